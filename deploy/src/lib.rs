//! The `swarm` command's library: the in-process simulation, the metrics shared by every run mode,
//! the paper's experiment, reports and benchmarks.

pub mod bench;
pub mod cli;
pub mod experiment;
pub mod metrics;
pub mod perception;
pub mod report;
pub mod seeds;
pub mod sim;
pub mod trace;
