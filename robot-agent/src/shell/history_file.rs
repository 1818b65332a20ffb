//! `--history-dir`: every change of the records table appended as a JSON line (see
//! `protocol::history`), by the beliefs task, before the belief is published, and every gossip
//! message as a digest: heard, in order with the tables (by the beliefs task); said, by the
//! radio task just before it goes out. What the chaos checker audits. Each batch is one `write`
//! to an append-only file, so `kill -9` leaves at most a torn last line.

use protocol::{
    history_file_name, records_digest, Belief, Gossip, GossipNote, GossipWay, HistoryLine, RobotId,
    SimTime,
};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::Path;

pub struct HistoryFile {
    file: File,
    path: std::path::PathBuf,
    robot: RobotId,
}

/// What the beliefs task writes down, in the brain's order.
pub enum Entry {
    /// A table, and the gossip message taken in that led to it: written (and lost to a crash)
    /// together.
    Table(Belief, Option<GossipNote>),
    /// A gossip message taken in that changed nothing, at this robot's time.
    Heard(GossipNote, SimTime),
}

fn wall_ms() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as u64)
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
        Ok(HistoryFile { file, path, robot })
    }

    /// Append the tables and heard gossip of `entries`, in order.
    pub fn append(&mut self, entries: &[Entry]) {
        let wall_ms = wall_ms();
        let heard = |note: &GossipNote, at: SimTime| HistoryLine {
            robot: self.robot,
            wall_ms,
            at,
            records: Vec::new(),
            gossip: Some(*note),
        };
        let lines = entries.iter().map(|e| match e {
            Entry::Table(b, note) => HistoryLine {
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
                gossip: *note,
            },
            Entry::Heard(note, at) => heard(note, *at),
        });
        let mut text = String::new();
        for line in lines {
            if let Ok(json) = serde_json::to_string(&line) {
                text.push_str(&json);
                text.push('\n');
            }
        }
        self.write(&text);
    }

    /// Write down a gossip message this robot is about to send (`unlogged`: the beliefs before
    /// it are not all written yet).
    pub fn said(&mut self, g: &Gossip, unlogged: bool) {
        let line = HistoryLine {
            robot: self.robot,
            wall_ms: wall_ms(),
            at: g.sent_at,
            records: Vec::new(),
            gossip: Some(GossipNote {
                way: GossipWay::Said,
                sender: g.sender,
                digest: records_digest(&g.records),
                records: g.records.len() as u32,
                refused: 0,
                unlogged,
            }),
        };
        if let Ok(mut json) = serde_json::to_string(&line) {
            json.push('\n');
            self.write(&json);
        }
    }

    fn write(&mut self, text: &str) {
        if let Err(e) = self.file.write_all(text.as_bytes()) {
            tracing::warn!(path = %self.path.display(), error = %e, "cannot append to the history");
        }
    }
}
