//! The command lines of the swarm's processes as typed values.
//!
//! A process's flags are a clap `Args` struct that lives in the process's own library (behind
//! its `cli` feature): `robot_agent::cli::AgentArgs`, `world_service::cli::WorldArgs`,
//! `face_service::cli::ServeArgs`. Whoever starts a process (`swarm run`, `swarm up`, compose
//! generation, the chaos harness) builds such a value and turns it into flags with
//! [`to_args`], the one inverse of clap: no flag name is written twice, and a flag added to a
//! struct reaches every process that starts it. [`round_trip::check`] proves, over generated
//! values, that `parse(to_args(a)) == a` for each of them.
//!
//! This crate owns the flags every process shares ([`ZenohArgs`], [`SwarmArgs`]). It is pure:
//! turning [`ZenohArgs`] into a Zenoh session is `swarm-zenoh`'s job.

pub mod bridge_flags;
pub mod help_check;
pub mod round_trip;
mod swarm_flags;
mod threads_flag;
mod to_args;
mod zenoh_flags;

pub use swarm_flags::SwarmArgs;
pub use threads_flag::Threads;
pub use to_args::{defaults, env_names, parse, parse_bare, to_args};
pub use zenoh_flags::{Mode, ZenohArgs};
