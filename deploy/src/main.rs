//! `swarm`: the command-line entry point.

use clap::{CommandFactory, FromArgMatches};
use deploy::bench;
use deploy::cli::{BenchCommand, Cli, Command};
use std::process::ExitCode;

fn main() -> ExitCode {
    swarm_zenoh::init_logging();
    let matches = Cli::command().get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    let sub = |name: &str| matches.subcommand_matches(name).expect("parsed subcommand");
    let result = match &cli.command {
        Command::Sweep(args) => deploy::sweep::run(args, sub("sweep"), deploy::sweep::Mode::Sweep),
        Command::Calibrate(args) => {
            deploy::sweep::run(args, sub("calibrate"), deploy::sweep::Mode::Calibrate)
        }
        Command::Experiment(args) => {
            deploy::cli::with_preset(args, sub("experiment")).and_then(|args| {
                if args.distributed {
                    deploy::commands::experiment::distributed(&args)
                } else {
                    deploy::commands::experiment::in_process(&args)
                }
            })
        }
        Command::Run(args) => deploy::commands::run::run(args),
        Command::Bench(BenchCommand::Net {
            round_trips,
            people,
            gossip_period,
            secure,
        }) => block_on(async {
            anyhow::ensure!(
                *round_trips > 0 && *gossip_period > 0.0,
                "--round-trips and --gossip-period must be positive"
            );
            let plain = deploy::bench_net::net(*round_trips, *people, *gossip_period).await?;
            if *secure {
                let r = deploy::bench_net::secure_vs_plain(
                    plain,
                    *round_trips,
                    *people,
                    *gossip_period,
                )
                .await?;
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!("{}", serde_json::to_string_pretty(&plain)?);
            }
            Ok(())
        }),
        Command::Bench(BenchCommand::Keepup {
            robots,
            speeds,
            wall_seconds,
            robots_per_copy,
            bin_dir,
        }) => block_on(async {
            let rows = deploy::bench_net::keepup(
                robots,
                speeds,
                *wall_seconds,
                *robots_per_copy,
                bin_dir.clone(),
            )
            .await?;
            println!("| robots | floor copies | target speed | achieved | late ticks | max lag ms | commands / tick / robot | gossip heard / agent / sim s | agent RSS MB | agent CPU ms / sim s | agents' cores | router cores | world cores | keeps up |");
            println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|");
            for r in rows {
                println!(
                    "| {} | {} | {} | {:.1} | {} | {:.0} | {:.2} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} | {} |",
                    r.robots,
                    r.floor_copies,
                    r.target_speed,
                    r.achieved_speed,
                    r.late_ticks,
                    r.max_lag_ms,
                    r.command_ratio,
                    r.gossip_heard_per_sim_s,
                    r.agent_rss_mb,
                    r.agent_cpu_ms_per_sim_s,
                    r.agents_cores,
                    r.router_cores,
                    r.world_cores,
                    r.limit.as_deref().map_or("yes".to_string(), |l| format!("no: {l}"))
                );
            }
            Ok(())
        }),
        Command::Chaos {
            robots,
            speed,
            seed,
            only,
            attack_target,
            json,
            bin_dir,
            sabotage,
            random,
            minutes,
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
                attack_insecure: *attack_target == deploy::cli::AttackTarget::Insecure,
                sabotage_no_merge: *sabotage == Some(deploy::cli::Sabotage::NoMerge),
                sabotage_physical_clock: *sabotage == Some(deploy::cli::Sabotage::PhysicalClock),
                sabotage_fifo_face: *sabotage == Some(deploy::cli::Sabotage::FifoFace),
                random_minutes: random.then_some(*minutes),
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
        Command::Cluster {
            shards,
            image,
            out,
            sweep,
        } => (|| {
            anyhow::ensure!(*shards >= 1, "--shards must be at least 1");
            let sweep = if sweep.is_empty() {
                vec!["calibrate".to_string()]
            } else {
                sweep.clone()
            };
            anyhow::ensure!(
                ["sweep", "calibrate"].contains(&sweep[0].as_str()),
                "the shards run `swarm sweep` or `swarm calibrate`, not {:?}",
                sweep[0]
            );
            std::fs::create_dir_all(out)?;
            for (name, text) in deploy::sweep::cluster::files(*shards, image, &sweep) {
                std::fs::write(out.join(name), text)?;
            }
            println!(
                "wrote {}/{{sweep-job.yaml,sweep-merge.yaml,sweep-array.sh}}",
                out.display()
            );
            Ok(())
        })(),
        Command::Models(deploy::cli::ModelsCommand::Fetch) => deploy::commands::models::fetch(),
        Command::Compose {
            robots,
            speed,
            env,
            insecure,
            body,
        } => (|| {
            anyhow::ensure!(*robots > 0, "--robots must be at least 1");
            let ros2 = *body == deploy::cli::BodyKindArg::Ros2;
            anyhow::ensure!(
                !ros2 || *insecure,
                "--body ros2 needs --insecure: the router's access control covers the swarm's keys, not ROS 2's"
            );
            anyhow::ensure!(
                speed.is_finite() && *speed > 0.0,
                "--speed must be positive"
            );
            swarm_files::PlanSource::Builtin(env.clone()).load()?;
            print!(
                "{}",
                deploy::procs::compose::docker_compose(*robots, *speed, env, *insecure, ros2)
            );
            Ok(())
        })(),
        Command::Report { dir } => deploy::report::html::write(dir).map(|p| {
            println!("wrote {}", p.display());
        }),
        Command::Models(deploy::cli::ModelsCommand::Path) => {
            println!("{}", face_service::ModelPaths::new(None).dir.display());
            Ok(())
        }
        Command::Router(args) => block_on(deploy::procs::router::run(args)),
        Command::Certs { out, robots, hosts } => {
            deploy::secure::make_certs(out, &deploy::secure::identities(*robots), hosts).map(|()| {
                println!(
                    "wrote {}/{{ca.pem,ca.key}} and a certificate + key for router, world, \
                         face, observer and robot-0..robot-{}",
                    out.display(),
                    robots.saturating_sub(1)
                )
            })
        }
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

fn block_on<F: std::future::Future<Output = anyhow::Result<()>>>(f: F) -> anyhow::Result<()> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(anyhow::Error::from)?
        .block_on(f)
}
