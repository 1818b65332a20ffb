//! How well the robots mix: location changes per robot-hour and the fraction of the run each
//! location held at least one robot, per (environment, swarm size).

use serde_json::{json, Value};
use std::collections::BTreeMap;
use swarm_sim::experiment::RunResult;

#[derive(Debug, Clone, PartialEq)]
pub struct Mixing {
    pub environment: String,
    pub robots: usize,
    pub location_changes_per_robot_hour: f64,
    /// `(location, fraction of the run it held a robot)`, in plan order, averaged over runs.
    pub occupancy: Vec<(String, f64)>,
}

/// One row per (environment, swarm size) with mixing statistics; empty when the runs did not
/// record them (distributed runs).
pub fn mixing(results: &[RunResult]) -> Vec<Mixing> {
    let mut groups: BTreeMap<(String, usize), Vec<&RunResult>> = BTreeMap::new();
    for r in results.iter().filter(|r| r.stats.sampled_s > 0) {
        groups
            .entry((r.environment.clone(), r.robots))
            .or_default()
            .push(r);
    }
    groups
        .into_iter()
        .map(|((environment, robots), runs)| {
            let robot_hours: f64 = runs
                .iter()
                .map(|r| r.robots as f64 * r.stats.sampled_s as f64 / 3600.0)
                .sum();
            let changes: u64 = runs.iter().map(|r| r.stats.location_changes).sum();
            let names = &runs[0].location_names;
            let occupancy = names
                .iter()
                .enumerate()
                .map(|(i, name)| {
                    let mean = runs
                        .iter()
                        .map(|r| r.stats.occupancy().get(i).copied().unwrap_or(0.0))
                        .sum::<f64>()
                        / runs.len() as f64;
                    (name.clone(), mean)
                })
                .collect();
            Mixing {
                environment,
                robots,
                location_changes_per_robot_hour: changes as f64 / robot_hours.max(1e-9),
                occupancy,
            }
        })
        .collect()
}

/// Location changes per robot-hour over all runs that recorded them.
pub fn overall_changes_per_robot_hour(results: &[RunResult]) -> Option<f64> {
    let runs: Vec<&RunResult> = results.iter().filter(|r| r.stats.sampled_s > 0).collect();
    let hours: f64 = runs
        .iter()
        .map(|r| r.robots as f64 * r.stats.sampled_s as f64 / 3600.0)
        .sum();
    (hours > 0.0).then(|| runs.iter().map(|r| r.stats.location_changes).sum::<u64>() as f64 / hours)
}

pub fn to_json(rows: &[Mixing]) -> Value {
    Value::Array(
        rows.iter()
            .map(|m| {
                let occupancy: serde_json::Map<String, Value> = m
                    .occupancy
                    .iter()
                    .map(|(n, f)| (n.clone(), json!(f)))
                    .collect();
                json!({
                    "environment": m.environment,
                    "robots": m.robots,
                    "location_changes_per_robot_hour": m.location_changes_per_robot_hour,
                    "occupancy": occupancy,
                })
            })
            .collect(),
    )
}
