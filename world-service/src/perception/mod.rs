//! How a robot's camera frame becomes identities: one choice, [`PerceptionModel`], for the
//! in-process experiment and the world-service alike.
//!
//! - [`ParametricPerception`]: each present person named with a fixed probability;
//! - [`RecordedPerception`] (the default): a pool frame drawn for what the robot sees, with the
//!   identities the real face pipeline reported for it (embedded for the default pool);
//! - [`ImagePool`]: the pool frame's JPEG itself, for robots that ask the face service.

mod embedded;
mod image_pool;
mod model;
mod parametric;
mod recorded;

pub use embedded::{embedded_frames, embedded_outcomes};
pub use image_pool::{ImagePool, PoolShot};
pub use model::Perception;
pub use parametric::ParametricPerception;
pub use recorded::RecordedPerception;

use crate::camera::FrameTruth;
use protocol::PersonId;
use std::sync::Arc;

/// The perception of a run.
#[derive(Debug, Clone)]
pub enum PerceptionModel {
    Parametric(ParametricPerception),
    Recorded(RecordedPerception),
    /// Real JPEGs identified by face-service processes: only a distributed run has those, so an
    /// in-process simulation refuses it ([`PerceptionModel::in_process`]).
    Images(ImagePool),
}

/// What the world puts in a camera frame.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameContent {
    /// The people a perception model named.
    Identities(Vec<PersonId>),
    /// A pool JPEG for the robot to send to the face service.
    Jpeg(Arc<Vec<u8>>),
    /// The pool has nothing to show.
    Nothing,
}

impl PerceptionModel {
    /// Whether an in-process simulation can run this perception.
    pub fn in_process(&self) -> bool {
        !matches!(self, PerceptionModel::Images(_))
    }

    /// The content of the frame a robot takes.
    pub fn frame(
        &mut self,
        truth: &FrameTruth,
        rng: &mut dyn rand::RngCore,
    ) -> anyhow::Result<FrameContent> {
        Ok(match self {
            PerceptionModel::Images(pool) => match pool.draw(truth, rng)? {
                Some(shot) => FrameContent::Jpeg(shot.jpeg),
                None => FrameContent::Nothing,
            },
            other => FrameContent::Identities(other.identify(truth, rng)),
        })
    }
}

impl Perception for PerceptionModel {
    /// Images name nobody by themselves (the face service does): no identities.
    fn identify(&mut self, frame: &FrameTruth, rng: &mut dyn rand::RngCore) -> Vec<PersonId> {
        match self {
            PerceptionModel::Parametric(p) => p.identify(frame, rng),
            PerceptionModel::Recorded(p) => p.identify(frame, rng),
            PerceptionModel::Images(_) => Vec::new(),
        }
    }

    fn describe(&self) -> String {
        match self {
            PerceptionModel::Parametric(p) => p.describe(),
            PerceptionModel::Recorded(p) => p.describe(),
            PerceptionModel::Images(p) => p.describe(),
        }
    }
}
