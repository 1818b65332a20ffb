//! Clock skew: agents whose clocks run 0.5 s and 5 s ahead and behind the world's (the
//! `--clock-offset-ms` of a robot that stamps by its own clock). What it shows: the future
//! tolerance (2 s) refuses the +5 s robot's records until the others' clocks catch up, so no
//! stamp pulls anyone more than 2 s ahead; and the hybrid clock keeps a robot's own sightings
//! from losing to stale records it already held (`own_sightings_outranked` must be 0; with
//! `--sabotage physical-clock` it is not).

use super::harness::Harness;
use super::report::FaultRow;
use super::Scenario;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// The offsets, ms, given to robots 0, 1, 2, 3 (a swarm of more keeps the rest on time).
const SKEWS_MS: [i64; 4] = [500, -500, 5000, -5000];
/// How long the skewed swarm runs, wall (x speed in simulated time).
const SKEWED_FOR: Duration = Duration::from_secs(6);
/// The agents' counters this scenario sums.
const COUNTERS: [&str; 3] = [
    "records_rejected_future",
    "sightings_restamped",
    "own_sightings_outranked",
];

impl Harness {
    pub(super) async fn clock_skew(&mut self) -> anyhow::Result<FaultRow> {
        let skewed: Vec<(usize, i64)> = SKEWS_MS
            .iter()
            .copied()
            .enumerate()
            .take(self.agents.len())
            .collect();
        for &(id, offset) in &skewed {
            let _ = self.agents[id].stop(Duration::from_secs(5)).await;
            self.launcher
                .extra_of
                .insert(id, super::harness::AgentFault::ClockOffset(offset));
            self.agents[id] = self.launcher.agent(id)?;
        }
        tokio::time::sleep(SKEWED_FOR).await;
        let mut counters: BTreeMap<String, u64> = BTreeMap::new();
        for &(id, offset) in &skewed {
            let _ = self.agents[id].stop(Duration::from_secs(5)).await;
            let stats = self.agents[id].stats_json().ok_or_else(|| {
                anyhow::anyhow!("robot {id} (clock {offset:+} ms) left no counters")
            })?;
            for c in COUNTERS {
                let v = stats["brain"][c].as_u64().unwrap_or(0);
                *counters.entry(c.into()).or_default() += v;
                *counters.entry(format!("{c}_at_{offset:+}ms")).or_default() += v;
            }
            self.launcher.extra_of.remove(&id);
        }
        let t = Instant::now();
        let mut reconnect = Vec::new();
        for &(id, _) in &skewed {
            self.agents[id] = self.launcher.agent(id)?;
        }
        for &(id, _) in &skewed {
            reconnect.extend(self.heard_after(&format!("robot-{id}"), t).await);
        }
        let mut row = self
            .finish(
                Scenario::ClockSkew.name(),
                skewed.len() as u64,
                self.processes(),
                reconnect,
            )
            .await?;
        tracing::info!(?counters, "clock skew");
        row.counters = counters;
        Ok(row)
    }
}
