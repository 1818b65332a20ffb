//! The `world-service` process's command line as a typed value: what the binary parses, and
//! what `swarm` builds to start one (`swarm_args::to_args`). Pure: clap and serde only.

mod sim;

pub use sim::{PerceptionKind, SimArgs};

use crate::{PerceptionModel, WorldConfig};
use clap::Parser;
use protocol::{FloorPlan, KeySpace};
use serde::Serialize;
use std::sync::Arc;
pub use swarm_args::{SwarmArgs, ZenohArgs};
use swarm_ros2::cli::GraphArgs;

#[derive(Debug, Clone, PartialEq, Parser, Serialize)]
#[command(
    name = "world-service",
    version,
    about = "Simulated office for the robot swarm: physics, sensors, camera, people, ground truth",
    long_about = "Simulated office for the robot swarm: physics, sensors, camera, people, ground truth.\n\n\
Publishes swarm/<run>/{clock, robot/<id>/sensors, robot/<id>/camera, truth/people, truth/events} and \
applies the latest swarm/<run>/robot/<id>/cmd of each robot. Logs: RUST_LOG."
)]
pub struct WorldArgs {
    #[command(flatten)]
    #[serde(flatten)]
    pub swarm: SwarmArgs,
    /// Number of robots (ids 0..N-1).
    #[arg(long, default_value_t = 4, env = "SWARM_ROBOTS")]
    pub robots: usize,
    /// Seed of the world: placement, the people's moves, perception draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulated seconds per real second.
    #[arg(long, default_value_t = 1.0, env = "SWARM_SPEED")]
    pub speed: f64,
    /// Stop after this many simulated seconds (0: run until stopped).
    #[arg(long, default_value_t = 0.0)]
    pub duration: f64,
    /// Start the clock here, simulated seconds (a restarted world resumes the run's time).
    #[arg(long = "start-at", default_value_t = 0.0)]
    pub start_at: f64,
    /// A robot whose last command is older than this (simulated ms) stops.
    #[arg(long = "command-timeout-ms", default_value_t = 1000)]
    pub command_timeout_ms: u64,
    /// People, camera and perception. With `--perception images` frames carry pool JPEGs that
    /// robots identify through the face service; otherwise they carry the identities of the
    /// recorded or parametric perception.
    #[command(flatten)]
    #[serde(flatten)]
    pub sim: SimArgs,
    /// Pose as a fleet of ROS 2 TurtleBots: robot N's scan, odom, imu and camera on `/robotN/...`
    /// and its `/robotN/cmd_vel`, plus `/clock` (the agents then run with `--body ros2`). Camera
    /// frames are real JPEGs (a CompressedImage carries no identities): needs `--perception images`.
    #[arg(long)]
    pub ros2: bool,
    #[command(flatten)]
    #[serde(flatten)]
    pub ros_graph: GraphArgs,
    /// Print run statistics as one JSON line on stdout when stopping.
    #[arg(long = "stats-json")]
    pub stats_json: bool,
    /// Sabotage, for the misaddressed-command attack's failure test: obey a command whatever
    /// robot its key names.
    #[arg(long = "chaos-no-key-check", hide = true)]
    pub chaos_no_key_check: bool,
    #[command(flatten)]
    #[serde(flatten)]
    pub zenoh: ZenohArgs,
}

impl WorldArgs {
    /// The checked model: floor plan, world, perception and key space.
    pub fn validate(
        &self,
    ) -> anyhow::Result<(Arc<FloorPlan>, WorldConfig, PerceptionModel, KeySpace)> {
        anyhow::ensure!(self.robots > 0, "--robots must be at least 1");
        anyhow::ensure!(
            self.speed.is_finite() && (0.01..=10_000.0).contains(&self.speed),
            "--speed must be a positive number within [0.01, 10000]"
        );
        anyhow::ensure!(
            self.duration.is_finite() && self.duration >= 0.0,
            "--duration must be >= 0"
        );
        self.sim.validate()?;
        let keys = self.swarm.keys()?;
        let plan = self.swarm.plan()?;
        let mut world = self.sim.world();
        world.robot.command_timeout_ms = self.command_timeout_ms;
        let perception = self.sim.perception(&world)?;
        anyhow::ensure!(
            !self.ros2 || matches!(perception, PerceptionModel::Images(_)),
            "--ros2 needs --perception images: a ROS 2 CompressedImage carries a JPEG, not the identities a simulated perception would attach"
        );
        Ok((plan, world, perception, keys))
    }
}

impl WorldArgs {
    /// The world of run `swarm` for `robots` robots, connecting to `endpoint`, every other
    /// flag at its default: what a recipe starts from.
    pub fn for_run(swarm: SwarmArgs, robots: usize, endpoint: &str) -> WorldArgs {
        let mut w: WorldArgs = swarm_args::defaults().expect("every world flag has a default");
        w.swarm = swarm;
        w.robots = robots;
        w.zenoh.connect = vec![endpoint.to_string()];
        w
    }

    /// The flags that start this world.
    pub fn to_args(&self) -> anyhow::Result<Vec<String>> {
        swarm_args::to_args(self)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn flags_round_trip() {
        swarm_args::round_trip::check::<super::WorldArgs>(500, 11).unwrap();
    }

    #[test]
    fn every_flag_says_what_it_does() {
        let blank = swarm_args::help_check::undocumented_args::<super::WorldArgs>();
        assert!(blank.is_empty(), "flags without help: {blank:?}");
    }
}
