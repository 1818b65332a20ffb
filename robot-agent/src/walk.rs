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
#[path = "walk_tests.rs"]
mod tests;
