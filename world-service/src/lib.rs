//! The simulated office: floor plans, differential-drive robots with collisions, a ray-cast LIDAR,
//! an IMU, the people automatons, the camera frame model and the ground-truth event log.
//!
//! Sans-IO: [`World`] advances only when [`World::step`] is called; time is simulated. The Zenoh
//! shell (the `world-service` binary) and the in-process experiment both drive this same model.

pub mod args;
pub mod camera;
pub mod config;
pub mod grid;
pub mod kinematics;
pub mod lidar;
pub mod people;
pub mod perception;
pub mod pool_perception;
pub mod world;

pub use args::{PerceptionKind, SimArgs};
pub use camera::{CameraSchedule, FrameTruth};
pub use config::{PeopleConfig, RobotConfig, WorldConfig};
pub use perception::{ParametricPerception, Perception, PerceptionModel};
pub use pool_perception::{ImagePool, RecordedPerception};
pub use protocol::plans::{
    builtin_environment, builtin_source, parse_plan, parse_plan_file, tiled, BUILTIN_ENVIRONMENTS,
};
pub use world::{World, WorldError};

/// A plan from a TOML file.
pub fn load_plan_file(path: &std::path::Path) -> Result<protocol::FloorPlan, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read floor plan {}: {e}", path.display()))?;
    parse_plan(&text).map_err(|e| format!("{}: {e}", path.display()))
}
