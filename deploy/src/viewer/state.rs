//! What the viewer knows, folded from the swarm's messages: robots (pose, records, last gossip),
//! the people's true whereabouts, and each move event with its detection and 25 / 50 / 75 %
//! propagation marks as they happen. Pure: the server feeds it and renders snapshots.

use protocol::{
    Belief, Clock, FloorPlan, Gossip, MoveEvent, PersonId, PoseReport, Record, RobotId, SimTime,
    TruthPeople,
};
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;

/// Events kept for the timeline.
const TIMELINE: usize = 40;

#[derive(Debug, Default)]
struct RobotView {
    pose: Option<(f64, f64, f64)>,
    records: Vec<Record>,
    last_gossip: Option<Instant>,
}

#[derive(Debug, Clone, Serialize)]
pub struct EventView {
    pub person: String,
    pub to: String,
    pub room: bool,
    pub at_s: f64,
    pub detect_s: Option<f64>,
    pub p25_s: Option<f64>,
    pub p50_s: Option<f64>,
    pub p75_s: Option<f64>,
    /// Fraction of the swarm that knows this location now (while it is the person's latest).
    pub knowing: f64,
    /// Superseded by the person's next move.
    pub closed: bool,
    #[serde(skip)]
    person_id: PersonId,
    #[serde(skip)]
    location: protocol::LocationId,
    #[serde(skip)]
    at: SimTime,
}

#[derive(Debug)]
pub struct LiveState {
    plan: std::sync::Arc<FloorPlan>,
    pub robots_expected: usize,
    pub range: f64,
    clock: Option<Clock>,
    robots: BTreeMap<RobotId, RobotView>,
    truth: Option<TruthPeople>,
    events: Vec<EventView>,
}

#[derive(Debug, Serialize)]
pub struct RecordView {
    pub person: String,
    pub location: String,
    pub age_s: f64,
    pub seen_by: u32,
    /// The record names where the person truly is now.
    pub current: bool,
}

#[derive(Debug, Serialize)]
pub struct RobotSnapshot {
    pub id: u32,
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub gossip_ms_ago: Option<u64>,
    pub records: Vec<RecordView>,
}

#[derive(Debug, Serialize)]
pub struct PersonSnapshot {
    pub person: String,
    pub location: String,
    pub x: f64,
    pub y: f64,
    /// Fraction of the robots whose record puts the person where they truly are.
    pub known_fraction: f64,
}

#[derive(Debug, Serialize)]
pub struct Snapshot {
    pub now_s: f64,
    pub speed: f64,
    pub paused: bool,
    pub range: f64,
    pub robots_expected: usize,
    pub robots: Vec<RobotSnapshot>,
    pub people: Vec<PersonSnapshot>,
    pub events: Vec<EventView>,
}

impl LiveState {
    pub fn new(plan: std::sync::Arc<FloorPlan>, robots_expected: usize, range: f64) -> LiveState {
        LiveState {
            plan,
            robots_expected,
            range,
            clock: None,
            robots: BTreeMap::new(),
            truth: None,
            events: Vec::new(),
        }
    }

    fn name(&self, l: protocol::LocationId) -> String {
        self.plan
            .locations
            .get(l.0 as usize)
            .map_or_else(|| format!("#{}", l.0), |x| x.name.clone())
    }

    pub fn clock(&mut self, c: Clock) {
        self.clock = Some(c);
    }

    pub fn pose(&mut self, p: PoseReport) {
        let pose = p.pose;
        if [pose.x, pose.y, pose.theta].iter().all(|v| v.is_finite()) {
            self.robots.entry(p.robot).or_default().pose = Some((pose.x, pose.y, pose.theta));
        }
    }

    pub fn gossip(&mut self, g: &Gossip) {
        // Phantom senders (chaos tests, bad input) are not robots of this run.
        if (g.sender.0 as usize) < self.robots_expected.max(1) * 4 {
            if let Some(r) = self.robots.get_mut(&g.sender) {
                r.last_gossip = Some(Instant::now());
            }
        }
    }

    pub fn truth(&mut self, t: TruthPeople) {
        self.truth = Some(t);
    }

    pub fn moved(&mut self, m: MoveEvent) {
        for e in self.events.iter_mut().filter(|e| e.person_id == m.person) {
            e.closed = true;
        }
        self.events.push(EventView {
            person: m.person.0.clone(),
            to: self.name(m.to),
            room: self.plan.is_room(m.to),
            at_s: m.at.as_secs_f64(),
            detect_s: None,
            p25_s: None,
            p50_s: None,
            p75_s: None,
            knowing: 0.0,
            closed: false,
            person_id: m.person,
            location: m.to,
            at: m.at,
        });
        let excess = self.events.len().saturating_sub(TIMELINE);
        self.events.drain(..excess);
    }

    pub fn belief(&mut self, b: Belief) {
        let at = b.at.as_secs_f64();
        self.robots.entry(b.robot).or_default().records = b.records;
        let n = self.robots_expected.max(self.robots.len()).max(1) as f64;
        for i in 0..self.events.len() {
            if self.events[i].closed {
                continue;
            }
            let (person, location, since) = {
                let e = &self.events[i];
                (e.person_id.clone(), e.location, e.at)
            };
            let knowing = self
                .robots
                .values()
                .filter(|r| {
                    r.records.iter().any(|rec| {
                        rec.person == person && rec.location == location && rec.seen_at >= since
                    })
                })
                .count() as f64
                / n;
            let e = &mut self.events[i];
            e.knowing = knowing;
            if knowing > 0.0 && e.detect_s.is_none() {
                e.detect_s = Some(at - e.at_s);
            }
            for (mark, q) in [
                (&mut e.p25_s, 0.25),
                (&mut e.p50_s, 0.5),
                (&mut e.p75_s, 0.75),
            ] {
                if knowing >= q && mark.is_none() {
                    *mark = Some(at - e.at_s);
                }
            }
        }
    }

    pub fn snapshot(&self) -> Snapshot {
        let now = self.clock.map_or(SimTime::ZERO, |c| c.now);
        let truth_of = |p: &PersonId| {
            self.truth
                .as_ref()
                .and_then(|t| t.people.iter().find(|s| &s.person == p))
                .map(|s| s.location)
        };
        let robots: Vec<RobotSnapshot> = self
            .robots
            .iter()
            .filter_map(|(id, r)| {
                let (x, y, theta) = r.pose?;
                Some(RobotSnapshot {
                    id: id.0,
                    x,
                    y,
                    theta,
                    gossip_ms_ago: r.last_gossip.map(|t| t.elapsed().as_millis() as u64),
                    records: r
                        .records
                        .iter()
                        .map(|rec| RecordView {
                            person: rec.person.0.clone(),
                            location: self.name(rec.location),
                            age_s: now.0.saturating_sub(rec.seen_at.0) as f64 / 1000.0,
                            seen_by: rec.seen_by.0,
                            current: truth_of(&rec.person) == Some(rec.location),
                        })
                        .collect(),
                })
            })
            .collect();
        let n = self.robots_expected.max(robots.len()).max(1) as f64;
        let people = self
            .truth
            .as_ref()
            .map(|t| {
                t.people
                    .iter()
                    .map(|s| PersonSnapshot {
                        person: s.person.0.clone(),
                        location: self.name(s.location),
                        x: s.x,
                        y: s.y,
                        known_fraction: self
                            .robots
                            .values()
                            .filter(|r| {
                                r.records
                                    .iter()
                                    .any(|rec| rec.person == s.person && rec.location == s.location)
                            })
                            .count() as f64
                            / n,
                    })
                    .collect()
            })
            .unwrap_or_default();
        Snapshot {
            now_s: now.as_secs_f64(),
            speed: self.clock.map_or(0.0, |c| c.speed),
            paused: self.clock.is_some_and(|c| c.speed == 0.0),
            range: self.range,
            robots_expected: self.robots_expected,
            robots,
            people,
            events: self.events.iter().rev().cloned().collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::{LocationId, Pose};

    fn rec(person: &str, loc: u16, at: u64, by: u32) -> Record {
        Record {
            person: PersonId(person.into()),
            location: LocationId(loc),
            seen_at: SimTime(at),
            seen_by: RobotId(by),
        }
    }

    #[test]
    fn marks_follow_the_fraction_that_knows() {
        let plan = std::sync::Arc::new(protocol::builtin_environment("A").unwrap());
        let mut s = LiveState::new(plan, 4, 2.5);
        for r in 0..4 {
            s.pose(PoseReport {
                robot: RobotId(r),
                at: SimTime(0),
                pose: Pose::new(1.0, 1.0, 0.0),
            });
        }
        s.moved(MoveEvent {
            at: SimTime(10_000),
            person: PersonId("alice".into()),
            from: LocationId(0),
            to: LocationId(1),
        });
        let belief = |robot: u32, at: u64, records: Vec<Record>| Belief {
            robot: RobotId(robot),
            at: SimTime(at),
            records,
        };
        s.belief(belief(0, 12_000, vec![rec("alice", 1, 11_000, 0)]));
        s.belief(belief(1, 15_000, vec![rec("alice", 1, 11_000, 0)]));
        // An old record of the same place does not count.
        s.belief(belief(2, 16_000, vec![rec("alice", 1, 1_000, 2)]));
        let e = &s.snapshot().events[0];
        assert_eq!(e.detect_s, Some(2.0));
        assert_eq!(e.p25_s, Some(2.0));
        assert_eq!(e.p50_s, Some(5.0));
        assert_eq!(e.p75_s, None);
        assert_eq!(e.knowing, 0.5);
        assert_eq!(s.snapshot().robots.len(), 4);
    }
}
