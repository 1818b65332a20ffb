//! `swarm`: the command-line entry point.

use clap::Parser;
use deploy::cli::{parameter_table, BenchCommand, Cli, Command, ExperimentArgs};
use deploy::{bench, report};
use indicatif::{ProgressBar, ProgressStyle};
use std::process::ExitCode;
use std::time::Instant;
use swarm_sim::experiment;
use world_service::Perception;

fn main() -> ExitCode {
    swarm_net::init_logging();
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Experiment(args) if args.distributed => deploy::run_command::experiment(args),
        Command::Experiment(args) => run_experiment(args),
        Command::Run(args) => deploy::run_command::run(args),
        Command::Bench(BenchCommand::Net {
            round_trips,
            people,
            gossip_period,
        }) => block_on(async {
            anyhow::ensure!(
                *round_trips > 0 && *gossip_period > 0.0,
                "--round-trips and --gossip-period must be positive"
            );
            let r = deploy::bench_net::net(*round_trips, *people, *gossip_period).await?;
            println!("{}", serde_json::to_string_pretty(&r)?);
            Ok(())
        }),
        Command::Bench(BenchCommand::Keepup {
            robots,
            speeds,
            wall_seconds,
            bin_dir,
        }) => block_on(async {
            let rows =
                deploy::bench_net::keepup(robots, speeds, *wall_seconds, bin_dir.clone()).await?;
            println!("| robots | target speed | achieved | late ticks | max lag ms | commands / tick / robot | keeps up |");
            println!("|---:|---:|---:|---:|---:|---:|---|");
            for r in rows {
                println!(
                    "| {} | {} | {:.1} | {} | {:.0} | {:.2} | {} |",
                    r.robots,
                    r.target_speed,
                    r.achieved_speed,
                    r.late_ticks,
                    r.max_lag_ms,
                    r.command_ratio,
                    r.keeps_up
                );
            }
            Ok(())
        }),
        Command::Chaos {
            robots,
            speed,
            seed,
            only,
            json,
            bin_dir,
        } => block_on(async {
            anyhow::ensure!(*robots >= 2, "--robots must be at least 2");
            anyhow::ensure!(
                speed.is_finite() && (0.1..=100.0).contains(speed),
                "--speed must be within [0.1, 100]"
            );
            let spec = deploy::chaos::ChaosSpec {
                robots: *robots,
                speed: *speed,
                seed: *seed,
                only: only.clone(),
                bin_dir: bin_dir.clone(),
            };
            let report = deploy::chaos::run(spec).await?;
            if *json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", deploy::chaos::table(&report));
            }
            Ok(())
        }),
        Command::Up(args) => block_on(deploy::procs::up::up(args)),
        Command::Models(deploy::cli::ModelsCommand::Fetch) => models_fetch(),
        Command::Report { dir } => deploy::report::html::write(dir).map(|p| {
            println!("wrote {}", p.display());
        }),
        Command::Models(deploy::cli::ModelsCommand::Path) => {
            println!("{}", face_service::ModelPaths::new(None).dir.display());
            Ok(())
        }
        Command::Router {
            listen,
            connect,
            zenoh_config,
        } => block_on(deploy::procs::router::run(
            listen.clone(),
            connect.clone(),
            zenoh_config.clone(),
        )),
        Command::Bench(BenchCommand::Sim(args)) => bench::run(args).map(|rows| {
            if args.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&rows).expect("plain data")
                );
            } else {
                print!("{}", bench::table(&rows));
            }
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run_experiment(args: &ExperimentArgs) -> anyhow::Result<()> {
    let spec = args.spec()?;
    if let Some(jobs) = args.jobs {
        anyhow::ensure!(jobs > 0, "--jobs must be at least 1");
        rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build_global()
            .map_err(|e| anyhow::anyhow!("thread pool: {e}"))?;
    }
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
    let ctx = report::ReportContext {
        title: "Collective perception for tracking people: in-process reproduction".into(),
        perception: spec.perception.describe(),
        parameters: parameter_table(&spec),
        wall_seconds: wall,
        sim_seconds: spec.sim_seconds(),
    };
    let summaries = report::write_all(&args.out, &results, &ctx)?;
    println!(
        "{jobs} runs, {:.0} simulated s in {wall:.1} s wall",
        spec.sim_seconds()
    );
    deploy::run_command::print_summary(&summaries);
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
        "wrote {}/{{events.csv,summary.json,report.md,ecdf.svg,ecdf.png}}",
        args.out.display()
    );
    Ok(())
}

/// `swarm models fetch`: provision, then check the real pipeline's outcomes on the default pool
/// against the copy embedded in the binary (what `swarm experiment` runs on).
fn models_fetch() -> anyhow::Result<()> {
    let paths = face_service::ModelPaths::new(None);
    let summary = face_service::provision::provision(&paths)?;
    println!(
        "models and image pool ready in {}\n{summary}",
        paths.dir.display()
    );
    let check = deploy::provisioning::check_embedded_outcomes()?;
    if check.agrees() {
        println!(
            "the recorded outcomes agree with the embedded copy ({} frames)",
            check.frames
        );
    } else {
        eprintln!(
            "warning: the recorded outcomes differ from the embedded copy: {} frames differ, {} \
             frames named other people (of {}); in-process runs use the embedded copy, or these \
             with --pool {}",
            check.other_frames.len(),
            check.other_identities.len(),
            check.frames,
            swarm_files::default_pool_dir().display()
        );
    }
    Ok(())
}

fn block_on<F: std::future::Future<Output = anyhow::Result<()>>>(f: F) -> anyhow::Result<()> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(anyhow::Error::from)?
        .block_on(f)
}
