//! The perception seam: what a robot's camera frame yields as identities.
//!
//! A simulator calls a [`Perception`] with a frame's ground truth (location and people present):
//! the in-process experiment directly, the world-service to fill `CameraFrame::identities`.

use crate::camera::FrameTruth;
use protocol::PersonId;

pub trait Perception: Send {
    /// Identities the pipeline reports for this frame.
    fn identify(&mut self, frame: &FrameTruth, rng: &mut dyn rand::RngCore) -> Vec<PersonId>;
    /// One line for reports: which perception was used and with what parameters.
    fn describe(&self) -> String;
}
