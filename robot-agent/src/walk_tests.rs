use super::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn scan_with(ahead: f32) -> LidarScan {
    let n = 36;
    let mut ranges = vec![3.5; n];
    ranges[18] = ahead; // straight ahead
    LidarScan {
        angle_min: -std::f32::consts::PI,
        angle_increment: std::f32::consts::TAU / n as f32,
        range_max: 3.5,
        ranges,
    }
}

#[test]
fn cruises_when_clear_and_turns_away_from_an_obstacle() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut w = BallisticWalk::new(WalkConfig::default());
    let pose = Pose::new(0.0, 0.0, 0.0);
    let v = w.control(&pose, &scan_with(2.0), &mut rng);
    assert_eq!(v.linear, 0.2);
    let v = w.control(&pose, &scan_with(0.2), &mut rng);
    assert_eq!(v.linear, 0.0);
    assert!(v.angular != 0.0);
    let Mode::Turn { target } = w.mode else {
        panic!()
    };
    // The new heading points into the half-plane away from the obstacle (which is at 0 rad).
    assert!(target.abs() >= FRAC_PI_2 - 1e-9, "{target}");
    // Once turned, it cruises again.
    let v = w.control(&Pose::new(0.0, 0.0, target), &scan_with(3.5), &mut rng);
    assert_eq!(v.linear, 0.2);
    assert_eq!(w.turns(), 1);
}

#[test]
fn a_robot_that_makes_no_progress_turns_away() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut w = BallisticWalk::new(WalkConfig::default());
    // Something at the robot's left (bearing +80 deg), outside the front arc, blocks it.
    let mut scan = scan_with(3.5);
    scan.ranges[26] = 0.21; // -180 + 26 * 10 = +80 deg
    let pose = Pose::new(1.0, 1.0, 0.0);
    for _ in 0..STALL_STEPS {
        assert_eq!(w.control(&pose, &scan, &mut rng).linear, 0.2);
    }
    let v = w.control(&pose, &scan, &mut rng);
    assert_eq!(v.linear, 0.0, "stuck: turn instead of pushing on");
    assert_eq!(w.stalls(), 1);
    let Mode::Turn { target } = w.mode else {
        panic!()
    };
    // Away from +80 deg: somewhere in [-190, -10] deg, i.e. pointing rightwards.
    assert!(wrap(target - (80f64.to_radians() + PI)).abs() <= FRAC_PI_2 + 1e-9);
}

#[test]
fn automode_spins_away_for_at_most_rwm_steps_then_goes_straight() {
    let cfg = WalkConfig {
        turn: TurnModel::AutoMoDe { rwm: 20 },
        ..WalkConfig::default()
    };
    let pose = Pose::new(0.0, 0.0, 0.0);
    // The obstacle a little to the left of straight ahead (+10 deg): spin right.
    let mut scan = scan_with(3.5);
    scan.ranges[19] = 0.2;
    let mut spins = Vec::new();
    for seed in 0..30 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut w = BallisticWalk::new(cfg.clone());
        let mut n = 0;
        loop {
            let v = w.control(&pose, &scan, &mut rng);
            if v.linear > 0.0 {
                break;
            }
            assert!(v.angular < 0.0, "spins right, away from the left: {v:?}");
            n += 1;
            // Once the spin has started, the scan no longer matters until it ends.
            scan.ranges[19] = 3.5;
        }
        assert!(n <= 20, "{n} steps");
        spins.push(n);
        scan.ranges[19] = 0.2;
    }
    // U[0, 20]: both short and long spins occur.
    assert!(
        spins.iter().any(|n| *n <= 5) && spins.iter().any(|n| *n >= 15),
        "{spins:?}"
    );
}

/// The front arc worked out once per layout finds what going through every beam finds,
/// also when the lidar's layout changes under it.
#[test]
fn the_remembered_front_arc_finds_the_nearest_obstacle_ahead() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut w = BallisticWalk::new(WalkConfig::default());
    for case in 0..300 {
        let n = [36, 36, 37, 360, 4][case % 5];
        let mut scan = scan_with(3.5);
        scan.angle_increment = std::f32::consts::TAU / n as f32;
        scan.angle_min = if case % 7 == 0 {
            -1.0
        } else {
            -std::f32::consts::PI
        };
        scan.ranges = (0..n)
            .map(|_| match rng.gen_range(0..10) {
                0 => f32::INFINITY,
                1 => f32::NAN,
                2 => 1.0, // ties: the first is kept
                _ => rng.gen_range(0.1..3.5),
            })
            .collect();
        let expected = BallisticWalk::nearest_within(&scan, w.cfg.front_half_angle);
        assert_eq!(w.nearest_ahead(&scan), expected, "case {case}");
    }
}

/// The scans of beams that hit at `hits` (f64, as the lidar casts them): whole, and as a
/// simulator casting only `need` reads them (NaN outside it, infinity for a hit at or
/// beyond a shortened range, the rest rounded to f32 as the whole scan's).
fn scans(hits: &[f64], need: &ScanNeed) -> (LidarScan, LidarScan) {
    let mut whole = scan_with(3.5);
    whole.ranges = hits.iter().map(|&d| d as f32).collect();
    let mut part = whole.clone();
    for (k, (r, &d)) in part.ranges.iter_mut().zip(hits).enumerate() {
        *r = match need {
            _ if !need.covers(k) => f32::NAN,
            ScanNeed::Part { within, .. } if d >= *within => f32::INFINITY,
            _ => *r,
        };
    }
    (whole, part)
}

/// A walk fed only what [`BallisticWalk::scan_need`] asks for does what a walk fed whole
/// scans does, step for step: through turns, spins, stalls and hits at the avoid distance
/// give or take a little more than an f32 step, for both turn models and for a front arc of
/// a half turn (where a turn may be done at once and the walk reads its scan again).
#[test]
fn a_walk_fed_only_what_it_needs_walks_as_one_fed_whole_scans() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut needs = [0usize; 3];
    let configs = [
        (TurnModel::Away, PI / 4.0),
        (TurnModel::AutoMoDe { rwm: 6 }, PI / 4.0),
        (TurnModel::Away, PI),
    ];
    for (turn, front_half_angle) in configs {
        let cfg = WalkConfig {
            turn,
            front_half_angle,
            ..WalkConfig::default()
        };
        let (mut whole, mut part) = (BallisticWalk::new(cfg.clone()), BallisticWalk::new(cfg));
        let (mut rng_w, mut rng_p) = (ChaCha8Rng::seed_from_u64(1), ChaCha8Rng::seed_from_u64(1));
        let (mut pose, mut held) = (Pose::new(0.0, 0.0, 0.0), 0);
        let mut hits = vec![3.5; 36];
        for step in 0..20_000 {
            // Half the scans show nothing near, the rest obstacles all round.
            let clear = rng.gen_bool(0.5);
            for d in hits.iter_mut() {
                *d = match rng.gen_range(0..8) {
                    _ if clear => rng.gen_range(0.6..3.5),
                    // At the avoid distance, give or take up to four f32 steps.
                    0 => 0.35 + rng.gen_range(-1.2e-7..1.2e-7),
                    1 => rng.gen_range(0.1..0.6),
                    _ => rng.gen_range(0.6..3.5),
                };
            }
            let need = part.scan_need(&pose);
            needs[match need {
                ScanNeed::Nothing => 0,
                ScanNeed::Part { .. } => 1,
                ScanNeed::All => 2,
            }] += 1;
            let (scan, cast) = scans(&hits, &need);
            let v = whole.control(&pose, &scan, &mut rng_w);
            let u = part.control(&pose, &cast, &mut rng_p);
            assert_eq!(v, u, "step {step} ({turn:?}, {need:?})");
            // Now and then the robot is held where it is for a few steps, so it stalls.
            if held == 0 && rng.gen_bool(0.05) {
                held = rng.gen_range(1..8);
            }
            if held > 0 {
                held -= 1;
            } else {
                pose = Pose::new(
                    pose.x + 0.1 * v.linear * pose.theta.cos(),
                    pose.y + 0.1 * v.linear * pose.theta.sin(),
                    wrap(pose.theta + 0.1 * v.angular),
                );
            }
        }
        assert_eq!(
            (whole.turns(), whole.stalls()),
            (part.turns(), part.stalls())
        );
        assert!(
            whole.turns() > 100 && whole.stalls() > 10,
            "{turn:?}: {} turns, {} stalls",
            whole.turns(),
            whole.stalls()
        );
    }
    assert!(needs.iter().all(|&n| n > 100), "needs seen: {needs:?}");
}
