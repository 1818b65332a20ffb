//! Process faults beyond crashes: a radio router killed and restarted, and a slow consumer (an
//! agent frozen with SIGSTOP for 30 s, far past Zenoh's 10 s lease, then SIGCONT).

use super::harness::{group, Harness};
use super::report::FaultRow;
use protocol::RobotId;
use std::time::{Duration, Instant};

/// How long the slow consumer stays frozen.
const STALL: Duration = Duration::from_secs(30);

impl Harness {
    /// `kill -9` radio router A (the even robots' radio), restart it on the same port.
    pub(super) async fn radio_router_crash(&mut self) -> anyhow::Result<FaultRow> {
        Self::kill9(&mut self.radio.routers[0]).await;
        tokio::time::sleep(Duration::from_secs(1)).await;
        let t = Instant::now();
        self.radio.routers[0] = self
            .launcher
            .recipe
            .router("radio-a", 8, &self.radio.endpoints[0], &[])
            .spawn()?;
        let mut reconnect = Vec::new();
        // Back when router A hears every even robot again, and router B hears them too.
        for id in (0..self.agents.len()).filter(|i| group(*i) == 0) {
            for g in [0, 1] {
                if let Some(ms) = self.gossip_after(g, id, t).await {
                    reconnect.push(ms);
                }
            }
        }
        self.finish("radio-router-crash", 1, self.processes(), reconnect)
            .await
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
        self.finish("slow-consumer", 1, self.processes(), reconnect)
            .await
    }
}

fn signal(pid: u32, sig: i32) {
    // SAFETY: signalling our own child.
    unsafe {
        libc::kill(pid as i32, sig);
    }
}
