use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn fast(
    pose: &Pose,
    beams: usize,
    range: f64,
    walls: &[Segment],
    bodies: &[(P2, f64)],
) -> LidarScan {
    let lidar = Lidar::new(beams, range);
    let mut scan = lidar.start(pose);
    for w in walls {
        scan.wall(w);
    }
    for (c, r) in bodies {
        scan.body(c, *r);
    }
    scan.finish()
}

#[test]
fn fast_atan2_is_within_a_twentieth_of_the_slack() {
    let mut worst = 0.0f64;
    for i in 0..100_000 {
        let a = -PI + TAU * i as f64 / 100_000.0;
        for r in [1e-3, 1.0, 7.0] {
            let (y, x) = (r * a.sin(), r * a.cos());
            let err = (fast_atan2(y, x) - y.atan2(x)).abs();
            // The same angle either side of the cut at pi.
            worst = worst.max(err.min(TAU - err));
        }
    }
    assert!(worst < ANGLE_SLACK / 20.0, "{worst}");
    assert_eq!(fast_atan2(0.0, 0.0), 0.0);
}

#[test]
fn odd_poses_and_bodies_read_as_the_reference_reads_them() {
    let wall = Segment::new(P2::new(2.0, -5.0), P2::new(2.0, 5.0));
    for theta in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 1e300, -1e20] {
        let pose = Pose::new(0.0, 0.0, theta);
        let r = scan_reference(&pose, 36, 3.5, &[wall], &[]);
        let f = fast(&pose, 36, 3.5, &[wall], &[]);
        assert_eq!(r.ranges.len(), f.ranges.len());
        assert!(
            f.ranges.iter().all(|v| v.is_finite() && *v <= 3.5),
            "{theta}"
        );
    }
    for radius in [-0.1, 0.0, f64::NAN] {
        let pose = Pose::new(0.0, 0.0, 0.3);
        let bodies = [(P2::new(1.0, 0.0), radius)];
        let (r, f) = (
            scan_reference(&pose, 36, 3.5, &[], &bodies),
            fast(&pose, 36, 3.5, &[], &bodies),
        );
        assert_eq!(r.ranges, f.ranges, "radius {radius}");
    }
}

/// From a point on a wall every beam not along it meets the wall at once, whether every
/// beam is cast or only those within the arc between the wall's ends; also on slanted walls,
/// where the point is on the line only to a rounding.
#[test]
fn a_lidar_on_a_wall_reads_zero_all_round() {
    let flat = Segment::new(P2::new(-2.0, 0.0), P2::new(3.0, 0.0));
    for beams in [36, 360] {
        let pose = Pose::new(0.5, 0.0, 0.3);
        let (r, f) = (
            scan_reference(&pose, beams, 3.5, &[flat], &[]),
            fast(&pose, beams, 3.5, &[flat], &[]),
        );
        assert_eq!(r.ranges, f.ranges, "{beams} beams");
        assert!(f.ranges.iter().filter(|&&v| v == 0.0).count() >= beams - 2);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..2000 {
        let a = P2::new(rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0));
        let b = P2::new(rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0));
        let on = a + (b - a) * rng.gen_range(0.05..0.95);
        let pose = Pose::new(on.x, on.y, rng.gen_range(-4.0..4.0));
        let wall = Segment::new(a, b);
        let r = scan_reference(&pose, 360, 3.5, &[wall], &[]);
        let f = fast(&pose, 360, 3.5, &[wall], &[]);
        for (k, (r, f)) in r.ranges.iter().zip(&f.ranges).enumerate() {
            assert!((r - f).abs() <= 1e-5, "case {case} beam {k}: {r} vs {f}");
        }
    }
}

#[test]
fn sees_the_wall_ahead_and_a_robot_behind() {
    let wall = Segment::new(P2::new(2.0, -5.0), P2::new(2.0, 5.0));
    let body = (P2::new(-1.0, 0.0), 0.1);
    for s in [
        scan_reference(&Pose::new(0.0, 0.0, 0.0), 36, 3.5, &[wall], &[body]),
        fast(&Pose::new(0.0, 0.0, 0.0), 36, 3.5, &[wall], &[body]),
    ] {
        let ahead = s.ranges[18]; // -pi + 18 * 10 deg = 0
        assert!((ahead - 2.0).abs() < 1e-5, "{ahead}");
        assert!((s.ranges[0] - 0.9).abs() < 1e-5, "{}", s.ranges[0]);
        assert!((s.ranges[9] - 3.5).abs() < 1e-5); // straight right: nothing
        assert!((s.bearing(18)).abs() < 1e-5);
    }
}

/// Random rooms of walls and bodies, beams through wall ends and along walls: the fast scan
/// (walls culled by angle for 360 beams, every beam for the rest; bodies always culled)
/// reads what casting every beam against everything reads, to the last f32 steps that beam
/// directions by rotation may move (the bits of whole runs are compared in the simulation
/// tests).
#[test]
fn culled_scan_equals_casting_every_beam() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut worst = 0.0f32;
    for case in 0..4000 {
        let beams = [4, 36, 37, 360][case % 4];
        let pose = Pose::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-10.0..10.0),
        );
        let mut walls: Vec<Segment> = (0..rng.gen_range(0..12))
            .map(|_| {
                let mut p = || P2::new(rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0));
                let (a, b) = (p(), p());
                Segment::new(a, b)
            })
            .collect();
        // Walls whose ends lie a hair inside beams 3 and 7 (far less than the atan2 error),
        // and one along beam 5's line.
        let at = |k: f64, off: f64, d: f64| {
            let a = pose.theta + ANGLE_MIN + TAU / beams as f64 * k + off;
            pose.position() + Vector2::new(a.cos(), a.sin()) * d
        };
        walls.push(Segment::new(at(3.0, -1e-7, 1.5), at(3.0, 0.3, 2.0)));
        walls.push(Segment::new(at(7.0, -0.4, 2.5), at(7.0, 1e-7, 1.0)));
        walls.push(Segment::new(at(5.0, 0.0, 0.5), at(5.0, 0.0, 2.0)));
        let bodies: Vec<(P2, f64)> = (0..rng.gen_range(0..8))
            .map(|_| {
                let c = P2::new(rng.gen_range(-4.0..4.0), rng.gen_range(-4.0..4.0));
                (c, 0.105)
            })
            .collect();
        let reference = scan_reference(&pose, beams, 3.5, &walls, &bodies);
        let culled = fast(&pose, beams, 3.5, &walls, &bodies);
        assert_eq!(reference.ranges.len(), culled.ranges.len());
        for (k, (r, c)) in reference.ranges.iter().zip(&culled.ranges).enumerate() {
            // Beam directions by rotation differ from sin/cos of the sum in the last bit.
            assert!((r - c).abs() <= 1e-5, "case {case} beam {k}: {r} vs {c}");
            worst = worst.max((r - c).abs());
        }
    }
    assert!(worst < 1e-5);
}

/// A scan of some beams to a shorter range reads what the whole scan reads on those beams
/// where it hits nearer than that range, infinity where it does not, and NaN elsewhere.
#[test]
fn a_part_scan_reads_the_whole_scan_where_it_casts() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut near_hits = 0;
    for case in 0..4000 {
        let beams = [36, 37, 360][case % 3];
        let pose = Pose::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-10.0..10.0),
        );
        let walls: Vec<Segment> = (0..rng.gen_range(0..12))
            .map(|_| {
                let mut p = || P2::new(rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0));
                Segment::new(p(), p())
            })
            .collect();
        let bodies: Vec<(P2, f64)> = (0..rng.gen_range(0..8))
            .map(|_| {
                (
                    P2::new(rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0)),
                    0.105,
                )
            })
            .collect();
        let a = rng.gen_range(0..beams);
        let b = rng.gen_range(0..beams);
        let within = [0.35, 1.0, 3.5, 9.0, f64::NAN, -0.2][case % 6];
        #[allow(clippy::reversed_empty_ranges)] // asked for, as bad input
        let need = match case % 7 {
            0 => ScanNeed::Nothing,
            1 => ScanNeed::All,
            // Runs backwards and past the last beam: clamped, never a panic.
            2 => ScanNeed::Part {
                runs: [a.max(b)..a.min(b), beams - 3..beams + 40],
                within,
            },
            _ => ScanNeed::Part {
                runs: [a.min(b)..a.max(b), 0..rng.gen_range(0..beams)],
                within,
            },
        };
        let lidar = Lidar::new(beams, 3.5);
        let cast = |need: &ScanNeed| {
            let mut scan = lidar.start_part(&pose, need);
            walls.iter().for_each(|w| scan.wall(w));
            bodies.iter().for_each(|(c, r)| scan.body(c, *r));
            scan.finish()
        };
        let (whole, part) = (cast(&ScanNeed::All), cast(&need));
        let short = match &need {
            ScanNeed::Part { within, .. } => *within < 3.5,
            _ => false,
        };
        for (k, (w, p)) in whole.ranges.iter().zip(&part.ranges).enumerate() {
            let ok = if !need.covers(k) {
                p.is_nan()
            } else if short && *p == f32::INFINITY {
                // Beyond the range asked for (a hit just under it may round up to it).
                f64::from(*w) >= within * (1.0 - 1e-7)
            } else {
                near_hits += usize::from(short);
                p.to_bits() == w.to_bits() && (!short || f64::from(*w) < within * (1.0 + 1e-7))
            };
            assert!(ok, "case {case} beam {k} of {need:?}: {p} (whole scan {w})");
        }
    }
    assert!(
        near_hits > 1000,
        "{near_hits} beams hit within a short range"
    );
}
