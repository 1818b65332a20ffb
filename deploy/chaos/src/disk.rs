//! Disk faults: an agent's state file damaged while it is down (it must set the file aside,
//! never silently start empty over it, and get the swarm's records back by gossip); a full disk
//! (it must keep running, keep the old file, and save once there is room again); and power lost
//! in the middle of a save (what comes back must be a table it saved, never a torn one).

use super::harness::Harness;
use super::report::FaultRow;
use super::tmpfs::Tmpfs;
use super::Scenario;
use protocol::Record;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The full disk's size: room for the state file; the filler takes the rest.
const FULL_DISK_BYTES: u64 = 256 * 1024;
/// How long the victim runs on the full disk, wall.
const FULL_FOR: Duration = Duration::from_secs(5);
/// Where power is cut, as operations on the state file's disk (a save is 4: write, fsync,
/// rename, fsync of the folder), so each cut falls in the third save.
const POWER_CUTS: [(&str, u64); 3] = [
    ("in the middle of writing", 8),
    ("before the file's fsync", 9),
    ("before the folder's fsync", 11),
];

fn same_records(a: &[Record], b: &[Record]) -> bool {
    let keys = |v: &[Record]| -> BTreeSet<(String, u16, u64, u32)> {
        v.iter()
            .map(|r| (r.person.0.clone(), r.location.0, r.seen_at.0, r.seen_by.0))
            .collect()
    };
    keys(a) == keys(b)
}

fn corrupt_copies(dir: &Path, victim: usize) -> usize {
    std::fs::read_dir(dir).map_or(0, |entries| {
        entries
            .flatten()
            .filter(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                name.starts_with(&format!("robot-{victim}.records.corrupt-"))
            })
            .count()
    })
}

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
        let reconnect = self.respawn_agent(victim).await?;
        let set_aside = corrupt_copies(&dir, victim);
        anyhow::ensure!(
            set_aside == 1,
            "robot {victim}'s damaged state file was not set aside ({set_aside} found)"
        );
        self.finish(
            Scenario::StateCorrupt.name(),
            1,
            self.processes(),
            reconnect,
        )
        .await
    }

    fn state_file(&self, root: &Path, victim: usize) -> PathBuf {
        root.join(&self.launcher.recipe.run)
            .join(format!("robot-{victim}.records"))
    }

    /// The victim's state on a size-limited tmpfs that is then filled: every save fails with
    /// ENOSPC for [`FULL_FOR`]; then the filler goes and the retried save must land. Injected:
    /// the saves the disk refused (the agent's own count).
    pub(super) async fn disk_full(&mut self) -> anyhow::Result<FaultRow> {
        let victim = 2 % self.agents.len();
        let (fs, filler) = self.state_onto_full_disk(victim).await?;
        let there = self.state_file(&fs.path, victim);
        let before = std::fs::read(&there).unwrap_or_default();
        let reconnect = self.respawn_agent(victim).await?;
        tokio::time::sleep(FULL_FOR).await;
        anyhow::ensure!(
            self.agents[victim].try_status().is_none(),
            "robot {victim} died on a full disk"
        );
        anyhow::ensure!(
            std::fs::read(&there).unwrap_or_default() == before,
            "robot {victim}'s state file changed on a full disk"
        );
        std::fs::remove_file(&filler)?;
        let mut row = self
            .finish(Scenario::DiskFull.name(), 0, self.processes(), reconnect)
            .await?;
        self.await_saved(victim, &there).await?;
        let _ = self.agents[victim].stop(Duration::from_secs(5)).await;
        row.injected = self.agents[victim]
            .stats_json()
            .and_then(|v| v["state_save_failures"].as_u64())
            .unwrap_or(0);
        anyhow::ensure!(
            row.injected > 0,
            "robot {victim} reported no failed save on a full disk"
        );
        self.state_back_home(victim, fs)?;
        // Back on the normal disk, and heard, before the next scenario (or the RSS readout).
        self.respawn_agent(victim).await?;
        Ok(row)
    }

    /// The victim stopped (`kill -9`: what it saved is on disk) and its state moved to a
    /// size-limited tmpfs of its own, then filled: its next start saves there, and fails.
    /// The tmpfs, and the filler file whose removal makes room again.
    async fn state_onto_full_disk(&mut self, victim: usize) -> anyhow::Result<(Tmpfs, PathBuf)> {
        Self::kill9(&mut self.agents[victim]).await;
        let normal = self.state_file(&self.launcher.state_dir, victim);
        let fs = Tmpfs::mount(
            &self
                .launcher
                .state_dir
                .with_extension(format!("full-{victim}")),
            FULL_DISK_BYTES,
        )?;
        let there = self.state_file(&fs.path, victim);
        std::fs::create_dir_all(there.parent().expect("in a folder"))?;
        if normal.exists() {
            std::fs::copy(&normal, &there)?;
        }
        let filler = fs.fill()?;
        self.launcher.state_dir_of.insert(victim, fs.path.clone());
        Ok((fs, filler))
    }

    /// The (stopped) victim's table copied back from its tmpfs to the normal disk, which its
    /// next start uses again; the tmpfs goes.
    fn state_back_home(&mut self, victim: usize, fs: Tmpfs) -> anyhow::Result<()> {
        let there = self.state_file(&fs.path, victim);
        std::fs::copy(&there, self.state_file(&self.launcher.state_dir, victim))?;
        self.launcher.state_dir_of.remove(&victim);
        drop(fs);
        Ok(())
    }

    /// Room again: the retried save lands, and the file at `there` holds the agent's table.
    async fn await_saved(&mut self, victim: usize, there: &Path) -> anyhow::Result<()> {
        let deadline = Instant::now() + Duration::from_secs(5);
        loop {
            self.history.refresh()?;
            let table = self
                .history
                .tables
                .get(&protocol::RobotId(victim as u32))
                .map(|(_, t)| t.clone())
                .unwrap_or_default();
            let saved = std::fs::read(there)
                .ok()
                .and_then(|b| protocol::decode::<Vec<Record>>(&b).ok());
            if saved.as_deref().is_some_and(|s| same_records(s, &table)) {
                return Ok(());
            }
            anyhow::ensure!(
                Instant::now() < deadline,
                "robot {victim} never saved its table once the disk had room again"
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    /// The random schedule's disk-full: the victim restarted with its state on a full tmpfs.
    pub(super) async fn fill_disk_of(&mut self, victim: usize) -> anyhow::Result<()> {
        let full = self.state_onto_full_disk(victim).await?;
        self.agents[victim] = self.launcher.agent(victim)?;
        self.full_disks.insert(victim, full);
        Ok(())
    }

    /// Room again: the retried save must land; then the victim is brought home (stopped, its
    /// table copied back to the normal disk, restarted there).
    pub(super) async fn heal_disk_of(&mut self, victim: usize) -> anyhow::Result<()> {
        let Some((fs, filler)) = self.full_disks.remove(&victim) else {
            return Ok(());
        };
        std::fs::remove_file(&filler)?;
        let there = self.state_file(&fs.path, victim);
        self.await_saved(victim, &there).await?;
        let _ = self.agents[victim].stop(Duration::from_secs(5)).await;
        self.state_back_home(victim, fs)?;
        self.agents[victim] = self.launcher.agent(victim)?;
        Ok(())
    }

    /// Power lost in the middle of a save, at three points ([`POWER_CUTS`]): the agent's disk
    /// is left as a real power loss would leave it (what was not fsynced is gone) and it dies;
    /// restarted, it must find a table it saved (nothing set aside), and the swarm converge.
    pub(super) async fn power_loss(&mut self) -> anyhow::Result<FaultRow> {
        let victim = 3 % self.agents.len();
        let dir = self.launcher.state_dir.join(&self.launcher.recipe.run);
        let mut reconnect = Vec::new();
        for (what, op) in POWER_CUTS {
            Self::kill9(&mut self.agents[victim]).await;
            self.launcher
                .extra_of
                .insert(victim, super::harness::AgentFault::PowerCut(op));
            self.agents[victim] = self.launcher.agent(victim)?;
            let started = Instant::now();
            while self.agents[victim].try_status().is_none() {
                anyhow::ensure!(
                    started.elapsed() < super::harness::RECONNECT_LIMIT,
                    "robot {victim} never reached the power cut {what} (operation {op})"
                );
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
            self.launcher.extra_of.remove(&victim);
            let aside = corrupt_copies(&dir, victim);
            reconnect.extend(self.respawn_agent(victim).await?);
            anyhow::ensure!(
                corrupt_copies(&dir, victim) == aside,
                "after power lost {what}, robot {victim}'s state file was damaged"
            );
            tracing::info!(what, "power cut survived");
        }
        self.finish(
            Scenario::PowerLoss.name(),
            POWER_CUTS.len() as u64,
            self.processes(),
            reconnect,
        )
        .await
    }
}
