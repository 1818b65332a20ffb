//! `swarm sweep`'s flags and the experiment's presets (a preset is nothing but flags).

use super::ExperimentArgs;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// An axis: FLAG=V1,V2,... over any flag of `swarm experiment` (without the dashes; a switch
    /// takes true,false). Repeatable: the grid is the product, first axis slowest.
    #[arg(long = "grid")]
    pub grid: Vec<String>,
    /// Score every point against the stated results of a reference (the paper's claims, each
    /// met or not, and their distance).
    #[arg(long, value_enum)]
    pub against: Option<Against>,
    /// Run only slice I of N of the grid (the points whose index is I modulo N, 0 <= I < N) and
    /// write them to OUT/shard-I-of-N.bin, for `--merge` (a Kubernetes Indexed Job or a Slurm
    /// array runs one slice per task: deploy/cluster/).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Base seeds every point runs on, comma-separated, their runs pooled (default: --seed;
    /// `swarm calibrate`: 1,2,3).
    #[arg(long, value_delimiter = ',')]
    pub seeds: Option<Vec<u64>>,
    /// Seeds the point closest to the paper runs on again, never seen by the choice, with its
    /// claims and score beside the fit's (default: none; `swarm calibrate`: 4,5,6,7,8).
    #[arg(long = "holdout-seeds", value_delimiter = ',')]
    pub holdout_seeds: Option<Vec<u64>>,
    /// Join the shards in these folders (or files) into OUT's sweep.csv, sweep.md, sweep.json and
    /// plots, the same files the sweep on one machine writes; no grid is run.
    #[arg(long, num_args = 1.., value_name = "DIR")]
    pub merge: Vec<PathBuf>,
    /// The experiment every point starts from (its flags; --out is the sweep's folder,
    /// default out/sweep or out/calibrate).
    #[command(flatten)]
    pub experiment: ExperimentArgs,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Against {
    /// Kegeleirs et al.'s stated results (deploy/report/src/claim_specs.rs).
    Paper,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Preset {
    /// 4 environments x 4/8/12 robots x 5 runs x 600 s (the paper).
    Paper,
    /// Environment A, 4 and 12 robots, 2 runs x 600 s: a smoke test in a second or two.
    Quick,
    /// The paper's grid with what it leaves out set to the point of `swarm calibrate` closest to
    /// its stated results on the fitting seeds (none meets them all; see the README): it sets
    /// --floor-scale=1.5 --door-width=1.2 --speed-cruise=0.12 --turn=away --p-visible=0.08
    /// --camera-period=2 --people-rate=any-move --no-cutoff, under the user's own flags (the
    /// defaults `--help` shows for these are those of the other presets).
    Calibrated,
}

/// `--preset calibrated`: the point of `swarm calibrate --no-cutoff` (its built-in grid over what
/// the paper leaves out, 432 points) closest to the paper's claims on the fitting seeds 1-3; the
/// README quotes its score on the held-out seeds 4-8. The reading of the metric is not fitted: it
/// is the paper's (its 250 s "is longer than the average time for a person to move").
pub const CALIBRATED_FLAGS: [&str; 8] = [
    "--floor-scale=1.5",
    "--door-width=1.2",
    "--speed-cruise=0.12",
    "--turn=away",
    "--p-visible=0.08",
    "--camera-period=2",
    "--people-rate=any-move",
    "--no-cutoff",
];

impl Preset {
    /// Flags the preset sets, before the user's own (which win).
    pub fn flags(self) -> &'static [&'static str] {
        match self {
            Preset::Paper | Preset::Quick => &[],
            Preset::Calibrated => &CALIBRATED_FLAGS,
        }
    }

    /// As `--preset` spells it.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Quick => "quick",
            Preset::Calibrated => "calibrated",
        }
    }

    /// For the report's parameter table.
    pub fn describe(self) -> String {
        match self {
            Preset::Paper => "paper: the paper's grid, the plans as drawn".into(),
            Preset::Quick => "quick".into(),
            Preset::Calibrated => format!(
                "calibrated: {} (of 432 points of `swarm calibrate --no-cutoff`, the closest to \
                 the paper's claims on seeds 1-3; none meets them all)",
                CALIBRATED_FLAGS.join(" ")
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    /// `--help` names every flag a preset sets, so a default it overrides is never shown alone.
    #[test]
    fn help_names_what_each_preset_sets() {
        use clap::ValueEnum;
        for p in super::Preset::value_variants() {
            let help = p
                .to_possible_value()
                .and_then(|v| v.get_help().map(|h| h.to_string()))
                .unwrap_or_default();
            for flag in p.flags() {
                assert!(
                    help.contains(flag),
                    "--preset {}: help omits {flag}",
                    p.name()
                );
            }
        }
    }
}
