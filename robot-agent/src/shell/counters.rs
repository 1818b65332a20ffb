//! What the agent counts across its tasks: the shared counters in one struct, read once at the
//! end ([`Counters::snapshot`]), and the inbox waits.

use super::AgentStats;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;
use swarm_zenoh::InputStats;

/// Counters the Zenoh callbacks and the agent's tasks add to while it runs.
#[derive(Default)]
pub(super) struct Counters {
    /// Gossip received, and refused undecodable.
    pub gossip_in: Arc<InputStats>,
    /// Sensor readings and camera frames received and refused (the native body).
    pub body_in: Arc<InputStats>,
    /// Bytes of commands sent (the native body).
    pub body_sent: Arc<AtomicU64>,
    /// Gossip shed at the inbox (full, or over its byte budget).
    pub inbox_shed: Arc<AtomicU64>,
    /// Readings or frames whose payload names another robot than the key.
    pub misaddressed: Arc<AtomicU64>,
    pub gossip_unlogged: Arc<AtomicU64>,
    pub save_failures: Arc<AtomicU64>,
    pub face_failures: Arc<AtomicU64>,
}

impl Counters {
    /// The counters' values into `stats`; the body's bytes from the ROS 2 body's own counts
    /// when it drove one (`stats.ros2`).
    pub fn snapshot(&self, stats: &mut AgentStats) {
        let get = |a: &AtomicU64| a.load(Ordering::Relaxed);
        stats.messages_received = self.gossip_in.received() + self.body_in.received();
        stats.messages_rejected = self.gossip_in.rejected() + self.body_in.rejected();
        stats.inbox_shed = get(&self.inbox_shed);
        stats.misaddressed = get(&self.misaddressed);
        stats.gossip_unlogged = get(&self.gossip_unlogged);
        stats.state_save_failures = get(&self.save_failures);
        stats.identify_failures = get(&self.face_failures);
        (stats.body_bytes_received, stats.body_bytes_sent) = match &stats.ros2 {
            Some(r) => (r.bytes_received, r.bytes_sent),
            None => (self.body_in.bytes(), get(&self.body_sent)),
        };
    }
}

/// The last few thousand inbox waits, for a percentile at the end.
#[derive(Default)]
pub(super) struct Waits {
    samples: Vec<u64>,
    next: usize,
    max: u64,
}

impl Waits {
    const KEEP: usize = 20_000;

    pub fn record(&mut self, d: Duration) {
        let us = d.as_micros().min(u128::from(u64::MAX)) as u64;
        self.max = self.max.max(us);
        if self.samples.len() < Self::KEEP {
            self.samples.push(us);
        } else {
            self.samples[self.next] = us;
            self.next = (self.next + 1) % Self::KEEP;
        }
    }

    pub fn p99_max(&self) -> (u64, u64) {
        let mut s = self.samples.clone();
        s.sort_unstable();
        let p99 = s
            .get(s.len().saturating_sub(1) * 99 / 100)
            .copied()
            .unwrap_or(0);
        (p99, self.max)
    }
}
