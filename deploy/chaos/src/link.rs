//! Link faults on the radio network: cut links, 30 % random loss on a host of its own, slow
//! links, and a partition.

use super::harness::{group, socket_of, Harness};
use super::report::FaultRow;
use super::Scenario;
use super::{netns, proxy};
use protocol::RobotId;
use std::time::{Duration, Instant};

/// An agent's host of its own and the forwarders that join it to the swarm (removed on drop).
pub(super) struct OwnHost {
    pub(super) host: netns::LossyHost,
    _forwarders: [proxy::Proxy; 2],
}

impl Harness {
    /// Cut the radio links of the odd robots for a while: they keep moving and sensing (their
    /// body link is separate), then gossip again once the links return.
    pub(super) async fn link_cut(&mut self) -> anyhow::Result<FaultRow> {
        let cut: Vec<usize> = (0..self.agents.len()).filter(|i| i % 2 == 1).collect();
        let poses_before: Vec<u64> = {
            let seen = self.seen.lock().expect("seen");
            cut.iter()
                .map(|i| seen.poses.get(&RobotId(*i as u32)).copied().unwrap_or(0))
                .collect()
        };
        for &i in &cut {
            self.radio.links[i].cut();
        }
        tokio::time::sleep(Duration::from_secs(3)).await;
        {
            let seen = self.seen.lock().expect("seen");
            for (k, &i) in cut.iter().enumerate() {
                let now = seen.poses.get(&RobotId(i as u32)).copied().unwrap_or(0);
                anyhow::ensure!(
                    now > poses_before[k],
                    "robot {i} stopped moving while its radio was cut (poses {} then {now})",
                    poses_before[k]
                );
            }
        }
        let t = Instant::now();
        for &i in &cut {
            self.radio.links[i].restore();
        }
        let mut reconnect = Vec::new();
        for &i in &cut {
            if let Some(ms) = self.gossip_after(group(i), i, t).await {
                reconnect.push(ms);
            }
        }
        self.finish(
            Scenario::LinkCut.name(),
            cut.len() as u64,
            self.processes(),
            reconnect,
        )
        .await
    }

    /// One agent moved onto a host of its own whose links drop 30 % of packets each way
    /// (iptables in a network namespace) for 10 s: it keeps moving and gossiping through the
    /// loss, and once the loss stops its gossip flows at once. Injected: packets dropped.
    pub(super) async fn random_loss(&mut self) -> anyhow::Result<FaultRow> {
        let victim = 1.min(self.agents.len() - 1);
        let away = self
            .move_to_own_host(victim, std::process::id(), true)
            .await?;
        let host = &away.host;
        let poses_before = self
            .seen
            .lock()
            .expect("seen")
            .poses
            .get(&RobotId(victim as u32))
            .copied()
            .unwrap_or(0);
        host.set_loss(0.3)?;
        let lossy = Instant::now();
        tokio::time::sleep(Duration::from_secs(10)).await;
        let dropped = host.dropped();
        let (poses_after, gossiped) = {
            let seen = self.seen.lock().expect("seen");
            (
                seen.poses
                    .get(&RobotId(victim as u32))
                    .copied()
                    .unwrap_or(0),
                seen.gossip
                    .iter()
                    .any(|g| g.get(&RobotId(victim as u32)).is_some_and(|at| *at > lossy)),
            )
        };
        host.clear_loss()?;
        let healed = Instant::now();
        let reconnect: Vec<f64> = self
            .gossip_after(group(victim), victim, healed)
            .await
            .into_iter()
            .collect();
        tracing::info!(
            dropped,
            poses = poses_after - poses_before,
            gossiped,
            "random loss over"
        );
        anyhow::ensure!(
            poses_after > poses_before,
            "robot {victim} fell silent under 30 % loss (poses {poses_before} then {poses_after})"
        );
        self.bring_home(victim, away, true).await?;
        self.finish(
            Scenario::RandomLoss.name(),
            dropped,
            self.processes(),
            reconnect,
        )
        .await
    }

    /// Move agent `victim` onto a host of its own (network namespace `tag`), reaching the swarm
    /// through forwarders on our end of the veth pair; returns once it is heard from there.
    /// With `wait_heard`, until the agent is heard from its new host. The random schedule does
    /// not wait: another fault of the epoch (its radio router down) may hold the agent's start
    /// up until that fault heals, which comes after this one's start; the epoch's end waits
    /// for every process to be heard instead.
    pub(super) async fn move_to_own_host(
        &mut self,
        victim: usize,
        tag: u32,
        wait_heard: bool,
    ) -> anyhow::Result<OwnHost> {
        let host = netns::LossyHost::create(tag)?;
        let body = proxy::Proxy::start_on(host.host_ip, socket_of(&self.launcher.recipe.endpoint)?)
            .await?;
        let radio =
            proxy::Proxy::start_on(host.host_ip, socket_of(&self.launcher.radio[victim])?).await?;
        Self::kill9(&mut self.agents[victim]).await;
        self.agents[victim] =
            self.launcher
                .agent_in(victim, &host, &body.endpoint(), &radio.endpoint())?;
        let t = Instant::now();
        anyhow::ensure!(
            !wait_heard
                || self
                    .heard_after(&format!("robot-{victim}"), t)
                    .await
                    .is_some(),
            "the agent in its own network namespace was never heard"
        );
        Ok(OwnHost {
            host,
            _forwarders: [body, radio],
        })
    }

    /// Back to its normal host (the records stay in its state dir).
    /// With `wait_heard`, until it is heard there (see [`Harness::move_to_own_host`]).
    pub(super) async fn bring_home(
        &mut self,
        victim: usize,
        away: OwnHost,
        wait_heard: bool,
    ) -> anyhow::Result<()> {
        Self::kill9(&mut self.agents[victim]).await;
        drop(away);
        if wait_heard {
            self.respawn_agent(victim).await?;
        } else {
            self.agents[victim] = self.launcher.agent(victim)?;
        }
        Ok(())
    }

    /// Slow the radio links of the odd robots (200 ms + up to 100 ms jitter each way) for a while:
    /// gossip still gets through, late.
    pub(super) async fn slow_link(&mut self) -> anyhow::Result<FaultRow> {
        let slow: Vec<usize> = (0..self.agents.len()).filter(|i| i % 2 == 1).collect();
        for &i in &slow {
            self.radio.links[i].slow(200, 100);
        }
        let t = Instant::now();
        let mut heard = Vec::new();
        for &i in &slow {
            if let Some(ms) = self.gossip_after(group(i), i, t).await {
                heard.push(ms);
            }
        }
        tokio::time::sleep(Duration::from_secs(3)).await;
        for &i in &slow {
            self.radio.links[i].restore();
        }
        // "Reconnect" here: how long until a slowed robot's gossip was heard at all.
        self.finish(
            Scenario::SlowLink.name(),
            slow.len() as u64,
            self.processes(),
            heard,
        )
        .await
    }

    /// Split the radio network in two (even and odd robots) for a while, then heal it.
    pub(super) async fn partition(&mut self) -> anyhow::Result<FaultRow> {
        self.radio.between.cut();
        tokio::time::sleep(Duration::from_secs(5)).await;
        let t = Instant::now();
        self.radio.between.restore();
        let mut reconnect = Vec::new();
        // Healed when router A hears an odd robot again and router B an even one.
        if let Some(ms) = self.gossip_after(0, 1, t).await {
            reconnect.push(ms);
        }
        if let Some(ms) = self.gossip_after(1, 0, t).await {
            reconnect.push(ms);
        }
        self.finish(Scenario::Partition.name(), 1, self.processes(), reconnect)
            .await
    }
}
