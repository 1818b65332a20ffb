//! The `robot-agent` process's command line as a typed value: what the binary parses, and
//! what `swarm` builds to start one (`swarm_args::to_args`). Pure: clap and serde only.

mod brain;
mod ros2;

pub use brain::{BrainArgs, TurnArg};
pub use ros2::Ros2Args;

use clap::Parser;
use serde::Serialize;
use std::path::PathBuf;
pub use swarm_args::{SwarmArgs, ZenohArgs};
pub use swarm_ros2::cli::BodyKind;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
pub enum ClockRuleArg {
    Hybrid,
    Physical,
}

#[derive(Debug, Clone, PartialEq, Parser, Serialize)]
#[command(
    name = "robot-agent",
    version,
    about = "One robot of the swarm: random walk, face-based sightings, gossip of records",
    long_about = "One robot of the swarm: random walk, face-based sightings, gossip of records.\n\n\
Subscribes to swarm/<run>/robot/<id>/{sensors,camera} and to the 3x3 gossip cells around it; \
publishes robot/<id>/{cmd,pose,belief} and gossip to its own cell. Logs: RUST_LOG."
)]
pub struct AgentArgs {
    /// This robot's id. Defaults to the trailing number of $SWARM_ROBOT_ID or of the host name
    /// (so `docker compose --scale robot=12` works).
    #[arg(long)]
    pub id: Option<u32>,
    /// Run and floor plan (the robot localises in the plan).
    #[command(flatten)]
    #[serde(flatten)]
    pub swarm: SwarmArgs,
    #[command(flatten)]
    #[serde(flatten)]
    pub brain: BrainArgs,
    /// Side of a gossip cell, m (at least the range; the whole floor on a real radio).
    #[arg(long = "cell-size")]
    pub cell_size: Option<f64>,
    /// Records stamped more than this after the robot's clock are refused, simulated ms. Clocks
    /// of simulated robots differ by their lag times the speed: raise it with --speed.
    #[arg(long = "future-tolerance-ms", default_value_t = 2000)]
    pub future_tolerance_ms: u64,
    /// With --secure: signatures checked per gossip sender per simulated second at most (the
    /// swarm's robots a budget each, every other claimed sender one between them); records over
    /// it are dropped unmerged until the sender's next gossip.
    #[arg(long = "verify-budget", default_value_t = 64)]
    pub verify_budget: u32,
    /// With --secure: this run's nonce (made by its supervisor when the run starts): every
    /// sighting's signature names the run (--run and this), so a record signed in another run
    /// with the same keys is refused. Without it the signature names --run alone.
    #[arg(long = "run-nonce")]
    pub run_nonce: Option<String>,
    /// How long to wait for the face service, ms (wall).
    #[arg(long = "face-timeout-ms", default_value_t = 2000)]
    pub face_timeout_ms: u64,
    /// Remember records across restarts in this directory (one small file per robot).
    #[arg(long = "state-dir", env = "SWARM_STATE_DIR")]
    pub state_dir: Option<PathBuf>,
    /// Append every change of the records table to DIR/robot-<id>.history.jsonl (what `swarm
    /// chaos` audits).
    #[arg(long = "history-dir")]
    pub history_dir: Option<PathBuf>,
    /// Sabotage, for the chaos checker's own failure test: take gossip in, merge none of it.
    #[arg(long = "chaos-drop-gossip", hide = true)]
    pub chaos_drop_gossip: bool,
    /// Sabotage, for the gossip audit's failure test: gossip only this robot's own sightings
    /// (relay none of what it heard).
    #[arg(long = "chaos-no-relay", hide = true)]
    pub chaos_no_relay: bool,
    /// Sabotage, for the flood attack's failure test: check every gossiped record's signature
    /// (no verification budget, no one record per person per message).
    #[arg(long = "chaos-verify-all", hide = true)]
    pub chaos_verify_all: bool,
    /// Sabotage, for the disk-full scenario's failure test: after the first save that fails
    /// (a full disk), stop saving the records table at all.
    #[arg(long = "chaos-no-save-retry", hide = true)]
    pub chaos_no_save_retry: bool,
    /// Sabotage, for the soak's memory check: hold on to this many KiB more with every sensor
    /// reading (a leak).
    #[arg(long = "chaos-leak-kib", hide = true, default_value_t = 0)]
    pub chaos_leak_kib: usize,
    /// Fault injection: the power goes at the N-th operation on the state file's disk (a save
    /// is 4: write, fsync, rename, fsync of the folder); what survives is left on disk, then abort.
    #[arg(long = "chaos-power-cut", hide = true, value_name = "N")]
    pub chaos_power_cut: Option<u64>,
    /// This robot's clock runs this many ms ahead (negative: behind) of the one it reads, the
    /// world's or the ROS 2 robot's: a skewed clock, for testing what the merge does with one.
    #[arg(
        long = "clock-offset-ms",
        default_value_t = 0,
        allow_hyphen_values = true
    )]
    pub clock_offset_ms: i64,
    /// How own sightings are stamped: `hybrid` (a hybrid logical clock: after every record held
    /// when the photo was taken) or `physical` (the photo's time alone).
    #[arg(long = "clock-rule", value_enum, default_value = "hybrid")]
    pub clock_rule: ClockRuleArg,
    /// Measure what the state file's durability costs: N saves of a 4-person table in
    /// --state-dir (default: the temp dir) with and without fsync, printed as JSON; then exit.
    #[arg(long = "bench-state-file", value_name = "N")]
    pub bench_state_file: Option<u32>,
    /// Print the agent's counters as one JSON line on stdout when stopping.
    #[arg(long = "stats-json")]
    pub stats_json: bool,
    /// Endpoints of a separate peer network for gossip (default: gossip goes over the same
    /// session as everything else).
    #[arg(long = "radio-connect", value_delimiter = ',')]
    pub radio_connect: Vec<String>,
    /// Where Zenoh and the agent's tasks run: `one` thread for both (a message costs one
    /// wakeup: what lets 100 agents share 2 cores), or Zenoh's own `pools` and a Tokio runtime
    /// beside them. A ZENOH_RUNTIME you set is kept either way.
    #[arg(long, value_enum, default_value = "one")]
    pub threads: swarm_args::Threads,
    /// What the agent drives: the swarm's own keys (the world-service), or a ROS 2 robot over
    /// Zenoh (rmw_zenoh or zenoh-bridge-ros2dds; see the --ros-* flags).
    #[arg(long, value_enum, default_value = "native")]
    pub body: BodyKind,
    #[command(flatten)]
    #[serde(flatten)]
    pub ros2: Ros2Args,
    #[command(flatten)]
    #[serde(flatten)]
    pub zenoh: ZenohArgs,
}

impl AgentArgs {
    /// Robot `id`'s agent of run `run`, connecting to `endpoint`, every other flag at its
    /// default: what a recipe starts from.
    pub fn for_robot(id: u32, swarm: SwarmArgs, endpoint: &str) -> AgentArgs {
        let mut a: AgentArgs = swarm_args::defaults().expect("every agent flag has a default");
        a.id = Some(id);
        a.swarm = swarm;
        a.zenoh.connect = vec![endpoint.to_string()];
        a
    }

    /// The flags that start this agent.
    pub fn to_args(&self) -> anyhow::Result<Vec<String>> {
        swarm_args::to_args(self)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn flags_round_trip() {
        swarm_args::round_trip::check::<super::AgentArgs>(500, 7).unwrap();
    }

    #[test]
    fn every_flag_says_what_it_does() {
        let blank = swarm_args::help_check::undocumented_args::<super::AgentArgs>();
        assert!(blank.is_empty(), "flags without help: {blank:?}");
    }
}
