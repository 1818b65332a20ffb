//! `world-service`: the simulated office as a process. Runs the world model on simulated time at
//! `--speed` x real time and talks to the agents over Zenoh (see DESIGN.md's key space).

mod ros2_fleet;
mod runtime;

use clap::Parser;
use std::process::ExitCode;
use swarm_zenoh::ZenohSession;
use world_service::cli::WorldArgs;

#[tokio::main]
async fn main() -> ExitCode {
    swarm_zenoh::init_logging();
    swarm_zenoh::exit_code(run(WorldArgs::parse()).await)
}

async fn run(args: WorldArgs) -> anyhow::Result<()> {
    let (plan, world_cfg, perception, keys) = args.validate()?;
    anyhow::ensure!(
        args.start_at.is_finite() && args.start_at >= 0.0,
        "--start-at must be >= 0"
    );
    let world = world_service::World::new(plan, world_cfg, args.robots, args.seed)?
        .starting_at(protocol::SimTime::from_secs_f64(args.start_at));
    let session = args.zenoh.identified_as("world")?.open().await?;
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
            check_command_keys: !args.chaos_no_key_check,
        },
        args.ros2.then(|| args.ros_graph.clone()),
    )
    .await?;
    if args.stats_json {
        println!("{}", serde_json::to_string(&stats)?);
    }
    swarm_zenoh::close(session).await
}
