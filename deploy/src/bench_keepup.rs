//! `swarm bench keepup`: how fast the distributed swarm runs before the world falls behind, and
//! where the CPU goes. With `--baseline-bin-dir`, every point runs with another build's binaries
//! too, alternating with the current ones, so a change is measured against its baseline on the
//! same machine in the same minutes.

use crate::procs::distributed::{self, RunSpec};
use anyhow::Context;
use serde::Serialize;

#[derive(Debug, Serialize)]
pub struct KeepUp {
    /// Whose robot-agent and world-service ran: `current` (--bin-dir, or beside swarm) or
    /// `baseline` (--baseline-bin-dir).
    pub binaries: String,
    pub robots: usize,
    /// Copies of environment A the swarm ran on.
    pub floor_copies: usize,
    pub target_speed: f64,
    pub achieved_speed: f64,
    pub late_ticks: u64,
    pub max_lag_ms: f64,
    /// Commands the world received per robot per tick: below 1, agents answer late or not at all
    /// (a robot whose command is older than the timeout stops).
    pub command_ratio: f64,
    /// Gossip messages an agent received per simulated second (its 3x3 cells; the fan-out a
    /// dense swarm pays for), mean over the agents.
    pub gossip_heard_per_sim_s: f64,
    /// Per agent, mean over the agents: peak RSS, and CPU ms per simulated second.
    pub agent_rss_mb: f64,
    pub agent_cpu_ms_per_sim_s: f64,
    /// CPU cores all agents together kept busy over the run's wall time.
    pub agents_cores: f64,
    /// ... the `swarm` process, which hosts the router (and the run's collector), and the world.
    pub router_cores: f64,
    pub world_cores: f64,
    pub keeps_up: bool,
    /// What stopped it, when it did not keep up.
    pub limit: Option<String>,
}

/// A folder for the tiled plans the child processes read, removed when dropped.
struct PlanDir(std::path::PathBuf);

impl Drop for PlanDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn tempdir_for_plans() -> anyhow::Result<PlanDir> {
    let dir = std::env::temp_dir().join(format!("swarm-keepup-plans-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    // Absolute, so children started in other folders find it whatever TMPDIR says.
    let dir =
        std::fs::canonicalize(&dir).with_context(|| format!("cannot resolve {}", dir.display()))?;
    Ok(PlanDir(dir))
}

/// Environment A, or `copies` of it side by side written where every process can read it.
fn tiled_plan(dir: &std::path::Path, copies: usize) -> anyhow::Result<swarm_files::PlanSource> {
    let a = swarm_files::PlanSource::Builtin("A".into());
    if copies <= 1 {
        return Ok(a);
    }
    let tiled = protocol::tiled(&a.read()?, copies).map_err(anyhow::Error::msg)?;
    let path = dir.join(format!("A-x{copies}.toml"));
    let text = toml::to_string(&tiled).context("writing the tiled plan")?;
    std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(swarm_files::PlanSource::File(path))
}

/// What `swarm bench keepup` runs.
pub struct KeepupPlan {
    pub sizes: Vec<usize>,
    pub speeds: Vec<f64>,
    pub wall_seconds: f64,
    pub robots_per_copy: usize,
    pub bin_dir: Option<std::path::PathBuf>,
    /// Another build's binaries, run at every point too, alternating with the current ones.
    pub baseline_bin_dir: Option<std::path::PathBuf>,
    /// Runs per point (of each binary set).
    pub repeats: usize,
    /// The agents' `--threads` (None: the agent's own default).
    pub agent_threads: Option<swarm_args::Threads>,
}

/// Distributed runs of `wall_seconds` each at increasing speeds, per swarm size, until the world
/// no longer reaches 95 % of its target or the agents no longer answer 80 % of the ticks (with
/// the 1 s command timeout, no robot then ever stops for want of a command). With a baseline,
/// each run of the current binaries follows one of the baseline's at the same point, so the
/// two meet the same machine (these machines are noisy); the sizes stop climbing when no run
/// of the current binaries kept up.
pub async fn keepup(plan: &KeepupPlan) -> anyhow::Result<Vec<KeepUp>> {
    anyhow::ensure!(
        plan.robots_per_copy > 0,
        "--robots-per-copy must be at least 1"
    );
    anyhow::ensure!(plan.repeats > 0, "--repeats must be at least 1");
    let plans = tempdir_for_plans()?;
    let mut parametric_world: world_service::cli::WorldArgs = swarm_args::defaults()?;
    parametric_world.sim.perception = world_service::PerceptionKind::Parametric;
    let mut agent: robot_agent::cli::AgentArgs = swarm_args::defaults()?;
    if let Some(t) = plan.agent_threads {
        agent.threads = t;
    }
    let mut binaries = Vec::new();
    if let Some(dir) = &plan.baseline_bin_dir {
        binaries.push(("baseline", Some(dir.clone())));
    }
    binaries.push(("current", plan.bin_dir.clone()));
    let mut rows = Vec::new();
    for &robots in &plan.sizes {
        let copies = robots.div_ceil(plan.robots_per_copy).max(1);
        let plan_arg = tiled_plan(&plans.0, copies)?;
        let floor = plan_arg.load()?;
        for &speed in &plan.speeds {
            let mut current_kept_up = false;
            for repeat in 0..plan.repeats {
                for (label, bin_dir) in &binaries {
                    let spec = RunSpec {
                        plan: floor.clone(),
                        plan_arg: plan_arg.clone(),
                        robots,
                        duration_s: (speed * plan.wall_seconds).round().max(1.0),
                        speed,
                        seed: 1,
                        run_name: format!(
                            "keepup-{}-{robots}-{}-{label}-{repeat}",
                            std::process::id(),
                            speed as u64
                        ),
                        router_port: 0,
                        bin_dir: bin_dir.clone(),
                        // The network is measured, not perception: no model files needed.
                        world: parametric_world.clone(),
                        agent: agent.clone(),
                        geometry: protocol::PlanGeometry::default(),
                        face_services: 0,
                        viewer: None,
                        range: 2.5,
                        secure: None,
                        progress: false,
                    };
                    let cpu_before = swarm_zenoh::own_cpu_seconds();
                    let out = distributed::run(&spec).await.with_context(|| {
                        format!("the {label} binaries at {robots} robots, {speed}x")
                    })?;
                    let router_cpu_s = swarm_zenoh::own_cpu_seconds() - cpu_before;
                    let mut row = keepup_row(&out, robots, copies, speed, router_cpu_s)?;
                    row.binaries = label.to_string();
                    tracing::info!(?row, "keep-up point");
                    current_kept_up |= *label == "current" && row.keeps_up;
                    rows.push(row);
                }
            }
            if !current_kept_up {
                break;
            }
        }
    }
    Ok(rows)
}

/// One size and speed's row: what the world achieved, the agents' commands per tick, and where
/// the time went.
fn keepup_row(
    out: &distributed::RunOutput,
    robots: usize,
    copies: usize,
    speed: f64,
    router_cpu_s: f64,
) -> anyhow::Result<KeepUp> {
    let world = out
        .process_stats
        .iter()
        .find(|(n, _)| n == "world")
        .map(|(_, v)| v.clone())
        .ok_or_else(|| anyhow::anyhow!("the world reported no statistics"))?;
    let sim = world["sim_seconds"].as_f64().unwrap_or(0.0);
    let wall = world["wall_seconds"].as_f64().unwrap_or(f64::INFINITY);
    let achieved = sim / wall;
    let ticks = world["ticks"].as_f64().unwrap_or(0.0).max(1.0);
    let command_ratio =
        world["commands_received"].as_f64().unwrap_or(0.0) / (ticks * robots as f64);
    let agents: Vec<&serde_json::Value> = out
        .process_stats
        .iter()
        .filter(|(n, _)| n.starts_with("robot-"))
        .map(|(_, v)| v)
        .collect();
    let mean = |k: &str| {
        agents.iter().filter_map(|v| v[k].as_f64()).sum::<f64>() / agents.len().max(1) as f64
    };
    let agents_cpu_s: f64 = agents.iter().filter_map(|v| v["cpu_s"].as_f64()).sum();
    // Over the world's run (the part that must keep up), not the starting and stopping.
    let agents_cores = agents_cpu_s / wall.max(1e-9);
    let router_cores = router_cpu_s / wall.max(1e-9);
    let world_cores = world["cpu_s"].as_f64().unwrap_or(0.0) / wall.max(1e-9);
    let keeps_up = achieved >= 0.95 * speed && command_ratio >= 0.8;
    let limit =
        (!keeps_up).then(|| limit_of(agents_cores, router_cores, world_cores, command_ratio));
    let gossip_heard = agents
        .iter()
        .filter_map(|v| v["brain"]["gossip_received"].as_f64())
        .sum::<f64>()
        / agents.len().max(1) as f64
        / sim.max(1e-9);
    Ok(KeepUp {
        binaries: "current".into(),
        robots,
        floor_copies: copies,
        gossip_heard_per_sim_s: gossip_heard,
        target_speed: speed,
        achieved_speed: achieved,
        late_ticks: world["late_ticks"].as_u64().unwrap_or(0),
        max_lag_ms: world["max_lag_ms"].as_f64().unwrap_or(0.0),
        command_ratio,
        agent_rss_mb: mean("peak_rss_mb"),
        agent_cpu_ms_per_sim_s: mean("cpu_ms_per_sim_s"),
        agents_cores,
        router_cores,
        world_cores,
        keeps_up,
        limit,
    })
}

/// Why a point did not keep up: the CPU, the agents' scheduling, or the world's own tick.
fn limit_of(agents_cores: f64, router_cores: f64, world_cores: f64, command_ratio: f64) -> String {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    if agents_cores + router_cores + world_cores >= 0.75 * cores {
        format!(
            "CPU: agents {agents_cores:.2} + router {router_cores:.2} + world {world_cores:.2} of {cores} cores"
        )
    } else if command_ratio < 0.8 {
        "the agents' commands came late with CPU to spare (scheduling)".into()
    } else {
        "the world's tick (its publish fan-out) fell behind".into()
    }
}

/// `swarm bench keepup`'s rows as a Markdown table.
pub fn keepup_table(rows: &[KeepUp]) -> String {
    let mut s = String::from(
        "| binaries | robots | floor copies | target speed | achieved | late ticks | max lag ms | commands / tick / robot | gossip heard / agent / sim s | agent RSS MB | agent CPU ms / sim s | agents' cores | router cores | world cores | keeps up |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for r in rows {
        s += &format!(
            "| {} | {} | {} | {} | {:.1} | {} | {:.0} | {:.2} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} | {} |\n",
            r.binaries,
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
    s
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// Per point run by both binary sets: medians of each, and current / baseline.
pub fn comparison_table(rows: &[KeepUp]) -> String {
    let mut points: Vec<(usize, f64)> = Vec::new();
    for r in rows {
        if !points.contains(&(r.robots, r.target_speed)) {
            points.push((r.robots, r.target_speed));
        }
    }
    let mut s = String::from(
        "| robots | target speed | runs each | agent CPU ms / sim s, baseline | current | ratio | commands / tick / robot, baseline | current | agents' cores, baseline | current | router cores, baseline | current |\n\
         |---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for (robots, speed) in points {
        let of = |who: &str, f: fn(&KeepUp) -> f64| {
            median(
                rows.iter()
                    .filter(|r| r.robots == robots && r.target_speed == speed && r.binaries == who)
                    .map(f)
                    .collect(),
            )
        };
        let runs = rows
            .iter()
            .filter(|r| r.robots == robots && r.target_speed == speed && r.binaries == "baseline")
            .count();
        if runs == 0 {
            continue;
        }
        let (cpu_b, cpu_c) = (
            of("baseline", |r| r.agent_cpu_ms_per_sim_s),
            of("current", |r| r.agent_cpu_ms_per_sim_s),
        );
        s += &format!(
            "| {robots} | {speed} | {runs} | {cpu_b:.2} | {cpu_c:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |\n",
            cpu_c / cpu_b,
            of("baseline", |r| r.command_ratio),
            of("current", |r| r.command_ratio),
            of("baseline", |r| r.agents_cores),
            of("current", |r| r.agents_cores),
            of("baseline", |r| r.router_cores),
            of("current", |r| r.router_cores),
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(binaries: &str, cpu: f64, commands: f64) -> KeepUp {
        KeepUp {
            binaries: binaries.into(),
            robots: 100,
            floor_copies: 9,
            target_speed: 10.0,
            achieved_speed: 10.0,
            late_ticks: 0,
            max_lag_ms: 0.0,
            command_ratio: commands,
            gossip_heard_per_sim_s: 1.0,
            agent_rss_mb: 15.0,
            agent_cpu_ms_per_sim_s: cpu,
            agents_cores: cpu,
            router_cores: 0.4,
            world_cores: 0.1,
            keeps_up: true,
            limit: None,
        }
    }

    #[test]
    fn the_comparison_is_of_medians() {
        let rows = [
            row("baseline", 1.5, 0.5),
            row("current", 1.0, 0.9),
            row("baseline", 9.0, 0.6),
            row("current", 1.2, 1.0),
            row("baseline", 1.4, 0.4),
            row("current", 0.1, 0.8),
        ];
        let table = comparison_table(&rows);
        let last: Vec<&str> = table
            .lines()
            .last()
            .unwrap()
            .split('|')
            .map(str::trim)
            .collect();
        assert_eq!(
            &last[1..8],
            ["100", "10", "3", "1.50", "1.00", "0.67", "0.50"],
            "{table}"
        );
        assert!(
            comparison_table(&rows[1..2]).lines().count() == 2,
            "no baseline, no row"
        );
    }
}
