//! What an agent remembers across its own restart: its records table, in a small file written
//! atomically (temp file, fsync, rename, fsync of the folder) on every change, by the beliefs
//! task (see `publish_beliefs`), never by the brain's. Records are the swarm's knowledge; if the
//! only robot holding the newest sighting crashes before gossiping it, the sighting would be
//! lost without this. The walk state, pending frames and gossip schedule are not kept: they are
//! rebuilt from the next sensor reading within a control step.
//!
//! The file is scoped to the run (`<dir>/<run>/robot-<id>.records`): a new run never reloads
//! another run's timestamps. A file that does not decode is set aside (renamed `.corrupt-<ms>`,
//! with a warning) rather than silently replaced by an empty memory.

use protocol::Record;
use std::path::{Path, PathBuf};

pub struct StateFile {
    path: PathBuf,
    tmp: PathBuf,
    dir: PathBuf,
}

impl StateFile {
    pub fn new(dir: &Path, run: &str, robot: u32) -> anyhow::Result<StateFile> {
        // Run names are [A-Za-z0-9_.-]+; "." and ".." must not climb out of the folder.
        let dir = dir.join(if run.starts_with('.') {
            format!("_{run}")
        } else {
            run.to_string()
        });
        std::fs::create_dir_all(&dir)
            .map_err(|e| anyhow::anyhow!("cannot create state dir {}: {e}", dir.display()))?;
        Ok(StateFile {
            path: dir.join(format!("robot-{robot}.records")),
            tmp: dir.join(format!(".robot-{robot}.records.tmp")),
            dir,
        })
    }

    /// The records saved by an earlier run of this robot. A missing file is an empty memory; a
    /// damaged one is set aside (kept for inspection) and logged, never a failure to start.
    pub fn load(&self) -> Vec<Record> {
        let bytes = match std::fs::read(&self.path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Vec::new(),
            Err(e) => {
                tracing::warn!(path = %self.path.display(), error = %e, "cannot read the state file; starting empty");
                return Vec::new();
            }
        };
        match protocol::decode::<Vec<Record>>(&bytes) {
            Ok(records) => records,
            Err(e) => {
                let ms = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_millis());
                let aside = self.path.with_extension(format!("records.corrupt-{ms}"));
                let moved = std::fs::rename(&self.path, &aside);
                tracing::warn!(
                    path = %self.path.display(),
                    set_aside = %aside.display(),
                    moved = moved.is_ok(),
                    error = %e,
                    "the state file is damaged: set aside, starting from what the swarm gossips"
                );
                Vec::new()
            }
        }
    }

    /// Write the table durably: a crash or power loss leaves the old file or the new one.
    pub fn save(&self, records: &[Record]) {
        if let Err(e) = self.write_durably(records) {
            tracing::warn!(path = %self.path.display(), error = %e, "cannot save records");
        }
    }

    fn write_durably(&self, records: &[Record]) -> std::io::Result<()> {
        use std::io::Write;
        let bytes = protocol::encode(&records.to_vec());
        let mut f = std::fs::File::create(&self.tmp)?;
        f.write_all(&bytes)?;
        f.sync_all()?;
        std::fs::rename(&self.tmp, &self.path)?;
        std::fs::File::open(&self.dir)?.sync_all()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::{LocationId, RobotId, SimTime};

    #[test]
    fn survives_a_restart_is_scoped_to_the_run_and_sets_a_damaged_file_aside() {
        let dir = std::env::temp_dir().join(format!("swarm-state-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let rec = Record {
            person: "alice".into(),
            location: LocationId(2),
            seen_at: SimTime(1234),
            seen_by: RobotId(3),
            signature: None,
        };
        let f = StateFile::new(&dir, "run-a", 3).unwrap();
        assert!(f.load().is_empty());
        f.save(std::slice::from_ref(&rec));
        assert_eq!(StateFile::new(&dir, "run-a", 3).unwrap().load(), vec![rec]);
        assert!(
            StateFile::new(&dir, "run-b", 3).unwrap().load().is_empty(),
            "another run does not reload this run's records"
        );
        // Truncated: set aside, not silently emptied.
        let path = dir.join("run-a").join("robot-3.records");
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        assert!(f.load().is_empty());
        assert!(!path.exists(), "the damaged file is moved away");
        let aside: Vec<_> = std::fs::read_dir(dir.join("run-a"))
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().contains(".corrupt-"))
            .collect();
        assert_eq!(aside.len(), 1, "kept for inspection");
        assert_eq!(
            std::fs::read(aside[0].path()).unwrap(),
            &bytes[..bytes.len() / 2]
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
