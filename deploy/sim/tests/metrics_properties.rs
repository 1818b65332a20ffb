//! Properties of the metric on random traces: every time it reports is backed by tables that
//! hold a sighting taken while the person was in that room, checked here independently of how
//! `evaluate_with` walks the trace.

use proptest::prelude::*;
use protocol::{LocationId, MoveEvent, PersonId, Record, RobotId, SimTime};
use swarm_sim::metrics::{evaluate_with, robots_needed, Cutoff, LEVELS};
use swarm_sim::trace::{BeliefUpdate, Trace};

const PEOPLE: [&str; 2] = ["ann", "bob"];
/// Location 0 is the corridor; 1..=3 are rooms.
const LOCATIONS: u16 = 4;

/// Random moves (people wander, often back into a room they left) and random tables, each
/// belief at its own instant so "the table at time t" is unambiguous.
fn trace() -> impl Strategy<Value = Trace> {
    let moves = prop::collection::vec((0..2usize, 1..60u64, 0..LOCATIONS), 1..12);
    let beliefs = prop::collection::vec(
        (
            1..40u64,
            0..6u32,
            prop::collection::vec((0..2usize, 0..LOCATIONS, 0..120u64, 0..6u32), 0..3),
        ),
        0..40,
    );
    (1..7usize, moves, beliefs).prop_map(|(robots, moves, beliefs)| {
        let mut t = 0;
        let mut at_of = [LocationId(0); 2];
        let mut out_moves = Vec::new();
        for (p, dt, to) in moves {
            t += dt * 1000;
            let to = LocationId(to);
            if to == at_of[p] {
                continue;
            }
            out_moves.push(MoveEvent {
                at: SimTime(t),
                person: PersonId(PEOPLE[p].into()),
                from: at_of[p],
                to,
            });
            at_of[p] = to;
        }
        let mut t = 0;
        let out_beliefs = beliefs
            .into_iter()
            .map(|(dt, robot, recs)| {
                t += dt * 1000 + 1;
                let mut records: Vec<Record> = Vec::new();
                for (p, loc, back_s, by) in recs {
                    if records.iter().any(|r| r.person.0 == PEOPLE[p]) {
                        continue; // one record per person, as a table holds
                    }
                    records.push(Record {
                        person: PersonId(PEOPLE[p].into()),
                        location: LocationId(loc),
                        seen_at: SimTime(t.saturating_sub(back_s * 1000)),
                        seen_by: RobotId(by % robots as u32),
                        signature: None,
                    });
                }
                BeliefUpdate {
                    at: SimTime(t),
                    robot: RobotId(robot % robots as u32),
                    records,
                }
            })
            .collect();
        Trace {
            robots,
            duration: SimTime(2_000_000),
            moves: out_moves,
            beliefs: out_beliefs,
        }
    })
}

/// Whether a record tells of the stay `[m.at, left)` in `m.to`.
fn of_the_stay(r: &Record, m: &MoveEvent, left: SimTime) -> bool {
    r.person == m.person && r.location == m.to && r.seen_at >= m.at && r.seen_at < left
}

/// Each robot's table as it stands at `t` (its latest belief at or before `t`).
fn tables_at(trace: &Trace, t: SimTime) -> Vec<(RobotId, &[Record])> {
    let mut tables: Vec<(RobotId, &[Record])> = Vec::new();
    for b in trace.beliefs.iter().filter(|b| b.at <= t) {
        tables.retain(|(r, _)| *r != b.robot);
        tables.push((b.robot, &b.records));
    }
    tables
}

proptest! {
    #[test]
    fn no_time_is_set_by_a_sighting_taken_after_the_person_left(trace in trace()) {
        for cutoff in [Cutoff::NextMove, Cutoff::None] {
            let outcomes = evaluate_with(&trace, |l| l != LocationId(0), 0, cutoff);
            let events: Vec<(usize, &MoveEvent)> = trace
                .moves
                .iter()
                .enumerate()
                .filter(|(_, m)| m.to != LocationId(0))
                .collect();
            prop_assert_eq!(outcomes.len(), events.len());
            for (o, (k, m)) in outcomes.iter().zip(events) {
                let left = trace.moves[k + 1..]
                    .iter()
                    .find(|n| n.person == m.person)
                    .map_or(SimTime(u64::MAX), |n| n.at);
                let at = |d: f64| m.at.plus_ms((d * 1000.0).round() as u64);
                if let Some(d) = o.detect {
                    let t = at(d);
                    let b = trace.beliefs.iter().find(|b| b.at == t).expect("a belief then");
                    prop_assert!(
                        b.records.iter().any(|r| of_the_stay(r, m, left) && r.seen_by == b.robot),
                        "{cutoff:?}: detection of {m:?} at {t} not by a sighting of the stay"
                    );
                }
                for (level, reach) in LEVELS.iter().zip(o.reach) {
                    let Some(d) = reach else { continue };
                    let t = at(d);
                    if cutoff == Cutoff::NextMove {
                        prop_assert!(t < left, "reached {level} after the person left");
                    }
                    let holders = tables_at(&trace, t)
                        .iter()
                        .filter(|(_, recs)| recs.iter().any(|r| of_the_stay(r, m, left)))
                        .count();
                    prop_assert!(
                        holders >= robots_needed(*level, trace.robots),
                        "{cutoff:?}: {level} of {m:?} at {t} with {holders} holders"
                    );
                }
            }
        }
    }
}
