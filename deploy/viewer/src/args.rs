//! The live viewer's command-line flags (`swarm run`, `swarm up`).

use clap::Args;

/// The live viewer of `swarm run` and `swarm up`.
#[derive(Debug, Clone, Args)]
pub struct ViewerArgs {
    /// Serve the live viewer here (open http://ADDR in a browser). Default: 127.0.0.1:8080, or a
    /// free port on 127.0.0.1 when that one is taken (the address is printed either way).
    #[arg(long = "viewer", value_name = "ADDR")]
    pub viewer: Option<std::net::SocketAddr>,
    /// Do not serve the viewer.
    #[arg(long = "no-viewer")]
    pub no_viewer: bool,
}

/// The viewer's address when none is given.
pub const DEFAULT_VIEWER: &str = "127.0.0.1:8080";

impl ViewerArgs {
    /// Where to serve the viewer: the address asked for (a taken one is then an error naming
    /// the flag), else the default, else a free port when the default is taken (on a shared
    /// machine another swarm may hold it).
    pub fn addr(&self) -> Option<std::net::SocketAddr> {
        if self.no_viewer {
            return None;
        }
        if let Some(a) = self.viewer {
            return Some(a);
        }
        let default: std::net::SocketAddr = DEFAULT_VIEWER.parse().expect("a socket address");
        if std::net::TcpListener::bind(default).is_ok() {
            return Some(default);
        }
        tracing::info!(
            "{DEFAULT_VIEWER} is taken: the viewer takes a free port (--viewer ADDR to choose)"
        );
        Some(std::net::SocketAddr::from(([127, 0, 0, 1], 0)))
    }
}
