//! `swarm experiment`: the paper's grid in one process (on the experiment core), or as real
//! processes over Zenoh one configuration after another (`--distributed`).

use super::print_summary;
use super::run::{runtime, templates, unique_run_name};
use crate::cli::{parameter_table, ExperimentArgs};
use crate::procs::distributed::{self, RunSpec};
use crate::report;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::time::Instant;
use swarm_files::PlanSource;
use swarm_sim::experiment::{self, RunResult};
use world_service::Perception;

/// The in-process experiment.
pub fn in_process(args: &ExperimentArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        !args.body.ros2(),
        "--body ros2 runs real processes: add --distributed"
    );
    let spec = args.spec()?;
    super::warn_if_no_event_can_count(&spec);
    super::ensure_out_dir(&args.out)?;
    super::set_threads(args.jobs)?;
    let jobs = spec.jobs().len();
    tracing::info!(
        runs = jobs,
        sim_seconds = spec.sim_seconds(),
        out = %args.out.display(),
        "experiment starting"
    );
    let bar = ProgressBar::new(jobs as u64).with_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs ({eta} left)")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let start = Instant::now();
    let results = experiment::run(&spec, || bar.inc(1))?;
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    write_environments(&spec, &args.out)?;
    let ctx = report::ReportContext {
        title: "Collective perception for tracking people: in-process reproduction".into(),
        figure_label: figure_label(args, &spec),
        figure_1: true,
        perception: spec.perception.describe(),
        parameters: parameter_table(&spec, args.preset),
        wall_seconds: wall,
        sim_seconds: spec.sim_seconds(),
        cutoff: spec.cutoff,
    };
    let summaries = report::write_all(&args.out, &results, &ctx)?;
    println!(
        "{jobs} run{}, {:.0} simulated s in {wall:.1} s wall",
        if jobs == 1 { "" } else { "s" },
        spec.sim_seconds()
    );
    print_summary(&summaries, &results);
    let robot_hours: f64 = results
        .iter()
        .map(|r| r.robots as f64 * spec.duration_ms as f64 / 3.6e6)
        .sum();
    let changes: u64 = results.iter().map(|r| r.stats.location_changes).sum();
    let bumps: u64 = results.iter().map(|r| r.stats.bumps).sum();
    let turns: u64 = results.iter().map(|r| r.stats.turns).sum();
    let stalls: u64 = results.iter().map(|r| r.stats.stalls).sum();
    println!(
        "mixing: {:.1} location changes, {:.0} turns ({:.0} unsticking), {:.0} bumps per robot-hour",
        changes as f64 / robot_hours,
        turns as f64 / robot_hours,
        stalls as f64 / robot_hours,
        bumps as f64 / robot_hours
    );
    println!(
        "wrote {}/{{events.csv,summary.json,report.md,report.html,ecdf.svg,ecdf.png,environments.svg,environments.png}}",
        args.out.display()
    );
    Ok(())
}

/// `swarm experiment --distributed`: every configuration of the preset as a distributed run.
pub fn distributed(args: &ExperimentArgs) -> anyhow::Result<()> {
    let spec = args.spec()?;
    super::warn_if_no_event_can_count(&spec);
    super::ensure_out_dir(&args.out)?;
    args.body.validate(&args.model)?;
    anyhow::ensure!(
        args.speed.is_finite() && args.speed > 0.0,
        "--speed must be positive"
    );
    anyhow::ensure!(
        args.floor_plans.is_empty(),
        "--distributed takes built-in environments (--env) only"
    );
    let rt = runtime()?;
    let jobs = spec.jobs();
    let started = std::time::Instant::now();
    let bar = indicatif::ProgressBar::new(jobs.len() as u64);
    let mut results: Vec<RunResult> = Vec::new();
    let (world, agent) = templates(&args.model, &args.body, None)?;
    for (e, robots, run, seed) in jobs {
        let plan = spec.environments[e].clone();
        let run_spec = RunSpec {
            plan: plan.clone(),
            plan_arg: PlanSource::Builtin(plan.name.clone()),
            robots,
            duration_s: spec.duration_ms as f64 / 1000.0,
            speed: args.speed,
            seed,
            run_name: format!("{}-{}-{robots}-{run}", unique_run_name(), plan.name),
            router_port: 0,
            bin_dir: args.bin_dir.clone(),
            world: world.clone(),
            agent: agent.clone(),
            geometry: spec.geometry,
            face_services: args.model.face_services(),
            // A batch of runs: watch one with `swarm run`.
            viewer: None,
            range: args.model.brain.range,
            secure: None,
            // The experiment's own bar counts the runs.
            progress: false,
        };
        let mut out = rt.block_on(distributed::run(&run_spec))?;
        out.result.run = run;
        if spec.cutoff != swarm_sim::metrics::Cutoff::NextMove {
            let r = &mut out.result;
            std::mem::swap(&mut r.outcomes, &mut r.other_reading);
        }
        results.push(out.result);
        bar.inc(1);
    }
    bar.finish_and_clear();
    write_environments(&spec, &args.out)?;
    let ctx = report::ReportContext {
        title: "Collective perception for tracking people: distributed reproduction".into(),
        figure_label: figure_label(args, &spec),
        figure_1: true,
        perception: spec.perception.describe(),
        parameters: parameter_table(&spec, args.preset),
        wall_seconds: started.elapsed().as_secs_f64(),
        sim_seconds: spec.sim_seconds(),
        cutoff: spec.cutoff,
    };
    let summaries = report::write_all(&args.out, &results, &ctx)?;
    print_summary(&summaries, &results);
    Ok(())
}

/// What the figures' titles say produced them: preset, reading of the metric, people model, seed.
fn figure_label(args: &ExperimentArgs, spec: &swarm_sim::ExperimentSpec) -> String {
    format!(
        "preset {}, {}, people: {}, base seed {}",
        args.preset.name(),
        spec.cutoff.describe(),
        match args.model.sim.p_leave_room {
            Some(p) => format!("--p-leave-room {p}"),
            None => args.model.sim.people_rate.name().to_string(),
        },
        spec.base_seed
    )
}

/// The paper's Figure 1 for this experiment: `environments.svg/png`.
fn write_environments(
    spec: &swarm_sim::ExperimentSpec,
    dir: &std::path::Path,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let scenes = report::floor_plot::experiment_scenes(spec).map_err(anyhow::Error::msg)?;
    report::floor_plot::write(
        &scenes,
        &dir.join("environments.svg"),
        &dir.join("environments.png"),
    )
    .map_err(anyhow::Error::msg)
}
