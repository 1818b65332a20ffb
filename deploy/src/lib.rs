//! The `swarm` command's library: the in-process simulation, the metrics shared by every run mode,
//! the paper's experiment, reports and benchmarks.

pub mod bench;
pub mod bench_net;
pub mod chaos;
pub mod cli;
pub mod distributed;
pub mod experiment;
pub mod launch;
pub mod metrics;
/// Perception models live with the world they simulate.
pub use world_service::perception;
pub mod report;
pub mod router;
pub mod run_command;
pub mod seeds;
pub mod sim;
pub mod trace;
pub mod up;
pub mod viewer;
