//! `swarm router`: a Zenoh router and nothing else, for multi-host swarms (one per host) and for
//! the docker-compose `router` service.

use swarm_net::{Mode, ZenohArgs};

pub async fn run(
    listen: Vec<String>,
    connect: Vec<String>,
    config: Option<std::path::PathBuf>,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        !listen.is_empty(),
        "--listen needs at least one endpoint, e.g. tcp/0.0.0.0:7447"
    );
    let session = ZenohArgs {
        mode: Some(Mode::Router),
        listen: listen.clone(),
        connect,
        config,
        ..ZenohArgs::default()
    }
    .open()
    .await?;
    tracing::info!(?listen, "router up; Ctrl-C stops it");
    swarm_net::shutdown_signal().await;
    session
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("closing the router: {e}"))
}
