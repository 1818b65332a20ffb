//! `swarm run` and `swarm experiment --distributed`: distributed runs, reported like the
//! in-process experiment.

use crate::cli::{parameter_table, ExperimentArgs, ModelArgs, RunCommandArgs};
use crate::procs::distributed::{self, RunSpec};
use crate::report;
use anyhow::Context;
use swarm_files::PlanSource;
use swarm_sim::experiment::RunResult;
use world_service::perception::Perception;

fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")
}

fn agent_flags(model: &ModelArgs, cell_size: Option<f64>) -> Vec<String> {
    let mut v = model.brain.flags();
    if let Some(c) = cell_size {
        v.extend(["--cell-size".to_string(), c.to_string()]);
    }
    v
}

fn unique_run_name() -> String {
    format!("run-{}", std::process::id())
}

pub fn run(args: &RunCommandArgs) -> anyhow::Result<()> {
    args.model.validate()?;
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
    let plan_arg = PlanSource::from_name_or_path(&args.env)?;
    let plan = plan_arg.load()?;
    let spec = RunSpec {
        plan: plan.clone(),
        plan_arg,
        robots: args.robots,
        duration_s: args.duration,
        speed: args.speed,
        seed: args.seed,
        run_name: args.run_name.clone().unwrap_or_else(unique_run_name),
        router_port: args.router_port,
        bin_dir: args.bin_dir.clone(),
        world_flags: args.model.sim.flags(),
        agent_flags: agent_flags(&args.model, args.cell_size),
        face_services: args.model.face_services(),
        viewer: args.viewer.addr(),
        range: args.model.brain.range,
    };
    let out = runtime()?.block_on(distributed::run(&spec))?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    std::fs::write(
        args.out.join("beliefs.csv"),
        distributed::beliefs_csv(&out.trace, &plan),
    )?;
    let stats: serde_json::Map<String, serde_json::Value> = out.process_stats.into_iter().collect();
    std::fs::write(
        args.out.join("processes.json"),
        serde_json::to_string_pretty(&stats)? + "\n",
    )?;
    let world = args.model.world();
    let ctx = report::ReportContext {
        title: format!(
            "Distributed run: environment {}, {} robots",
            plan.name, args.robots
        ),
        perception: args.model.describe_perception(&world)?,
        parameters: vec![
            (
                "speed".into(),
                format!("{} x real time", args.speed),
                "world-service --speed".into(),
            ),
            (
                "run length".into(),
                format!("{} s", args.duration),
                "".into(),
            ),
            ("seed".into(), args.seed.to_string(), "world seed".into()),
        ],
        wall_seconds: out.wall_seconds,
        sim_seconds: args.duration,
    };
    let summaries = report::write_all(&args.out, std::slice::from_ref(&out.result), &ctx)?;
    print_summary(&summaries);
    println!("wrote {}/{{events.csv,summary.json,report.md,ecdf.svg,ecdf.png,beliefs.csv,processes.json}}", args.out.display());
    Ok(())
}

/// `swarm experiment --distributed`: every configuration of the preset as a distributed run.
pub fn experiment(args: &ExperimentArgs) -> anyhow::Result<()> {
    let spec = args.spec()?;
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
            world_flags: args.model.sim.flags(),
            agent_flags: agent_flags(&args.model, None),
            face_services: args.model.face_services(),
            // A batch of runs: watch one with `swarm run`.
            viewer: None,
            range: args.model.brain.range,
        };
        let mut out = rt.block_on(distributed::run(&run_spec))?;
        out.result.run = run;
        results.push(out.result);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let ctx = report::ReportContext {
        title: "Collective perception for tracking people: distributed reproduction".into(),
        perception: spec.perception.describe(),
        parameters: parameter_table(&spec),
        wall_seconds: started.elapsed().as_secs_f64(),
        sim_seconds: spec.sim_seconds(),
    };
    let summaries = report::write_all(&args.out, &results, &ctx)?;
    print_summary(&summaries);
    Ok(())
}

pub fn print_summary(summaries: &[report::SizeSummary]) {
    println!("robots  events  detected  reach25  reach50  reach75  median_detect");
    for s in summaries {
        println!(
            "{:>6}  {:>6}  {:>7.0}%  {:>6.0}%  {:>6.0}%  {:>6.0}%  {:>12}",
            s.robots,
            s.events,
            100.0 * s.detected,
            100.0 * s.reach[0],
            100.0 * s.reach[1],
            100.0 * s.reach[2],
            s.median_detect_s
                .map(|v| format!("{v:.0} s"))
                .unwrap_or("-".into())
        );
    }
}
