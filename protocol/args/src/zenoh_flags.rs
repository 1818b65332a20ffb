//! The Zenoh session flags every binary shares (`--connect`, `--listen`, `--mode`, `--secure`).

use clap::{Args, ValueEnum};
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
pub enum Mode {
    /// Connect to a router and route through it (the default: works without multicast).
    Client,
    /// Talk to other peers directly as well.
    Peer,
    /// Route for others (one per host is the usual layout).
    Router,
}

impl Mode {
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Client => "client",
            Mode::Peer => "peer",
            Mode::Router => "router",
        }
    }
}

/// Zenoh flags shared by every binary.
#[derive(Debug, Clone, Default, PartialEq, Args, Serialize)]
pub struct ZenohArgs {
    /// A Zenoh JSON5 configuration file; the flags below override it.
    #[arg(long = "zenoh-config", env = "SWARM_ZENOH_CONFIG")]
    pub config: Option<PathBuf>,
    /// Session mode (default: client, or what the --zenoh-config file says).
    #[arg(long, value_enum, env = "SWARM_ZENOH_MODE")]
    pub mode: Option<Mode>,
    /// Endpoints to connect to, e.g. tcp/127.0.0.1:7447 (repeatable or comma-separated).
    #[arg(long, value_delimiter = ',', env = "SWARM_ZENOH_CONNECT")]
    pub connect: Vec<String>,
    /// Endpoints to listen on, e.g. tcp/0.0.0.0:7447.
    #[arg(long, value_delimiter = ',', env = "SWARM_ZENOH_LISTEN")]
    pub listen: Vec<String>,
    /// Enable multicast scouting (off by default: containers and CI rarely have multicast; a
    /// --zenoh-config file decides for itself).
    #[arg(long)]
    pub multicast: bool,
    /// Mutual TLS with the certificates in this directory (made by `swarm certs`).
    #[arg(long, env = "SWARM_SECURE")]
    pub secure: Option<PathBuf>,
    /// With --secure: who this process is (its certificate's name). A binary is only its own
    /// role (robot-agent --id 3 is robot-3, world-service is world, face-service face), so this
    /// only confirms it; the folder's `identity` file must say the same.
    #[arg(long, env = "SWARM_IDENTITY")]
    pub identity: Option<String>,
    /// Allow listening beyond loopback without TLS.
    #[arg(long)]
    pub insecure: bool,
    /// Sabotage, for the payload-64mib scenario's failure test: reassemble messages of any size
    /// (Zenoh's own 1 GiB limit) instead of the swarm's bound.
    #[arg(long = "chaos-unbounded-transport", hide = true)]
    pub chaos_unbounded_transport: bool,
    /// Zenoh access control (JSON5), for routers of a secure swarm: set in code, never a flag.
    #[arg(skip)]
    #[serde(skip)]
    pub access_control: Option<String>,
    /// Zenoh's limit on a router's sessions, all together (its default is 1000): set in code,
    /// for the attacks' router, never a flag.
    #[arg(skip)]
    #[serde(skip)]
    pub max_sessions: Option<usize>,
}

impl ZenohArgs {
    /// These flags as the process of role `name`: its certificate identity is `name`, and an
    /// --identity that names another is refused (a robot cannot speak as the world).
    pub fn identified_as(&self, name: &str) -> anyhow::Result<ZenohArgs> {
        if let Some(other) = self.identity.as_deref().filter(|i| *i != name) {
            anyhow::bail!("--identity {other}: this process can only be {name}");
        }
        Ok(ZenohArgs {
            identity: Some(name.to_string()),
            ..self.clone()
        })
    }

    /// A client of the router(s) at `endpoints`, with nothing else set.
    pub fn client(endpoints: &[String]) -> ZenohArgs {
        ZenohArgs {
            connect: endpoints.to_vec(),
            ..ZenohArgs::default()
        }
    }
}
