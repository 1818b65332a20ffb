//! Disk faults: an agent's state file damaged while it is down. It must set the file aside
//! (never silently start empty over it) and get the swarm's records back by gossip.

use super::harness::Harness;
use super::report::FaultRow;
use std::time::{Duration, Instant};

impl Harness {
    pub(super) async fn state_corrupt(&mut self) -> anyhow::Result<FaultRow> {
        let victim = 1 % self.agents.len();
        Self::kill9(&mut self.agents[victim]).await;
        let dir = self.launcher.state_dir.join(&self.launcher.recipe.run);
        let path = dir.join(format!("robot-{victim}.records"));
        let bytes = std::fs::read(&path).map_err(|e| {
            anyhow::anyhow!("robot {victim} left no state file {}: {e}", path.display())
        })?;
        // Truncated to half, with its last byte flipped: what a torn write or a bad sector leaves.
        let mut damaged = bytes[..bytes.len() / 2].to_vec();
        if let Some(b) = damaged.last_mut() {
            *b ^= 0xff;
        }
        std::fs::write(&path, &damaged)?;
        tokio::time::sleep(Duration::from_millis(300)).await;
        let t = Instant::now();
        self.agents[victim] = self.launcher.agent(victim)?;
        let reconnect: Vec<f64> = self
            .heard_after(&format!("robot-{victim}"), t)
            .await
            .into_iter()
            .collect();
        let set_aside = std::fs::read_dir(&dir)?
            .flatten()
            .filter(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                name.starts_with(&format!("robot-{victim}.records.corrupt-"))
            })
            .count();
        anyhow::ensure!(
            set_aside == 1,
            "robot {victim}'s damaged state file was not set aside ({set_aside} found)"
        );
        self.finish("state-corrupt", 1, self.processes(), reconnect)
            .await
    }
}
