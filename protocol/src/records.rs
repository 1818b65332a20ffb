//! Records and the merge rule.
//!
//! The paper's rule: on receiving a record for a known person keep the most recent; append records of
//! unknown persons. We make it a last-writer-wins register per person with a *total* order on records
//! (`seen_at`, then `seen_by`, then `location`), so merging is a join on a semilattice: commutative,
//! associative and idempotent. Every robot that has heard the same records holds the same table,
//! whatever the order or duplication of the messages.

use crate::ids::{LocationId, PersonId, RobotId, SimTime};
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::collections::BTreeMap;

/// An ed25519 signature (64 bytes) over a record's content.
#[derive(Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Signature(pub Vec<u8>);

impl std::fmt::Debug for Signature {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let head: String = self.0.iter().take(4).map(|b| format!("{b:02x}")).collect();
        write!(f, "Signature({head}..)")
    }
}

/// "`person` was seen in `location` at `seen_at` by `seen_by`."
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Record {
    pub person: PersonId,
    pub location: LocationId,
    pub seen_at: SimTime,
    pub seen_by: RobotId,
    /// `seen_by`'s signature over the other fields, in a secure swarm (see `sighting`); not
    /// part of the merge order.
    pub signature: Option<Signature>,
}

impl Record {
    /// The order that decides which of two records of the same person wins: newer first, ties on the
    /// observer's id, then on the location (only a faulty robot reports two places at one instant,
    /// but the order must still be total for the merge to converge).
    pub fn freshness_cmp(&self, other: &Record) -> Ordering {
        (self.seen_at, self.seen_by, self.location).cmp(&(
            other.seen_at,
            other.seen_by,
            other.location,
        ))
    }
}

/// What a merge did with one incoming record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MergeOutcome {
    /// First record of this person.
    Inserted,
    /// Newer than the one held; replaced it.
    Replaced,
    /// Not newer than the one held; ignored.
    Kept,
    /// Refused without looking at the table.
    Rejected(RejectReason),
}

impl MergeOutcome {
    pub fn changed(self) -> bool {
        matches!(self, MergeOutcome::Inserted | MergeOutcome::Replaced)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RejectReason {
    /// Stamped later than `now + tolerance`: a robot with a broken clock must not freeze the swarm.
    FromTheFuture,
    /// Names a location the floor plan does not have.
    UnknownLocation,
}

/// One robot's knowledge: the freshest record per person.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordTable {
    records: BTreeMap<PersonId, Record>,
}

impl RecordTable {
    pub fn new() -> Self {
        Self::default()
    }

    /// The pure merge rule, no validation. This is the semilattice join.
    pub fn merge(&mut self, record: Record) -> MergeOutcome {
        match self.records.get_mut(&record.person) {
            None => {
                self.records.insert(record.person.clone(), record);
                MergeOutcome::Inserted
            }
            Some(held) if record.freshness_cmp(held) == Ordering::Greater => {
                *held = record;
                MergeOutcome::Replaced
            }
            Some(_) => MergeOutcome::Kept,
        }
    }

    /// Merge a record received from the outside: refuse it when stamped more than
    /// `future_tolerance_ms` after `now`, or when its location is not below `location_count`.
    pub fn merge_checked(
        &mut self,
        record: Record,
        now: SimTime,
        future_tolerance_ms: u64,
        location_count: usize,
    ) -> MergeOutcome {
        if record.seen_at > now.plus_ms(future_tolerance_ms) {
            return MergeOutcome::Rejected(RejectReason::FromTheFuture);
        }
        if usize::from(record.location.0) >= location_count {
            return MergeOutcome::Rejected(RejectReason::UnknownLocation);
        }
        self.merge(record)
    }

    /// Merge another table into this one (the join of two tables).
    pub fn merge_table(&mut self, other: &RecordTable) -> bool {
        let mut changed = false;
        for r in other.records.values() {
            changed |= self.merge(r.clone()).changed();
        }
        changed
    }

    pub fn get(&self, person: &PersonId) -> Option<&Record> {
        self.records.get(person)
    }
    /// Forget a person (to make room under a size bound; not part of the merge rule).
    pub fn remove(&mut self, person: &PersonId) -> Option<Record> {
        self.records.remove(person)
    }
    pub fn iter(&self) -> impl Iterator<Item = &Record> {
        self.records.values()
    }
    pub fn len(&self) -> usize {
        self.records.len()
    }
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }
    pub fn to_vec(&self) -> Vec<Record> {
        self.records.values().cloned().collect()
    }
}

impl FromIterator<Record> for RecordTable {
    fn from_iter<I: IntoIterator<Item = Record>>(iter: I) -> Self {
        let mut t = RecordTable::new();
        for r in iter {
            t.merge(r);
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(p: &str, loc: u16, at: u64, by: u32) -> Record {
        Record {
            person: p.into(),
            location: LocationId(loc),
            seen_at: SimTime(at),
            seen_by: RobotId(by),
            signature: None,
        }
    }

    #[test]
    fn newest_wins_and_ties_break_on_observer() {
        let mut t = RecordTable::new();
        assert_eq!(t.merge(rec("ann", 1, 100, 3)), MergeOutcome::Inserted);
        assert_eq!(t.merge(rec("ann", 2, 50, 9)), MergeOutcome::Kept);
        assert_eq!(t.merge(rec("ann", 2, 100, 2)), MergeOutcome::Kept);
        assert_eq!(t.merge(rec("ann", 2, 100, 4)), MergeOutcome::Replaced);
        assert_eq!(t.get(&"ann".into()).unwrap().location, LocationId(2));
        assert_eq!(t.merge(rec("bob", 0, 1, 1)), MergeOutcome::Inserted);
        assert_eq!(t.len(), 2);
    }

    #[test]
    fn future_and_unknown_location_are_rejected() {
        let mut t = RecordTable::new();
        let now = SimTime(10_000);
        assert_eq!(
            t.merge_checked(rec("ann", 1, 12_001, 1), now, 2_000, 5),
            MergeOutcome::Rejected(RejectReason::FromTheFuture)
        );
        assert_eq!(
            t.merge_checked(rec("ann", 5, 9_000, 1), now, 2_000, 5),
            MergeOutcome::Rejected(RejectReason::UnknownLocation)
        );
        assert_eq!(
            t.merge_checked(rec("ann", 4, 12_000, 1), now, 2_000, 5),
            MergeOutcome::Inserted
        );
        assert!(t.len() == 1);
    }
}
