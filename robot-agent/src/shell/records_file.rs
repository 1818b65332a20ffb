//! What an agent remembers across its own restart: its records table, in a small file written
//! atomically (temp file + rename) on every change, by the beliefs task (see `publish_beliefs`),
//! never by the brain's. Records are the swarm's knowledge; if the
//! only robot holding the newest sighting crashes before gossiping it, the sighting would be
//! lost without this. The walk state, pending frames and gossip schedule are not kept: they are
//! rebuilt from the next sensor reading within a control step.

use protocol::Record;
use std::path::{Path, PathBuf};

pub struct StateFile {
    path: PathBuf,
    tmp: PathBuf,
}

impl StateFile {
    pub fn new(dir: &Path, robot: u32) -> anyhow::Result<StateFile> {
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow::anyhow!("cannot create state dir {}: {e}", dir.display()))?;
        Ok(StateFile {
            path: dir.join(format!("robot-{robot}.records")),
            tmp: dir.join(format!(".robot-{robot}.records.tmp")),
        })
    }

    /// The records saved by an earlier run of this robot; a missing or damaged file is an empty
    /// memory (logged), never a failure to start.
    pub fn load(&self) -> Vec<Record> {
        match std::fs::read(&self.path) {
            Ok(bytes) => protocol::decode::<Vec<Record>>(&bytes).unwrap_or_else(|e| {
                tracing::warn!(path = %self.path.display(), error = %e, "ignoring a damaged state file");
                Vec::new()
            }),
            Err(_) => Vec::new(),
        }
    }

    pub fn save(&self, records: &[Record]) {
        let bytes = protocol::encode(&records.to_vec());
        let result =
            std::fs::write(&self.tmp, bytes).and_then(|()| std::fs::rename(&self.tmp, &self.path));
        if let Err(e) = result {
            tracing::warn!(path = %self.path.display(), error = %e, "cannot save records");
        }
    }
}
