//! `--threads`: where a process's Zenoh and its own tasks run (see `swarm_zenoh::threads`).

use serde::Serialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
pub enum Threads {
    /// One thread for Zenoh and the process's tasks (blocking work still goes to a blocking
    /// pool): the fewest wakeups per message, for light processes such as a robot's agent.
    One,
    /// Zenoh's own thread pools, and a Tokio runtime of one worker per core beside them.
    Pools,
}
