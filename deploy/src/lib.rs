//! The `swarm` command: the operator's front door. It parses the command line ([`cli`]), runs
//! the commands ([`commands`], [`sweep`], the benches) and leaves the work to the crates beside
//! it under `deploy/`, each of one concern:
//!
//! - `swarm-sim` (`deploy/sim`): the experiment core, pure;
//! - `swarm-report` (`deploy/report`): reports, claims and plots, pure;
//! - `swarm-supervise` (`deploy/supervise`): the processes (recipe, supervision, certificates);
//! - `swarm-viewer` (`deploy/viewer`): the live web page;
//! - `swarm-chaos` (`deploy/chaos`): the chaos suite, a development crate behind the `chaos`
//!   feature (on by default; `--no-default-features` builds an operator's `swarm` without it).
//!
//! Their modules are re-exported under the names this crate has always used.

pub mod bench;
pub mod bench_keepup;
pub mod bench_net;
pub mod cli;
pub mod commands;
pub mod sweep;

#[cfg(feature = "chaos")]
pub use swarm_chaos as chaos;
pub use swarm_report as report;
pub use swarm_supervise as procs;
pub use swarm_supervise::{provisioning, secure};
pub use swarm_viewer as viewer;
