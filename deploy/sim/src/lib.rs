//! The experiment core: N brains, the world model and a perception model stepped together on
//! simulated time with an in-memory radio ([`driver`]), what a run leaves behind ([`trace`]), the
//! one implementation of the paper's metrics ([`metrics`]) and the paper's experiment grid
//! ([`experiment`]).
//!
//! Sans-IO, enforced by Cargo: this crate depends on the protocol, the brain and the world model
//! built without their Zenoh shells, so it cannot reach a network, a clock or tokio. The `swarm`
//! CLI, the viewer, the reports and the cross-crate tests all use it.

pub mod driver;
pub mod experiment;
pub mod metrics;
pub mod seeds;
pub mod trace;

pub use driver::{run, run_observed, Sensing, SimConfig, SimStats};
pub use experiment::{ExperimentSpec, RunResult};
pub use metrics::{evaluate, EventOutcome, DEFAULT_EXCLUDED_TAIL_MS, LEVELS};
pub use trace::{BeliefUpdate, Trace};
