//! The `swarm` command's library: experiments on the experiment core (`swarm-sim`), process
//! supervision (`run`, `up`, `router`, the process recipe), chaos, the live viewer, reports and
//! benchmarks.

pub mod bench;
pub mod bench_net;
pub mod chaos;
pub mod cli;
pub mod commands;
pub mod procs;
pub mod provisioning;
pub mod report;
pub mod secure;
pub mod sweep;
pub mod viewer;
