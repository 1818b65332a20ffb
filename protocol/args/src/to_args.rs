//! `to_args`: a parsed flags value back into the flags that give it.
//!
//! Derived from the two descriptions a flags struct already has, so nothing is written twice:
//! serde gives each field's value under the field's name, and clap's command (built from the
//! same struct) gives that field's flag, its action and its possible values. Only fields that
//! differ from the flag's own default are written, so command lines stay short; the process
//! must then not read those flags from its environment either ([`env_names`]: the spawner
//! removes them), so the command line is the whole truth.

use clap::{ArgAction, Args, Command, FromArgMatches};
use serde::Serialize;
use serde_json::Value;

/// The command a flags struct describes, as a process sees it (no binary name).
fn command<T: Args>() -> Command {
    T::augment_args(Command::new("flags").no_binary_name(true))
}

/// The same command with no flag read from the environment: what an empty command line means.
fn bare_command<T: Args>() -> Command {
    command::<T>().mut_args(|a| a.env(None::<&'static str>))
}

/// The environment variables `T`'s flags fall back to (`SWARM_RUN`, ...): a spawner removes
/// them from a child's environment, so only its command line decides.
pub fn env_names<T: Args>() -> Vec<String> {
    command::<T>()
        .get_arguments()
        .filter_map(|a| a.get_env())
        .map(|e| e.to_string_lossy().into_owned())
        .collect()
}

/// Parse `args` as a process whose environment holds none of its flags' variables (a child
/// started by a recipe).
pub fn parse_bare<T: Args + FromArgMatches>(args: &[String]) -> Result<T, clap::Error> {
    let matches = bare_command::<T>().try_get_matches_from(args)?;
    T::from_arg_matches(&matches)
}

/// Every flag at its own default (none read from the environment): what a recipe starts from.
pub fn defaults<T: Args + FromArgMatches>() -> anyhow::Result<T> {
    parse_bare(&[]).map_err(|e| anyhow::anyhow!("flags with no defaults: {e}"))
}

/// Parse `args` (flags only, no program name) into `T`, as the process itself would.
pub fn parse<T: Args + FromArgMatches>(args: &[String]) -> Result<T, clap::Error> {
    let matches = command::<T>().try_get_matches_from(args)?;
    T::from_arg_matches(&matches)
}

/// The flags that make the process parse `value` (fields at their default are left out).
pub fn to_args<T: Args + FromArgMatches + Serialize>(value: &T) -> anyhow::Result<Vec<String>> {
    let fields = fields_of(value)?;
    let defaults = match parse_bare::<T>(&[]) {
        Ok(d) => fields_of(&d)?,
        // Some flag is required: every field is written.
        Err(_) => serde_json::Map::new(),
    };
    let cmd = command::<T>();
    let mut out = Vec::new();
    // In clap's order (the struct's), so a command line reads like the struct.
    for arg in cmd.get_arguments() {
        let id = arg.get_id().as_str();
        let Some(v) = fields.get(id) else { continue };
        if defaults.get(id) == Some(v) {
            continue;
        }
        let Some(long) = arg.get_long() else {
            anyhow::bail!("flag {id} has no long name: to_args writes long flags only");
        };
        let possible: Vec<String> = arg
            .get_possible_values()
            .iter()
            .map(|p| p.get_name().to_string())
            .collect();
        let default_is_number = defaults.get(id).is_some_and(Value::is_number);
        match (arg.get_action(), v) {
            (ArgAction::SetTrue, Value::Bool(true)) => out.push(format!("--{long}")),
            (ArgAction::SetTrue, _) => {}
            (ArgAction::SetFalse, Value::Bool(false)) => out.push(format!("--{long}")),
            (ArgAction::SetFalse, _) => {}
            (_, Value::Array(items)) => {
                for item in items {
                    out.push(format!("--{long}={}", word(id, item, &possible)?));
                }
            }
            // serde_json writes a non-finite float as null: pass on a NaN, which the process
            // refuses with its own message, rather than silently its default.
            (_, Value::Null) if default_is_number => out.push(format!("--{long}=NaN")),
            (_, Value::Null) => {}
            (_, v) => out.push(format!("--{long}={}", word(id, v, &possible)?)),
        }
    }
    Ok(out)
}

/// A struct's fields by name (flattened groups merged in, as clap merges them).
fn fields_of<T: Serialize>(value: &T) -> anyhow::Result<serde_json::Map<String, Value>> {
    match serde_json::to_value(value)? {
        Value::Object(m) => Ok(m),
        other => anyhow::bail!("flags must be a struct, got {other}"),
    }
}

/// One value as the flag's word: an enum variant by the name clap knows it by.
fn word(id: &str, v: &Value, possible: &[String]) -> anyhow::Result<String> {
    let text = match v {
        Value::String(s) => s.clone(),
        Value::Number(n) => n.to_string(),
        Value::Bool(b) => b.to_string(),
        other => anyhow::bail!("flag {id}: cannot write {other} as one value"),
    };
    if possible.is_empty() {
        return Ok(text);
    }
    let key = |s: &str| s.to_lowercase().replace(['-', '_'], "");
    possible
        .iter()
        .find(|p| key(p) == key(&text))
        .cloned()
        .ok_or_else(|| anyhow::anyhow!("flag {id}: {text:?} is none of {possible:?}"))
}
