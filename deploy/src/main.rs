//! `swarm`: the command-line entry point. Parses, then hands each command to its function.

use clap::{CommandFactory, FromArgMatches};
use deploy::cli::{BenchCommand, Cli, Command, ModelsCommand};
use deploy::commands::{experiment, ops};
use deploy::sweep;
use std::process::ExitCode;

/// `--robots -3` is a negative number, refused by the flag's own check with its name, not "an
/// unexpected argument '-3'".
fn negatives_are_values(cmd: clap::Command) -> clap::Command {
    cmd.allow_negative_numbers(true)
        .mut_subcommands(negatives_are_values)
}

fn main() -> ExitCode {
    swarm_zenoh::init_logging();
    let matches = negatives_are_values(Cli::command()).get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    let sub = |name: &str| matches.subcommand_matches(name).expect("parsed subcommand");
    let result = match &cli.command {
        Command::Sweep(args) => sweep::run(args, sub("sweep"), sweep::Mode::Sweep),
        Command::Calibrate(args) => sweep::run(args, sub("calibrate"), sweep::Mode::Calibrate),
        Command::Experiment(args) => {
            sweep::grid::with_preset(args, sub("experiment")).and_then(|args| {
                if args.distributed {
                    experiment::distributed(&args)
                } else {
                    experiment::in_process(&args)
                }
            })
        }
        Command::Run(args) => deploy::commands::run::run(args),
        Command::Up(args) => ops::block_on(deploy::procs::up::up(args)),
        Command::Router(args) => ops::block_on(deploy::procs::router::run(args)),
        #[cfg(feature = "chaos")]
        Command::Chaos(args) => ops::chaos(args),
        Command::Bench(BenchCommand::Net(args)) => ops::bench_net(args),
        Command::Bench(BenchCommand::Keepup(args)) => ops::keepup(args),
        Command::Bench(BenchCommand::Sim(args)) => ops::bench_sim(args),
        Command::Cluster(args) => ops::cluster(args),
        Command::Compose(args) => ops::compose(args),
        Command::Certs(args) => ops::certs(args),
        Command::Report(args) => ops::report(args),
        Command::Models(ModelsCommand::Fetch) => deploy::commands::models::fetch(),
        Command::Models(ModelsCommand::Path) => ops::models_path(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
