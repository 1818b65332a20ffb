//! `swarm sweep` and `swarm calibrate`: a grid over `swarm experiment`'s flags, every point a
//! whole in-process experiment on the same seeds; `sweep.csv`, `sweep.md`, `sweep.json` and
//! plots. With `--against paper` every point is scored against the paper's stated results.

pub mod cluster;
pub mod grid;
pub mod plots;
pub mod point;
pub mod shard;
pub mod table;

use crate::cli::{Against, SweepArgs};
use anyhow::Context;
use clap::parser::ValueSource;
use clap::ArgMatches;
use grid::Axis;
use indicatif::{ProgressBar, ProgressStyle};
use point::PointResult;
use std::path::PathBuf;
use std::time::Instant;

/// `swarm calibrate`'s grid when none is given: only what the paper leaves out (floor scale, door
/// width up to what offices have, speed, turn model, per-frame visibility, camera period, the
/// people model's reading of its 200 s), 432 points.
pub const CALIBRATION_GRID: [&str; 7] = [
    "floor-scale=1.25,1.5,2",
    "door-width=0.9,1.2",
    "speed-cruise=0.12,0.2",
    "turn=away,automode",
    "p-visible=0.08,0.15,0.4",
    "camera-period=2,4,8",
    "people-rate=room-stay,any-move",
];

/// Seeds `swarm calibrate` fits on, and the seeds it then checks the chosen point on.
pub const CALIBRATION_SEEDS: [u64; 3] = [1, 2, 3];
pub const HOLDOUT_SEEDS: [u64; 5] = [4, 5, 6, 7, 8];

/// What a sweep is: the same on every shard of it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SweepPlan {
    /// Flags every point starts from (the preset's, then the user's).
    pub base: Vec<String>,
    pub axes: Vec<Axis>,
    pub against_paper: bool,
    /// Base seeds every point runs on, pooled (runs of every seed together).
    pub seeds: Vec<u64>,
    /// Seeds the point closest to the paper is run on again afterwards, never seen by the fit.
    pub holdout_seeds: Vec<u64>,
}

/// Which command: `sweep`, or `calibrate` (against the paper, with a default grid and folder).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Sweep,
    Calibrate,
}

/// Every run of one point: its experiment on each seed, pooled.
fn run_point(
    base: &[String],
    point: &[(String, String)],
    seeds: &[u64],
    on_done: &(impl Fn() + Sync),
) -> anyhow::Result<PointResult> {
    let mut runs = Vec::new();
    for spec in point_specs(base, point, seeds)? {
        runs.extend(swarm_sim::experiment::run(&spec, on_done)?);
    }
    Ok(PointResult::new(point.to_vec(), &runs))
}

/// A point's experiment on each seed.
fn point_specs(
    base: &[String],
    point: &[(String, String)],
    seeds: &[u64],
) -> anyhow::Result<Vec<swarm_sim::ExperimentSpec>> {
    let mut args = grid::point_args(base, point)?;
    seeds
        .iter()
        .map(|s| {
            args.seed = *s;
            args.spec()
                .with_context(|| format!("grid point {}", grid::describe(point)))
        })
        .collect()
}

fn progress(total: usize, what: &str) -> ProgressBar {
    ProgressBar::new(total as u64).with_style(
        ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} runs, {what} {{msg}} ({{eta}} left)"
        ))
        .expect("valid template")
        .progress_chars("=> "),
    )
}

/// The point closest to the paper, run again on the held-out seeds.
pub fn holdout(plan: &SweepPlan, results: &[PointResult]) -> anyhow::Result<Option<PointResult>> {
    let Some(best) = point::best(results).filter(|_| plan.against_paper) else {
        return Ok(None);
    };
    if plan.holdout_seeds.is_empty() {
        return Ok(None);
    }
    let runs: usize = point_specs(&plan.base, &best.point, &plan.holdout_seeds)?
        .iter()
        .map(|s| s.jobs().len())
        .sum();
    let bar = progress(runs, "held-out seeds of");
    bar.set_message(grid::describe(&best.point));
    let r = run_point(&plan.base, &best.point, &plan.holdout_seeds, &|| bar.inc(1))?;
    bar.finish_and_clear();
    Ok(Some(r))
}

pub fn run(args: &SweepArgs, matches: &ArgMatches, mode: Mode) -> anyhow::Result<()> {
    let experiment = &args.experiment;
    let out: PathBuf = if matches.value_source("out") == Some(ValueSource::CommandLine) {
        experiment.out.clone()
    } else {
        match mode {
            Mode::Sweep => "out/sweep".into(),
            Mode::Calibrate => "out/calibrate".into(),
        }
    };
    if !args.merge.is_empty() {
        return merge(args, &out);
    }
    let slice = args.shard.as_deref().map(shard::parse).transpose()?;
    anyhow::ensure!(
        !experiment.distributed,
        "a sweep runs in process: --distributed is for `swarm experiment`"
    );
    let plan = plan_of(args, matches, mode)?;
    crate::commands::set_threads(experiment.jobs)?;
    run_plan(plan, slice, &out)
}

/// `--merge DIR...`: the shards' points as one sweep.
fn merge(args: &SweepArgs, out: &std::path::Path) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.grid.is_empty()
            && args.shard.is_none()
            && args.seeds.is_none()
            && args.holdout_seeds.is_none(),
        "--merge takes its grid and seeds from the shards: drop --grid, --shard, --seeds and \
         --holdout-seeds"
    );
    crate::commands::set_threads(args.experiment.jobs)?;
    let (plan, results, wall) = shard::merge(&args.merge)?;
    let started = Instant::now();
    let held = holdout(&plan, &results)?;
    let wall = wall + started.elapsed().as_secs_f64();
    write(out, &plan, &results, held.as_ref(), wall)?;
    println!(
        "{} points merged from {} folder(s)",
        results.len(),
        args.merge.len()
    );
    Ok(())
}

/// The sweep these flags ask for: its axes, seeds and base flags, checked.
fn plan_of(args: &SweepArgs, matches: &ArgMatches, mode: Mode) -> anyhow::Result<SweepPlan> {
    let against_paper = mode == Mode::Calibrate || args.against == Some(Against::Paper);
    let grid: Vec<String> = if args.grid.is_empty() && mode == Mode::Calibrate {
        CALIBRATION_GRID.iter().map(|s| s.to_string()).collect()
    } else {
        args.grid.clone()
    };
    anyhow::ensure!(
        !grid.is_empty(),
        "a sweep needs at least one --grid FLAG=V1,V2,... (e.g. --grid floor-scale=1,2)"
    );
    let axes: Vec<Axis> = grid
        .iter()
        .map(|g| grid::parse_axis(g))
        .collect::<anyhow::Result<_>>()?;
    for (i, a) in axes.iter().enumerate() {
        anyhow::ensure!(
            !axes[..i].iter().any(|b| b.flag == a.flag),
            "--grid {} given twice",
            a.flag
        );
    }
    let (seeds, holdout_seeds) = seeds_of(args, matches, mode)?;
    anyhow::ensure!(
        holdout_seeds.is_empty() || against_paper,
        "--holdout-seeds checks the point closest to the paper: add --against paper"
    );
    // The preset's flags first: the user's own and then the point's win over them.
    let mut base: Vec<String> = args
        .experiment
        .preset
        .flags()
        .iter()
        .map(|s| s.to_string())
        .collect();
    base.extend(grid::base_tokens(matches));
    base.retain(|t| !t.starts_with("--seed="));
    Ok(SweepPlan {
        base,
        axes,
        against_paper,
        seeds,
        holdout_seeds,
    })
}

/// The fitting seeds and the held-out ones: distinct, and no seed in both.
fn seeds_of(
    args: &SweepArgs,
    matches: &ArgMatches,
    mode: Mode,
) -> anyhow::Result<(Vec<u64>, Vec<u64>)> {
    let seed_given = matches.value_source("seed") == Some(ValueSource::CommandLine);
    anyhow::ensure!(
        !(seed_given && args.seeds.is_some()),
        "--seed and --seeds both given: --seeds S1,S2,... alone"
    );
    let seeds = match (&args.seeds, mode) {
        (Some(s), _) => s.clone(),
        (None, Mode::Calibrate) if !seed_given => CALIBRATION_SEEDS.to_vec(),
        (None, _) => vec![args.experiment.seed],
    };
    let holdout_seeds = match (&args.holdout_seeds, mode) {
        (Some(s), _) => s.clone(),
        // The default held-out seeds, less any the user fits on.
        (None, Mode::Calibrate) => HOLDOUT_SEEDS
            .into_iter()
            .filter(|s| !seeds.contains(s))
            .collect(),
        (None, Mode::Sweep) => vec![],
    };
    anyhow::ensure!(!seeds.is_empty(), "--seeds needs at least one seed");
    for (flag, list) in [("--seeds", &seeds), ("--holdout-seeds", &holdout_seeds)] {
        let mut sorted = list.clone();
        sorted.sort_unstable();
        sorted.dedup();
        anyhow::ensure!(
            sorted.len() == list.len(),
            "{flag} {list:?} repeats a seed: its runs would count twice"
        );
    }
    anyhow::ensure!(
        !seeds.iter().any(|s| holdout_seeds.contains(s)),
        "--holdout-seeds must be seeds the fit never sees: {seeds:?} and {holdout_seeds:?} share some"
    );
    Ok((seeds, holdout_seeds))
}

/// Run this machine's points of the plan (all, or the shard's), then write the sweep or the
/// shard file.
fn run_plan(
    plan: SweepPlan,
    slice: Option<(usize, usize)>,
    out: &std::path::Path,
) -> anyhow::Result<()> {
    let all_points = grid::points(&plan.axes);
    let total_points = all_points.len();
    // This machine's slice: every point, or those of index I modulo N.
    let (indices, points): (Vec<usize>, Vec<_>) = all_points
        .into_iter()
        .enumerate()
        .filter(|(i, _)| slice.is_none_or(|(k, n)| i % n == k))
        .unzip();
    // Every point's specs first: a bad value fails before hours of work.
    let specs = points
        .iter()
        .map(|p| point_specs(&plan.base, p, &plan.seeds))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let total: usize = specs.iter().flatten().map(|s| s.jobs().len()).sum();
    let sim_seconds: f64 = specs.iter().flatten().map(|s| s.sim_seconds()).sum();
    tracing::info!(points = points.len(), runs = total, seeds = ?plan.seeds, out = %out.display(), "sweep starting");
    let bar = progress(total, "point");
    let started = Instant::now();
    let mut results = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        bar.set_message(format!("{}/{}: {}", i + 1, points.len(), grid::describe(p)));
        let r = run_point(&plan.base, p, &plan.seeds, &|| bar.inc(1))?;
        tracing::info!(point = i + 1, of = points.len(), values = %grid::describe(p), score = r.score(), "grid point done");
        results.push(r);
    }
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    if let Some((k, n)) = slice {
        let count = points.len();
        let file = shard::ShardFile {
            shard: k,
            of: n,
            plan,
            total_points,
            points: indices.into_iter().zip(results).collect(),
            wall_seconds: wall,
        };
        let path = shard::write(out, &file)?;
        println!(
            "shard {k} of {n}: {count} of {total_points} points, {total} runs in {wall:.1} s wall -> {} (join with --merge)",
            path.display()
        );
        return Ok(());
    }
    let held = holdout(&plan, &results)?;
    let wall = started.elapsed().as_secs_f64();
    write(out, &plan, &results, held.as_ref(), wall)?;
    println!(
        "{} points, {total} runs, {sim_seconds:.0} simulated s in {wall:.1} s wall",
        results.len(),
    );
    if let Some(b) = point::best(&results).filter(|_| plan.against_paper) {
        println!("closest to the paper: {}\n", grid::describe(&b.point));
        print!("{}", table::fit_and_holdout(&plan, b, held.as_ref()));
    }
    Ok(())
}

/// Write `sweep.csv`, `sweep.md`, `sweep.json` and the plots into `dir`.
pub fn write(
    dir: &std::path::Path,
    plan: &SweepPlan,
    points: &[PointResult],
    held: Option<&PointResult>,
    wall_seconds: f64,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let put = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
    };
    let (axes, against_paper) = (&plan.axes, plan.against_paper);
    put("sweep.csv", table::csv(axes, points, against_paper))?;
    put("sweep.md", table::markdown(plan, points, held))?;
    let best = point::best(points).filter(|_| against_paper);
    let side = |p: &PointResult| {
        serde_json::json!({
            "claims_met": crate::report::claims::met(&p.claims),
            "claims_total": p.claims.len(),
            "score": p.score(),
            "claims_met_other_reading": crate::report::claims::met(&p.other_claims),
            "score_other_reading": crate::report::claims::score(&p.other_claims),
        })
    };
    let json = serde_json::json!({
        "wall_seconds": wall_seconds,
        "points": points.len(),
        "base": plan.base,
        "axes": axes.iter().map(|a| serde_json::json!({"flag": a.flag, "values": a.values})).collect::<Vec<_>>(),
        "seeds": plan.seeds,
        "holdout_seeds": plan.holdout_seeds,
        "closest_to_paper": best.map(|b| grid::describe(&b.point)),
        "fit": best.map(side),
        "holdout": held.map(side),
    });
    put("sweep.json", serde_json::to_string_pretty(&json)? + "\n")?;
    let figures = plots::write(dir, axes, points, against_paper).map_err(anyhow::Error::msg)?;
    println!(
        "wrote {}/{{sweep.csv,sweep.md,sweep.json,{}}}",
        dir.display(),
        figures.join(",")
    );
    Ok(())
}
