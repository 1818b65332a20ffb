//! A blackhole: one agent on a host of its own (a network namespace) whose every packet, in and
//! out, is dropped by iptables for 60 s, six times Zenoh's 10 s lease. Unlike a cut link, no end
//! sees a reset: TCP retransmits into the void until the leases expire on both sides. Then the
//! rules go, the agent must find the swarm again by itself, and the history checker must find
//! every sighting made on either side of the hole in every live agent.

use super::harness::{group, Harness};
use super::report::FaultRow;
use super::Scenario;
use protocol::RobotId;
use std::time::{Duration, Instant};

/// How long the hole lasts.
pub(super) const BLACKHOLE: Duration = Duration::from_secs(60);

impl Harness {
    pub(super) async fn blackhole(&mut self) -> anyhow::Result<FaultRow> {
        let victim = 1.min(self.agents.len() - 1);
        let away = self
            .move_to_own_host(victim, std::process::id() + 1, true)
            .await?;
        let host = &away.host;
        host.set_loss(1.0)?;
        let hole = Instant::now();
        tokio::time::sleep(BLACKHOLE).await;
        let dropped = host.dropped();
        let heard_inside = self.seen.lock().expect("seen").gossip.iter().any(|g| {
            g.get(&RobotId(victim as u32))
                .is_some_and(|at| *at > hole + Duration::from_secs(1))
        });
        anyhow::ensure!(
            !heard_inside,
            "robot {victim}'s gossip got out of the blackhole: the hole leaks"
        );
        host.clear_loss()?;
        let healed = Instant::now();
        let mut reconnect: Vec<f64> = Vec::new();
        // Found the swarm again by itself: its gossip on its radio router, its pose on the body.
        reconnect.extend(self.gossip_after(group(victim), victim, healed).await);
        reconnect.extend(self.heard_after(&format!("robot-{victim}"), healed).await);
        tracing::info!(dropped, reconnect = ?reconnect, "blackhole healed");
        // Check convergence while it is still on its own host (the records it made there must
        // reach everyone), then bring it home.
        let row = self
            .finish(
                Scenario::Blackhole.name(),
                dropped,
                self.processes(),
                reconnect,
            )
            .await;
        self.bring_home(victim, away, true).await?;
        row
    }
}
