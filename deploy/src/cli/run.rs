//! `swarm run`'s flags, and the body the agents drive.

use super::{GeometryArgs, ModelArgs};
use crate::viewer::ViewerArgs;
use clap::Args;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct RunCommandArgs {
    /// Built-in environment (A, B, C, D) or a floor-plan file.
    #[arg(long, default_value = "A")]
    pub env: String,
    /// Robots in the swarm, each its own robot-agent process.
    #[arg(long, default_value_t = 12)]
    pub robots: usize,
    /// Run length, simulated seconds.
    #[arg(long, default_value_t = 600.0)]
    pub duration: f64,
    /// Simulated seconds per real second.
    #[arg(long, default_value_t = 20.0)]
    pub speed: f64,
    /// Folder for the run's files (report.md, events.csv, beliefs.csv, processes.json, ...).
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// The world's seed: floor placement, people's moves, perception.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run name (keys live under swarm/<run>/); default: unique per invocation.
    #[arg(long = "run-name")]
    pub run_name: Option<String>,
    /// Port of the router inside `swarm` on 127.0.0.1 (0: pick a free one).
    #[arg(long = "router-port", default_value_t = 0)]
    pub router_port: u16,
    /// Directory holding world-service and robot-agent (default: beside swarm).
    #[arg(long = "bin-dir")]
    pub bin_dir: Option<PathBuf>,
    /// Gossip cell side, m (default: the range).
    #[arg(long = "cell-size")]
    pub cell_size: Option<f64>,
    /// Mutual TLS and access control per role with the certificates in DIR (made by `swarm
    /// certs`, or here if DIR is empty): the router listens only on quic/127.0.0.1 (TLS 1.3).
    #[arg(long)]
    pub secure: Option<PathBuf>,
    #[command(flatten)]
    pub viewer: ViewerArgs,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub body: BodyArgs,
    #[command(flatten)]
    pub geometry: GeometryArgs,
}

/// Which body the agents drive: the world's own keys, or the world posing as ROS 2 robots.
#[derive(Debug, Args, Clone, Default)]
pub struct BodyArgs {
    /// `ros2`: the world poses as a fleet of ROS 2 TurtleBots (`world-service --ros2`) and every
    /// agent speaks only ROS 2 to it (`robot-agent --body ros2`); needs `--perception images`.
    #[arg(long = "body", value_enum, default_value = "native")]
    pub kind: BodyKindArg,
    #[command(flatten)]
    pub graph: swarm_ros2::cli::GraphArgs,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum BodyKindArg {
    #[default]
    Native,
    Ros2,
}

impl BodyArgs {
    pub fn ros2(&self) -> bool {
        self.kind == BodyKindArg::Ros2
    }

    /// Refuse what a ROS 2 run cannot do, before anything starts.
    pub fn validate(&self, model: &ModelArgs) -> anyhow::Result<()> {
        if self.ros2() {
            anyhow::ensure!(
                model.face_services() > 0,
                "--body ros2 needs --perception images: a ROS 2 CompressedImage carries a JPEG, not identities"
            );
        }
        Ok(())
    }
}
