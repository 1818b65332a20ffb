//! `swarm chaos`: the real processes (a separate router, the world, N agents) with faults
//! injected one scenario after another, and what came of it: processes that survived, how long
//! reconnecting took, what the history checker found (must be nothing), bad inputs tried and
//! rejected, every process's peak memory.
//!
//! After each scenario and a healing pause the history checker ([`history`]) reads every agent's
//! history (`--history-dir`): every sighting made up to the heal must be held by every live agent
//! (or superseded there), within [`harness::CONVERGE_PERIODS`] gossip periods, and no agent may hold a record its
//! robot never sighted; `records_lost` counts the first kind. Agents run with `--state-dir`, so
//! a robot killed before gossiping its newest sighting still has it when it comes back.
//!
//! The `attacks` scenario runs on a swarm of its own, secure (mutual TLS, access control, signed
//! sightings), and reports each attack's effect on it ([`attacks`], [`attack_swarm`]).
//!
//! `host-partition` runs a swarm of its own over three hosts (network namespaces, [`hosts`]);
//! `--random` draws a schedule of overlapping faults from the seed ([`schedule`], run by
//! [`random`]) and checks after each epoch.
//!
//! The pieces: [`harness`] (the swarm and its observer), the faults ([`crash`], [`link`],
//! [`input`], [`stall`], [`replay`], [`blackhole`], [`disk`], [`clock`], [`flood`], with
//! [`garbage`], [`netns`], [`lan`], [`tmpfs`] and [`proxy`] as their tools) and [`report`].

mod attack_swarm;
mod attacks;
mod blackhole;
mod clock;
mod crash;
mod disk;
mod flood;
pub mod garbage;
mod harness;
pub mod history;
mod hosts;
mod input;
mod lan;
mod link;
pub mod netns;
pub mod proxy;
mod random;
mod replay;
pub mod report;
pub mod schedule;
mod stall;
mod tmpfs;

pub use report::{table, AttackRow, ChaosReport, FaultRow};

use harness::Harness;
use std::path::PathBuf;

pub const SCENARIOS: [&str; 23] = [
    "agent-crash",
    "world-crash",
    "router-crash",
    "radio-router-crash",
    "router-crash-under-load",
    "slow-consumer",
    "reorder-duplicate",
    "state-corrupt",
    "disk-full",
    "power-loss",
    "clock-skew",
    "link-cut",
    "random-loss",
    "blackhole",
    "slow-link",
    "partition",
    "bad-input",
    "overload",
    "face-outage",
    "face-flood",
    "payload-64mib",
    "host-partition",
    "attacks",
];

/// Simulated seconds the face service stays down in the face-outage scenario.
const FACE_OUTAGE_SIM_S: f64 = 30.0;

#[derive(Debug, Clone)]
pub struct ChaosSpec {
    pub robots: usize,
    pub speed: f64,
    pub seed: u64,
    pub only: Vec<String>,
    pub bin_dir: Option<PathBuf>,
    /// The attacks scenario's target: the secure swarm (false), or a plain one as the baseline.
    pub attack_insecure: bool,
    /// Robot 1's agent ignores all gossip: the history checker must report it (its own test).
    pub sabotage_no_merge: bool,
    /// Agents stamp sightings by their own clock alone: clock-skew must report the damage.
    pub sabotage_physical_clock: bool,
    /// The face service serves all robots from one first-come queue: face-flood must show it.
    pub sabotage_fifo_face: bool,
    /// `--random --minutes M`: a schedule drawn from `seed` instead of the scenarios.
    pub random_minutes: Option<f64>,
}

pub async fn run(spec: ChaosSpec) -> anyhow::Result<ChaosReport> {
    for s in &spec.only {
        anyhow::ensure!(
            SCENARIOS.contains(&s.as_str()),
            "unknown scenario {s:?}; known: {}",
            SCENARIOS.join(", ")
        );
    }
    if let Some(minutes) = spec.random_minutes {
        anyhow::ensure!(
            spec.only.is_empty(),
            "--random draws its own faults: drop --only"
        );
        anyhow::ensure!(
            minutes.is_finite() && minutes > 0.0,
            "--minutes must be positive, got {minutes}"
        );
        return random_schedule(&spec, minutes).await;
    }
    let wanted = |s: &str| spec.only.is_empty() || spec.only.iter().any(|o| o == s);
    let on_harness = SCENARIOS
        .iter()
        .any(|s| !["attacks", "host-partition"].contains(s) && wanted(s));
    let mut report = if on_harness {
        faults(&spec).await?
    } else {
        ChaosReport::default()
    };
    if wanted("host-partition") && root_available("host-partition", &spec)? {
        report.faults.push(hosts::run(&spec).await?);
    }
    if wanted("attacks") {
        report.attacks = attacks::run(
            spec.robots,
            spec.speed,
            spec.seed,
            !spec.attack_insecure,
            crate::procs::child::bin_dir(spec.bin_dir.as_deref())?,
        )
        .await?;
    }
    Ok(report)
}

/// Whether a scenario that needs root (network namespaces, iptables, mounts) can run: when it
/// cannot, skipped with a warning in a full run, an error when asked for by name.
fn root_available(scenario: &str, spec: &ChaosSpec) -> anyhow::Result<bool> {
    match netns::unavailable() {
        None => Ok(true),
        Some(why) if spec.only.is_empty() => {
            tracing::warn!("skipping {scenario}: {why}");
            Ok(false)
        }
        Some(why) => anyhow::bail!("{scenario}: {why}"),
    }
}

/// A schedule drawn from the seed, run on one harness, checked after every epoch.
async fn random_schedule(spec: &ChaosSpec, minutes: f64) -> anyhow::Result<ChaosReport> {
    let plan = schedule::draw(spec.seed, minutes, spec.robots);
    let mut h = Harness::start(spec.clone(), false).await?;
    let outcome = h.random(&plan).await;
    let stopped = h.stop().await;
    Ok(ChaosReport {
        faults: outcome?,
        bad_inputs_rejected: stopped.rejected,
        gossip_merge_wait_ms_p99: stopped.wait_ms_p99,
        gossip_merge_wait_ms_max: stopped.wait_ms_max,
        processes: stopped.processes,
        seed: Some(spec.seed),
        schedule: Some(plan),
        ..ChaosReport::default()
    })
}

/// The fault scenarios, one after another on one harness.
async fn faults(spec: &ChaosSpec) -> anyhow::Result<ChaosReport> {
    let wanted = |s: &str| spec.only.is_empty() || spec.only.iter().any(|o| o == s);
    let images = wanted("face-outage") || wanted("face-flood");
    if images {
        crate::provisioning::ensure_default_pool()?;
    }
    let mut h = Harness::start(spec.clone(), images).await?;
    let mut during_outage = None;
    let mut face_refused = 0;
    let mut faults = Vec::new();
    let mut tried = 0;
    let outcome: anyhow::Result<()> = async {
        if wanted("agent-crash") {
            faults.push(h.agent_crash().await?);
        }
        if wanted("world-crash") {
            faults.push(h.world_crash().await?);
        }
        if wanted("router-crash") {
            faults.push(h.router_crash().await?);
        }
        if wanted("radio-router-crash") {
            faults.push(h.radio_router_crash().await?);
        }
        if wanted("router-crash-under-load") {
            faults.push(h.router_crash_under_load().await?);
        }
        if wanted("state-corrupt") {
            faults.push(h.state_corrupt().await?);
        }
        if wanted("disk-full") && root_available("disk-full", spec)? {
            faults.push(h.disk_full().await?);
        }
        if wanted("power-loss") {
            faults.push(h.power_loss().await?);
        }
        if wanted("clock-skew") {
            faults.push(h.clock_skew().await?);
        }
        if wanted("reorder-duplicate") {
            faults.push(h.reorder_duplicate().await?);
        }
        if wanted("slow-consumer") {
            faults.push(h.slow_consumer().await?);
        }
        if wanted("link-cut") {
            faults.push(h.link_cut().await?);
        }
        if wanted("random-loss") && root_available("random-loss", spec)? {
            faults.push(h.random_loss().await?);
        }
        if wanted("blackhole") && root_available("blackhole", spec)? {
            faults.push(h.blackhole().await?);
        }
        if wanted("slow-link") {
            faults.push(h.slow_link().await?);
        }
        if wanted("partition") {
            faults.push(h.partition().await?);
        }
        if wanted("bad-input") {
            let (row, t, refused) = h.bad_input().await?;
            tried = t;
            face_refused = refused;
            faults.push(row);
        }
        if wanted("overload") {
            faults.push(h.overload().await?);
        }
        if wanted("payload-64mib") {
            faults.push(h.payload_64mib().await?);
        }
        if wanted("face-flood") {
            faults.push(h.face_flood().await?);
        }
        if wanted("face-outage") {
            let (row, during) = h.face_outage().await?;
            during_outage = Some(during);
            faults.push(row);
        }
        Ok(())
    }
    .await;
    let stopped = h.stop().await;
    outcome?;
    Ok(ChaosReport {
        faults,
        bad_inputs_tried: tried,
        bad_inputs_rejected: stopped.rejected + face_refused,
        gossip_merge_wait_ms_p99: stopped.wait_ms_p99,
        gossip_merge_wait_ms_max: stopped.wait_ms_max,
        face_queries: images.then_some(stopped.face_queries),
        face_queries_failed: images.then_some(stopped.face_failed),
        sightings_during_face_outage: during_outage,
        attacks: Vec::new(),
        processes: stopped.processes,
        seed: None,
        schedule: None,
    })
}
