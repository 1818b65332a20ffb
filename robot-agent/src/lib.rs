//! The robot agent's brain: a sans-IO state machine, `handle(event, now) -> actions`.
//!
//! It owns the random walk, the records table and the gossip schedule. It performs no I/O and
//! reads no clock: the Zenoh shell (the `robot-agent` binary), a real robot's driver and the
//! in-process simulation all feed it the same events, and carry out its actions through one
//! interpreter ([`Driver`] and a transport's [`Body`]). Without default features this crate
//! builds without Zenoh, tokio and clap.

#[cfg(feature = "cli")]
pub mod args;
pub mod brain;
pub mod driver;
pub mod walk;

#[cfg(feature = "cli")]
pub use args::BrainArgs;
pub use brain::{Action, Brain, BrainConfig, BrainStats, ClockRule, Event};
pub use driver::{Body, Driver};
pub use walk::{BallisticWalk, WalkConfig};
