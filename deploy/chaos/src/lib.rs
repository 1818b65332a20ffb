//! `swarm chaos`, a development crate (the CLI's default `chaos` feature): the real processes
//! (a separate router, the world, N agents, started through `swarm-supervise`'s recipe) with faults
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

mod attack_connect;
mod attack_flood;
mod attack_identity;
mod attack_records;
mod attack_ros2;
mod attack_swarm;
mod attack_viewer;
mod attacks;
pub use attacks::{check_names as check_attack_names, ATTACKS};
mod blackhole;
mod clock;
mod crash;
mod disk;
mod flood;
pub mod garbage;
pub mod gossip_audit;
mod harness;
pub mod history;
mod hosts;
mod hosts_certs;
mod input;
mod lan;
mod launcher;
mod link;
pub mod netns;
pub mod proxy;
mod random;
mod replay;
pub mod report;
pub mod scenario;
pub mod schedule;
mod stall;
#[cfg(test)]
mod test_lines;
mod tmpfs;

pub use report::{table, AttackRow, ChaosReport, FaultRow};
pub use scenario::Scenario;

use harness::Harness;
use std::path::PathBuf;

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
    /// The attacks scenario's attacks to run (`--attack`; all when empty).
    pub attacks: Vec<String>,
    /// Checks switched off on purpose, each to show that a scenario's zero can fail.
    pub sabotage: Vec<Sabotage>,
    /// `--random --minutes M`: a schedule drawn from `seed` instead of the scenarios.
    pub random_minutes: Option<f64>,
    /// `--kinds all`: the random schedule also draws the faults that need root (where the
    /// machine has it; else they are listed as skipped).
    pub random_all_kinds: bool,
}

/// A check or mechanism switched off on purpose: with it, the scenario named beside it must fail
/// (its test asserts so), which is what makes that scenario's zero worth something.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sabotage {
    /// Robot 1's agent ignores all gossip (agent-crash; in host-partition, the cut host's
    /// robots): the history checker must report lost sightings.
    NoMerge,
    /// Robot 1's agent gossips its own sightings alone, relaying nothing it heard: with every
    /// robot in range each still holds everything (no `lost`), but the audit of what was said
    /// must report robot 1 never telling the others' sightings (`untold`).
    NoRelay,
    /// secure-host-partition's host 2 gets its certificates from another CA: the mesh must
    /// refuse it, so its robots are never heard.
    ForeignCa,
    /// Agents stamp by their own clock alone: clock-skew must report outranked sightings.
    PhysicalClock,
    /// One first-come queue at the face service: face-flood must starve the robots.
    FifoFace,
    /// Agents check every gossiped signature, on Zenoh's own thread pools (so the socket is
    /// read on while the brain checks): the forgery flood must slow the victims.
    VerifyAll,
    /// An agent's records writer gives up after its first failed save: disk-full must find
    /// the file never saved once the disk has room again.
    NoSaveRetry,
    /// Every process's transport takes messages of any size: payload-64mib must see a
    /// process grow by the payload.
    UnboundedTransport,
    /// The world obeys a command whatever robot its key names: misaddressed-command must be
    /// obeyed.
    NoKeyCheck,
    /// The agents track any name (no roster): muting's made-up names must be held.
    NoRoster,
    /// The agents take records stamped any time ahead: frozen-person's record must be held.
    NoFutureCheck,
    /// The overload scenario's phantom gossip goes out in robot 0's name: the history checker
    /// must find messages robot 0 never said (`forged`).
    Impersonate,
    /// The stolen robot's folder holds the CA's key, as the one-folder layout's did:
    /// minted-certificate's observer must be let in and pause the world.
    StolenCaKey,
    /// The attacks' router counts no sessions per certificate: session-flood must lock robot 0
    /// out.
    NoSessionCap,
    /// The attacks' viewer checks no token, `Host` or `Origin` (as the first viewer did):
    /// viewer-without-token and viewer-rebinding must then read the state and pause the world.
    OpenViewer,
    /// Every agent holds on to 32 KiB more with every sensor reading: a soak's memory must be
    /// seen growing.
    Leak,
}

impl ChaosSpec {
    pub fn sabotaged(&self, s: Sabotage) -> bool {
        self.sabotage.contains(&s)
    }
}

pub async fn run(spec: ChaosSpec) -> anyhow::Result<ChaosReport> {
    let only = spec
        .only
        .iter()
        .map(|s| Scenario::parse(s))
        .collect::<anyhow::Result<Vec<_>>>()?;
    if let Some(minutes) = spec.random_minutes {
        anyhow::ensure!(
            spec.only.is_empty(),
            "--random draws its own faults: drop --only"
        );
        anyhow::ensure!(
            minutes.is_finite() && minutes > 0.0,
            "--minutes must be positive, got {minutes}"
        );
        let mut kinds = Scenario::RANDOM.to_vec();
        let mut skipped = Vec::new();
        if spec.random_all_kinds {
            let mut root = Scenario::RANDOM_ROOT.to_vec();
            skipped = runnable(&mut root, netns::unavailable(), false)?;
            kinds.extend(root);
            // The face service's faults need its models: where they cannot be had (no
            // registry), those faults are skipped, with why.
            match swarm_supervise::provisioning::ensure_default_pool() {
                Ok(_) => kinds.extend(Scenario::RANDOM_FACES),
                Err(e) => skipped.extend(Scenario::RANDOM_FACES.iter().map(|s| {
                    tracing::warn!("skipping {s}: {e:#}");
                    report::Skipped {
                        scenario: s.name().to_string(),
                        why: format!("no face service: {e:#}"),
                    }
                })),
            }
        }
        let mut report = random_schedule(&spec, minutes, &kinds).await?;
        report.skipped = skipped;
        return Ok(report);
    }
    let mut wanted: Vec<Scenario> = Scenario::ALL
        .into_iter()
        .filter(|s| only.is_empty() || only.contains(s))
        .collect();
    // What this machine cannot run is said, with why, never silently left out.
    let skipped = runnable(&mut wanted, netns::unavailable(), !spec.only.is_empty())?;
    let mut report = if wanted.iter().any(|s| !s.own_swarm()) {
        faults(&spec, &wanted).await?
    } else {
        ChaosReport::default()
    };
    report.skipped = skipped;
    if wanted.contains(&Scenario::HostPartition) {
        report.faults.push(hosts::run(&spec, false).await?);
    }
    if wanted.contains(&Scenario::SecureHostPartition) {
        report.faults.push(hosts::run(&spec, true).await?);
    }
    if wanted.contains(&Scenario::Attacks) {
        report.attacks = attacks::run(
            spec.robots,
            spec.speed,
            spec.seed,
            !spec.attack_insecure,
            &spec.sabotage,
            &spec.attacks,
            swarm_supervise::child::bin_dir(spec.bin_dir.as_deref())?,
        )
        .await?;
    }
    Ok(report)
}

/// Keep in `wanted` what this machine can run: the scenarios that need root (network
/// namespaces, iptables, mounts) go when `no_root` says why not, each skipped with a warning and
/// listed for the report in a full run, an error when asked for `by_name`.
fn runnable(
    wanted: &mut Vec<Scenario>,
    no_root: Option<String>,
    by_name: bool,
) -> anyhow::Result<Vec<report::Skipped>> {
    let Some(why) = no_root else {
        return Ok(Vec::new());
    };
    let mut skipped = Vec::new();
    for s in wanted.iter().filter(|s| s.needs_root()) {
        anyhow::ensure!(!by_name, "{s}: {why}");
        tracing::warn!("skipping {s}: {why}");
        skipped.push(report::Skipped {
            scenario: s.name().to_string(),
            why: why.clone(),
        });
    }
    wanted.retain(|s| !s.needs_root());
    Ok(skipped)
}

/// A schedule drawn from the seed, run on one harness, checked after every epoch.
async fn random_schedule(
    spec: &ChaosSpec,
    minutes: f64,
    kinds: &[Scenario],
) -> anyhow::Result<ChaosReport> {
    let plan = schedule::draw(spec.seed, minutes, spec.robots, kinds);
    let images = kinds.iter().any(|s| s.needs_faces());
    let mut h = Harness::start(spec.clone(), images).await?;
    let outcome = h.random(&plan).await;
    let stopped = h.stop().await;
    let (faults, memory_over_time) = outcome?;
    Ok(ChaosReport {
        faults,
        memory_over_time,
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
async fn faults(spec: &ChaosSpec, wanted: &[Scenario]) -> anyhow::Result<ChaosReport> {
    let images = wanted.iter().any(|s| s.needs_faces());
    if images {
        swarm_supervise::provisioning::ensure_default_pool()?;
    }
    let mut h = Harness::start(spec.clone(), images).await?;
    let mut during_outage = None;
    let mut face_refused = 0;
    let mut faults = Vec::new();
    let mut tried = 0;
    let outcome: anyhow::Result<()> = async {
        for &s in wanted.iter().filter(|s| !s.own_swarm()) {
            let row = match s {
                Scenario::AgentCrash => h.agent_crash().await?,
                Scenario::WorldCrash => h.world_crash().await?,
                Scenario::RouterCrash => h.router_crash().await?,
                Scenario::RadioRouterCrash => h.radio_router_crash().await?,
                Scenario::RouterCrashUnderLoad => h.router_crash_under_load().await?,
                Scenario::StateCorrupt => h.state_corrupt().await?,
                Scenario::DiskFull => h.disk_full().await?,
                Scenario::PowerLoss => h.power_loss().await?,
                Scenario::ClockSkew => h.clock_skew().await?,
                Scenario::ReorderDuplicate => h.reorder_duplicate().await?,
                Scenario::SlowConsumer => h.slow_consumer().await?,
                Scenario::LinkCut => h.link_cut().await?,
                Scenario::RandomLoss => h.random_loss().await?,
                Scenario::Blackhole => h.blackhole().await?,
                Scenario::SlowLink => h.slow_link().await?,
                Scenario::Partition => h.partition().await?,
                Scenario::BadInput => {
                    let (row, t, refused) = h.bad_input().await?;
                    (tried, face_refused) = (t, refused);
                    row
                }
                Scenario::Overload => h.overload().await?,
                Scenario::Payload64Mib => h.payload_64mib().await?,
                Scenario::FaceFlood => h.face_flood().await?,
                Scenario::FaceOutage => {
                    let (row, during) = h.face_outage().await?;
                    during_outage = Some(during);
                    row
                }
                Scenario::HostPartition | Scenario::SecureHostPartition | Scenario::Attacks => {
                    unreachable!("own swarm")
                }
            };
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
        ..ChaosReport::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_cannot_run_here_is_listed_with_why() {
        let mut all = Scenario::ALL.to_vec();
        assert!(runnable(&mut all, None, false).unwrap().is_empty());
        assert_eq!(all.len(), Scenario::ALL.len());
        let why = Some("needs root".to_string());
        let skipped = runnable(&mut all, why.clone(), false).unwrap();
        let names: Vec<&str> = skipped.iter().map(|k| k.scenario.as_str()).collect();
        assert!(
            names.contains(&"blackhole") && names.contains(&"disk-full"),
            "{names:?}"
        );
        assert!(skipped.iter().all(|k| k.why == "needs root"));
        assert!(all.iter().all(|s| !s.needs_root()) && !all.is_empty());
        let mut asked = vec![Scenario::Blackhole];
        assert!(runnable(&mut asked, why, true).is_err());
    }
}
