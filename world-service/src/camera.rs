//! The camera frame model: what a frame taken by a robot shows. The paper samples an image from a
//! pool chosen by (the robot's location, the people present there); this is that key. The Zenoh
//! shell turns it into a JPEG, the in-process experiment hands it to a `Perception` model.

use protocol::{LocationId, PersonId, RobotId, SimTime};

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameTruth {
    pub robot: RobotId,
    pub frame_id: u64,
    pub taken_at: SimTime,
    /// The robot's location when the frame was taken (None if it stands outside every polygon).
    pub location: Option<LocationId>,
    /// People present in that location, in a stable order.
    pub present: Vec<PersonId>,
}
