//! What a run leaves behind for the metrics: the truth (people's moves) and every robot's belief
//! changes. Both run modes (in-process and distributed) produce this same shape.

use protocol::{Belief, MoveEvent, Record, RobotId, SimTime};

/// Robot `robot`'s whole table became `records` at `at`.
#[derive(Debug, Clone, PartialEq)]
pub struct BeliefUpdate {
    pub at: SimTime,
    pub robot: RobotId,
    pub records: Vec<Record>,
}

impl From<Belief> for BeliefUpdate {
    fn from(b: Belief) -> Self {
        BeliefUpdate {
            at: b.at,
            robot: b.robot,
            records: b.records,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    /// Swarm size (the denominator of the propagation levels).
    pub robots: usize,
    /// Length of the run.
    pub duration: SimTime,
    /// Every move of every person, in time order.
    pub moves: Vec<MoveEvent>,
    /// Belief changes in time order (ties in any order).
    pub beliefs: Vec<BeliefUpdate>,
}
