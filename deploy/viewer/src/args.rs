//! The live viewer's command-line flags (`swarm run`, `swarm up`).

use clap::Args;

/// The live viewer of `swarm run` and `swarm up`.
#[derive(Debug, Clone, Args)]
pub struct ViewerArgs {
    /// Serve the live viewer here (open http://ADDR in a browser).
    #[arg(long = "viewer", default_value = "127.0.0.1:8080")]
    pub viewer: std::net::SocketAddr,
    /// Do not serve the viewer.
    #[arg(long = "no-viewer")]
    pub no_viewer: bool,
}

impl ViewerArgs {
    pub fn addr(&self) -> Option<std::net::SocketAddr> {
        (!self.no_viewer).then_some(self.viewer)
    }
}
