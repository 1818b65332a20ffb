//! `swarm bench sim`: how fast the in-process simulation runs, by swarm size.

use crate::cli::BenchSimArgs;
use protocol::FloorPlan;
use serde::Serialize;
use std::sync::Arc;
use std::time::Instant;
use swarm_sim::driver::{self as sim, Sensing, SimConfig};

#[derive(Debug, Clone, Serialize)]
pub struct SimBench {
    pub robots: usize,
    /// Copies of the environment the swarm ran on.
    pub floor_copies: usize,
    /// Worker threads.
    pub threads: usize,
    pub sim_seconds: f64,
    pub wall_seconds: f64,
    pub sim_seconds_per_wall_second: f64,
    /// Robot-steps (one sense-think-act-move cycle of one robot) per wall second.
    pub robot_steps_per_second: f64,
    /// The same size run as before the simulation was made fast (`--baseline`), in this run.
    pub baseline_robot_steps_per_second: Option<f64>,
    /// `robot_steps_per_second` over the baseline's.
    pub ratio_to_baseline: Option<f64>,
    /// The same size and thread count with every beam of every scan cast (`--full-scans`).
    pub full_scans_robot_steps_per_second: Option<f64>,
}

/// One timed run: its trace (to check every thread count gives the same) and wall seconds.
fn time_one(
    cfg: &SimConfig,
    args: &BenchSimArgs,
    world: &world_service::WorldConfig,
    threads: usize,
) -> anyhow::Result<(swarm_sim::Trace, f64)> {
    let mut perception = args.model.perception(world)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| anyhow::anyhow!("could not start {threads} threads: {e}"))?;
    let start = Instant::now();
    let (trace, _) = pool.install(|| sim::run(cfg, &mut perception))?;
    Ok((trace, start.elapsed().as_secs_f64()))
}

pub fn run(args: &BenchSimArgs) -> anyhow::Result<Vec<SimBench>> {
    args.model.validate()?;
    anyhow::ensure!(
        args.robots_per_copy > 0,
        "--robots-per-copy must be at least 1"
    );
    anyhow::ensure!(args.sim_seconds > 0.0, "--sim-seconds must be positive");
    anyhow::ensure!(
        !args.threads.is_empty(),
        "--threads needs at least one count"
    );
    let file = swarm_files::PlanSource::from_name_or_path(&args.env)?.read()?;
    let world = args.model.world();
    let mut out = Vec::new();
    for &robots in &args.robots {
        let copies = robots.div_ceil(args.robots_per_copy).max(1);
        let tiled = world_service::tiled(&file, copies).map_err(anyhow::Error::msg)?;
        let plan = Arc::new(FloorPlan::from_file(tiled)?);
        let mut cfg = SimConfig {
            plan,
            robots,
            duration_ms: (args.sim_seconds * 1000.0) as u64,
            seed: 42,
            world: world.clone(),
            brain: args.model.brain()?,
            camera_period_ms: args.model.camera_period_ms(),
            sensing: Sensing::AsRead,
        };
        let steps = (cfg.duration_ms / world.dt_ms * robots as u64) as f64;
        let mut first: Option<swarm_sim::Trace> = None;
        // Every run of this size must give the first one's trace.
        let mut same = |trace: swarm_sim::Trace, what: &str| match &first {
            None => {
                first = Some(trace);
                Ok(())
            }
            Some(t) => {
                anyhow::ensure!(
                    *t == trace,
                    "{robots} robots {what} gave another trace than the first run of that \
                     size: the simulation is not deterministic"
                );
                Ok(())
            }
        };
        let baseline = if args.baseline {
            cfg.sensing = Sensing::Baseline;
            let (trace, wall) = time_one(&cfg, args, &world, 1)?;
            same(trace, "with the baseline sensing")?;
            tracing::info!(robots, wall, "baseline done");
            Some(steps / wall)
        } else {
            None
        };
        for threads in args.threads.iter().map(|t| t.count()) {
            let full_scans = if args.full_scans {
                cfg.sensing = Sensing::Full;
                let (trace, wall) = time_one(&cfg, args, &world, threads)?;
                same(trace, &format!("on {threads} threads with full scans"))?;
                tracing::info!(robots, threads, wall, "full scans done");
                Some(steps / wall)
            } else {
                None
            };
            cfg.sensing = Sensing::AsRead;
            let (trace, wall) = time_one(&cfg, args, &world, threads)?;
            same(trace, &format!("on {threads} threads"))?;
            let rate = steps / wall;
            out.push(SimBench {
                robots,
                floor_copies: copies,
                threads,
                sim_seconds: args.sim_seconds,
                wall_seconds: wall,
                sim_seconds_per_wall_second: args.sim_seconds / wall,
                robot_steps_per_second: rate,
                baseline_robot_steps_per_second: baseline,
                ratio_to_baseline: baseline.map(|b| rate / b),
                full_scans_robot_steps_per_second: full_scans,
            });
            tracing::info!(robots, threads, wall, "bench done");
        }
    }
    Ok(out)
}

/// A Markdown table of the results.
pub fn table(rows: &[SimBench]) -> String {
    let mut s = String::from(
        "| robots | floor copies | threads | sim s | wall s | sim s / wall s | robot-steps / s | baseline robot-steps / s | ratio | full-scan robot-steps / s |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let opt =
        |v: Option<f64>, digits: usize| v.map_or("-".to_string(), |v| format!("{v:.digits$}"));
    for r in rows {
        s += &format!(
            "| {} | {} | {} | {:.0} | {:.3} | {:.0} | {:.0} | {} | {} | {} |\n",
            r.robots,
            r.floor_copies,
            r.threads,
            r.sim_seconds,
            r.wall_seconds,
            r.sim_seconds_per_wall_second,
            r.robot_steps_per_second,
            opt(r.baseline_robot_steps_per_second, 0),
            opt(r.ratio_to_baseline, 1),
            opt(r.full_scans_robot_steps_per_second, 0),
        );
    }
    s
}
