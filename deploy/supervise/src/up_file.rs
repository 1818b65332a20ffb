//! The compose file of `swarm up` (`deploy/swarm.toml`'s format) and the flags that override
//! it: what runs where, checked before anything starts.

use anyhow::Context;
use clap::{Args, ValueEnum};
use face_service::cli::ServeArgs;
use protocol::KeySpace;
use robot_agent::cli::AgentArgs;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use world_service::cli::WorldArgs;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Restart {
    Never,
    OnFailure,
    Always,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComposeFile {
    pub run: String,
    pub env: String,
    pub robots: usize,
    pub speed: f64,
    pub seed: u64,
    pub router_port: u16,
    #[serde(default)]
    pub duration: f64,
    pub restart: Restart,
    pub max_restarts: u32,
    #[serde(default)]
    pub world: Extra,
    #[serde(default)]
    pub robot: Extra,
    #[serde(default)]
    pub face: Face,
    /// Mutual TLS and access control with the certificates in this directory (made if empty).
    #[serde(default)]
    pub secure: Option<PathBuf>,
    /// Where the robots keep their records across restarts (`<state_dir>/<run>/robot-N.records`);
    /// absent: memory only.
    #[serde(default)]
    pub state_dir: Option<PathBuf>,
    /// This host's part of a swarm spread over several hosts (absent: all of it, here).
    #[serde(default)]
    pub host: Host,
}

/// One host of a multi-host swarm: its router listens on `address`, meshes with the other
/// hosts' routers, and runs the robots named here (and the world, on exactly one host).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Host {
    /// The address this host's router listens on and its processes connect to.
    #[serde(default = "loopback")]
    pub address: String,
    /// The other hosts' routers, `address:port` (the protocol is this swarm's: TLS when secure).
    #[serde(default)]
    pub peers: Vec<String>,
    /// The robots this host runs (default: all of `robots`).
    #[serde(default)]
    pub robot_ids: Option<Vec<usize>>,
    /// Whether the world-service runs here.
    #[serde(default = "yes")]
    pub world: bool,
    /// Listen beyond loopback without TLS (a network you trust, or a test's namespaces).
    #[serde(default)]
    pub insecure: bool,
}

impl Default for Host {
    fn default() -> Self {
        Host {
            address: loopback(),
            peers: Vec::new(),
            robot_ids: None,
            world: true,
            insecure: false,
        }
    }
}

fn loopback() -> String {
    "127.0.0.1".into()
}

fn yes() -> bool {
    true
}

/// Face services to supervise: needed when the world sends images (`--perception images` in
/// `[world] args`), harmless otherwise.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Face {
    #[serde(default)]
    pub instances: usize,
    #[serde(default)]
    pub args: Vec<String>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Extra {
    #[serde(default)]
    pub args: Vec<String>,
}

/// The compose file compiled in, used when `--file` is not given and `deploy/swarm.toml` is not
/// in the current directory.
pub(crate) const DEFAULT_FILE: &str = include_str!("../../swarm.toml");

#[derive(Debug, Args)]
pub struct UpArgs {
    /// Compose file (default: deploy/swarm.toml if present, else the built-in copy of it).
    #[arg(long)]
    pub file: Option<PathBuf>,
    /// Run name: every key lives under swarm/<run>/ (overrides the file's `run`).
    #[arg(long)]
    pub run: Option<String>,
    /// Built-in environment (A, B, C, D) or a floor-plan file (overrides the file's `env`).
    #[arg(long)]
    pub env: Option<String>,
    /// Robots in the swarm, ids 0..N-1 (overrides the file's `robots`).
    #[arg(long)]
    pub robots: Option<usize>,
    /// Simulated seconds per real second (overrides the file's `speed`).
    #[arg(long)]
    pub speed: Option<f64>,
    /// The world's seed (overrides the file's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// The port this host's router listens on; other hosts connect to it (overrides the file's
    /// `router_port`).
    #[arg(long = "router-port")]
    pub router_port: Option<u16>,
    /// Stop after this many simulated seconds (0: until Ctrl-C).
    #[arg(long)]
    pub duration: Option<f64>,
    /// When an exited process is started again (overrides the file's `restart`).
    #[arg(long, value_enum)]
    pub restart: Option<Restart>,
    /// Restarts per process before it is given up (overrides the file's `max_restarts`).
    #[arg(long = "max-restarts")]
    pub max_restarts: Option<u32>,
    /// Seconds between status lines.
    #[arg(long = "status-every", default_value_t = 10.0)]
    pub status_every: f64,
    /// Directory holding world-service and robot-agent (default: beside swarm).
    #[arg(long = "bin-dir")]
    pub bin_dir: Option<PathBuf>,
    /// Mutual TLS and access control per role with the certificates in DIR (made by `swarm
    /// certs`, or here if DIR is empty).
    #[arg(long)]
    pub secure: Option<PathBuf>,
    /// Where the robots keep their records (overrides the file's `state_dir`).
    #[arg(long = "state-dir")]
    pub state_dir: Option<PathBuf>,
    #[command(flatten)]
    pub viewer: swarm_viewer::ViewerArgs,
}

impl ComposeFile {
    /// The `[world]`, `[robot]` and `[face]` args as the processes' flags, parsed as each binary
    /// parses them: a typo fails here, before anything starts.
    pub fn templates(&self) -> anyhow::Result<(WorldArgs, AgentArgs, ServeArgs)> {
        fn section<T: clap::Args + clap::FromArgMatches>(
            name: &str,
            args: &[String],
        ) -> anyhow::Result<T> {
            swarm_args::parse(args).map_err(|e| {
                let e = e.render().to_string();
                anyhow::anyhow!("[{name}] args {args:?}: {}", e.trim())
            })
        }
        Ok((
            section("world", &self.world.args)?,
            section("robot", &self.robot.args)?,
            section("face", &self.face.args)?,
        ))
    }
}

impl UpArgs {
    pub fn compose(&self) -> anyhow::Result<ComposeFile> {
        let local = Path::new("deploy/swarm.toml");
        let text = match &self.file {
            Some(p) => {
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?
            }
            None if local.is_file() => std::fs::read_to_string(local)?,
            None => DEFAULT_FILE.to_string(),
        };
        let mut c: ComposeFile = toml::from_str(&text).context("compose file")?;
        macro_rules! over {
            ($($f:ident),*) => { $( if let Some(v) = &self.$f { c.$f = v.clone(); } )* };
        }
        over!(
            run,
            env,
            robots,
            speed,
            seed,
            router_port,
            duration,
            restart,
            max_restarts
        );
        if let Some(dir) = &self.secure {
            c.secure = Some(dir.clone());
        }
        if let Some(dir) = &self.state_dir {
            c.state_dir = Some(dir.clone());
        }
        anyhow::ensure!(c.robots > 0, "robots must be at least 1");
        anyhow::ensure!(
            c.speed.is_finite() && c.speed > 0.0,
            "speed must be positive"
        );
        anyhow::ensure!(
            c.duration.is_finite() && c.duration >= 0.0,
            "duration must be >= 0"
        );
        if let Some(ids) = &c.host.robot_ids {
            anyhow::ensure!(
                ids.iter().all(|id| *id < c.robots),
                "[host] robot_ids must be below robots ({}), got {ids:?}",
                c.robots
            );
        }
        KeySpace::new(&c.run)?;
        c.templates()?;
        Ok(c)
    }
}
