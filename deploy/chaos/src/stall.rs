//! Process faults beyond crashes: a radio router killed and restarted (idle, and under the 10x
//! gossip flood), and a slow consumer (an agent frozen with SIGSTOP for 30 s, far past Zenoh's
//! 10 s lease, then SIGCONT).

use super::harness::{group, Harness};
use super::report::FaultRow;
use super::Scenario;
use protocol::{encode, Cell, RobotId};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How long the slow consumer stays frozen.
const STALL: Duration = Duration::from_secs(30);

impl Harness {
    /// `kill -9` radio router A (the even robots' radio), restart it on the same port.
    pub(super) async fn radio_router_crash(&mut self) -> anyhow::Result<FaultRow> {
        let t = self.restart_radio_router_a().await?;
        let reconnect = self.even_robots_heard(t).await;
        self.finish(
            Scenario::RadioRouterCrash.name(),
            1,
            self.processes(),
            reconnect,
        )
        .await
    }

    /// The same while phantom robots flood both radio routers at 10x the swarm's gossip rate
    /// (before, during and after the crash). Injected: flood messages.
    pub(super) async fn router_crash_under_load(&mut self) -> anyhow::Result<FaultRow> {
        let stop = Arc::new(AtomicBool::new(false));
        let sent = Arc::new(AtomicU64::new(0));
        self.history
            .note_injected(&super::input::phantom_gossip(0, 0, 0).records);
        let (sessions, keys) = (self.radio_observers.clone(), self.keys.clone());
        let (s, n) = (stop.clone(), sent.clone());
        let flood = tokio::spawn(async move {
            let mut k = 0u64;
            while !s.load(Ordering::Relaxed) {
                for cx in -1..=4 {
                    for cy in -3..=3 {
                        let g = encode(&super::input::phantom_gossip(k % 100, cx, cy));
                        for o in &sessions {
                            // A dead router refuses nothing: puts to it just go nowhere.
                            let _ = o.put(keys.gossip(Cell { cx, cy }), g.clone()).await;
                            n.fetch_add(1, Ordering::Relaxed);
                        }
                    }
                }
                k += 1;
                tokio::time::sleep(Duration::from_millis(2)).await;
            }
        });
        tokio::time::sleep(Duration::from_secs(1)).await;
        let t = self.restart_radio_router_a().await?;
        let reconnect = self.even_robots_heard(t).await;
        tokio::time::sleep(Duration::from_secs(1)).await;
        stop.store(true, Ordering::Relaxed);
        let _ = flood.await;
        let sent = sent.load(Ordering::Relaxed);
        tracing::info!(sent, "flood over");
        self.finish(
            Scenario::RouterCrashUnderLoad.name(),
            sent,
            self.processes(),
            reconnect,
        )
        .await
    }

    async fn restart_radio_router_a(&mut self) -> anyhow::Result<Instant> {
        Self::kill9(&mut self.radio.routers[0]).await;
        tokio::time::sleep(Duration::from_secs(1)).await;
        let t = Instant::now();
        self.spawn_radio_router_a()?;
        Ok(t)
    }

    /// Radio router A (the even robots' radio) again, on its port.
    pub(super) fn spawn_radio_router_a(&mut self) -> anyhow::Result<()> {
        self.radio.routers[0] = self
            .launcher
            .recipe
            .router("radio-a", 8, &self.radio.endpoints[0], &[])
            .spawn()?;
        Ok(())
    }

    /// How long until both radio routers hear every even robot (router A's) again.
    async fn even_robots_heard(&self, t: Instant) -> Vec<f64> {
        let mut reconnect = Vec::new();
        // Back when router A hears every even robot again, and router B hears them too.
        for id in (0..self.agents.len()).filter(|i| group(*i) == 0) {
            for g in [0, 1] {
                if let Some(ms) = self.gossip_after(g, id, t).await {
                    reconnect.push(ms);
                }
            }
        }
        reconnect
    }

    /// Freeze robot 1's agent (SIGSTOP) for 30 s: its sessions' leases expire, the routers queue
    /// and then drop what it cannot take. The others must go on (their poses keep coming), and
    /// once thawed (SIGCONT) it must catch up with every sighting.
    pub(super) async fn slow_consumer(&mut self) -> anyhow::Result<FaultRow> {
        let victim = 1 % self.agents.len();
        let pid = self.agents[victim]
            .pid()
            .ok_or_else(|| anyhow::anyhow!("robot {victim} has no pid"))?;
        let others: Vec<RobotId> = (0..self.agents.len())
            .filter(|i| *i != victim)
            .map(|i| RobotId(i as u32))
            .collect();
        let poses = |h: &Harness| -> u64 {
            let seen = h.seen.lock().expect("seen");
            others
                .iter()
                .map(|r| seen.poses.get(r).copied().unwrap_or(0))
                .sum()
        };
        let before = poses(self);
        signal(pid, libc::SIGSTOP);
        tokio::time::sleep(STALL).await;
        let during = poses(self) - before;
        let t = Instant::now();
        signal(pid, libc::SIGCONT);
        anyhow::ensure!(
            during > 0,
            "the other robots fell silent while robot {victim} was frozen"
        );
        let reconnect: Vec<f64> = self
            .heard_after(&format!("robot-{victim}"), t)
            .await
            .into_iter()
            .collect();
        tracing::info!(victim, poses_of_others = during, "slow consumer thawed");
        self.finish(
            Scenario::SlowConsumer.name(),
            1,
            self.processes(),
            reconnect,
        )
        .await
    }
}

pub(super) fn signal(pid: u32, sig: i32) {
    // SAFETY: signalling our own child.
    unsafe {
        libc::kill(pid as i32, sig);
    }
}
