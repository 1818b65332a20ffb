//! Crash faults: agents, the world and the router killed with SIGKILL and restarted, and the face
//! service down for a while.

use super::harness::{Harness, RECONNECT_LIMIT};
use super::report::FaultRow;
use super::Scenario;
use super::FACE_OUTAGE_SIM_S;
use protocol::RobotId;
use std::time::{Duration, Instant};

impl Harness {
    pub(super) async fn agent_crash(&mut self) -> anyhow::Result<FaultRow> {
        let victims: Vec<usize> = (0..self.agents.len()).filter(|i| i % 2 == 1).collect();
        let mut reconnect = Vec::new();
        for &i in &victims {
            Self::kill9(&mut self.agents[i]).await;
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
        for &i in &victims {
            reconnect.extend(self.respawn_agent(i).await?);
        }
        self.finish(
            Scenario::AgentCrash.name(),
            victims.len() as u64,
            self.processes(),
            reconnect,
        )
        .await
    }

    pub(super) async fn world_crash(&mut self) -> anyhow::Result<FaultRow> {
        Self::kill9(&mut self.world).await;
        tokio::time::sleep(Duration::from_millis(500)).await;
        let resume = self.seen.lock().expect("seen").clock.as_secs_f64();
        let t = Instant::now();
        self.world = self.launcher.world(resume)?;
        let mut reconnect: Vec<f64> = self.heard_after("world", t).await.into_iter().collect();
        // The agents pick up again: each publishes a pose from the new world's sensors.
        for i in 0..self.agents.len() {
            if let Some(ms) = self.heard_after(&format!("robot-{i}"), t).await {
                reconnect.push(ms);
            }
        }
        self.finish(Scenario::WorldCrash.name(), 1, self.processes(), reconnect)
            .await
    }

    pub(super) async fn router_crash(&mut self) -> anyhow::Result<FaultRow> {
        Self::kill9(&mut self.router).await;
        tokio::time::sleep(Duration::from_secs(1)).await;
        let t = Instant::now();
        self.router = self.launcher.router()?;
        let mut reconnect = Vec::new();
        for name in std::iter::once("world".to_string())
            .chain((0..self.agents.len()).map(|i| format!("robot-{i}")))
        {
            if let Some(ms) = self.heard_after(&name, t).await {
                reconnect.push(ms);
            }
        }
        self.finish(Scenario::RouterCrash.name(), 1, self.processes(), reconnect)
            .await
    }

    /// Start the face service again, and wait until it answers.
    pub(super) async fn restart_face(&mut self) -> anyhow::Result<()> {
        let mut face = self.launcher.face()?;
        swarm_supervise::distributed::wait_for_face_service(
            &self.observer,
            &self.keys,
            std::slice::from_mut(&mut face),
        )
        .await?;
        self.face = Some(face);
        Ok(())
    }

    /// The face service down for 30 simulated seconds: agents keep gossiping (their radio is
    /// heard during the outage), no sighting is made, and identification resumes once it is
    /// back. Reconnect: from the restart until the first new sighting.
    pub(super) async fn face_outage(&mut self) -> anyhow::Result<(FaultRow, u64)> {
        let Some(face) = self.face.as_mut() else {
            anyhow::bail!("face-outage needs the harness started with a face service");
        };
        Self::kill9(face).await;
        let down_at = self.seen.lock().expect("seen").clock;
        let cut = Instant::now();
        tokio::time::sleep(Duration::from_secs_f64(FACE_OUTAGE_SIM_S / self.spec.speed)).await;
        // Every robot was heard on the radio while the service was down.
        let gossiping = (0..self.agents.len())
            .filter(|&id| {
                let seen = self.seen.lock().expect("seen");
                seen.gossip
                    .iter()
                    .any(|g| g.get(&RobotId(id as u32)).is_some_and(|t| *t > cut))
            })
            .count();
        let up_at = self.seen.lock().expect("seen").clock;
        self.restart_face().await?;
        let restarted = Instant::now();
        let resumed_at = self.seen.lock().expect("seen").clock;
        let mut reconnect = Vec::new();
        while restarted.elapsed() < RECONNECT_LIMIT {
            let fresh = self
                .seen
                .lock()
                .expect("seen")
                .sightings
                .range((resumed_at, RobotId(0))..)
                .next()
                .is_some();
            if fresh {
                reconnect.push(restarted.elapsed().as_secs_f64() * 1000.0);
                break;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        // Stamped strictly inside the outage (a frame identified just before the kill may land
        // at its start).
        let during = self
            .seen
            .lock()
            .expect("seen")
            .sightings
            .iter()
            .filter(|(at, _)| *at > down_at.plus_ms(1000) && *at < up_at)
            .count() as u64;
        tracing::info!(
            gossiping,
            robots = self.agents.len(),
            during,
            "face outage over"
        );
        anyhow::ensure!(
            gossiping == self.agents.len(),
            "only {gossiping} of {} robots gossiped while the face service was down",
            self.agents.len()
        );
        let row = self
            .finish(Scenario::FaceOutage.name(), 1, self.processes(), reconnect)
            .await?;
        Ok((row, during))
    }
}
