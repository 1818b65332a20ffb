//! A 360-degree ray-cast LIDAR against walls and other robots' bodies.
//!
//! [`Lidar`] turns the beam directions with one rotation per scan and casts each body only
//! against the beams inside the angle it covers as seen from the robot; walls against every beam
//! in one vectorised loop for the usual few beams, and like bodies above 64; [`scan_reference`]
//! casts every beam against everything, with a sine and cosine per beam, and is kept as the
//! oracle the fast scan is tested against and as `swarm bench sim --baseline`.

use nalgebra::Vector2;
use protocol::geometry::ray_circle_hit;
use protocol::{LidarScan, Pose, ScanNeed, Segment, P2};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Beam 0 points backwards (-pi) so the scan is symmetric around straight ahead.
const ANGLE_MIN: f64 = -PI;

/// Beams within this angle outside a wall's or body's extent are still cast: the extent comes
/// from [`fast_atan2`], whose error is 20 times smaller, so no beam that hits is skipped (the
/// beams cast are tested exactly).
const ANGLE_SLACK: f64 = 2e-4;

/// `atan2` to within 1e-5 rad (a degree-11 odd polynomial on `[-1, 1]`, then octant symmetry):
/// only decides which beams to cast, at a fraction of libm's cost.
fn fast_atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let (num, den) = if ay > ax { (ax, ay) } else { (ay, ax) };
    if den == 0.0 {
        return 0.0;
    }
    let t = num / den;
    let t2 = t * t;
    let mut a = t
        * (0.999_977_26
            + t2 * (-0.332_623_47
                + t2 * (0.193_543_46
                    + t2 * (-0.116_432_87 + t2 * (0.052_653_32 - t2 * 0.011_721_20)))));
    if ay > ax {
        a = FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = PI - a;
    }
    if y < 0.0 {
        -a
    } else {
        a
    }
}

/// `floor` for the beam arithmetic's small values, without a libm call.
fn floor_i64(v: f64) -> i64 {
    let t = v as i64; // saturates; NaN is 0
    if (t as f64) > v {
        t.saturating_sub(1)
    } else {
        t
    }
}

fn cross(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// A lidar's fixed geometry: its range and its beams' directions relative to beam 0.
#[derive(Debug, Clone)]
pub struct Lidar {
    range: f64,
    inc: f64,
    /// `(cos, sin)` of `inc * i`.
    offsets: Vec<(f64, f64)>,
}

impl Lidar {
    pub fn new(beams: usize, range: f64) -> Lidar {
        let inc = TAU / beams.max(1) as f64;
        Lidar {
            range,
            inc,
            offsets: (0..beams)
                .map(|i| {
                    let (s, c) = (inc * i as f64).sin_cos();
                    (c, s)
                })
                .collect(),
        }
    }

    /// A scan from `pose`: feed it the walls and bodies near the robot, then [`Scan::finish`].
    /// Everything farther than the range may be fed too; it cannot shorten a beam.
    pub fn start(&self, pose: &Pose) -> Scan<'_> {
        self.start_part(pose, &ScanNeed::All)
    }

    /// A scan from `pose` of only what `need` asks for: the beams outside it read NaN, and
    /// those that hit nothing nearer than its range (when nearer than the lidar's) infinity.
    pub fn start_part(&self, pose: &Pose, need: &ScanNeed) -> Scan<'_> {
        self.start_turned(pose, &Heading::of(pose.theta), need)
    }

    /// [`Lidar::start_part`] with beam 0's direction for the pose's heading already worked
    /// out (it is worked out again if `heading` is another heading's).
    pub fn start_turned(&self, pose: &Pose, heading: &Heading, need: &ScanNeed) -> Scan<'_> {
        let heading = heading.at(pose.theta);
        let n = self.offsets.len();
        let (runs, range) = match need {
            ScanNeed::Nothing => ([(0, 0), (0, 0)], self.range),
            ScanNeed::All => ([(0, n), (0, 0)], self.range),
            ScanNeed::Part { runs, within } => (
                runs.clone()
                    .map(|r| (r.start.min(n), r.end.min(n).max(r.start.min(n)))),
                // A NaN range casts to the lidar's.
                within.min(self.range),
            ),
        };
        let (base, sin, cos) = (heading.base, heading.sin, heading.cos);
        let mut buf = vec![f64::NAN; 3 * n];
        if runs.iter().any(|&(lo, hi)| lo < hi) {
            let (dx, rest) = buf.split_at_mut(n);
            let (dy, best) = rest.split_at_mut(n);
            for &(lo, hi) in &runs {
                for k in lo..hi {
                    let (c, s) = self.offsets[k];
                    dx[k] = cos * c - sin * s;
                    dy[k] = sin * c + cos * s;
                    best[k] = range;
                }
            }
        }
        Scan {
            lidar: self,
            origin: pose.position(),
            base,
            buf,
            runs,
            range,
        }
    }
}

/// Beam 0's angle for a heading, and its sine and cosine: where a scan's beam directions are
/// turned from. Worth keeping while the heading stays (a cruising robot's does for many scans).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heading {
    theta: f64,
    base: f64,
    sin: f64,
    cos: f64,
}

impl Heading {
    pub fn of(theta: f64) -> Heading {
        let turn = theta + ANGLE_MIN;
        // Into [0, 2 pi) (give or take a rounding), without libm's fmod for a heading of a few
        // turns (the world keeps it within one).
        let base = if turn.abs() < 1e6 {
            turn - TAU * floor_i64(turn / TAU) as f64
        } else {
            turn.rem_euclid(TAU)
        };
        let (sin, cos) = base.sin_cos();
        Heading {
            theta,
            base,
            sin,
            cos,
        }
    }

    /// The same heading if `theta` is it, else the heading of `theta`.
    pub fn at(self, theta: f64) -> Heading {
        if self.theta.to_bits() == theta.to_bits() {
            self
        } else {
            Heading::of(theta)
        }
    }
}

/// Beam counts up to this cast every wall against every beam, a loop the compiler vectorises;
/// larger ones only against the beams inside the angle the wall covers, which costs two arc
/// tangents per wall and pays when most beams would miss it.
const EVERY_BEAM_UP_TO: usize = 64;

/// One scan being cast.
pub struct Scan<'a> {
    lidar: &'a Lidar,
    origin: P2,
    /// Beam 0's angle.
    base: f64,
    /// Three runs of one value per beam: the direction's x, its y (beam 0's direction turned by
    /// the beam's offset), and the nearest hit so far. Hits are kept in f64 and rounded once at
    /// the end: rounding is monotonic, so that is the minimum of the rounded hits.
    buf: Vec<f64>,
    /// The beams cast, as at most two runs `lo..hi`.
    runs: [(usize, usize); 2],
    /// Hits at or beyond this are not cast: the lidar's range, or a nearer one asked for.
    range: f64,
}

impl Scan<'_> {
    fn beams(&self) -> usize {
        self.lidar.offsets.len()
    }

    /// Angle of `v` from beam 0, in `[0, 2 pi)` give or take the slack.
    fn angle_of(&self, v: &Vector2<f64>) -> f64 {
        // `base` is in [0, 2 pi), the arc tangent in [-pi, pi].
        let mut a = fast_atan2(v.y, v.x) - self.base;
        // Twice at most (and never for a heading that is not finite, whose scan reads nothing).
        for _ in 0..2 {
            if a < 0.0 {
                a += TAU;
            }
        }
        a
    }

    /// The beams whose angle from beam 0 lies in `[from, from + len]`, widened by the slack,
    /// as at most two runs `lo..hi` (the second where the span wraps past the last beam).
    fn spans(&self, from: f64, len: f64) -> [(usize, usize); 2] {
        let n = self.beams();
        if !(from.is_finite() && len.is_finite()) {
            // A heading that is not finite: every beam (they read the range, as the reference's).
            return [(0, n), (0, 0)];
        }
        if n == 0 {
            return [(0, 0), (0, 0)];
        }
        let n64 = n as i64;
        // From the beam at or below the start: at most one beam more than needed.
        let first = floor_i64((from - ANGLE_SLACK) / self.lidar.inc);
        let last = floor_i64((from + len + ANGLE_SLACK) / self.lidar.inc);
        let count = last.saturating_sub(first).saturating_add(1).clamp(0, n64) as usize;
        // The spans start within a turn of beam 0 (a remainder only for those starting below).
        let lo = if (0..n64).contains(&first) {
            first
        } else {
            first.rem_euclid(n64)
        } as usize;
        let end = lo + count;
        [(lo, end.min(n)), (0, end.saturating_sub(n))]
    }

    /// Hits at or beyond this are not cast.
    pub fn range(&self) -> f64 {
        self.range
    }

    /// The parts of `spans` that are cast: at most four runs, some empty.
    fn cast_in(&self, spans: [(usize, usize); 2]) -> [(usize, usize); 4] {
        let [a, b] = spans;
        let [r, q] = self.runs;
        [(a, r), (a, q), (b, r), (b, q)].map(|(s, t)| {
            let lo = s.0.max(t.0);
            (lo, s.1.min(t.1).max(lo))
        })
    }

    pub fn wall(&mut self, w: &Segment) {
        let (range, o) = (self.range, self.origin);
        let outside = |a: f64, b: f64, v: f64| v < a.min(b) - range || v > a.max(b) + range;
        if outside(w.a.x, w.b.x, o.x) || outside(w.a.y, w.b.y, o.y) {
            return; // its box is beyond the range
        }
        if w.distance_to(&o) > range * (1.0 + 1e-9) {
            return; // every hit would read beyond the range
        }
        let (va, vb) = (w.a - o, w.b - o);
        let e = w.b - w.a;
        let n = self.beams();
        if n <= EVERY_BEAM_UP_TO {
            self.cast_wall_every_beam(&va, &e);
            return;
        }
        let (aa, ab) = (self.angle_of(&va), self.angle_of(&vb));
        // Seen from outside it, a segment covers the shorter arc between its ends.
        let d = (ab - aa).rem_euclid(TAU);
        if (d - PI).abs() <= ANGLE_SLACK {
            // The ends are (nearly) opposite: the robot is on the wall's line or a rounding off
            // it, where every beam not along the wall meets it at once, and the arc tangents'
            // error could pick the wrong half turn. Every beam, then.
            self.cast_wall_every_beam(&va, &e);
            return;
        }
        let (from, len) = if d <= PI { (aa, d) } else { (ab, TAU - d) };
        for (lo, hi) in self.cast_in(self.spans(from, len)) {
            self.cast_wall(lo, hi, &va, &e);
        }
    }

    /// Every beam cast against the wall from `origin + va` along `e`.
    fn cast_wall_every_beam(&mut self, va: &Vector2<f64>, e: &Vector2<f64>) {
        for (lo, hi) in self.runs {
            self.cast_wall(lo, hi, va, e);
        }
    }

    /// Beams `lo..hi` against the wall from `origin + va` along `e`: `Segment::ray_hit`'s
    /// arithmetic, with what does not depend on the beam done once and no branch per beam. The
    /// ray meets the wall's line at s = (va x e) / (dir x e), inside the wall when
    /// u = (va x dir) / (dir x e) is in [0, 1]; the signs of the numerators against the
    /// denominator's decide that without dividing.
    fn cast_wall(&mut self, lo: usize, hi: usize, va: &Vector2<f64>, e: &Vector2<f64>) {
        let n = self.beams();
        let num = cross(va, e);
        let (dirs, best) = self.buf.split_at_mut(2 * n);
        let (dx, dy) = dirs.split_at(n);
        for ((b, &x), &y) in best[lo..hi].iter_mut().zip(&dx[lo..hi]).zip(&dy[lo..hi]) {
            let denom = x * e.y - y * e.x;
            let cw = va.x * y - va.y * x;
            let s = num / denom;
            // Parallel (|denom| < 1e-12): a grazing ray does not "see" a zero-thickness wall.
            let ahead = (denom >= 1e-12 && cw >= 0.0 && cw <= denom && num >= 0.0)
                || (denom <= -1e-12 && cw <= 0.0 && cw >= denom && num <= 0.0);
            *b = if ahead && s < *b { s } else { *b };
        }
    }

    pub fn body(&mut self, centre: &P2, radius: f64) {
        let v = centre - self.origin;
        let reach = self.range + radius + 1e-6;
        let dist2 = v.norm_squared();
        if dist2 > reach * reach {
            return; // every hit would read beyond the range
        }
        let dist = dist2.sqrt();
        let spans = if dist <= radius || dist.is_nan() || radius.is_nan() || radius <= 0.0 {
            // Inside the body, or not a body: no shortcut.
            [(0, self.beams()), (0, 0)]
        } else {
            // asin is convex on [0, 1], so asin(x) <= x * pi / 2: a bound, not the angle.
            let half = radius / dist * FRAC_PI_2;
            self.spans(self.angle_of(&v) - half, 2.0 * half)
        };
        let n = self.beams();
        let cast = self.cast_in(spans);
        let (dirs, best) = self.buf.split_at_mut(2 * n);
        for (lo, hi) in cast {
            for k in lo..hi {
                let dir = Vector2::new(dirs[k], dirs[n + k]);
                if let Some(s) = ray_circle_hit(&self.origin, &dir, centre, radius) {
                    best[k] = best[k].min(s);
                }
            }
        }
    }

    pub fn finish(self) -> LidarScan {
        let n = self.beams();
        LidarScan {
            angle_min: ANGLE_MIN as f32,
            angle_increment: self.lidar.inc as f32,
            range_max: self.lidar.range as f32,
            ranges: self.buf[2 * n..]
                .iter()
                .map(|&r| {
                    // Nothing nearer than a shortened range: not "the range", but beyond it.
                    if r >= self.range && self.range < self.lidar.range {
                        f32::INFINITY
                    } else {
                        r as f32
                    }
                })
                .collect(),
        }
    }
}

/// Cast `beams` rays evenly over 360 degrees from `pose`, each against every wall and body.
/// Every hit beyond `range` reads `range`.
pub fn scan_reference(
    pose: &Pose,
    beams: usize,
    range: f64,
    walls: &[Segment],
    bodies: &[(P2, f64)],
) -> LidarScan {
    let origin = pose.position();
    let inc = TAU / beams.max(1) as f64;
    let ranges = (0..beams)
        .map(|i| {
            let a = pose.theta + ANGLE_MIN + inc * i as f64;
            let dir = Vector2::new(a.cos(), a.sin());
            let mut best = range;
            for w in walls {
                if let Some(s) = w.ray_hit(&origin, &dir) {
                    best = best.min(s);
                }
            }
            for (c, r) in bodies {
                if let Some(s) = ray_circle_hit(&origin, &dir, c, *r) {
                    best = best.min(s);
                }
            }
            best as f32
        })
        .collect();
    LidarScan {
        angle_min: ANGLE_MIN as f32,
        angle_increment: inc as f32,
        range_max: range as f32,
        ranges,
    }
}

#[cfg(test)]
#[path = "lidar_tests.rs"]
mod tests;
