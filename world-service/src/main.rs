//! `world-service`: the simulated office as a process. Runs the world model on simulated time at
//! `--speed` x real time and talks to the agents over Zenoh (see DESIGN.md's key space).

mod ros2_fleet;
mod runtime;

use clap::Parser;
use protocol::{FloorPlan, KeySpace};
use std::process::ExitCode;
use std::sync::Arc;
use swarm_net::{SwarmArgs, ZenohArgs};
use world_service::{PerceptionModel, SimArgs, WorldConfig};

#[derive(Debug, Parser)]
#[command(
    name = "world-service",
    version,
    about = "Simulated office for the robot swarm: physics, sensors, camera, people, ground truth",
    long_about = "Simulated office for the robot swarm: physics, sensors, camera, people, ground truth.\n\n\
Publishes swarm/<run>/{clock, robot/<id>/sensors, robot/<id>/camera, truth/people, truth/events} and \
applies the latest swarm/<run>/robot/<id>/cmd of each robot. Logs: RUST_LOG."
)]
pub struct Args {
    #[command(flatten)]
    pub swarm: SwarmArgs,
    /// Number of robots (ids 0..N-1).
    #[arg(long, default_value_t = 4, env = "SWARM_ROBOTS")]
    pub robots: usize,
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
    pub sim: SimArgs,
    /// Pose as a fleet of ROS 2 TurtleBots: robot N's scan, odom, imu and camera on `/robotN/...`
    /// and its `/robotN/cmd_vel`, plus `/clock` (the agents then run with `--body ros2`). Camera
    /// frames are real JPEGs (a CompressedImage carries no identities): needs `--perception images`.
    #[arg(long)]
    pub ros2: bool,
    #[command(flatten)]
    pub ros_graph: swarm_ros2::cli::GraphArgs,
    /// Print run statistics as one JSON line on stdout when stopping.
    #[arg(long = "stats-json")]
    pub stats_json: bool,
    #[command(flatten)]
    pub zenoh: ZenohArgs,
}

impl Args {
    fn validate(&self) -> anyhow::Result<(Arc<FloorPlan>, WorldConfig, PerceptionModel, KeySpace)> {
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

#[tokio::main]
async fn main() -> ExitCode {
    swarm_net::init_logging();
    swarm_net::exit_code(run(Args::parse()).await)
}

async fn run(args: Args) -> anyhow::Result<()> {
    let (plan, world_cfg, perception, keys) = args.validate()?;
    anyhow::ensure!(
        args.start_at.is_finite() && args.start_at >= 0.0,
        "--start-at must be >= 0"
    );
    let world = world_service::World::new(plan, world_cfg, args.robots, args.seed)?
        .starting_at(protocol::SimTime::from_secs_f64(args.start_at));
    let session = args.zenoh.identified_as("world").open().await?;
    let stats = runtime::run(
        &session,
        world,
        perception,
        keys,
        runtime::Pace {
            speed: args.speed,
            duration_ms: (args.duration * 1000.0).round() as u64,
            camera_period_ms: args.sim.camera_period_ms(),
            seed: args.seed,
        },
        args.ros2.then(|| args.ros_graph.clone()),
    )
    .await?;
    if args.stats_json {
        println!("{}", serde_json::to_string(&stats)?);
    }
    swarm_net::close(session).await
}
