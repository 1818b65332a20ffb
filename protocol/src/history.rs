//! An agent's history: one line per change of its records table, and one per gossip message it
//! sent or took in (a digest, not the records), appended to a file the chaos checker reads (what
//! every robot held, said and heard, and when; its own sightings are the records it made).
//! JSON lines, so a torn last line after `kill -9` is recognisable and skipped.

use crate::{Record, RobotId, SimTime};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HistoryLine {
    pub robot: RobotId,
    /// Wall clock (ms since the Unix epoch) when the line was written down.
    pub wall_ms: u64,
    /// Simulated time of the change (of the message, for a gossip line).
    pub at: SimTime,
    /// The whole table after the change (signatures left out). On a heard line, the table the
    /// message led to (one line, so a crash keeps both or neither), empty if it changed
    /// nothing; empty on a said line.
    #[serde(default)]
    pub records: Vec<Record>,
    /// Set on a gossip line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gossip: Option<GossipNote>,
}

/// Which way a gossip message went.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GossipWay {
    /// This robot sent it (written before it goes out).
    Said,
    /// This robot took it in (in range): written just before the table it led to, if any.
    Heard,
}

/// A gossip message as a history records it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct GossipNote {
    pub way: GossipWay,
    /// Who sent it (this robot, for `said`).
    pub sender: RobotId,
    /// [`records_digest`] of its records: a gossip carries its sender's whole table, so this is
    /// the digest of that table.
    pub digest: u64,
    pub records: u32,
    /// Heard: how many of its records the brain refused (bounds, roster, future, place,
    /// signature, budget, duplicates). A message refused nothing must leave the table holding
    /// every record of it, or fresher.
    #[serde(default)]
    pub refused: u32,
    /// Said: sent before the beliefs before it were logged (the disk held them up past the
    /// agent's wait), so its table may be missing from a history cut short by a crash.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub unlogged: bool,
}

/// A digest of a set of records that does not depend on their order nor on their signatures
/// (FNV-1a over person, place, stamp and sighter, sorted).
pub fn records_digest(records: &[Record]) -> u64 {
    let mut sorted: Vec<&Record> = records.iter().collect();
    sorted.sort_by(|a, b| {
        (&a.person, a.seen_at, a.seen_by, a.location)
            .cmp(&(&b.person, b.seen_at, b.seen_by, b.location))
    });
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for r in sorted {
        eat(r.person.0.as_bytes());
        eat(&[0xff]);
        eat(&r.location.0.to_le_bytes());
        eat(&r.seen_at.0.to_le_bytes());
        eat(&r.seen_by.0.to_le_bytes());
    }
    h
}

/// The history file of robot `id` in a history folder.
pub fn history_file_name(id: RobotId) -> String {
    format!("robot-{}.history.jsonl", id.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LocationId;

    fn rec(p: &str, at: u64, by: u32) -> Record {
        Record {
            person: p.into(),
            location: LocationId(1),
            seen_at: SimTime(at),
            seen_by: RobotId(by),
            signature: None,
        }
    }

    #[test]
    fn the_digest_ignores_order_and_signatures_and_sees_every_field() {
        let t = vec![rec("alice", 10, 1), rec("bob", 20, 2)];
        let d = records_digest(&t);
        assert_eq!(d, records_digest(&[t[1].clone(), t[0].clone()]));
        let mut signed = t.clone();
        signed[0].signature = Some(crate::Signature(vec![7; 64]));
        assert_eq!(d, records_digest(&signed));
        assert_ne!(d, records_digest(&[rec("alice", 11, 1), t[1].clone()]));
        assert_ne!(d, records_digest(&[rec("alice", 10, 3), t[1].clone()]));
        assert_ne!(d, records_digest(&t[..1]));
    }

    #[test]
    fn a_table_line_of_before_still_reads() {
        let old = r#"{"robot":1,"wall_ms":5,"at":7,"records":[]}"#;
        let h: HistoryLine = serde_json::from_str(old).unwrap();
        assert!(h.gossip.is_none());
    }
}
