//! The flags of `swarm`'s smaller commands: certificates, the compose file, the cluster files,
//! reports and the network benchmarks.

use super::BodyKindArg;
use clap::Args;
use std::path::PathBuf;

#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct CertsArgs {
    #[command(subcommand)]
    pub action: Option<CertsAction>,
    #[command(flatten)]
    pub make: MakeCertsArgs,
}

#[derive(Debug, clap::Subcommand)]
pub enum CertsAction {
    /// Revoke an identity (e.g. robot-3): the router refuses it everything from its next start
    /// (it is added to DIR/router/revoked.txt). To bring the robot back, make it a new identity.
    Revoke(RevokeArgs),
}

#[derive(Debug, Args)]
pub struct RevokeArgs {
    /// The swarm's certificate folder (made by `swarm certs --out DIR`).
    pub dir: PathBuf,
    /// The identity to revoke: robot-<id>, bridge-<id>, world, face or observer.
    pub identity: String,
}

#[derive(Debug, Args)]
pub struct MakeCertsArgs {
    /// Folder to write into: DIR/ca/ (the CA, to keep off the robots) and DIR/<identity>/ per
    /// identity, each holding only that identity's certificate, key and trust.
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    /// Robots (ids 0..N-1).
    #[arg(long, required = true)]
    pub robots: Option<usize>,
    /// Host names or addresses the router is reached at beyond loopback (repeatable); only the
    /// router's certificate carries them.
    #[arg(long = "host", value_delimiter = ',')]
    pub hosts: Vec<String>,
    /// Days each identity's certificate is valid (the CA: ten years).
    #[arg(long, default_value_t = crate::secure::DEFAULT_DAYS)]
    pub days: u32,
    /// Also a `bridge-<id>` identity per robot, for robots that keep DDS behind a
    /// `swarm-ros2-bridge` (`swarm compose --dds-robots`): it may speak only its robot's ROS topics.
    #[arg(long)]
    pub bridges: bool,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The output folder of `swarm experiment` or `swarm run`.
    pub dir: PathBuf,
}

#[derive(Debug, Args)]
pub struct ClusterArgs {
    /// Shards the sweep's points are dealt into: one array task (Slurm) or pod (Kubernetes)
    /// each.
    #[arg(long, default_value_t = 10)]
    pub shards: usize,
    /// Container image holding `swarm` (Kubernetes, and Slurm through Apptainer).
    #[arg(long, default_value = "swarm:latest")]
    pub image: String,
    /// Folder to write the Kubernetes and Slurm files into.
    #[arg(long, default_value = "out/cluster")]
    pub out: PathBuf,
    /// How a Slurm task runs `swarm`: through Apptainer from the image (a real cluster), or the
    /// binary itself (`$SWARM_BIN`, else `swarm` on PATH: a cluster whose nodes have it installed).
    #[arg(long, value_enum, default_value_t = Runner::Apptainer)]
    pub runner: Runner,
    /// The sweep every shard runs, after `--` (default: calibrate), e.g. `-- sweep --grid
    /// door-width=1,2`.
    #[arg(last = true)]
    pub sweep: Vec<String>,
}

/// How a Slurm task runs `swarm`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Runner {
    Apptainer,
    Local,
}

#[derive(Debug, Args)]
pub struct ComposeArgs {
    /// Robots in the swarm (one service each when secure: each mounts only its own
    /// certificates).
    #[arg(long, default_value_t = 12)]
    pub robots: usize,
    /// Simulated seconds per real second.
    #[arg(long, default_value_t = 5.0)]
    pub speed: f64,
    /// Built-in environment.
    #[arg(long, default_value = "A")]
    pub env: String,
    /// Plain TCP on the compose network instead of mutual TLS with a certificate volume.
    #[arg(long)]
    pub insecure: bool,
    /// `ros2`: the world poses as ROS 2 TurtleBots and the robots speak only ROS 2 to it
    /// (needs --insecure here; `swarm run --secure DIR --body ros2` runs it secured).
    #[arg(long = "body", value_enum, default_value = "native")]
    pub body: BodyKindArg,
    /// For real ROS 2 robots that keep DDS, instead of the simulation: no world, and per robot a
    /// `bridge-<id>` service (swarm-ros2-bridge on the host network; robot N on ROS_DOMAIN_ID N)
    /// beside its agent (`--body ros2 --ros-keys bridge`). Secure unless --insecure: each
    /// bridge is `bridge-<id>` (`swarm certs --bridges`), kept to its robot's topics.
    #[arg(long = "dds-robots")]
    pub dds_robots: bool,
}

#[derive(Debug, Args)]
pub struct NetArgs {
    /// Gossip round trips to time between two sessions through the router.
    #[arg(long = "round-trips", default_value_t = 2000)]
    pub round_trips: usize,
    /// Records per gossip message (one per person).
    #[arg(long, default_value_t = 4)]
    pub people: usize,
    /// Seconds between a robot's gossip messages, for the per-robot send rates reported.
    #[arg(long = "gossip-period", default_value_t = 1.0)]
    pub gossip_period: f64,
    /// Also measure the secure swarm (mutual TLS over QUIC through a router with the access
    /// control, records signed) in the same run, and print both side by side.
    #[arg(long)]
    pub secure: bool,
}

#[derive(Debug, Args)]
pub struct KeepupArgs {
    /// Swarm sizes to try, comma-separated (each robot its own robot-agent process).
    #[arg(long, value_delimiter = ',', default_value = "4,12,24")]
    pub robots: Vec<usize>,
    /// Simulated seconds per real second to try at each size, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "10,20,40,80,160")]
    pub speeds: Vec<f64>,
    /// Wall seconds per point.
    #[arg(long = "wall-seconds", default_value_t = 5.0)]
    pub wall_seconds: f64,
    /// Robots per copy of environment A, copies side by side as in `swarm bench sim`: 12 keeps
    /// the density of the paper's largest swarm; as many as the swarm crowds it all into one
    /// copy, where a gossip message reaches dozens of agents.
    #[arg(long = "robots-per-copy", default_value_t = 12)]
    pub robots_per_copy: usize,
    /// Directory holding world-service and robot-agent (default: beside swarm).
    #[arg(long = "bin-dir")]
    pub bin_dir: Option<PathBuf>,
    /// Another build's world-service and robot-agent (e.g. of the commit before a change): every
    /// point runs with them too, each run just before the current binaries' run, and a second
    /// table gives the medians and current / baseline.
    #[arg(long = "baseline-bin-dir")]
    pub baseline_bin_dir: Option<PathBuf>,
    /// Runs per point, of each set of binaries.
    #[arg(long, default_value_t = 1)]
    pub repeats: usize,
    /// The agents' --threads (default: the agent's own).
    #[arg(long = "agent-threads", value_enum)]
    pub agent_threads: Option<swarm_args::Threads>,
    /// Print the rows as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}
