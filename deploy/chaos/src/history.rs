//! The history checker: reads every agent's history (`--history-dir`, one JSON line per change of
//! its records table) and checks, after a fault has healed:
//! - **lost**: every sighting made up to the heal (by any robot, dead or alive: a robot's own
//!   sightings are the records it made) is held by every live agent, or superseded there by a
//!   fresher record of the same person;
//! - **invented**: every record any agent ever held was sighted by the robot it names, at that
//!   place and time (checked once the logs have caught up);
//! - from the gossip lines ([`super::gossip_audit`]): nothing said that was not held, nothing
//!   heard in a robot's name that it did not say, nothing taken in and not merged, and at the
//!   end every live agent *telling* every sighting (`unsaid`, `forged`, `unmerged`, `untold`).
//!
//! With every robot in radio range of every other (the chaos swarm's `--range`), a live agent
//! that can reach the others converges within a few gossip periods of the heal; the time it took
//! is `converged_ms`. Violations name the person, the robots and the times.

use protocol::{HistoryLine, PersonId, Record, RobotId, SimTime};
use serde::Serialize;
use std::collections::{BTreeMap, HashMap, HashSet};
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Violation {
    /// `lost` or `invented`.
    pub kind: String,
    pub person: String,
    /// The robots concerned: for `lost`, the live agent missing it; for `invented`, who held it.
    pub robots: Vec<u32>,
    /// The record concerned: who sighted it (or is said to have), where (location id), when (sim ms).
    pub seen_by: u32,
    pub location: u32,
    pub seen_at_ms: u64,
}

/// What the logs say, read incrementally.
#[derive(Default)]
pub struct History {
    dir: PathBuf,
    offsets: HashMap<PathBuf, u64>,
    /// Bytes of a file's unfinished last line.
    partial: HashMap<PathBuf, Vec<u8>>,
    /// Each robot's latest table, and the simulated time of its latest change.
    pub tables: BTreeMap<RobotId, (SimTime, Vec<Record>)>,
    /// Every record a robot made itself, by person, in freshness order.
    sightings: BTreeMap<PersonId, Vec<Record>>,
    sighted: HashSet<(PersonId, u32, u64, u32)>,
    /// Every record ever held, and by whom.
    held: HashMap<(PersonId, u32, u64, u32), HashSet<u32>>,
    /// Lines that did not parse (a torn line is completed by a later read, not counted).
    pub bad_lines: u64,
    /// What was said and heard.
    pub gossip: super::gossip_audit::GossipAudit,
}

fn key(r: &Record) -> (PersonId, u32, u64, u32) {
    (
        r.person.clone(),
        r.location.0.into(),
        r.seen_at.0,
        r.seen_by.0,
    )
}

impl History {
    pub fn new(dir: &Path) -> History {
        History {
            dir: dir.to_path_buf(),
            ..History::default()
        }
    }

    /// Read whatever the agents appended since the last call.
    pub fn refresh(&mut self) -> anyhow::Result<()> {
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return Ok(());
        };
        let mut files: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.to_string_lossy().ends_with(".history.jsonl"))
            .collect();
        files.sort();
        for path in files {
            let offset = self.offsets.get(&path).copied().unwrap_or(0);
            let mut f = std::fs::File::open(&path)?;
            f.seek(SeekFrom::Start(offset))?;
            let mut fresh = Vec::new();
            f.read_to_end(&mut fresh)?;
            self.offsets
                .insert(path.clone(), offset + fresh.len() as u64);
            let mut bytes = self.partial.remove(&path).unwrap_or_default();
            bytes.extend(fresh);
            let complete = bytes.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
            for line in bytes[..complete].split(|b| *b == b'\n') {
                if line.is_empty() {
                    continue;
                }
                match serde_json::from_slice::<HistoryLine>(line) {
                    Ok(h) => self.add(h),
                    Err(_) => self.bad_lines += 1,
                }
            }
            self.partial.insert(path, bytes[complete..].to_vec());
        }
        Ok(())
    }

    fn add(&mut self, h: HistoryLine) {
        self.gossip
            .add(&h, self.tables.get(&h.robot).map(|(_, t)| t));
        // A gossip line holds a table only when it is a heard one that changed it.
        if h.gossip.is_some() && h.records.is_empty() {
            return;
        }
        for r in &h.records {
            let k = key(r);
            if r.seen_by == h.robot && self.sighted.insert(k.clone()) {
                let list = self.sightings.entry(r.person.clone()).or_default();
                list.push(r.clone());
                list.sort_by(|a, b| b.freshness_cmp(a));
            }
            self.held.entry(k).or_default().insert(h.robot.0);
        }
        self.tables.insert(h.robot, (h.at, h.records));
    }

    /// Records the harness itself injected (phantom robots' old records in the overload
    /// scenario): an insecure swarm may hold them, and they are not the swarm's invention.
    pub fn note_injected<'a>(&mut self, records: impl IntoIterator<Item = &'a Record>) {
        for r in records {
            self.sighted.insert(key(r));
        }
    }

    /// The freshest sighting of each person up to `cut`: what every live agent must hold.
    pub fn owed(&self, cut: SimTime) -> Vec<Record> {
        self.sightings
            .values()
            .filter_map(|list| list.iter().find(|r| r.seen_at <= cut).cloned())
            .collect()
    }

    /// Sightings up to `cut` that a live agent's latest gossip did not carry (nor fresher).
    pub fn untold(&self, live: &[RobotId], cut: SimTime) -> Vec<Violation> {
        self.gossip.untold(live, &self.owed(cut))
    }

    /// What keeps `live` from having converged on the sightings up to `cut`: sightings a
    /// table misses, else sightings a latest gossip did not carry. Empty: converged.
    pub fn unconverged(&self, live: &[RobotId], cut: SimTime) -> Vec<Violation> {
        let lost = self.lost(live, cut);
        if lost.is_empty() {
            self.untold(live, cut)
        } else {
            lost
        }
    }

    /// Whether the lines read hold what every robot of `live` held and said up to `t`: each has
    /// said something sent after it (its tables are logged before its gossip goes out). A
    /// verdict at a deadline waits for this, or it would judge lines not written yet.
    pub fn caught_up(&self, live: &[RobotId], t: SimTime) -> bool {
        self.gossip.said_after(live, t)
    }

    /// What the gossip lines read so far show (each reported once).
    pub fn gossip_violations(&mut self) -> Vec<Violation> {
        self.gossip.violations()
    }

    /// Sightings up to `cut` missing from a live agent's latest table (nor superseded there).
    pub fn lost(&self, live: &[RobotId], cut: SimTime) -> Vec<Violation> {
        let mut out = Vec::new();
        for (person, list) in &self.sightings {
            // The freshest sighting up to the cut: whoever holds it or fresher holds them all.
            let Some(s) = list.iter().find(|r| r.seen_at <= cut) else {
                continue;
            };
            for robot in live {
                let held = self
                    .tables
                    .get(robot)
                    .and_then(|(_, t)| t.iter().find(|r| &r.person == person));
                if held.is_none_or(|h| h.freshness_cmp(s).is_lt()) {
                    out.push(Violation {
                        kind: "lost".into(),
                        person: person.0.clone(),
                        robots: vec![robot.0],
                        seen_by: s.seen_by.0,
                        location: s.location.0.into(),
                        seen_at_ms: s.seen_at.0,
                    });
                }
            }
        }
        out
    }

    /// Records some agent held that the robot they name never sighted.
    pub fn invented(&self) -> Vec<Violation> {
        let mut out: Vec<Violation> = self
            .held
            .iter()
            .filter(|(k, _)| !self.sighted.contains(*k))
            .map(|((person, location, at, by), holders)| {
                let mut robots: Vec<u32> = holders.iter().copied().collect();
                robots.sort_unstable();
                Violation {
                    kind: "invented".into(),
                    person: person.0.clone(),
                    robots,
                    seen_by: *by,
                    location: *location,
                    seen_at_ms: *at,
                }
            })
            .collect();
        out.sort_by(|a, b| (a.seen_at_ms, &a.person).cmp(&(b.seen_at_ms, &b.person)));
        out
    }

    /// The latest simulated time any agent logged.
    pub fn now(&self) -> SimTime {
        self.tables
            .values()
            .map(|(t, _)| *t)
            .max()
            .unwrap_or(SimTime::ZERO)
    }

    pub fn sightings(&self) -> usize {
        self.sighted.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_lines::{rec, table};
    use std::io::Write;

    fn line(robot: u32, at: u64, records: Vec<Record>) -> String {
        serde_json::to_string(&table(robot, at, 0, records)).unwrap() + "\n"
    }

    #[test]
    fn finds_lost_and_invented_records_and_tolerates_a_torn_line() {
        let dir = std::env::temp_dir().join(format!("swarm-history-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let write = |robot: u32, text: &str| {
            let mut f = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(dir.join(protocol::history_file_name(RobotId(robot))))
                .unwrap();
            f.write_all(text.as_bytes()).unwrap();
        };
        // Robot 0 sees alice at 1000; robot 1 gets it by gossip; robot 2 never does.
        write(0, &line(0, 1000, vec![rec("alice", 1000, 0)]));
        write(1, &line(1, 1100, vec![rec("alice", 1000, 0)]));
        write(2, &line(2, 900, vec![rec("bob", 900, 2)]));
        // Robot 1 holds a record robot 3 never made; robot 2's last line is torn.
        write(
            1,
            &line(1, 1200, vec![rec("alice", 1000, 0), rec("carol", 50, 3)]),
        );
        let torn = line(2, 1300, vec![rec("bob", 1300, 2)]);
        write(2, &torn[..10]);
        let mut h = History::new(&dir);
        h.refresh().unwrap();
        assert_eq!(h.bad_lines, 0);
        let live = [RobotId(0), RobotId(1), RobotId(2)];
        let lost = h.lost(&live, SimTime(2000));
        let who: Vec<(String, Vec<u32>)> = lost
            .iter()
            .map(|v| (v.person.clone(), v.robots.clone()))
            .collect();
        assert!(who.contains(&("alice".into(), vec![2])), "{lost:?}");
        assert!(who.contains(&("bob".into(), vec![0])), "{lost:?}");
        assert!(who.contains(&("bob".into(), vec![1])), "{lost:?}");
        assert_eq!(lost.len(), 3);
        // Before the sightings nothing is owed.
        assert!(h.lost(&live, SimTime(800)).is_empty());
        let invented = h.invented();
        assert_eq!(invented.len(), 1);
        assert_eq!(
            (invented[0].person.as_str(), invented[0].seen_by),
            ("carol", 3)
        );
        // The torn line completes later.
        write(2, &torn[10..]);
        h.refresh().unwrap();
        assert_eq!(h.tables[&RobotId(2)].0, SimTime(1300));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
