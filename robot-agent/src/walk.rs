//! Ballistic motion (Kegeleirs et al.): drive straight at cruise speed; when the LIDAR shows an
//! obstacle ahead closer than a threshold, turn in place by a random angle away from it, then
//! drive straight again. A robot that commands cruise speed but makes no progress for a few
//! steps (jammed against another robot or a wall edge outside the front arc) turns away from the
//! nearest return anywhere around it.

use protocol::{LidarScan, Pose, ScanNeed, Velocity};
use rand::Rng;
use std::f64::consts::{FRAC_PI_2, PI};

#[derive(Debug, Clone, PartialEq)]
pub struct WalkConfig {
    /// Forward speed, m/s (*: 0.2 m/s, just under a TurtleBot3's 0.22 m/s limit).
    pub cruise_speed: f64,
    /// Turn rate while turning in place, rad/s (*).
    pub turn_speed: f64,
    /// An obstacle closer than this (from the robot's centre, m) within the front arc triggers a
    /// turn (*: 0.35 m = robot radius + ~0.25 m of braking room).
    pub avoid_distance: f64,
    /// Half-width of the front arc, rad (*: 45 degrees each side).
    pub front_half_angle: f64,
    /// How the robot turns away from an obstacle.
    pub turn: TurnModel,
}

/// The turn of the ballistic motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TurnModel {
    /// Turn in place to the direction opposite the obstacle, give or take a quarter turn (*).
    Away,
    /// AutoMoDe's exploration module (Francesca et al.): spin in place away from the obstacle
    /// for N control steps, N uniform in [0, rwm], then go straight again.
    AutoMoDe { rwm: u32 },
}

impl Default for WalkConfig {
    fn default() -> Self {
        WalkConfig {
            cruise_speed: 0.2,
            turn_speed: 1.5,
            avoid_distance: 0.35,
            front_half_angle: PI / 4.0,
            turn: TurnModel::Away,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Cruise,
    Turn {
        target: f64,
    },
    /// Spin at the turn rate in `direction` (+1 left, -1 right) for `steps` more control steps.
    Spin {
        steps: u32,
        direction: f64,
    },
}

/// Steps without progress while cruising before the robot counts as stuck.
const STALL_STEPS: u32 = 3;
/// Progress below this per step (m) counts as none.
const STALL_DISTANCE: f64 = 0.002;
/// A turn within this of its target heading (rad) is done.
const TURN_DONE: f64 = 0.05;

#[derive(Debug, Clone)]
pub struct BallisticWalk {
    cfg: WalkConfig,
    mode: Mode,
    turns: u64,
    stalls: u64,
    /// Where the robot was at the last cruising step, and for how many steps it has not moved.
    last_cruise: Option<(f64, f64)>,
    stalled_steps: u32,
    /// The beams of the front arc for the scans' layout, worked out once (every scan of a
    /// lidar has the same).
    front: FrontArc,
}

/// The beams within the front arc for scans laid out as `layout` (first angle, increment,
/// count, and the arc's half angle, as bits): their index and bearing from straight ahead, in
/// beam order; and what a cruising robot reads of such a scan.
#[derive(Debug, Clone, Default)]
struct FrontArc {
    layout: Option<(u32, u32, usize, u64)>,
    beams: Vec<(usize, f64)>,
    need: Option<ScanNeed>,
}

impl FrontArc {
    /// The beams of the arc for `scan`'s layout, worked out (with what a cruising robot reads
    /// of such scans) when the layout is new.
    fn beams_for(&mut self, scan: &LidarScan, half_angle: f64, within: f64) -> &[(usize, f64)] {
        let layout = (
            scan.angle_min.to_bits(),
            scan.angle_increment.to_bits(),
            scan.ranges.len(),
            half_angle.to_bits(),
        );
        if self.layout != Some(layout) {
            self.layout = Some(layout);
            self.beams = arc(scan, half_angle).collect();
            self.need = Some(if within.is_finite() {
                ScanNeed::part(self.beams.iter().map(|&(i, _)| i), within)
            } else {
                ScanNeed::All
            });
        }
        &self.beams
    }
}

/// The beams of `scan` within `half_angle` of straight ahead: index and bearing, in beam order.
fn arc(scan: &LidarScan, half_angle: f64) -> impl Iterator<Item = (usize, f64)> + '_ {
    (0..scan.ranges.len())
        .map(|i| (i, wrap(scan.bearing(i) as f64)))
        .filter(move |(_, b)| b.abs() <= half_angle)
}

/// Angle in (-pi, pi].
pub fn wrap(a: f64) -> f64 {
    let t = a + PI;
    // Already within a turn, the remainder is `t` itself: skip libm's fmod (the same bits).
    let t = if (0.0..2.0 * PI).contains(&t) {
        t
    } else {
        t.rem_euclid(2.0 * PI)
    };
    let a = t - PI;
    if a == -PI {
        PI
    } else {
        a
    }
}

impl BallisticWalk {
    pub fn new(cfg: WalkConfig) -> Self {
        BallisticWalk {
            cfg,
            mode: Mode::Cruise,
            turns: 0,
            stalls: 0,
            last_cruise: None,
            stalled_steps: 0,
            front: FrontArc::default(),
        }
    }

    /// Number of times the robot found itself stuck and turned.
    pub fn stalls(&self) -> u64 {
        self.stalls
    }

    /// Number of avoidance turns started so far.
    pub fn turns(&self) -> u64 {
        self.turns
    }

    pub fn is_turning(&self) -> bool {
        matches!(self.mode, Mode::Turn { .. } | Mode::Spin { .. })
    }

    /// The nearest return within `half_angle` of straight ahead: (range, relative bearing).
    fn nearest_within(scan: &LidarScan, half_angle: f64) -> Option<(f64, f64)> {
        Self::nearest_of(scan, arc(scan, half_angle))
    }

    /// The nearest finite return of `beams` (index, bearing); the first of equals.
    fn nearest_of(
        scan: &LidarScan,
        beams: impl Iterator<Item = (usize, f64)>,
    ) -> Option<(f64, f64)> {
        beams
            .filter_map(|(i, b)| {
                let r = *scan.ranges.get(i)?;
                r.is_finite().then_some((r as f64, b))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// [`Self::nearest_within`] the front arc.
    fn nearest_ahead(&mut self, scan: &LidarScan) -> Option<(f64, f64)> {
        let (half_angle, within) = (self.cfg.front_half_angle, self.avoid_within());
        Self::nearest_of(
            scan,
            self.front
                .beams_for(scan, half_angle, within)
                .iter()
                .copied(),
        )
    }

    /// Hits nearer than this decide whether to avoid: a hit at or beyond it, rounded to the
    /// scan's f32, still reads at least the avoid distance (f32 rounds by under 1e-7 of it).
    fn avoid_within(&self) -> f64 {
        self.cfg.avoid_distance.max(0.0) * (1.0 + 1e-6)
    }

    /// Whether a turn toward `target` is done at `pose`.
    fn turned(target: f64, pose: &Pose) -> bool {
        let err = wrap(target - pose.theta);
        // A NaN heading goes on as cruising.
        err.abs() <= TURN_DONE || err.is_nan()
    }

    /// The steps without progress counted once the robot is at `pose`.
    fn stalled_steps_at(&self, pose: &Pose) -> u32 {
        match self.last_cruise {
            Some((x, y)) => {
                let moved = ((pose.x - x).powi(2) + (pose.y - y).powi(2)).sqrt();
                if moved < STALL_DISTANCE {
                    self.stalled_steps + 1
                } else {
                    0
                }
            }
            None => self.stalled_steps,
        }
    }

    /// What [`Self::control`] at `pose` will read of its scan: nothing while turning or
    /// spinning, every beam when stuck, else the front arc's hits nearer than the avoid
    /// distance (every beam until a scan has shown the lidar's layout).
    pub fn scan_need(&self, pose: &Pose) -> ScanNeed {
        match self.mode {
            Mode::Spin { .. } => return ScanNeed::Nothing,
            Mode::Turn { target } if !Self::turned(target, pose) => return ScanNeed::Nothing,
            _ => {}
        }
        if self.stalled_steps_at(pose) >= STALL_STEPS {
            return ScanNeed::All;
        }
        self.front.need.clone().unwrap_or(ScanNeed::All)
    }

    fn start_turn(&mut self, pose: &Pose, obstacle_bearing: f64, rng: &mut impl Rng) {
        self.mode = match self.cfg.turn {
            TurnModel::Away => {
                // Away from the obstacle: its opposite direction, give or take a quarter turn.
                let away = obstacle_bearing + PI + rng.gen_range(-FRAC_PI_2..FRAC_PI_2);
                Mode::Turn {
                    target: wrap(pose.theta + away),
                }
            }
            TurnModel::AutoMoDe { rwm } => Mode::Spin {
                steps: rng.gen_range(0..=rwm),
                // An obstacle on the left (positive bearing) sends the robot spinning right.
                direction: if obstacle_bearing > 0.0 { -1.0 } else { 1.0 },
            },
        };
        self.turns += 1;
        self.last_cruise = None;
        self.stalled_steps = 0;
    }

    /// One control step from the latest pose and scan.
    pub fn control(&mut self, pose: &Pose, scan: &LidarScan, rng: &mut impl Rng) -> Velocity {
        if let Mode::Spin { steps, direction } = self.mode {
            if steps > 0 {
                self.mode = Mode::Spin {
                    steps: steps - 1,
                    direction,
                };
                return Velocity {
                    linear: 0.0,
                    angular: direction * self.cfg.turn_speed,
                };
            }
            // A spin of 0 steps goes straight on: if the obstacle is still ahead, the next
            // step draws again (but not in this one, so the walk cannot loop on itself).
            self.mode = Mode::Cruise;
            self.last_cruise = Some((pose.x, pose.y));
            return Velocity {
                linear: self.cfg.cruise_speed,
                angular: 0.0,
            };
        }
        if let Mode::Turn { target } = self.mode {
            if !Self::turned(target, pose) {
                let err = wrap(target - pose.theta);
                // Slow down near the target so one control step does not overshoot it.
                let w = (3.0 * err.abs()).min(self.cfg.turn_speed);
                return Velocity {
                    linear: 0.0,
                    angular: w.copysign(err),
                };
            }
            self.mode = Mode::Cruise;
        }
        self.stalled_steps = self.stalled_steps_at(pose);
        if self.stalled_steps >= STALL_STEPS {
            self.stalls += 1;
            let bearing = Self::nearest_within(scan, PI).map_or(0.0, |(_, b)| b);
            self.start_turn(pose, bearing, rng);
            return self.control(pose, scan, rng);
        }
        match self.nearest_ahead(scan) {
            Some((range, bearing)) if range < self.cfg.avoid_distance => {
                self.start_turn(pose, bearing, rng);
                self.control(pose, scan, rng)
            }
            _ => {
                self.last_cruise = Some((pose.x, pose.y));
                Velocity {
                    linear: self.cfg.cruise_speed,
                    angular: 0.0,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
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
            let (mut rng_w, mut rng_p) =
                (ChaCha8Rng::seed_from_u64(1), ChaCha8Rng::seed_from_u64(1));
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
}
