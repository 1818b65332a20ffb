//! The robot agent's brain: a sans-IO state machine, `handle(event, now) -> actions`.
//!
//! It owns the random walk, the records table and the gossip schedule. It performs no I/O and
//! reads no clock: the Zenoh shell (the `robot-agent` binary), a real robot's driver and the
//! in-process simulation all feed it the same events and carry out the same actions.

pub mod args;
pub mod brain;
pub mod walk;

pub use args::BrainArgs;
pub use brain::{Action, Brain, BrainConfig, BrainStats, Event};
pub use walk::{BallisticWalk, WalkConfig};
