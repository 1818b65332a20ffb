//! World parameters. Defaults follow DESIGN.md's table; every value the paper does not give is
//! marked and explained.

use protocol::PersonId;

/// The robot body and its sensors (TurtleBot3 Burger-like: the paper says "a standard mobile
/// robot model equipped with LIDAR and IMU" and gives no numbers).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotConfig {
    /// Body radius, m (TurtleBot3 Burger: ~0.105 m).
    pub radius: f64,
    /// Speed limits applied by the world, m/s and rad/s (TurtleBot3: 0.22 m/s, 2.84 rad/s).
    pub max_linear: f64,
    pub max_angular: f64,
    /// LIDAR beams over 360 degrees and maximum range, m (LDS-01: 360 beams, 3.5 m; 36 beams are
    /// plenty for the avoidance rule and ten times cheaper to cast).
    pub lidar_beams: usize,
    pub lidar_range: f64,
    /// A robot whose last command is older than this stops (a dead agent must not drive on).
    pub command_timeout_ms: u64,
}

impl Default for RobotConfig {
    fn default() -> Self {
        RobotConfig {
            radius: 0.105,
            max_linear: 0.22,
            max_angular: 2.84,
            lidar_beams: 36,
            lidar_range: 3.5,
            command_timeout_ms: 500,
        }
    }
}

/// The people automatons (paper: "can transition to an adjacent location every 20 seconds with a
/// fixed probability, biased so that automatons stay longer in rooms than corridors").
#[derive(Debug, Clone, PartialEq)]
pub struct PeopleConfig {
    pub names: Vec<PersonId>,
    /// Period of the move decision, ms (paper: 20 s).
    pub step_ms: u64,
    /// Probability of leaving a room at a step: 0.1 gives a geometric stay of mean 20/0.1 = 200 s,
    /// the paper's "average time for a person to move".
    pub p_leave_room: f64,
    /// Probability of leaving the corridor at a step (*not in the paper*): 0.8, mean stay 25 s, so
    /// people mostly pass through the corridor as the paper says they "spend little time" there.
    pub p_leave_corridor: f64,
}

/// The paper's "average time for a person to move", s.
pub const PAPER_MEAN_MOVE_S: f64 = 200.0;

/// Two readings of the paper's 200 s: it gives no stay per location, only that automatons "stay
/// longer in rooms than corridors" and "the average time for a person to move (200 s)".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum PeopleRate {
    /// 200 s is the mean stay in a room (p = step / 200 s = 0.1 per 20 s step).
    #[default]
    RoomStay,
    /// 200 s is the mean time between any two moves: rooms open onto the corridor, so a room
    /// stay and a corridor stay alternate and average 200 s (a room stay of 400 s less the
    /// corridor's mean stay: 375 s with the default corridor).
    AnyMove,
}

impl PeopleRate {
    pub fn name(self) -> &'static str {
        match self {
            PeopleRate::RoomStay => "room-stay",
            PeopleRate::AnyMove => "any-move",
        }
    }

    /// The probability of leaving a room per step of `step_ms`, given that of leaving the
    /// corridor (at most 1: a room stay is at least one step).
    pub fn p_leave_room(self, step_ms: u64, p_leave_corridor: f64) -> f64 {
        let step_s = step_ms as f64 / 1000.0;
        let room_stay_s = match self {
            PeopleRate::RoomStay => PAPER_MEAN_MOVE_S,
            PeopleRate::AnyMove => 2.0 * PAPER_MEAN_MOVE_S - step_s / p_leave_corridor,
        };
        step_s / room_stay_s.max(step_s)
    }
}

impl Default for PeopleConfig {
    fn default() -> Self {
        PeopleConfig {
            names: ["alice", "bob", "carol", "dave"]
                .iter()
                .map(|n| PersonId((*n).to_string()))
                .collect(),
            step_ms: 20_000,
            p_leave_room: 0.1,
            p_leave_corridor: 0.8,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct WorldConfig {
    pub robot: RobotConfig,
    pub people: PeopleConfig,
    /// Physics and control step, ms (*: 0.1 s, a typical ROS control rate of 10 Hz).
    pub dt_ms: u64,
}

impl Default for WorldConfig {
    fn default() -> Self {
        WorldConfig {
            robot: RobotConfig::default(),
            people: PeopleConfig::default(),
            dt_ms: 100,
        }
    }
}
