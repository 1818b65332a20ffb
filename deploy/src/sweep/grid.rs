//! A sweep's grid: axes `flag=v1,v2,...` over `swarm experiment`'s own flags, their product, and
//! each point's experiment arguments (the sweep's base flags with the point's values on top,
//! parsed by the same clap definition `swarm experiment` uses).

use crate::cli::ExperimentArgs;
use clap::parser::ValueSource;
use clap::{ArgAction, ArgMatches, Args, Command, FromArgMatches};

/// Flags that are the sweep's to decide, not a grid point's.
const NOT_AXES: [&str; 8] = [
    "out",
    "seed",
    "jobs",
    "distributed",
    "speed",
    "bin-dir",
    "body",
    "preset",
];

/// One axis of the grid: a `swarm experiment` flag (without `--`) and its values in order.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Axis {
    pub flag: String,
    pub values: Vec<String>,
}

fn experiment_command() -> Command {
    ExperimentArgs::augment_args(Command::new("experiment")).args_override_self(true)
}

/// Parse `flag=v1,v2,...`, checking the flag is one of `swarm experiment`'s.
pub fn parse_axis(text: &str) -> anyhow::Result<Axis> {
    let (flag, values) = text.split_once('=').ok_or_else(|| {
        anyhow::anyhow!("--grid {text:?}: expected FLAG=V1,V2,... (e.g. floor-scale=1,1.5,2)")
    })?;
    let flag = flag.trim().trim_start_matches("--").to_string();
    let cmd = experiment_command();
    let arg = cmd
        .get_arguments()
        .find(|a| a.get_long() == Some(flag.as_str()))
        .ok_or_else(|| {
            anyhow::anyhow!(
                "--grid {flag}: not a flag of `swarm experiment` (see `swarm experiment --help`)"
            )
        })?;
    anyhow::ensure!(
        !NOT_AXES.contains(&flag.as_str()),
        "--grid {flag}: a sweep runs in process into one folder on --seeds; {flag} cannot vary"
    );
    let values: Vec<String> = if arg.get_action().takes_values() {
        values.split(',').map(|v| v.trim().to_string()).collect()
    } else {
        // A switch: its values say whether it is on.
        values
            .split(',')
            .map(|v| match v.trim() {
                "true" | "on" | "yes" => Ok("true".to_string()),
                "false" | "off" | "no" => Ok("false".to_string()),
                other => anyhow::bail!("--grid {flag}: a switch takes true/false, got {other:?}"),
            })
            .collect::<anyhow::Result<_>>()?
    };
    anyhow::ensure!(
        values.iter().all(|v| !v.is_empty()),
        "--grid {flag}: empty value in {values:?}"
    );
    Ok(Axis { flag, values })
}

/// Every point of the grid, first axis slowest: `[(flag, value)]` per point.
pub fn points(axes: &[Axis]) -> Vec<Vec<(String, String)>> {
    let mut out: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for axis in axes {
        out = out
            .into_iter()
            .flat_map(|p| {
                axis.values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push((axis.flag.clone(), v.clone()));
                    q
                })
            })
            .collect();
    }
    out
}

/// The experiment flags given on the command line, as tokens, but the sweep's own (its folder
/// and threads are not the points' flags).
pub fn base_tokens(matches: &ArgMatches) -> Vec<String> {
    tokens(matches, &["out", "jobs"])
}

/// The experiment flags given on the command line as tokens (`--flag=value`, `--switch`), but
/// those in `except`.
pub fn tokens(matches: &ArgMatches, except: &[&str]) -> Vec<String> {
    let mut tokens = Vec::new();
    for arg in experiment_command().get_arguments() {
        let (Some(long), id) = (arg.get_long(), arg.get_id().as_str()) else {
            continue;
        };
        if matches.value_source(id) != Some(ValueSource::CommandLine) || except.contains(&long) {
            continue;
        }
        let values = || {
            matches
                .get_raw(id)
                .into_iter()
                .flatten()
                .map(|v| v.to_string_lossy().into_owned())
        };
        match arg.get_action() {
            // Repeated flags (`--floor-plan a --floor-plan b`) stay one token per value.
            ArgAction::Append => tokens.extend(values().map(|v| format!("--{long}={v}"))),
            a if a.takes_values() => tokens.push(format!(
                "--{long}={}",
                values().collect::<Vec<_>>().join(",")
            )),
            _ if matches.get_flag(id) => tokens.push(format!("--{long}")),
            _ => {}
        }
    }
    tokens
}

/// A point's experiment arguments: the base tokens, then the point's values (which win).
pub fn point_args(base: &[String], point: &[(String, String)]) -> anyhow::Result<ExperimentArgs> {
    let mut argv = vec!["experiment".to_string()];
    argv.extend(base.iter().cloned());
    let mut switches_off = Vec::new();
    for (flag, value) in point {
        match value.as_str() {
            "true" if is_switch(flag) => argv.push(format!("--{flag}")),
            "false" if is_switch(flag) => switches_off.push(flag.clone()),
            _ => argv.push(format!("--{flag}={value}")),
        }
    }
    // A switch set in the base but off at this point.
    argv.retain(|t| !switches_off.iter().any(|f| t == &format!("--{f}")));
    let matches = experiment_command()
        .try_get_matches_from(&argv)
        .map_err(|e| anyhow::anyhow!("grid point {}: {e}", describe(point)))?;
    ExperimentArgs::from_arg_matches(&matches)
        .map_err(|e| anyhow::anyhow!("grid point {}: {e}", describe(point)))
}

fn is_switch(flag: &str) -> bool {
    experiment_command()
        .get_arguments()
        .any(|a| a.get_long() == Some(flag) && !a.get_action().takes_values())
}

/// `floor-scale=2 turn=automode`.
pub fn describe(point: &[(String, String)]) -> String {
    if point.is_empty() {
        return "(base)".into();
    }
    point
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The experiment's arguments with its preset's flags under the user's: parsed again by the same
/// definition, so a preset is nothing but flags.
pub fn with_preset(
    args: &ExperimentArgs,
    matches: &clap::ArgMatches,
) -> anyhow::Result<ExperimentArgs> {
    let mut words: Vec<String> = args.preset.flags().iter().map(|s| s.to_string()).collect();
    words.extend(tokens(matches, &[]));
    point_args(&words, &[])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_products_and_overrides() {
        let a = parse_axis("floor-scale=1,2").unwrap();
        let b = parse_axis("--turn=away,automode").unwrap();
        let c = parse_axis("no-cutoff=false,true").unwrap();
        let pts = points(&[a, b, c]);
        assert_eq!(pts.len(), 8);
        assert_eq!(describe(&pts[1]), "floor-scale=1 turn=away no-cutoff=true");
        let base = vec!["--floor-scale=3".to_string(), "--runs=2".to_string()];
        let args = point_args(&base, &pts[7]).unwrap();
        assert_eq!(
            args.geometry.floor_scale,
            Some(2.0),
            "the point's value wins"
        );
        assert_eq!(args.runs, Some(2), "the base's value stays");
        assert!(args.no_cutoff);
        let off = point_args(&["--no-cutoff".to_string()], &pts[0]).unwrap();
        assert!(!off.no_cutoff, "a switch the point turns off");
        assert!(parse_axis("floor-scale").is_err());
        assert!(parse_axis("warp=1").is_err());
        assert!(parse_axis("out=a,b").is_err());
        assert!(parse_axis("no-cutoff=maybe").is_err());
        assert!(point_args(&[], &[("floor-scale".into(), "big".into())]).is_err());
    }
}
