//! The robot agent's brain: a sans-IO state machine, `handle(event, now) -> actions`.
//!
//! It owns the random walk, the records table and the gossip schedule. It performs no I/O and
//! reads no clock: the Zenoh shell (the `robot-agent` binary), a real robot's driver and the
//! in-process simulation all feed it the same events, and carry out its actions through one
//! interpreter ([`Driver`] and a transport's [`Body`]). Without default features this crate
//! builds without Zenoh, tokio and clap
//! (CI checks it: `tests/tests/sans_io.rs`). The `cli` feature adds the process's flags as a
//! typed value ([`cli::AgentArgs`]); `shell` adds the Zenoh binary.

pub mod brain;
pub mod brain_config;
#[cfg(feature = "cli")]
pub mod cli;
pub mod driver;
pub mod verify_budget;
pub mod walk;

pub use brain::{Action, Brain, BrainConfig, BrainStats, ClockRule, Event};
#[cfg(feature = "cli")]
pub use cli::BrainArgs;
pub use driver::{Body, Driver};
pub use walk::{BallisticWalk, WalkConfig};
