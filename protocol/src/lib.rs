//! The swarm's shared language: identifiers, wire messages, the versioned envelope, Zenoh key
//! expressions, floor-plan types and the record-merge rule.
//!
//! Pure data and functions: no I/O, no clocks, no async. Everything that needs "now" takes it as an
//! argument, so the same code runs in a real process, on a robot and in the deterministic simulation.

pub mod buckets;
pub mod envelope;
pub mod floorplan;
pub mod geometry;
pub mod history;
pub mod ids;
pub mod keys;
pub mod messages;
pub mod plan_geometry;
pub mod plans;
pub mod pool;
pub mod records;
pub mod scan_need;
pub mod sighting;

pub use envelope::{decode, encode, DecodeError, MAX_PAYLOAD_BYTES, PROTOCOL_VERSION};
pub use floorplan::{Door, FloorPlan, FloorPlanError, Location, LocationKind};
pub use floorplan::{DoorFile, FloorPlanFile, LocationFile};
pub use geometry::{Segment, P2};
pub use history::{history_file_name, records_digest, GossipNote, GossipWay, HistoryLine};
pub use ids::{LocationId, PersonId, RobotId, SimTime};
pub use keys::{Cell, KeySpace};
pub use messages::*;
pub use plan_geometry::PlanGeometry;
pub use plans::{
    builtin_environment, builtin_source, parse_plan, parse_plan_file, tiled, BUILTIN_ENVIRONMENTS,
};
pub use records::Signature;
pub use records::{MergeOutcome, Record, RecordTable, RejectReason};
pub use scan_need::ScanNeed;
pub use sighting::{SightingKeys, SightingSigner};
