//! Wire messages, one per key of DESIGN.md's key space. Each travels inside the envelope
//! (`crate::envelope`), postcard-encoded.

use crate::ids::{LocationId, PersonId, RobotId, SimTime};
use crate::records::Record;
use nalgebra::Point2;
use serde::{Deserialize, Serialize};

/// A planar pose: position in metres, heading in radians (counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl Pose {
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Pose { x, y, theta }
    }
    pub fn position(&self) -> Point2<f64> {
        Point2::new(self.x, self.y)
    }
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
    pub fn distance_to(&self, other: &Pose) -> f64 {
        (self.position() - other.position()).norm()
    }
}

/// A differential-drive command: forward speed (m/s) and turn rate (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Velocity {
    pub linear: f64,
    pub angular: f64,
}

impl Velocity {
    pub const STOP: Velocity = Velocity {
        linear: 0.0,
        angular: 0.0,
    };
    pub fn is_finite(&self) -> bool {
        self.linear.is_finite() && self.angular.is_finite()
    }
}

/// A 2-D laser scan: `ranges[i]` is the distance along heading `angle_min + i * angle_increment`
/// relative to the robot; `range_max` means nothing was hit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct LidarScan {
    pub angle_min: f32,
    pub angle_increment: f32,
    pub range_max: f32,
    pub ranges: Vec<f32>,
}

impl LidarScan {
    /// Bearing of beam `i`, relative to the robot's heading.
    pub fn bearing(&self, i: usize) -> f32 {
        self.angle_min + self.angle_increment * i as f32
    }
}

/// Inertial reading: yaw rate (rad/s) and forward acceleration (m/s^2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Imu {
    pub yaw_rate: f64,
    pub linear_acceleration: f64,
}

/// `robot/<id>/sensors`: perfect self-localisation (as in the paper), lidar and IMU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorReading {
    pub robot: RobotId,
    pub at: SimTime,
    pub pose: Pose,
    pub lidar: LidarScan,
    pub imu: Imu,
}

/// `robot/<id>/camera`: an encoded image (JPEG) and its frame id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CameraFrame {
    pub robot: RobotId,
    pub frame_id: u64,
    pub taken_at: SimTime,
    pub jpeg: Vec<u8>,
    /// Set only by a simulator that models the identification pipeline itself (the parametric
    /// or recorded perception): the identities the pipeline would report. `None` means: identify
    /// the JPEG through the face service, as a real robot does.
    pub identities: Option<Vec<PersonId>>,
}

/// `robot/<id>/cmd`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Command {
    pub robot: RobotId,
    pub at: SimTime,
    pub velocity: Velocity,
}

/// `robot/<id>/pose`: what the agent believes its pose is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseReport {
    pub robot: RobotId,
    pub at: SimTime,
    pub pose: Pose,
}

/// `robot/<id>/belief`: the agent's whole records table, published when it changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Belief {
    pub robot: RobotId,
    pub at: SimTime,
    pub records: Vec<Record>,
}

/// `gossip/<cx>/<cy>`: all of a robot's records, with where it stood, so receivers can drop
/// senders beyond radio range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gossip {
    pub sender: RobotId,
    pub sender_pose: Pose,
    pub sent_at: SimTime,
    pub records: Vec<Record>,
}

/// `face/identify` query.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdentifyRequest {
    pub robot: RobotId,
    pub frame_id: u64,
    pub jpeg: Vec<u8>,
}

/// One face found in an image: the enrolled person it matched (None = unknown), the descriptor
/// distance, and its box in pixels `[x, y, w, h]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Face {
    pub person: Option<PersonId>,
    pub distance: f32,
    pub bbox: [f32; 4],
}

/// `face/identify` reply.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdentifyReply {
    pub frame_id: u64,
    pub faces: Vec<Face>,
}

/// `clock`: the world's simulated time and its speed factor over real time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Clock {
    pub now: SimTime,
    pub speed: f64,
}

/// `control`: what an operator (the viewer) asks of the world: pause, or run at another speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WorldControl {
    pub paused: bool,
    /// Simulated seconds per real second; None keeps the current speed.
    pub speed: Option<f64>,
}

/// Where one person truly is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PersonState {
    pub person: PersonId,
    pub location: LocationId,
    pub x: f64,
    pub y: f64,
}

/// `truth/people`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthPeople {
    pub at: SimTime,
    pub people: Vec<PersonState>,
}

/// `truth/events`: person `person` left `from` and entered `to` at `at`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct MoveEvent {
    pub at: SimTime,
    pub person: PersonId,
    pub from: LocationId,
    pub to: LocationId,
}
