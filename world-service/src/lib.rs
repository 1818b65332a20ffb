//! The simulated office: floor plans, differential-drive robots with collisions, a ray-cast LIDAR,
//! an IMU, the people automatons, the camera frame model and the ground-truth event log.
//!
//! Sans-IO: [`World`] advances only when [`World::step`] is called; time is simulated. The Zenoh
//! shell (the `world-service` binary) and the in-process experiment both drive this same model.

pub mod camera;
pub mod config;
pub mod grid;
pub mod kinematics;
pub mod lidar;
pub mod people;
pub mod plans;
pub mod world;

pub use camera::FrameTruth;
pub use config::{PeopleConfig, RobotConfig, WorldConfig};
pub use plans::{
    builtin_environment, builtin_source, load_plan_file, parse_plan, parse_plan_file, tiled,
    BUILTIN_ENVIRONMENTS,
};
pub use world::{World, WorldError};
