//! An agent's history: one line per change of its records table, appended to a file the chaos
//! checker reads (what every robot held, and when; its own sightings are the records it made).
//! JSON lines, so a torn last line after `kill -9` is recognisable and skipped.

use crate::{Record, RobotId, SimTime};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HistoryLine {
    pub robot: RobotId,
    /// Wall clock (ms since the Unix epoch) when the table was written down.
    pub wall_ms: u64,
    /// Simulated time of the change.
    pub at: SimTime,
    /// The whole table after the change (signatures left out).
    pub records: Vec<Record>,
}

/// The history file of robot `id` in a history folder.
pub fn history_file_name(id: RobotId) -> String {
    format!("robot-{}.history.jsonl", id.0)
}
