//! `swarm run`: one distributed run, reported like the in-process experiment, plus `beliefs.csv`
//! and `processes.json`.

use super::print_summary;
use crate::cli::{BodyArgs, ModelArgs, RunCommandArgs};
use crate::procs::distributed::{self, RunSpec};
use crate::report;
use anyhow::Context;
use robot_agent::cli::AgentArgs;
use swarm_files::PlanSource;
use world_service::cli::WorldArgs;

pub(super) fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")
}

/// The world's and the agents' flags for a run of this model and body.
pub(super) fn templates(
    model: &ModelArgs,
    body: &BodyArgs,
    cell_size: Option<f64>,
) -> anyhow::Result<(WorldArgs, AgentArgs)> {
    let mut world: WorldArgs = swarm_args::defaults()?;
    world.sim = model.sim.clone();
    let mut agent: AgentArgs = swarm_args::defaults()?;
    agent.brain = model.brain_args();
    agent.cell_size = cell_size;
    if body.ros2() {
        world.ros2 = true;
        world.ros_graph = body.graph.clone();
        agent.body = robot_agent::cli::BodyKind::Ros2;
        agent.ros2.graph = body.graph.clone();
    }
    Ok((world, agent))
}

pub(super) fn unique_run_name() -> String {
    format!("run-{}", std::process::id())
}

pub fn run(args: &RunCommandArgs) -> anyhow::Result<()> {
    check(args)?;
    let spec = run_spec(args)?;
    let out = runtime()?.block_on(distributed::run(&spec))?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    std::fs::write(
        args.out.join("beliefs.csv"),
        distributed::beliefs_csv(&out.trace, &spec.plan),
    )?;
    let stats: serde_json::Map<String, serde_json::Value> = out.process_stats.into_iter().collect();
    std::fs::write(
        args.out.join("processes.json"),
        serde_json::to_string_pretty(&stats)? + "\n",
    )?;
    let ctx = report_context(args, &spec, out.wall_seconds)?;
    let summaries = report::write_all(&args.out, std::slice::from_ref(&out.result), &ctx)?;
    print_summary(&summaries, std::slice::from_ref(&out.result));
    println!("wrote {}/{{events.csv,summary.json,report.md,report.html,ecdf.svg,ecdf.png,beliefs.csv,processes.json}}", args.out.display());
    Ok(())
}

/// Refuse what cannot run before anything starts.
fn check(args: &RunCommandArgs) -> anyhow::Result<()> {
    super::ensure_out_dir(&args.out)?;
    args.model.validate()?;
    args.body.validate(&args.model)?;
    args.model.ensure_provisioned()?;
    anyhow::ensure!(args.robots > 0, "--robots must be at least 1");
    anyhow::ensure!(
        args.duration.is_finite() && args.duration > 0.0,
        "--duration must be positive"
    );
    anyhow::ensure!(
        args.speed.is_finite() && args.speed > 0.0,
        "--speed must be positive"
    );
    Ok(())
}

/// The run these flags describe: its plan, and its processes' flags.
fn run_spec(args: &RunCommandArgs) -> anyhow::Result<RunSpec> {
    let plan_arg = PlanSource::from_name_or_path(&args.env)?;
    let geometry = args.geometry.over(protocol::PlanGeometry::default())?;
    let plan = protocol::FloorPlan::from_file(
        geometry
            .apply(plan_arg.read()?)
            .map_err(anyhow::Error::msg)?,
    )
    .map(std::sync::Arc::new)
    .map_err(|e| anyhow::anyhow!("{} with {}: {e}", plan_arg.describe(), geometry.describe()))?;
    // The robots keep their records across their own restarts, in the run's folder.
    let state = args.out.join("state");
    std::fs::create_dir_all(&state).with_context(|| format!("creating {}", state.display()))?;
    let state = std::fs::canonicalize(&state)?;
    let (world, mut agent) = templates(&args.model, &args.body, args.cell_size)?;
    agent.state_dir = Some(state);
    Ok(RunSpec {
        plan,
        plan_arg,
        robots: args.robots,
        duration_s: args.duration,
        speed: args.speed,
        seed: args.seed,
        run_name: args.run_name.clone().unwrap_or_else(unique_run_name),
        router_port: args.router_port,
        bin_dir: args.bin_dir.clone(),
        world,
        agent,
        geometry,
        face_services: args.model.face_services(),
        viewer: args.viewer.addr(),
        range: args.model.brain.range,
        secure: args.secure.clone(),
        progress: true,
    })
}

/// What the report says about this run.
fn report_context(
    args: &RunCommandArgs,
    spec: &RunSpec,
    wall_seconds: f64,
) -> anyhow::Result<report::ReportContext> {
    let plan = &spec.plan;
    let body = if args.body.ros2() {
        format!(
            "ROS 2 ({}, {:?} keys)",
            args.body.graph.distro().as_str(),
            args.body.graph.keys
        )
    } else {
        "native".into()
    };
    let row = |n: &str, v: String, why: &str| (n.to_string(), v, why.to_string());
    Ok(report::ReportContext {
        title: format!(
            "Distributed run: environment {}, {} robots",
            plan.name, args.robots
        ),
        perception: args.model.describe_perception(&args.model.world())?,
        parameters: vec![
            row(
                "speed",
                format!("{} x real time", args.speed),
                "world-service --speed",
            ),
            row("run length", format!("{} s", args.duration), ""),
            row("seed", args.seed.to_string(), "world seed"),
            row(
                "floor geometry",
                spec.geometry.describe(),
                "--floor-scale / --door-width, given to the world and every agent",
            ),
            row("body", body, "robot-agent --body"),
        ],
        wall_seconds,
        sim_seconds: args.duration,
        cutoff: swarm_sim::metrics::Cutoff::NextMove,
        figure_label: format!("swarm run, environment {}, seed {}", plan.name, args.seed),
        figure_1: false,
    })
}
