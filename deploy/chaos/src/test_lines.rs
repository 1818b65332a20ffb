//! History lines for the checker's unit tests (history and gossip audit alike).

use protocol::{HistoryLine, LocationId, Record, RobotId, SimTime};

/// `person` sighted at location 1 at `at` (sim ms) by robot `by`.
pub fn rec(person: &str, at: u64, by: u32) -> Record {
    Record {
        person: person.into(),
        location: LocationId(1),
        seen_at: SimTime(at),
        seen_by: RobotId(by),
        signature: None,
    }
}

/// Robot `robot`'s table `records` at `at` (sim ms), written at `wall_ms`.
pub fn table(robot: u32, at: u64, wall_ms: u64, records: Vec<Record>) -> HistoryLine {
    HistoryLine {
        robot: RobotId(robot),
        wall_ms,
        at: SimTime(at),
        records,
        gossip: None,
    }
}
