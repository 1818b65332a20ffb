//! What a chaos run reports: one row per fault, and the whole run's counters.

use serde::Serialize;

#[derive(Debug, Clone, Serialize)]
pub struct FaultRow {
    pub fault: String,
    pub injected: u64,
    pub processes: usize,
    pub survived: usize,
    /// The processes not running at the end, each with how it ended (`robot-1: signal: 9`): a
    /// count alone cannot say which one to look at.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub down: Vec<String>,
    pub reconnect_ms_p50: Option<f64>,
    pub reconnect_ms_max: Option<f64>,
    /// Sightings some live agent neither holds nor has superseded after the healing wait (the
    /// history checker's `lost` violations).
    pub records_lost: u64,
    /// What the history checker found after this fault (must be empty).
    pub violations: Vec<super::history::Violation>,
    /// Wall ms from the heal until every live agent held every earlier sighting (None: not
    /// within the limit).
    pub converged_ms: Option<f64>,
    /// What the scenario measured beyond the common columns (clock-skew: stamps refused as
    /// from the future, sightings restamped and outranked).
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub counters: std::collections::BTreeMap<String, u64>,
}

/// A process's peak resident memory over the chaos run.
#[derive(Debug, Clone, Serialize)]
pub struct ProcessRss {
    pub name: String,
    pub peak_rss_mb: f64,
}

/// With `--random`: every process's memory when an epoch was checked, to show it does not grow
/// over a long schedule (a respawned agent starts its peak again).
#[derive(Debug, Clone, Serialize)]
pub struct MemorySample {
    pub epoch: usize,
    /// Wall seconds since the schedule started.
    pub wall_s: f64,
    pub processes: Vec<ProcessMemory>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ProcessMemory {
    pub name: String,
    pub rss_mb: f64,
    pub peak_rss_mb: f64,
}

/// One attack of the `attacks` scenario and what it changed in the swarm (`"none"` is the goal).
#[derive(Debug, Clone, Serialize)]
pub struct AttackRow {
    pub attack: String,
    pub tried: u64,
    pub refused: u64,
    pub effect: String,
}

/// A scenario this machine could not run, and why (e.g. no root or no iptables).
#[derive(Debug, Clone, Serialize)]
pub struct Skipped {
    pub scenario: String,
    pub why: String,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct ChaosReport {
    pub faults: Vec<FaultRow>,
    /// Scenarios of the run left out because this machine cannot run them (a full report has
    /// this empty).
    pub skipped: Vec<Skipped>,
    pub bad_inputs_tried: u64,
    pub bad_inputs_rejected: u64,
    /// Over the whole chaos run (flood included), the worst agent's inbox wait before a gossip
    /// merge: p99 and max, ms.
    pub gossip_merge_wait_ms_p99: f64,
    pub gossip_merge_wait_ms_max: f64,
    /// With a face service: frames the agents handed to their face client over the whole run
    /// (those skipped while a client backs off or is busy included)...
    pub face_queries: Option<u64>,
    /// ...and queries they gave up on (refused or timed out; each agent then backs off, 200 ms
    /// doubling to 5 s, so under face-outage this stays small).
    pub face_queries_failed: Option<u64>,
    /// Sightings stamped while the face service was down (must be 0: nothing else names people).
    pub sightings_during_face_outage: Option<u64>,
    /// With the attacks scenario: each attack against the secure swarm (or the insecure one,
    /// with `--attack-target insecure`).
    pub attacks: Vec<AttackRow>,
    /// Peak resident memory of every process of the fault swarm.
    pub processes: Vec<ProcessRss>,
    /// With `--random`: the seed and the schedule drawn from it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub schedule: Option<Vec<super::schedule::Planned>>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub memory_over_time: Vec<MemorySample>,
}

pub fn table(r: &ChaosReport) -> String {
    let mut s = String::new();
    if !r.faults.is_empty() {
        s += &faults_table(r);
    }
    for k in &r.skipped {
        s += &format!("\nskipped {}: {}\n", k.scenario, k.why);
    }
    if !r.attacks.is_empty() {
        s += "\n| attack | tried | refused | effect |\n|---|---:|---:|---|\n";
        for a in &r.attacks {
            s += &format!(
                "| {} | {} | {} | {} |\n",
                a.attack, a.tried, a.refused, a.effect
            );
        }
    }
    s
}

fn faults_table(r: &ChaosReport) -> String {
    let ms = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:.0}"));
    let mut s = String::from("| fault | injected | processes | survived | reconnect ms p50 | reconnect ms max | records lost | violations | converged ms |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for f in &r.faults {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            f.fault,
            f.injected,
            f.processes,
            f.survived,
            ms(f.reconnect_ms_p50),
            ms(f.reconnect_ms_max),
            f.records_lost,
            f.violations.len(),
            ms(f.converged_ms)
        );
    }
    for f in &r.faults {
        for v in f.violations.iter().take(10) {
            s += &format!(
                "violation after {}: {} {} (sighted by robot {} in location {} at {} ms), robots {:?}\n",
                f.fault, v.kind, v.person, v.seen_by, v.location, v.seen_at_ms, v.robots
            );
        }
    }
    if let (Some(seed), Some(plan)) = (r.seed, &r.schedule) {
        s += &format!(
            "random schedule: seed {seed}, {} faults in {} epochs (the same --seed, --minutes and --robots draw it again)\n",
            plan.len(),
            r.faults.len()
        );
    }
    if !r.processes.is_empty() {
        let worst = r
            .processes
            .iter()
            .max_by(|a, b| a.peak_rss_mb.total_cmp(&b.peak_rss_mb))
            .expect("not empty");
        s += &format!(
            "peak RSS: {} processes, largest {} {:.0} MB\n",
            r.processes.len(),
            worst.name,
            worst.peak_rss_mb
        );
    }
    s += &memory_growth(&r.memory_over_time);
    s += &format!(
        "\nbad inputs: {} tried, {} rejected\n",
        r.bad_inputs_tried, r.bad_inputs_rejected
    );
    if let (Some(failed), Some(during)) = (r.face_queries_failed, r.sightings_during_face_outage) {
        s += &format!(
            "face outage: {failed} identification queries given up on (backoff), {during} sightings while the service was down\n"
        );
    }
    s += &format!(
        "gossip merge wait in the agents' inbox (worst agent, whole run): p99 {:.2} ms, max {:.2} ms\n",
        r.gossip_merge_wait_ms_p99, r.gossip_merge_wait_ms_max
    );
    s
}

/// The resident memory of all processes together at the first and last checked epoch, and the
/// process that grew most between them.
fn memory_growth(samples: &[MemorySample]) -> String {
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return String::new();
    };
    let total = |s: &MemorySample| s.processes.iter().map(|p| p.rss_mb).sum::<f64>();
    let grew = last
        .processes
        .iter()
        .filter_map(|p| {
            let before = first.processes.iter().find(|q| q.name == p.name)?;
            Some((p.rss_mb - before.rss_mb, &p.name, before.rss_mb, p.rss_mb))
        })
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let mut s = format!(
        "resident memory, all processes: {:.0} MB after epoch {} ({:.0} s), {:.0} MB after epoch {} ({:.0} s)",
        total(first),
        first.epoch,
        first.wall_s,
        total(last),
        last.epoch,
        last.wall_s
    );
    if let Some((_, name, a, b)) = grew {
        s += &format!("; most grown {name} {a:.0} -> {b:.0} MB");
    }
    s + "\n"
}

pub(super) fn p50_max(v: &[f64]) -> (Option<f64>, Option<f64>) {
    if v.is_empty() {
        return (None, None);
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    (Some(s[s.len() / 2]), s.last().copied())
}
