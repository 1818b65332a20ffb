//! The proof that [`to_args`](crate::to_args) inverts clap for a flags struct: random command
//! lines drawn from the struct's own clap description are parsed into a value `a`, and
//! `parse(to_args(a))` must give `a` back. Nothing here is written per struct, so a flag added
//! to one is covered the moment it exists.

use crate::{parse_bare as parse, to_args};
use clap::{ArgAction, Args, FromArgMatches};
use rand::{seq::SliceRandom, Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::fmt::Debug;

/// Check `parse(to_args(a)) == a` (as a recipe's child parses: no flag from the environment) on
/// `cases` values of `T` drawn from seed `seed`; the error
/// names the first value that does not come back, its flags, and what came back.
pub fn check<T>(cases: usize, seed: u64) -> anyhow::Result<()>
where
    T: Args + FromArgMatches + Serialize + PartialEq + Debug,
{
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut checked = 0;
    for _ in 0..cases * 20 {
        if checked == cases {
            break;
        }
        // Flags that exclude each other, or a draw the struct's own checks refuse: draw again.
        let Ok(a) = parse::<T>(&draw::<T>(&mut rng)) else {
            continue;
        };
        let flags = to_args(&a)?;
        let back = parse::<T>(&flags)
            .map_err(|e| anyhow::anyhow!("{a:?} gave flags {flags:?}, which do not parse: {e}"))?;
        anyhow::ensure!(
            back == a,
            "{a:?}\ngave flags {flags:?}\nwhich parse to {back:?}"
        );
        checked += 1;
    }
    anyhow::ensure!(
        checked == cases,
        "only {checked} of {cases} drawn command lines parsed: the draw does not fit the flags"
    );
    Ok(())
}

/// A random command line for `T`: each flag present or not, with a value its parser takes.
pub fn draw<T: Args>(rng: &mut ChaCha8Rng) -> Vec<String> {
    let cmd = T::augment_args(clap::Command::new("flags").no_binary_name(true));
    let mut argv = Vec::new();
    for arg in cmd.get_arguments() {
        let Some(long) = arg.get_long() else { continue };
        if rng.gen_bool(0.4) {
            continue;
        }
        match arg.get_action() {
            ArgAction::SetTrue | ArgAction::SetFalse => argv.push(format!("--{long}")),
            ArgAction::Set | ArgAction::Append => {
                let times = match arg.get_action() {
                    ArgAction::Append => rng.gen_range(1..=3),
                    _ => 1,
                };
                for _ in 0..times {
                    if let Some(v) = value_for(&cmd, long, arg, rng) {
                        argv.push(format!("--{long}={v}"));
                    }
                }
            }
            _ => {}
        }
    }
    argv
}

/// A value the flag's parser accepts: one of its possible values, else the first kind of word
/// (a name, a decimal, a count) that it takes.
fn value_for(
    cmd: &clap::Command,
    long: &str,
    arg: &clap::Arg,
    rng: &mut ChaCha8Rng,
) -> Option<String> {
    let possible = arg.get_possible_values();
    if !possible.is_empty() {
        return possible.choose(rng).map(|p| p.get_name().to_string());
    }
    let candidates = [name(rng), decimal(rng), count(rng), signed(rng)];
    candidates.into_iter().find(|c| {
        cmd.clone()
            .ignore_errors(false)
            .try_get_matches_from([format!("--{long}={c}")])
            .is_ok_and(|m| m.contains_id(arg.get_id().as_str()))
    })
}

fn name(rng: &mut ChaCha8Rng) -> String {
    let len = rng.gen_range(1..8);
    (0..len)
        .map(|_| {
            *b"abcdefghijklmnopqrstuvwxyz0123456789_./"
                .choose(rng)
                .unwrap() as char
        })
        .collect::<String>()
        .trim_start_matches(['.', '/'])
        .to_string()
        + "x"
}

fn decimal(rng: &mut ChaCha8Rng) -> String {
    let v: f64 = rng.gen_range(0.0..1000.0) * if rng.gen_bool(0.5) { 1.0 } else { 1e-3 };
    v.to_string()
}

fn count(rng: &mut ChaCha8Rng) -> String {
    rng.gen_range(0u32..5000).to_string()
}

fn signed(rng: &mut ChaCha8Rng) -> String {
    rng.gen_range(-5000i32..5000).to_string()
}
