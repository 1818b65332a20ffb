//! The history checker's audit of what was said: every agent writes down each gossip message
//! it sends (before it goes out) and each it takes in (just before the table it led to), as a
//! digest of the records (`protocol::GossipNote`). From those lines, against the tables the
//! same histories hold:
//! - **unsaid**: a robot gossiped a table it never held (no table of its history has the
//!   message's digest);
//! - **forged**: a robot took in a message in the name of a robot of the swarm that never said
//!   it (altered on the way, or sent by someone else under its id);
//! - **unmerged**: a robot took in a message and refused none of its records, yet the table it
//!   held after does not hold each of them (or a fresher record of the person).
//!
//! Senders without a history (the harness's phantom and hostile robots) are not audited. A line
//! is judged once its sender's history has moved past it: a said line is written before the
//! message goes out, so once the sender wrote anything later than a heard line, a said line
//! for it would be there; a gossiped table is logged by the beliefs task before the round (or
//! within 2 s, when the disk is slow), so once that task wrote a line [`GRACE_MS`] after a said
//! line, its table would be there.

use super::history::Violation;
use protocol::{records_digest, GossipWay, HistoryLine, Record, RobotId, SimTime};
use std::collections::{HashMap, HashSet};

/// Wall ms of the sender's own progress after which a said line's table must be logged.
const GRACE_MS: u64 = 2_500;
/// Wall ms of a robot's own progress after which its older tables are forgotten (its latest
/// said one is kept): bounded memory over a long soak.
const KEEP_TABLES_MS: u64 = 120_000;

/// A heard message whose sender's table was not known yet when it was read.
struct Merge {
    receiver: u32,
    sender: u32,
    digest: u64,
    at: SimTime,
    wall_ms: u64,
    /// The receiver's table right after taking it in.
    after: Vec<Record>,
}

#[derive(Default)]
pub struct GossipAudit {
    /// Robots that keep a history (only their names are audited).
    writers: HashSet<u32>,
    /// The tables each robot logged (by digest), with when.
    tables: HashMap<(u32, u64), (u64, Vec<Record>)>,
    said: HashSet<(u32, u64)>,
    /// Said lines not matched to a table yet: (robot, digest, at, wall ms).
    said_open: Vec<(u32, u64, SimTime, u64)>,
    /// Heard lines whose sender's said line is not seen yet: (receiver, sender, digest, at, wall ms).
    heard_open: Vec<(u32, u32, u64, SimTime, u64)>,
    merges: Vec<Merge>,
    /// Each writer's newest line (any), and newest table or heard line (its beliefs task), wall ms.
    newest_of: HashMap<u32, u64>,
    newest_logged_of: HashMap<u32, u64>,
    /// Each robot's newest said digest, and the simulated time it was sent at.
    latest_said: HashMap<u32, u64>,
    latest_said_at: HashMap<u32, SimTime>,
    /// Violations found as lines came, not reported yet.
    found: Vec<Violation>,
    pub said_lines: u64,
    pub heard_lines: u64,
}

fn violation(kind: &str, robots: Vec<u32>, sender: u32, at: SimTime, person: &str) -> Violation {
    Violation {
        kind: kind.into(),
        person: person.into(),
        robots,
        seen_by: sender,
        location: 0,
        seen_at_ms: at.0,
    }
}

/// The first record of `told` that `after` holds neither as is nor fresher.
fn missing<'a>(told: &'a [Record], after: &[Record]) -> Option<&'a Record> {
    told.iter().find(|s| {
        after
            .iter()
            .find(|h| h.person == s.person)
            .is_none_or(|h| h.freshness_cmp(s).is_lt())
    })
}

impl GossipAudit {
    /// A line of robot `h.robot`'s history; `held` is that robot's table before it.
    pub fn add(&mut self, h: &HistoryLine, held: Option<&Vec<Record>>) {
        let r = h.robot.0;
        self.writers.insert(r);
        let newest = self.newest_of.entry(r).or_default();
        *newest = (*newest).max(h.wall_ms);
        if h.gossip.is_none_or(|n| n.way == GossipWay::Heard) {
            let logged = self.newest_logged_of.entry(r).or_default();
            *logged = (*logged).max(h.wall_ms);
        }
        let Some(n) = h.gossip else {
            self.table(r, h);
            return;
        };
        if n.way == GossipWay::Said {
            self.said_lines += 1;
            self.said.insert((r, n.digest));
            self.latest_said.insert(r, n.digest);
            let at = self.latest_said_at.entry(r).or_default();
            *at = (*at).max(h.at);
            if !n.unlogged {
                self.said_open.push((r, n.digest, h.at, h.wall_ms));
            }
            return;
        }
        self.heard_lines += 1;
        // A heard line carries the table it led to, or none if it changed nothing.
        let after = if h.records.is_empty() {
            held.cloned().unwrap_or_default()
        } else {
            self.table(r, h);
            h.records.clone()
        };
        if n.sender.0 != r {
            self.heard_open
                .push((r, n.sender.0, n.digest, h.at, h.wall_ms));
        }
        if n.refused == 0 {
            let m = Merge {
                receiver: r,
                sender: n.sender.0,
                digest: n.digest,
                at: h.at,
                wall_ms: h.wall_ms,
                after,
            };
            if !self.judge(&m) {
                self.merges.push(m);
            }
        }
    }

    fn table(&mut self, r: u32, h: &HistoryLine) {
        self.tables.insert(
            (r, records_digest(&h.records)),
            (h.wall_ms, h.records.clone()),
        );
    }

    /// Judge a merge whose sender's table is known (false: not known yet).
    fn judge(&mut self, m: &Merge) -> bool {
        let Some((_, told)) = self.tables.get(&(m.sender, m.digest)) else {
            return false;
        };
        if let Some(s) = missing(told, &m.after) {
            let v = violation("unmerged", vec![m.receiver], m.sender, m.at, &s.person.0);
            self.found.push(v);
        }
        true
    }

    /// What the lines read so far show, each reported once: lines whose sender has not moved
    /// past them yet are kept for the next call.
    pub fn violations(&mut self) -> Vec<Violation> {
        let mut out = std::mem::take(&mut self.found);
        let wall_of = |map: &HashMap<u32, u64>, r: u32| map.get(&r).copied().unwrap_or(0);
        let (newest, logged) = (&self.newest_of, &self.newest_logged_of);
        let tables_known = &self.tables;
        self.said_open.retain(|&(r, d, at, wall)| {
            if tables_known.contains_key(&(r, d)) {
                return false;
            }
            if wall_of(logged, r) > wall + GRACE_MS {
                out.push(violation("unsaid", vec![r], r, at, ""));
                return false;
            }
            true
        });
        let (writers, said) = (&self.writers, &self.said);
        self.heard_open.retain(|&(r, s, d, at, wall)| {
            if !writers.contains(&s) || said.contains(&(s, d)) {
                return false;
            }
            if wall_of(newest, s) > wall {
                out.push(violation("forged", vec![r], s, at, ""));
                return false;
            }
            true
        });
        for m in std::mem::take(&mut self.merges) {
            if !self.writers.contains(&m.sender) || self.judge(&m) {
                continue;
            }
            // Never held: reported as unsaid or forged; else its table is still to come.
            if wall_of(&self.newest_logged_of, m.sender) <= m.wall_ms + GRACE_MS {
                self.merges.push(m);
            }
        }
        out.extend(std::mem::take(&mut self.found));
        // Forget old tables, but each robot's latest said one (what `untold` reads).
        let (newest, latest) = (&self.newest_of, &self.latest_said);
        self.tables.retain(|(r, d), (wall, _)| {
            latest.get(r) == Some(d) || *wall + KEEP_TABLES_MS > wall_of(newest, *r)
        });
        out
    }

    /// Every robot of `live` has said something sent after `t`: what it told up to `t` is in
    /// the lines read (a said line is written as the message goes out).
    pub fn said_after(&self, live: &[RobotId], t: SimTime) -> bool {
        live.iter()
            .all(|r| self.latest_said_at.get(&r.0).is_some_and(|at| *at > t))
    }

    /// Every live robot said (its latest gossip carries) each of the `owed` sightings, or a
    /// fresher record: the swarm's agreement checked from what its robots told, not only from
    /// what they hold.
    pub fn untold(&self, live: &[RobotId], owed: &[Record]) -> Vec<Violation> {
        let mut out = Vec::new();
        for robot in live {
            let told = self
                .latest_said
                .get(&robot.0)
                .and_then(|d| self.tables.get(&(robot.0, *d)))
                .map(|(_, t)| t);
            for s in owed {
                let said = told.is_some_and(|t| {
                    t.iter()
                        .any(|h| h.person == s.person && !h.freshness_cmp(s).is_lt())
                });
                if !said {
                    out.push(Violation {
                        kind: "untold".into(),
                        person: s.person.0.clone(),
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_lines::{rec, table};
    use protocol::GossipNote;

    fn note(
        robot: u32,
        at: u64,
        wall_ms: u64,
        way: GossipWay,
        sender: u32,
        of: &[Record],
    ) -> HistoryLine {
        HistoryLine {
            robot: RobotId(robot),
            wall_ms,
            at: SimTime(at),
            records: Vec::new(),
            gossip: Some(GossipNote {
                way,
                sender: RobotId(sender),
                digest: records_digest(of),
                records: of.len() as u32,
                refused: 0,
                unlogged: false,
            }),
        }
    }

    /// A heard line carrying the table it led to.
    fn heard_then(
        robot: u32,
        at: u64,
        wall_ms: u64,
        sender: u32,
        of: &[Record],
        after: Vec<Record>,
    ) -> HistoryLine {
        HistoryLine {
            records: after,
            ..note(robot, at, wall_ms, GossipWay::Heard, sender, of)
        }
    }

    /// Feeds lines as History does (each robot's table before the line beside it).
    fn feed(a: &mut GossipAudit, held: &mut HashMap<u32, Vec<Record>>, lines: &[HistoryLine]) {
        for h in lines {
            a.add(h, held.get(&h.robot.0));
            if h.gossip.is_none() || !h.records.is_empty() {
                held.insert(h.robot.0, h.records.clone());
            }
        }
    }

    #[test]
    fn an_honest_exchange_passes_and_every_lie_is_named() {
        let alice = vec![rec("alice", 1000, 0)];
        let (mut a, mut held) = (GossipAudit::default(), HashMap::new());
        feed(
            &mut a,
            &mut held,
            &[
                table(0, 1000, 0, alice.clone()),
                note(0, 1100, 10, GossipWay::Said, 0, &alice),
                table(1, 900, 0, vec![]),
                heard_then(1, 1150, 20, 0, &alice, alice.clone()),
                note(1, 1200, 30, GossipWay::Said, 1, &alice),
            ],
        );
        assert!(a.violations().is_empty());
        assert!(a.untold(&[RobotId(0), RobotId(1)], &alice).is_empty());
        // Caught up to 1100 ms: both said something sent later; not yet to 1150 (robot 0).
        let both = [RobotId(0), RobotId(1)];
        assert!(a.said_after(&both, SimTime(1099)));
        assert!(!a.said_after(&both, SimTime(1150)));
        assert!(!a.said_after(&[RobotId(7)], SimTime(0)), "never said");

        // Robot 2 takes robot 0's table in and keeps nothing; robot 3 hears robot 0 say what it
        // never said; robot 0 says a table it never held; robot 2 never tells alice.
        let bob = vec![rec("bob", 1300, 9)];
        let carol = vec![rec("carol", 1300, 9)];
        feed(
            &mut a,
            &mut held,
            &[
                table(2, 900, 40, vec![]),
                note(2, 1300, 40, GossipWay::Heard, 0, &alice),
                note(2, 1310, 41, GossipWay::Said, 2, &[]),
                note(3, 1300, 42, GossipWay::Heard, 0, &carol),
                note(0, 1400, 43, GossipWay::Said, 0, &bob),
                // Later lines: the grace for the ones above runs out.
                table(0, 9000, 10_000, alice.clone()),
            ],
        );
        let v = a.violations();
        let kinds: Vec<(&str, u32)> = v.iter().map(|v| (v.kind.as_str(), v.robots[0])).collect();
        assert!(kinds.contains(&("unmerged", 2)), "{v:?}");
        assert!(kinds.contains(&("forged", 3)), "{v:?}");
        assert!(kinds.contains(&("unsaid", 0)), "{v:?}");
        assert_eq!(v.len(), 3, "{v:?}");
        assert!(a.violations().is_empty(), "each reported once");
        let untold = a.untold(&[RobotId(1), RobotId(2)], &alice);
        assert_eq!(untold.len(), 1, "{untold:?}");
        assert_eq!(
            (untold[0].kind.as_str(), untold[0].robots[0]),
            ("untold", 2)
        );
    }

    #[test]
    fn a_message_with_refused_records_or_from_a_stranger_is_not_audited() {
        let alice = vec![rec("alice", 1000, 0)];
        let (mut a, mut held) = (GossipAudit::default(), HashMap::new());
        let mut refused = note(1, 1150, 20, GossipWay::Heard, 0, &alice);
        if let Some(n) = refused.gossip.as_mut() {
            n.refused = 1;
        }
        feed(
            &mut a,
            &mut held,
            &[
                table(0, 1000, 0, alice.clone()),
                note(0, 1100, 10, GossipWay::Said, 0, &alice),
                table(1, 900, 0, vec![]),
                refused,
                note(1, 1160, 21, GossipWay::Heard, 5000, &alice),
                table(1, 9000, 10_000, vec![]),
            ],
        );
        assert!(a.violations().is_empty());
    }
}
