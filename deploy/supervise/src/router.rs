//! `swarm router`: a Zenoh router and nothing else, for multi-host swarms (one per host) and for
//! the docker-compose `router` service. Beyond loopback it listens only with TLS (`--secure`,
//! with the swarm's access control) unless told `--insecure`.

use clap::Args;
use serde::Serialize;
use std::path::PathBuf;
use swarm_zenoh::{Mode, ZenohArgs, ZenohSession};

#[derive(Debug, Clone, PartialEq, Args, Serialize)]
pub struct RouterArgs {
    /// Endpoints to listen on (quic/... with --secure).
    #[arg(long, value_delimiter = ',', default_value = "tcp/0.0.0.0:7447")]
    pub listen: Vec<String>,
    /// Other routers to connect to (other hosts).
    #[arg(long, value_delimiter = ',')]
    pub connect: Vec<String>,
    /// A Zenoh JSON5 configuration (e.g. `transport/auth/usrpwd` to admit only sessions with
    /// a user and password); the flags above override it.
    #[arg(long = "zenoh-config")]
    pub zenoh_config: Option<PathBuf>,
    /// Mutual TLS as the router, with its own folder DIR (`CERTS/router`, made by `swarm
    /// certs`), and access control per role, default deny; the identities in DIR/revoked.txt
    /// (`swarm certs revoke`) are refused everything.
    #[arg(long)]
    pub secure: Option<PathBuf>,
    /// With --secure: robots 0..N-1 get their access rules.
    #[arg(long, default_value_t = 0)]
    pub robots: usize,
    /// Allow listening beyond loopback without TLS.
    #[arg(long)]
    pub insecure: bool,
    /// With --secure: sessions one certificate may hold at once; one more is closed at once, so
    /// a single identity (a stolen robot key) cannot crowd the others out (0: no cap).
    #[arg(long = "sessions-per-identity", default_value_t = swarm_zenoh::session_cap::DEFAULT_SESSIONS_PER_IDENTITY)]
    pub sessions_per_identity: usize,
    /// Sabotage, for the payload-64mib scenario's failure test: reassemble messages of any size.
    #[arg(long = "chaos-unbounded-transport", hide = true)]
    pub chaos_unbounded_transport: bool,
}

impl Default for RouterArgs {
    fn default() -> Self {
        swarm_args::defaults().expect("every router flag has a default")
    }
}

impl RouterArgs {
    /// The command line that starts this router: `router` and its flags.
    pub fn to_args(&self) -> anyhow::Result<Vec<String>> {
        let mut v = vec!["router".to_string()];
        v.extend(swarm_args::to_args(self)?);
        Ok(v)
    }
}

/// The router's session flags: secure ones (`secure`: the router's own certificate folder) carry
/// the access control for `robots` robots, less the identities the folder revokes.
pub fn router_zenoh(
    listen: Vec<String>,
    connect: Vec<String>,
    secure: Option<PathBuf>,
    robots: usize,
) -> anyhow::Result<ZenohArgs> {
    let access_control = match &secure {
        Some(dir) => {
            let revoked = swarm_zenoh::secure::CertDir(dir.clone()).revoked()?;
            if !revoked.is_empty() {
                tracing::info!(?revoked, "refusing revoked identities");
            }
            Some(crate::secure::router_access_control(robots, &revoked).to_string())
        }
        None => None,
    };
    Ok(ZenohArgs {
        mode: Some(Mode::Router),
        listen,
        connect,
        access_control,
        identity: secure.as_ref().map(|_| "router".to_string()),
        secure,
        ..ZenohArgs::default()
    })
}

/// Open a router's session: a secure one with the cap of `sessions_per_identity` sessions per
/// certificate (0: none).
pub async fn open(
    zenoh: &ZenohArgs,
    sessions_per_identity: usize,
) -> anyhow::Result<zenoh::Session> {
    if zenoh.secure.is_none() || sessions_per_identity == 0 {
        return zenoh.open().await;
    }
    let (session, _cap) =
        swarm_zenoh::session_cap::open_capped(zenoh.config()?, sessions_per_identity)
            .await
            .map_err(|e| {
                anyhow::anyhow!("cannot open the router (listen {:?}): {e}", zenoh.listen)
            })?;
    Ok(session)
}

pub async fn run(args: &RouterArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        !args.listen.is_empty(),
        "--listen needs at least one endpoint, e.g. tcp/0.0.0.0:7447"
    );
    let zenoh = ZenohArgs {
        config: args.zenoh_config.clone(),
        insecure: args.insecure,
        chaos_unbounded_transport: args.chaos_unbounded_transport,
        ..router_zenoh(
            args.listen.clone(),
            args.connect.clone(),
            args.secure.clone(),
            args.robots,
        )?
    };
    let session = open(&zenoh, args.sessions_per_identity).await?;
    tracing::info!(listen = ?args.listen, secure = args.secure.is_some(), "router up; Ctrl-C stops it");
    swarm_zenoh::shutdown_signal().await;
    session
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("closing the router: {e}"))
}

#[cfg(test)]
mod tests {
    #[test]
    fn flags_round_trip() {
        swarm_args::round_trip::check::<super::RouterArgs>(300, 17).unwrap();
    }

    #[test]
    fn every_flag_says_what_it_does() {
        let blank = swarm_args::help_check::undocumented_args::<super::RouterArgs>();
        assert!(blank.is_empty(), "flags without help: {blank:?}");
    }
}
