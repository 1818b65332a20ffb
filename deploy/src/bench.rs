//! `swarm bench sim`: how fast the in-process simulation runs, by swarm size.

use crate::cli::BenchSimArgs;
use protocol::FloorPlan;
use serde::Serialize;
use std::sync::Arc;
use std::time::Instant;
use swarm_sim::driver::{self as sim, SimConfig};

#[derive(Debug, Clone, Serialize)]
pub struct SimBench {
    pub robots: usize,
    /// Copies of the environment the swarm ran on.
    pub floor_copies: usize,
    pub sim_seconds: f64,
    pub wall_seconds: f64,
    pub sim_seconds_per_wall_second: f64,
    /// Robot-steps (one sense-think-act-move cycle of one robot) per wall second.
    pub robot_steps_per_second: f64,
}

pub fn run(args: &BenchSimArgs) -> anyhow::Result<Vec<SimBench>> {
    args.model.validate()?;
    anyhow::ensure!(
        args.robots_per_copy > 0,
        "--robots-per-copy must be at least 1"
    );
    anyhow::ensure!(args.sim_seconds > 0.0, "--sim-seconds must be positive");
    let file = swarm_files::PlanSource::from_name_or_path(&args.env)?.read()?;
    let world = args.model.world();
    let mut out = Vec::new();
    for &robots in &args.robots {
        let copies = robots.div_ceil(args.robots_per_copy).max(1);
        let tiled = world_service::tiled(&file, copies).map_err(anyhow::Error::msg)?;
        let plan = Arc::new(FloorPlan::from_file(tiled)?);
        let cfg = SimConfig {
            plan,
            robots,
            duration_ms: (args.sim_seconds * 1000.0) as u64,
            seed: 42,
            world: world.clone(),
            brain: args.model.brain()?,
            camera_period_ms: args.model.camera_period_ms(),
        };
        let mut perception = args.model.perception(&world)?;
        let start = Instant::now();
        sim::run(&cfg, &mut perception)?;
        let wall = start.elapsed().as_secs_f64();
        let steps = cfg.duration_ms / world.dt_ms;
        out.push(SimBench {
            robots,
            floor_copies: copies,
            sim_seconds: args.sim_seconds,
            wall_seconds: wall,
            sim_seconds_per_wall_second: args.sim_seconds / wall,
            robot_steps_per_second: (steps * robots as u64) as f64 / wall,
        });
        tracing::info!(robots, wall, "bench done");
    }
    Ok(out)
}

/// A Markdown table of the results.
pub fn table(rows: &[SimBench]) -> String {
    let mut s = String::from(
        "| robots | floor copies | sim s | wall s | sim s / wall s | robot-steps / s |\n|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        s += &format!(
            "| {} | {} | {:.0} | {:.3} | {:.0} | {:.0} |\n",
            r.robots,
            r.floor_copies,
            r.sim_seconds,
            r.wall_seconds,
            r.sim_seconds_per_wall_second,
            r.robot_steps_per_second
        );
    }
    s
}
