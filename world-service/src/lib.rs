//! The simulated office: floor plans, differential-drive robots with collisions, a ray-cast LIDAR,
//! an IMU, the people automatons, the camera frame model and the ground-truth event log.
//!
//! Sans-IO: [`World`] advances only when [`World::step`] is called; time is simulated. The Zenoh
//! shell (the `world-service` binary, feature `shell`) and the in-process experiment both drive
//! this same model; without default features this crate builds without Zenoh, tokio and clap
//! (CI checks it: `tests/tests/sans_io.rs`). `cli` adds the process's flags as a typed value
//! ([`cli::WorldArgs`]); `shell` adds the Zenoh binary.

pub mod camera;
#[cfg(feature = "cli")]
pub mod cli;
pub mod config;
pub mod grid;
pub mod kinematics;
pub mod lidar;
pub mod near_walls;
pub mod people;
pub mod perception;
pub mod world;

pub use camera::{CameraSchedule, FrameTruth};
#[cfg(feature = "cli")]
pub use cli::{PerceptionKind, SimArgs};
pub use config::{PeopleConfig, RobotConfig, WorldConfig};
pub use perception::{
    FrameContent, ImagePool, ParametricPerception, Perception, PerceptionModel, RecordedPerception,
};
pub use protocol::plans::{
    builtin_environment, builtin_source, parse_plan, parse_plan_file, tiled, BUILTIN_ENVIRONMENTS,
};
pub use world::{PlannedMove, World, WorldError};
