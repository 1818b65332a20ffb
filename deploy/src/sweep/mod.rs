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

/// `swarm calibrate`'s grid when none is given: the quantities the paper leaves out (floor scale,
/// door width, speed, turn model), 100 points.
pub const CALIBRATION_GRID: [&str; 4] = [
    "floor-scale=1,1.5,2,2.5,3",
    "door-width=1,1.25,1.5,1.75,2",
    "speed-cruise=0.12,0.2",
    "turn=away,automode",
];

/// Which command: `sweep`, or `calibrate` (against the paper, with a default grid and folder).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Sweep,
    Calibrate,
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
        anyhow::ensure!(
            args.grid.is_empty() && args.shard.is_none(),
            "--merge takes its grid from the shards: drop --grid and --shard"
        );
        let (base, axes, against_paper, results, wall) = shard::merge(&args.merge)?;
        write(&out, &base, &axes, &results, against_paper, wall)?;
        println!(
            "{} points merged from {} folder(s)",
            results.len(),
            args.merge.len()
        );
        return Ok(());
    }
    let slice = args.shard.as_deref().map(shard::parse).transpose()?;
    anyhow::ensure!(
        !experiment.distributed,
        "a sweep runs in process: --distributed is for `swarm experiment`"
    );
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
    crate::commands::set_threads(experiment.jobs)?;
    // The preset's flags first: the user's own and then the point's win over them.
    let mut base: Vec<String> = experiment
        .preset
        .flags()
        .iter()
        .map(|s| s.to_string())
        .collect();
    base.extend(grid::base_tokens(matches));
    let all_points = grid::points(&axes);
    let total_points = all_points.len();
    // This machine's slice: every point, or those of index I modulo N.
    let (indices, points): (Vec<usize>, Vec<_>) = all_points
        .into_iter()
        .enumerate()
        .filter(|(i, _)| slice.is_none_or(|(k, n)| i % n == k))
        .unzip();
    // Every point's spec first: a bad value fails before hours of work.
    let specs = points
        .iter()
        .map(|p| {
            grid::point_args(&base, p).and_then(|a| {
                a.spec()
                    .with_context(|| format!("grid point {}", grid::describe(p)))
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let total: usize = specs.iter().map(|s| s.jobs().len()).sum();
    tracing::info!(points = points.len(), runs = total, out = %out.display(), "sweep starting");
    let bar = ProgressBar::new(total as u64).with_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} runs, point {msg} ({eta} left)",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    let started = Instant::now();
    let mut results = Vec::with_capacity(points.len());
    for (i, (p, spec)) in points.iter().zip(&specs).enumerate() {
        bar.set_message(format!("{}/{}: {}", i + 1, points.len(), grid::describe(p)));
        let runs = swarm_sim::experiment::run(spec, || bar.inc(1))
            .with_context(|| format!("grid point {}", grid::describe(p)))?;
        let r = PointResult::new(p.clone(), &runs);
        tracing::info!(
            point = i + 1,
            of = points.len(),
            values = %grid::describe(p),
            score = r.score(),
            "grid point done"
        );
        results.push(r);
    }
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    if let Some((k, n)) = slice {
        let path = shard::write(
            &out,
            &shard::ShardFile {
                shard: k,
                of: n,
                base: base.clone(),
                axes: axes.clone(),
                against_paper,
                total_points,
                points: indices.into_iter().zip(results).collect(),
                wall_seconds: wall,
            },
        )?;
        println!(
            "shard {k} of {n}: {} of {total_points} points, {total} runs in {wall:.1} s wall -> {} (join with --merge)",
            points.len(),
            path.display()
        );
        return Ok(());
    }
    write(&out, &base, &axes, &results, against_paper, wall)?;
    println!(
        "{} points, {total} runs, {:.0} simulated s in {wall:.1} s wall",
        results.len(),
        specs.iter().map(|s| s.sim_seconds()).sum::<f64>()
    );
    if against_paper {
        if let Some(b) = point::best(&results) {
            println!(
                "closest to the paper: {} (score {:.2}, {} of {} claims met)",
                grid::describe(&b.point),
                b.score(),
                crate::report::claims::met(&b.claims),
                b.claims.len()
            );
        }
    }
    Ok(())
}

/// Write `sweep.csv`, `sweep.md`, `sweep.json` and the plots into `dir`.
pub fn write(
    dir: &std::path::Path,
    base: &[String],
    axes: &[Axis],
    points: &[PointResult],
    against_paper: bool,
    wall_seconds: f64,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let put = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
    };
    put("sweep.csv", table::csv(axes, points, against_paper))?;
    put(
        "sweep.md",
        table::markdown(base, axes, points, against_paper),
    )?;
    let best = if against_paper {
        point::best(points).map(|b| grid::describe(&b.point))
    } else {
        None
    };
    let json = serde_json::json!({
        "wall_seconds": wall_seconds,
        "points": points.len(),
        "base": base,
        "axes": axes.iter().map(|a| serde_json::json!({"flag": a.flag, "values": a.values})).collect::<Vec<_>>(),
        "closest_to_paper": best,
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
