//! Events -> detection and propagation times. One implementation for both run modes.
//!
//! An *event* is a person entering a room (corridor entries are not events; events in the last
//! `excluded_tail_ms` of the run are left out, as in the paper). For each event we measure, in
//! seconds after it:
//! - `detect`: the first time a robot holds a record of it from its own camera;
//! - `reach[i]`: the first time at least `LEVELS[i]` of the swarm *simultaneously* hold a record of
//!   it (same person, that location, `seen_at` at or after the event and before the person's next
//!   move: a robot can only photograph who is there).
//!
//! By default an event superseded by the person's next move before a level is reached never
//! reaches it; under [`Cutoff::None`] the records taken during the stay may still spread after it.

use crate::trace::Trace;
use protocol::{LocationId, MoveEvent, PersonId, Record, RobotId, SimTime};
use std::collections::HashSet;

/// Propagation levels, as fractions of the swarm.
pub const LEVELS: [f64; 3] = [0.25, 0.5, 0.75];

/// The paper excludes events in the last 180 s: too little time to propagate.
pub const DEFAULT_EXCLUDED_TAIL_MS: u64 = 180_000;

#[derive(Debug, Clone, PartialEq)]
pub struct EventOutcome {
    pub person: PersonId,
    pub location: LocationId,
    pub t_event: SimTime,
    /// Seconds from the event to the first direct detection.
    pub detect: Option<f64>,
    /// Seconds from the event until each of `LEVELS` of the swarm held it.
    pub reach: [Option<f64>; 3],
}

/// Robots needed for a level: `ceil(level * robots)`, at least one.
pub fn robots_needed(level: f64, robots: usize) -> usize {
    ((level * robots as f64) - 1e-9).ceil().max(1.0) as usize
}

/// Whether `record` tells of event `m`: the same person, in the room entered, photographed
/// during that stay (at or after the entry, before `left_at`, the person's next move). A later
/// return to the same room is another event, and never completes this one.
pub fn holds(record: &Record, m: &MoveEvent, left_at: SimTime) -> bool {
    record.person == m.person
        && record.location == m.to
        && record.seen_at >= m.at
        && record.seen_at < left_at
}

/// When an event stops counting: the paper does not say.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Cutoff {
    /// At the person's next move (a delay longer than the stay is impossible): the default.
    #[default]
    NextMove,
    /// Never: awareness of the old room may still spread after the person left it (the paper's
    /// "typically 250 s", longer than the 200 s a person stays, suggests this reading).
    None,
}

impl Cutoff {
    /// The other reading.
    pub fn other(self) -> Cutoff {
        match self {
            Cutoff::NextMove => Cutoff::None,
            Cutoff::None => Cutoff::NextMove,
        }
    }

    /// How the report names it.
    pub fn describe(self) -> &'static str {
        match self {
            Cutoff::NextMove => "an event ends at the person's next move",
            Cutoff::None => "an event never ends (--no-cutoff)",
        }
    }
}

/// Evaluate every event of a run, each ending at the person's next move.
pub fn evaluate(
    trace: &Trace,
    is_room: impl Fn(LocationId) -> bool,
    excluded_tail_ms: u64,
) -> Vec<EventOutcome> {
    evaluate_with(trace, is_room, excluded_tail_ms, Cutoff::NextMove)
}

/// Evaluate every event of a run under either reading of when an event ends.
pub fn evaluate_with(
    trace: &Trace,
    is_room: impl Fn(LocationId) -> bool,
    excluded_tail_ms: u64,
    cutoff: Cutoff,
) -> Vec<EventOutcome> {
    let mut beliefs: Vec<&crate::trace::BeliefUpdate> = trace.beliefs.iter().collect();
    beliefs.sort_by_key(|b| b.at); // stable: ties keep their recorded order
    let last_event = trace.duration.saturating_sub(SimTime(excluded_tail_ms));
    let needed: Vec<usize> = LEVELS
        .iter()
        .map(|l| robots_needed(*l, trace.robots))
        .collect();
    let mut out = Vec::new();
    for (k, m) in trace.moves.iter().enumerate() {
        if !is_room(m.to) || m.at > last_event {
            continue;
        }
        let left_at = trace.moves[k + 1..]
            .iter()
            .find(|n| n.person == m.person)
            .map_or(SimTime(u64::MAX), |n| n.at);
        let superseded = match cutoff {
            Cutoff::None => SimTime(u64::MAX),
            Cutoff::NextMove => left_at,
        };
        let start = beliefs.partition_point(|b| b.at < m.at);
        let mut holders: HashSet<RobotId> = HashSet::new();
        let mut detect = None;
        let mut reach = [None; 3];
        let delay = |t: SimTime| t.saturating_sub(m.at).as_secs_f64();
        for b in beliefs[start..].iter().take_while(|b| b.at < superseded) {
            let rec = b.records.iter().find(|r| r.person == m.person);
            if rec.is_some_and(|r| holds(r, m, left_at)) {
                holders.insert(b.robot);
                if detect.is_none() && rec.is_some_and(|r| r.seen_by == b.robot) {
                    detect = Some(delay(b.at));
                }
            } else {
                holders.remove(&b.robot);
            }
            for (level, need) in reach.iter_mut().zip(&needed) {
                if level.is_none() && holders.len() >= *need {
                    *level = Some(delay(b.at));
                }
            }
            if reach[2].is_some() && detect.is_some() {
                break;
            }
        }
        out.push(EventOutcome {
            person: m.person.clone(),
            location: m.to,
            t_event: m.at,
            detect,
            reach,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::BeliefUpdate;
    use protocol::{MoveEvent, Record};

    const CORRIDOR: LocationId = LocationId(0);
    const ROOM1: LocationId = LocationId(1);
    const ROOM2: LocationId = LocationId(2);

    fn mv(at_s: u64, p: &str, from: LocationId, to: LocationId) -> MoveEvent {
        MoveEvent {
            at: SimTime(at_s * 1000),
            person: p.into(),
            from,
            to,
        }
    }

    fn bel(at_s: u64, robot: u32, recs: &[(&str, LocationId, u64, u32)]) -> BeliefUpdate {
        BeliefUpdate {
            at: SimTime(at_s * 1000),
            robot: RobotId(robot),
            records: recs
                .iter()
                .map(|(p, l, t, by)| Record {
                    person: (*p).into(),
                    location: *l,
                    seen_at: SimTime(t * 1000),
                    seen_by: RobotId(*by),
                    signature: None,
                })
                .collect(),
        }
    }

    fn eval(t: &Trace) -> Vec<EventOutcome> {
        evaluate(t, |l| l != CORRIDOR, DEFAULT_EXCLUDED_TAIL_MS)
    }

    #[test]
    fn without_the_cutoff_an_event_outlives_the_stay() {
        // Ann stays 50 s in room 1; the news reaches the second robot 20 s after she left.
        let trace = Trace {
            robots: 4,
            duration: SimTime(600_000),
            moves: vec![
                mv(100, "ann", CORRIDOR, ROOM1),
                mv(150, "ann", ROOM1, CORRIDOR),
            ],
            beliefs: vec![
                bel(110, 1, &[("ann", ROOM1, 110, 1)]),
                bel(170, 2, &[("ann", ROOM1, 110, 1)]),
            ],
        };
        let cut = eval(&trace);
        assert_eq!(cut[0].reach, [Some(10.0), None, None]);
        let uncut = evaluate_with(
            &trace,
            |l| l != CORRIDOR,
            DEFAULT_EXCLUDED_TAIL_MS,
            Cutoff::None,
        );
        assert_eq!(uncut[0].detect, Some(10.0));
        assert_eq!(uncut[0].reach, [Some(10.0), Some(70.0), None]);
    }

    #[test]
    fn a_return_to_the_same_room_never_completes_the_earlier_event() {
        // Bob is in room 1 from 160 to 200 s, unseen; he comes back at 240 s and is seen at 274 s.
        let trace = Trace {
            robots: 4,
            duration: SimTime(600_000),
            moves: vec![
                mv(160, "bob", CORRIDOR, ROOM1),
                mv(200, "bob", ROOM1, CORRIDOR),
                mv(240, "bob", CORRIDOR, ROOM1),
            ],
            beliefs: vec![
                bel(274, 1, &[("bob", ROOM1, 274, 1)]),
                bel(290, 2, &[("bob", ROOM1, 274, 1)]),
            ],
        };
        for cutoff in [Cutoff::NextMove, Cutoff::None] {
            let out = evaluate_with(&trace, |l| l != CORRIDOR, DEFAULT_EXCLUDED_TAIL_MS, cutoff);
            assert_eq!(out.len(), 2);
            assert_eq!(out[0].detect, None, "{cutoff:?}: seen after he left");
            assert_eq!(out[0].reach, [None; 3], "{cutoff:?}");
            assert_eq!(
                out[1].detect,
                Some(34.0),
                "{cutoff:?}: the re-entry is its own event"
            );
            assert_eq!(out[1].reach, [Some(34.0), Some(50.0), None], "{cutoff:?}");
        }
    }

    #[test]
    fn levels_round_up() {
        assert_eq!(robots_needed(0.25, 4), 1);
        assert_eq!(robots_needed(0.25, 12), 3);
        assert_eq!(robots_needed(0.5, 8), 4);
        assert_eq!(robots_needed(0.75, 4), 3);
        assert_eq!(robots_needed(0.75, 10), 8);
    }

    #[test]
    fn detection_then_propagation_to_each_level() {
        // 4 robots: the levels need 1, 2 and 3 robots.
        let trace = Trace {
            robots: 4,
            duration: SimTime(600_000),
            moves: vec![mv(100, "ann", CORRIDOR, ROOM1)],
            beliefs: vec![
                bel(90, 0, &[("ann", CORRIDOR, 90, 0)]), // before the event: irrelevant
                bel(110, 1, &[("ann", ROOM1, 110, 1)]),  // robot 1 sees her: detect + 25 %
                bel(130, 2, &[("ann", ROOM1, 110, 1)]),  // gossip: 2 robots = 50 %
                bel(150, 3, &[("ann", ROOM1, 110, 1)]),  // 3 robots = 75 %
            ],
        };
        let out = eval(&trace);
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].detect, Some(10.0));
        assert_eq!(out[0].reach, [Some(10.0), Some(30.0), Some(50.0)]);
    }

    #[test]
    fn holding_must_be_simultaneous_and_records_must_postdate_the_event() {
        let trace = Trace {
            robots: 4,
            duration: SimTime(600_000),
            moves: vec![mv(100, "ann", CORRIDOR, ROOM1)],
            beliefs: vec![
                // A stale record of the same room from before the event does not count.
                bel(105, 0, &[("ann", ROOM1, 50, 0)]),
                bel(110, 1, &[("ann", ROOM1, 110, 1)]),
                // Robot 1 then believes a wrong sighting elsewhere: it no longer holds the event.
                bel(120, 1, &[("ann", ROOM2, 120, 3)]),
                bel(130, 2, &[("ann", ROOM1, 110, 1)]),
            ],
        };
        let out = eval(&trace);
        assert_eq!(out[0].detect, Some(10.0));
        assert_eq!(out[0].reach[0], Some(10.0));
        assert_eq!(out[0].reach[1], None, "never two holders at once");
    }

    #[test]
    fn relayed_records_are_not_detections_and_superseded_events_stop() {
        let trace = Trace {
            robots: 4,
            duration: SimTime(600_000),
            moves: vec![
                mv(100, "ann", CORRIDOR, ROOM1),
                mv(200, "ann", ROOM1, CORRIDOR),
                mv(210, "ann", CORRIDOR, ROOM2),
            ],
            beliefs: vec![
                // Robot 2 holds a record seen by robot 1 (whose own belief we never got): not a
                // direct detection, but it does count for propagation.
                bel(140, 2, &[("ann", ROOM1, 120, 1)]),
                // After she left ROOM1 at 200, holding the old record no longer counts.
                bel(205, 3, &[("ann", ROOM1, 120, 1)]),
                bel(230, 0, &[("ann", ROOM2, 230, 0)]),
            ],
        };
        let out = eval(&trace);
        assert_eq!(out.len(), 2, "the corridor entry is not an event");
        assert_eq!(out[0].detect, None);
        assert_eq!(out[0].reach, [Some(40.0), None, None]);
        assert_eq!(out[1].location, ROOM2);
        assert_eq!(out[1].detect, Some(20.0));
    }

    #[test]
    fn events_in_the_excluded_tail_are_dropped() {
        let trace = Trace {
            robots: 4,
            duration: SimTime(600_000),
            moves: vec![
                mv(420, "ann", CORRIDOR, ROOM1),
                mv(421, "bob", CORRIDOR, ROOM2),
            ],
            beliefs: vec![],
        };
        let out = eval(&trace);
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].person, "ann".into());
        assert_eq!(out[0].detect, None);
    }
}
