//! The Zenoh binding of the protocol, shared by every process of the swarm: the one crate of
//! `protocol/` that does I/O.
//!
//! `protocol` and `swarm-args` stay pure; this crate turns the shared flags into a Zenoh
//! session ([`ZenohSession`]), publishes typed messages through the versioned envelope, and
//! decodes what arrives counting and logging bad input instead of panicking. It may touch the
//! network, the signal handlers and the process's clock; nothing pure may depend on it.

pub mod ros2;
pub mod secure;
pub mod session_cap;
pub mod threads;

pub use swarm_args::{Mode, SwarmArgs, ZenohArgs};

use anyhow::Context;
use serde::{de::DeserializeOwned, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};
use zenoh::sample::Sample;
use zenoh::Session;

/// The largest message any session of the swarm takes from the network: the envelope's payload
/// limit plus room for the key and Zenoh's own headers. Bigger messages are dropped by the
/// transport, before they are reassembled.
pub const MAX_MESSAGE_BYTES: usize = protocol::MAX_PAYLOAD_BYTES + 64 * 1024;

fn json_list(items: &[String]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| format!("{s:?}")).collect();
    format!("[{}]", quoted.join(","))
}

/// What the shared flags mean to Zenoh: a configuration, and a session opened with it.
pub trait ZenohSession {
    /// The Zenoh configuration these flags describe.
    fn config(&self) -> anyhow::Result<zenoh::Config>;
    /// Open a session with these flags.
    fn open(&self) -> impl std::future::Future<Output = anyhow::Result<Session>> + Send;
}

impl ZenohSession for ZenohArgs {
    fn config(&self) -> anyhow::Result<zenoh::Config> {
        let mut c = match &self.config {
            Some(path) => zenoh::Config::from_file(path)
                .map_err(|e| anyhow::anyhow!("zenoh config {}: {e}", path.display()))?,
            None => zenoh::Config::default(),
        };
        let set = |c: &mut zenoh::Config, key: &str, value: String| {
            c.insert_json5(key, &value)
                .map_err(|e| anyhow::anyhow!("zenoh config {key} = {value}: {e}"))
        };
        // Flags override the file; without a file, our defaults apply.
        let from_file = self.config.is_some();
        if let Some(mode) = self.mode.or((!from_file).then_some(Mode::Client)) {
            set(&mut c, "mode", format!("{:?}", mode.as_str()))?;
        }
        if self.multicast || !from_file {
            set(
                &mut c,
                "scouting/multicast/enabled",
                self.multicast.to_string(),
            )?;
        }
        check_endpoints("connect", &self.connect)?;
        check_endpoints("listen", &self.listen)?;
        let client = self.mode == Some(Mode::Client) || (self.mode.is_none() && !from_file);
        let nowhere = client && self.connect.is_empty() && !self.multicast && !from_file;
        anyhow::ensure!(
            !nowhere,
            "no router to connect to: pass --connect tcp/HOST:7447 (or set SWARM_ZENOH_CONNECT)"
        );
        if !self.connect.is_empty() {
            set(&mut c, "connect/endpoints", json_list(&self.connect))?;
        }
        if !self.listen.is_empty() {
            set(&mut c, "listen/endpoints", json_list(&self.listen))?;
        }
        secure::check_listen(&self.listen, self.secure.as_deref(), self.insecure)?;
        if let Some(dir) = &self.secure {
            let identity = self.identity.as_deref().ok_or_else(|| {
                anyhow::anyhow!("with --secure, name this process's certificate with --identity")
            })?;
            secure::apply_tls(
                &mut c,
                &secure::CertDir(dir.clone()),
                identity,
                !self.listen.is_empty(),
            )?;
        }
        if let Some(acl) = &self.access_control {
            c.insert_json5("access_control", acl)
                .map_err(|e| anyhow::anyhow!("zenoh access control: {e}"))?;
        }
        if let Some(n) = self.max_sessions {
            set(&mut c, "transport/unicast/max_sessions", n.to_string())?;
        }
        // The largest legitimate message is a camera frame under the envelope's limit; Zenoh
        // would otherwise reassemble up to 1 GiB from a peer before our decoder sees it.
        if !self.chaos_unbounded_transport {
            set(
                &mut c,
                "transport/link/rx/max_message_size",
                MAX_MESSAGE_BYTES.to_string(),
            )?;
        }
        if self.mode == Some(Mode::Client) || (self.mode.is_none() && !from_file) {
            // Wait for the router forever, retrying quickly: processes may start in any order and
            // the router may restart under us.
            set(&mut c, "connect/timeout_ms", "-1".into())?;
            set(
                &mut c,
                "connect/retry",
                "{period_init_ms: 100, period_max_ms: 1000, period_increase_factor: 2}".into(),
            )?;
        }
        Ok(c)
    }

    fn open(&self) -> impl std::future::Future<Output = anyhow::Result<Session>> + Send {
        let config = self.config();
        let (mode, connect, listen) = (self.mode, self.connect.clone(), self.listen.clone());
        async move {
            let config = config?;
            if !connect.is_empty() {
                tracing::info!(?connect, "opening a zenoh session (waits for the router)");
            }
            zenoh::open(config).await.map_err(|e| {
                anyhow::anyhow!(
                    "cannot open a zenoh session (mode {}, connect {connect:?}, listen {listen:?}): {e}",
                    mode.map_or("from config", Mode::as_str),
                )
            })
        }
    }
}

/// Publish `msg` on `key` in the current envelope.
pub async fn put<T: Serialize>(session: &Session, key: &str, msg: &T) -> anyhow::Result<()> {
    session
        .put(key, protocol::encode(msg))
        .await
        .map_err(|e| anyhow::anyhow!("put {key}: {e}"))
        .context("zenoh")
}

/// `key`, declared to the session once: a put on it is then routed from the session's table
/// entry for it, where a plain key's put is matched against every key the session holds.
pub async fn declare_key(
    session: &Session,
    key: String,
) -> anyhow::Result<zenoh::key_expr::KeyExpr<'static>> {
    session
        .declare_keyexpr(key.clone())
        .await
        .map_err(|e| anyhow::anyhow!("declaring the key {key}: {e}"))
}

/// [`put`] on a key made by [`declare_key`].
pub async fn put_declared<T: Serialize>(
    session: &Session,
    key: &zenoh::key_expr::KeyExpr<'static>,
    msg: &T,
) -> anyhow::Result<()> {
    session
        .put(key, protocol::encode(msg))
        .await
        .map_err(|e| anyhow::anyhow!("put {key}: {e}"))
        .context("zenoh")
}

/// Counts of what arrived and what was refused, per process.
#[derive(Debug, Default)]
pub struct InputStats {
    pub received: AtomicU64,
    pub rejected: AtomicU64,
    /// Payload bytes of everything received.
    pub bytes: AtomicU64,
}

impl InputStats {
    pub fn received(&self) -> u64 {
        self.received.load(Ordering::Relaxed)
    }
    pub fn rejected(&self) -> u64 {
        self.rejected.load(Ordering::Relaxed)
    }
    pub fn bytes(&self) -> u64 {
        self.bytes.load(Ordering::Relaxed)
    }
}

/// Subscribe to `key`: every sample is decoded through the envelope and handed to `forward`; a bad
/// one is counted in `stats` and dropped (see [`decode_sample`]). The subscription lasts as long
/// as the returned handle.
pub async fn subscribe<T, F>(
    session: &Session,
    key: impl Into<String>,
    stats: &std::sync::Arc<InputStats>,
    forward: F,
) -> anyhow::Result<zenoh::pubsub::Subscriber<()>>
where
    T: DeserializeOwned,
    F: Fn(T) + Send + Sync + 'static,
{
    subscribe_keyed(session, key, stats, move |_, v| forward(v)).await
}

/// [`subscribe`], handing `forward` the sample's key too (for checks the key decides, such as
/// which robot a message is for).
pub async fn subscribe_keyed<T, F>(
    session: &Session,
    key: impl Into<String>,
    stats: &std::sync::Arc<InputStats>,
    forward: F,
) -> anyhow::Result<zenoh::pubsub::Subscriber<()>>
where
    T: DeserializeOwned,
    F: Fn(&str, T) + Send + Sync + 'static,
{
    let key = key.into();
    let stats = stats.clone();
    session
        .declare_subscriber(key.clone())
        .callback(move |s| {
            if let Some(v) = decode_sample::<T>(&s, &stats) {
                forward(s.key_expr().as_str(), v);
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("subscribing to {key}: {e}"))
}

/// Decode a sample's payload; a bad one is counted, logged at debug level, and dropped.
pub fn decode_sample<T: DeserializeOwned>(sample: &Sample, stats: &InputStats) -> Option<T> {
    stats.received.fetch_add(1, Ordering::Relaxed);
    let bytes = sample.payload().to_bytes();
    stats.bytes.fetch_add(bytes.len() as u64, Ordering::Relaxed);
    match protocol::decode::<T>(&bytes) {
        Ok(v) => Some(v),
        Err(e) => {
            let n = stats.rejected.fetch_add(1, Ordering::Relaxed) + 1;
            // Logged at warn for the first few so an operator sees a misconfigured peer.
            if n <= 5 {
                tracing::warn!(key = %sample.key_expr(), error = %e, "dropped a bad message");
            } else {
                tracing::debug!(key = %sample.key_expr(), error = %e, "dropped a bad message");
            }
            None
        }
    }
}

/// Publish `msg` on `key`, waiting for room instead of dropping when the link is congested: for
/// the few messages that must not be lost on a healthy link (truth events, beliefs).
pub async fn put_reliable<T: Serialize>(
    session: &Session,
    key: &str,
    msg: &T,
) -> anyhow::Result<()> {
    session
        .put(key, protocol::encode(msg))
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .await
        .map_err(|e| anyhow::anyhow!("put {key}: {e}"))
}

/// Logging for every binary of the swarm: `RUST_LOG` if set, else info (Zenoh's own chatter at
/// warn), to stderr.
pub fn init_logging() {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info,zenoh=warn")),
        )
        .with_writer(std::io::stderr)
        // Colour only for a person at a terminal: a pipe or a log file gets plain text, and
        // NO_COLOR (https://no-color.org) turns it off everywhere.
        .with_ansi(
            std::io::IsTerminal::is_terminal(&std::io::stderr())
                && std::env::var_os("NO_COLOR").is_none(),
        )
        .init();
}

/// An endpoint is `PROTOCOL/ADDRESS` (`tcp/127.0.0.1:7447`, `quic/router:7447`): checked here so
/// a typo gets one clear line, not the configuration parser's internals.
fn check_endpoints(flag: &str, endpoints: &[String]) -> anyhow::Result<()> {
    for e in endpoints {
        let ok = e.split_once('/').is_some_and(|(proto, addr)| {
            !proto.is_empty()
                && proto.chars().all(|c| c.is_ascii_alphanumeric() || c == '-')
                && !addr.is_empty()
        });
        anyhow::ensure!(
            ok,
            "--{flag} {e:?}: an endpoint is PROTOCOL/ADDRESS, e.g. tcp/127.0.0.1:7447"
        );
    }
    Ok(())
}

/// A binary's exit: success, or the error's whole chain on stderr and exit code 1.
pub fn exit_code(result: anyhow::Result<()>) -> std::process::ExitCode {
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

/// Close a session, naming it in the error.
pub async fn close(session: Session) -> anyhow::Result<()> {
    session
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("closing the zenoh session: {e}"))
}

/// Resolves on Ctrl-C or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = tokio::signal::ctrl_c();
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .expect("installing a SIGTERM handler");
    tokio::select! {
        _ = ctrl_c => {}
        _ = term.recv() => {}
    }
}

/// CPU seconds (user + system) this process has used so far: what a benchmark reads to say
/// which process a swarm's time goes to.
pub fn own_cpu_seconds() -> f64 {
    // SAFETY: getrusage only fills the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return 0.0;
    }
    let t = |tv: libc::timeval| tv.tv_sec as f64 + tv.tv_usec as f64 / 1e6;
    t(u.ru_utime) + t(u.ru_stime)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_become_config() {
        let args = ZenohArgs {
            connect: vec!["tcp/127.0.0.1:7447".into()],
            ..ZenohArgs::default()
        };
        let c = args.config().unwrap();
        let text = format!("{c}");
        assert!(text.contains("tcp/127.0.0.1:7447"), "{text}");
        let bad = ZenohArgs {
            connect: vec!["nonsense".into()],
            ..ZenohArgs::default()
        };
        let e = bad.config().unwrap_err().to_string();
        assert!(e.contains("PROTOCOL/ADDRESS"), "{e}");
        let nowhere = ZenohArgs::default().config().unwrap_err().to_string();
        assert!(nowhere.contains("--connect tcp/HOST:7447"), "{nowhere}");
        let missing = ZenohArgs {
            config: Some("/nonexistent/zenoh.json5".into()),
            ..ZenohArgs::default()
        };
        assert!(missing
            .config()
            .unwrap_err()
            .to_string()
            .contains("zenoh config"));
    }

    #[test]
    fn every_process_applies_the_same_floor_geometry() {
        let args = |scale: f64, door: Option<f64>| SwarmArgs {
            run: "t".into(),
            env: "A".into(),
            floor_plan: None,
            floor_scale: scale,
            door_width: door,
        };
        let plain = args(1.0, None).plan().unwrap();
        let scaled = args(2.0, Some(1.5)).plan().unwrap();
        let (lo, hi) = plain.bounds();
        let (lo2, hi2) = scaled.bounds();
        assert_eq!((lo2.x, hi2.x), (2.0 * lo.x, 2.0 * hi.x));
        assert_eq!((lo2.y, hi2.y), (2.0 * lo.y, 2.0 * hi.y));
        assert_eq!(plain.adjacency, scaled.adjacency);
        for d in &scaled.doors {
            assert!((d.segment.length() - 1.5).abs() < 1e-9);
        }
        let err = args(50.0, None).plan().unwrap_err().to_string();
        assert!(err.contains("--floor-scale"), "{err}");
    }
}
