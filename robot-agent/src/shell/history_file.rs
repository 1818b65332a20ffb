//! `--history-dir`: every change of the records table appended as a JSON line (see
//! `protocol::history`), by the beliefs task, before the belief is published: what the chaos
//! checker audits. Each batch is one `write` to an append-only file, so `kill -9` leaves at
//! most a torn last line.

use protocol::{history_file_name, Belief, HistoryLine, RobotId};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::Path;

pub struct HistoryFile {
    file: File,
    path: std::path::PathBuf,
}

impl HistoryFile {
    pub fn open(dir: &Path, robot: RobotId) -> anyhow::Result<HistoryFile> {
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow::anyhow!("cannot create history dir {}: {e}", dir.display()))?;
        let path = dir.join(history_file_name(robot));
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|e| anyhow::anyhow!("cannot open history file {}: {e}", path.display()))?;
        Ok(HistoryFile { file, path })
    }

    /// Append the tables of `beliefs`, in order.
    pub fn append(&mut self, beliefs: &[Belief]) {
        let wall_ms = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_millis() as u64);
        let mut text = String::new();
        for b in beliefs {
            let line = HistoryLine {
                robot: b.robot,
                wall_ms,
                at: b.at,
                records: b
                    .records
                    .iter()
                    .map(|r| protocol::Record {
                        signature: None,
                        ..r.clone()
                    })
                    .collect(),
            };
            if let Ok(json) = serde_json::to_string(&line) {
                text.push_str(&json);
                text.push('\n');
            }
        }
        if let Err(e) = self.file.write_all(text.as_bytes()) {
            tracing::warn!(path = %self.path.display(), error = %e, "cannot append to the history");
        }
    }
}
