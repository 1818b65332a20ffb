//! What the viewer knows, folded from the swarm's messages: robots (pose, records, last gossip),
//! the people's true whereabouts, and each move event with its detection and 25 / 50 / 75 %
//! propagation marks. The marks come from `swarm_sim::metrics`, the code that scores the run's
//! report, so the timeline and the report of a run agree. No clock and no I/O: the server feeds
//! it messages and the wall time, and renders snapshots.

use protocol::{
    Belief, Clock, FloorPlan, Gossip, MoveEvent, PersonId, PoseReport, Record, RobotId, SimTime,
    TruthPeople,
};
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;
use swarm_sim::metrics::{self, EventOutcome};
use swarm_sim::{BeliefUpdate, Trace};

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
}

#[derive(Debug)]
pub struct LiveState {
    plan: std::sync::Arc<FloorPlan>,
    pub robots_expected: usize,
    pub range: f64,
    clock: Option<Clock>,
    robots: BTreeMap<RobotId, RobotView>,
    truth: Option<TruthPeople>,
    /// The timeline's moves (the last [`TIMELINE`]) and the belief changes since the oldest,
    /// as the metrics read them.
    trace: Trace,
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
            trace: Trace::default(),
        }
    }

    fn name(&self, l: protocol::LocationId) -> String {
        self.plan
            .locations
            .get(l.0 as usize)
            .map_or_else(|| format!("#{}", l.0), |x| x.name.clone())
    }

    /// The swarm's size as the metrics count it.
    fn swarm_size(&self) -> usize {
        self.robots_expected.max(self.robots.len()).max(1)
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

    /// Gossip from `g.sender`, heard at wall time `at`.
    pub fn gossip(&mut self, g: &Gossip, at: Instant) {
        // Phantom senders (chaos tests, bad input) are not robots of this run.
        if (g.sender.0 as usize) < self.robots_expected.max(1) * 4 {
            if let Some(r) = self.robots.get_mut(&g.sender) {
                r.last_gossip = Some(at);
            }
        }
    }

    pub fn truth(&mut self, t: TruthPeople) {
        self.truth = Some(t);
    }

    pub fn moved(&mut self, m: MoveEvent) {
        let at = self.trace.moves.partition_point(|x| x.at <= m.at);
        self.trace.moves.insert(at, m);
        let excess = self.trace.moves.len().saturating_sub(TIMELINE);
        self.trace.moves.drain(..excess);
        // Beliefs older than the oldest event kept can no longer mark anything.
        if let Some(oldest) = self.trace.moves.first().map(|m| m.at) {
            self.trace.beliefs.retain(|b| b.at >= oldest);
        }
    }

    pub fn belief(&mut self, b: Belief) {
        self.robots.entry(b.robot).or_default().records = b.records.clone();
        if self.trace.moves.first().is_some_and(|m| b.at >= m.at) {
            self.trace.beliefs.push(BeliefUpdate::from(b));
        }
    }

    /// The timeline, newest first: each event's marks as the run's report will score them.
    fn events(&mut self) -> Vec<EventView> {
        let last_move = self.trace.moves.last().map_or(SimTime::ZERO, |m| m.at);
        let now = self.clock.map_or(last_move, |c| c.now.max(last_move));
        self.trace.robots = self.swarm_size();
        self.trace.duration = now;
        // Every event so far counts while the run goes on (the report leaves out its last 180 s).
        let outcomes = metrics::evaluate(&self.trace, |l| self.plan.is_room(l), 0);
        let n = self.swarm_size() as f64;
        self.trace
            .moves
            .iter()
            .enumerate()
            .rev()
            .map(|(k, m)| {
                let closed = self.trace.moves[k + 1..]
                    .iter()
                    .any(|n| n.person == m.person);
                let outcome: Option<&EventOutcome> = outcomes
                    .iter()
                    .find(|o| o.person == m.person && o.t_event == m.at && o.location == m.to);
                // An open event: the person is still in the room.
                let knowing = if closed {
                    0.0
                } else {
                    self.robots
                        .values()
                        .filter(|r| {
                            r.records
                                .iter()
                                .any(|rec| metrics::holds(rec, m, SimTime(u64::MAX)))
                        })
                        .count() as f64
                        / n
                };
                let mark = |i: usize| outcome.and_then(|o| o.reach[i]);
                EventView {
                    person: m.person.0.clone(),
                    to: self.name(m.to),
                    room: self.plan.is_room(m.to),
                    at_s: m.at.as_secs_f64(),
                    detect_s: outcome.and_then(|o| o.detect),
                    p25_s: mark(0),
                    p50_s: mark(1),
                    p75_s: mark(2),
                    knowing,
                    closed,
                }
            })
            .collect()
    }

    /// What the page shows, at wall time `wall_now`.
    pub fn snapshot(&mut self, wall_now: Instant) -> Snapshot {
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
                    gossip_ms_ago: r
                        .last_gossip
                        .map(|t| wall_now.saturating_duration_since(t).as_millis() as u64),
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
            events: self.events(),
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
            signature: None,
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
        let e = &s.snapshot(Instant::now()).events[0];
        assert_eq!(e.detect_s, Some(2.0));
        assert_eq!(e.p25_s, Some(2.0));
        assert_eq!(e.p50_s, Some(5.0));
        assert_eq!(e.p75_s, None);
        assert_eq!(e.knowing, 0.5);
        assert_eq!(s.snapshot(Instant::now()).robots.len(), 4);
        // A relayed record is not a detection, whatever the fraction (the report's rule).
        s.moved(MoveEvent {
            at: SimTime(20_000),
            person: PersonId("bob".into()),
            from: LocationId(0),
            to: LocationId(2),
        });
        s.belief(belief(3, 21_000, vec![rec("bob", 2, 20_500, 1)]));
        let e = &s.snapshot(Instant::now()).events[0];
        assert_eq!(
            (e.person.as_str(), e.detect_s, e.p25_s),
            ("bob", None, Some(1.0))
        );
    }
}
