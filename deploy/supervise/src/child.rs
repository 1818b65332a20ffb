//! Starting, watching and stopping child processes (what they are started with is the recipe's).
//!
//! Every child gets `PR_SET_PDEATHSIG`, so none outlives `swarm` even if `swarm` is killed with
//! SIGKILL; its stderr is prefixed with its name (coloured on a terminal) and its stdout lines are
//! kept for the caller (the agents and the world print their statistics there as JSON).

use anyhow::Context;
use std::io::IsTerminal;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::process::{Child, Command};

/// Where the sibling binaries (`world-service`, `robot-agent`) are: `--bin-dir`, else the
/// directory of the running `swarm`.
pub fn bin_dir(explicit: Option<&Path>) -> anyhow::Result<PathBuf> {
    if let Some(d) = explicit {
        return Ok(d.to_path_buf());
    }
    let exe = std::env::current_exe().context("locating the swarm binary")?;
    Ok(exe
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(".")))
}

/// The path of binary `name` in `dir`, or a clear error naming the build command.
pub fn binary(dir: &Path, name: &str) -> anyhow::Result<PathBuf> {
    let p = dir.join(name);
    anyhow::ensure!(
        p.is_file(),
        "binary {} not found; build it with `cargo build --release --workspace` or pass --bin-dir",
        p.display()
    );
    Ok(p)
}

/// A started child process.
pub struct Proc {
    pub name: String,
    child: Child,
    stdout: Arc<Mutex<Vec<String>>>,
    readers: Vec<tokio::task::JoinHandle<()>>,
}

fn colour(i: usize) -> &'static str {
    const C: [&str; 6] = [
        "\x1b[36m", "\x1b[33m", "\x1b[32m", "\x1b[35m", "\x1b[34m", "\x1b[31m",
    ];
    C[i % C.len()]
}

/// Start `program args..` as `name`, without the environment variables `env_remove`; `index`
/// picks its log colour.
pub fn spawn(
    name: &str,
    index: usize,
    program: &Path,
    args: &[String],
    env_remove: &[String],
) -> anyhow::Result<Proc> {
    let mut cmd = Command::new(program);
    for var in env_remove {
        cmd.env_remove(var);
    }
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        // Its own process group: a terminal's Ctrl-C reaches only `swarm`, which stops the
        // children in order (and knows the run was interrupted).
        .process_group(0)
        // The user's Zenoh overrides are for `swarm` itself, not for every child.
        .env_remove("SWARM_ZENOH_CONFIG")
        .env_remove("SWARM_ZENOH_MODE")
        .env_remove("SWARM_ZENOH_CONNECT")
        .env_remove("SWARM_ZENOH_LISTEN")
        .kill_on_drop(true);
    // SAFETY: prctl is async-signal-safe and touches only the calling (child) process.
    unsafe {
        cmd.pre_exec(|| {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let mut child = cmd
        .spawn()
        .with_context(|| format!("starting {name} ({})", program.display()))?;
    let stdout = Arc::new(Mutex::new(Vec::new()));
    let mut readers = Vec::new();
    if let Some(out) = child.stdout.take() {
        let lines = stdout.clone();
        readers.push(tokio::spawn(async move {
            let mut r = BufReader::new(out);
            let mut buf = Vec::new();
            // Drain to EOF whatever the bytes: a stalled pipe would block the child.
            while r.read_until(b'\n', &mut buf).await.is_ok_and(|n| n > 0) {
                let line = String::from_utf8_lossy(&buf).trim_end().to_string();
                lines.lock().expect("stdout buffer").push(line);
                buf.clear();
            }
        }));
    }
    if let Some(err) = child.stderr.take() {
        let tty = std::io::stderr().is_terminal();
        let prefix = if tty {
            format!("{}{name:>10}\x1b[0m |", colour(index))
        } else {
            format!("{name:>10} |")
        };
        readers.push(tokio::spawn(async move {
            let mut r = BufReader::new(err);
            let mut buf = Vec::new();
            while r.read_until(b'\n', &mut buf).await.is_ok_and(|n| n > 0) {
                let line = String::from_utf8_lossy(&buf);
                // A closed stderr (e.g. piped into `head`) must not stop the draining.
                let _ = writeln!(std::io::stderr(), "{prefix} {}", line.trim_end());
                buf.clear();
            }
        }));
    }
    Ok(Proc {
        name: name.to_string(),
        child,
        stdout,
        readers,
    })
}

impl Proc {
    pub fn pid(&self) -> Option<u32> {
        self.child.id()
    }

    /// Wait for the process to exit on its own.
    pub async fn wait(&mut self) -> anyhow::Result<std::process::ExitStatus> {
        let status = self
            .child
            .wait()
            .await
            .with_context(|| format!("waiting for {}", self.name))?;
        for r in self.readers.drain(..) {
            let _ = r.await;
        }
        Ok(status)
    }

    /// Exited already? (non-blocking)
    pub fn try_status(&mut self) -> Option<std::process::ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// Ask the process to stop (SIGTERM), without waiting.
    pub fn terminate(&mut self) {
        if self.try_status().is_some() {
            return;
        }
        if let Some(pid) = self.child.id() {
            // SAFETY: sending a signal to our own child's pid.
            unsafe {
                libc::kill(pid as i32, libc::SIGTERM);
            }
        }
    }

    /// SIGTERM, then SIGKILL after `grace`; its output is drained either way.
    pub async fn stop(&mut self, grace: Duration) -> anyhow::Result<std::process::ExitStatus> {
        self.terminate();
        match tokio::time::timeout(grace, self.child.wait()).await {
            Ok(s) => {
                for r in self.readers.drain(..) {
                    let _ = r.await;
                }
                Ok(s?)
            }
            Err(_) => {
                tracing::warn!(process = %self.name, "did not stop in time; killing it");
                self.child.kill().await?;
                Ok(self.child.wait().await?)
            }
        }
    }

    /// Its resident memory now (`VmRSS`) and at its peak (`VmHWM`), and CPU time so far
    /// (user + system), from `/proc`, while it runs.
    pub fn usage(&self) -> Option<Usage> {
        let pid = self.pid()?;
        let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
        let kb_of = |field: &str| -> Option<f64> {
            status
                .lines()
                .find_map(|l| l.strip_prefix(field))?
                .trim()
                .trim_end_matches("kB")
                .trim()
                .parse()
                .ok()
        };
        let kb = kb_of("VmHWM:")?;
        let rss_kb = kb_of("VmRSS:")?;
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
        // After the command's ")": state is field 3, utime 14 and stime 15 (man 5 proc).
        let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
        let ticks: f64 =
            fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
        // SAFETY: sysconf has no preconditions.
        let per_s = unsafe { libc::sysconf(libc::_SC_CLK_TCK) }.max(1) as f64;
        Some(Usage {
            rss_mb: rss_kb / 1024.0,
            peak_rss_mb: kb / 1024.0,
            cpu_s: ticks / per_s,
        })
    }

    /// The last JSON line the process printed on stdout (its `--stats-json` counters).
    pub fn stats_json(&self) -> Option<serde_json::Value> {
        self.stdout_lines()
            .iter()
            .rev()
            .find_map(|l| serde_json::from_str(l).ok())
    }

    /// Lines the process printed on stdout so far.
    pub fn stdout_lines(&self) -> Vec<String> {
        self.stdout.lock().expect("stdout buffer").clone()
    }
}

/// What a process has used (see [`Proc::usage`]).
#[derive(Debug, Clone, Copy)]
pub struct Usage {
    pub rss_mb: f64,
    pub peak_rss_mb: f64,
    pub cpu_s: f64,
}

/// Stop them all at once: SIGTERM to every one, then one shared grace period, then SIGKILL.
pub async fn stop_all<'a>(procs: impl IntoIterator<Item = &'a mut Proc>, grace: Duration) {
    let procs: Vec<&mut Proc> = procs.into_iter().collect();
    let deadline = tokio::time::Instant::now() + grace;
    let mut procs = procs;
    for p in procs.iter_mut() {
        p.terminate();
    }
    for p in procs {
        let left = deadline.saturating_duration_since(tokio::time::Instant::now());
        let _ = p.stop(left.max(Duration::from_millis(10))).await;
    }
}

/// A free TCP port on loopback (bound and released; the tiny race is acceptable for tests and
/// single-host runs, and an explicit port can always be given).
/// A free TCP port on loopback for a child to listen on, never one this process was given
/// before, and outside the kernel's ephemeral range.
///
/// The port is checked and released, and the child binds it later. A port the kernel picked
/// (`bind(0)`) is free for it to pick again before then: for the next `bind(0)` (2000 calls here
/// return ~150 repeats), an in-process listener (a chaos proxy took its router's port, the
/// router died and the harness waited on it forever) or any outgoing connection's source port.
/// Two radio routers were sometimes given one port (a flaky chaos scenario, "7 of 8 processes
/// up"). Below the ephemeral range (`ip_local_port_range`) the kernel never picks a port by
/// itself, so only another such picker can take it, and this process never repeats one.
pub fn free_port() -> anyhow::Result<u16> {
    static GIVEN: std::sync::Mutex<Option<std::collections::HashSet<u16>>> =
        std::sync::Mutex::new(None);
    let mut given = GIVEN.lock().unwrap_or_else(|p| p.into_inner());
    let given = given.get_or_insert_with(Default::default);
    if let Some((lo, hi)) = below_ephemeral() {
        let seed = std::collections::hash_map::RandomState::new();
        for i in 0..4000u32 {
            let draw = std::hash::BuildHasher::hash_one(&seed, i);
            let port = lo + (draw % u64::from(hi - lo)) as u16;
            if !given.contains(&port) && std::net::TcpListener::bind(("127.0.0.1", port)).is_ok() {
                given.insert(port);
                return Ok(port);
            }
        }
    }
    for _ in 0..1000 {
        let l = std::net::TcpListener::bind("127.0.0.1:0").context("finding a free port")?;
        let port = l.local_addr()?.port();
        if given.insert(port) {
            return Ok(port);
        }
    }
    anyhow::bail!("no free port on 127.0.0.1 that this process was not given already")
}

/// Up to 12 000 ports just below the kernel's ephemeral range (Linux: 32768-60999 by default),
/// if it reads and leaves room above the privileged ports.
fn below_ephemeral() -> Option<(u16, u16)> {
    let range = std::fs::read_to_string("/proc/sys/net/ipv4/ip_local_port_range").ok()?;
    let low: u16 = range.split_whitespace().next()?.parse().ok()?;
    let start = low.checked_sub(12_000)?.max(1024);
    (low > start + 1000).then_some((start, low))
}

/// Fail early, with a clear message, when a port is taken.
pub fn check_port_free(port: u16) -> anyhow::Result<()> {
    std::net::TcpListener::bind(("127.0.0.1", port))
        .map(drop)
        .with_context(|| {
            format!("port {port} on 127.0.0.1 is already in use; pick another with --router-port")
        })
}

/// The router inside `swarm`, on `127.0.0.1:port`: plain TCP, or with `secure` (the swarm's
/// certificate folder; the router takes its own, `router/`) QUIC (TLS 1.3) only, with mutual authentication and the access control for `robots` robots.
/// The session, and the endpoint its clients connect to.
pub async fn open_router(
    port: u16,
    secure: Option<&Path>,
    robots: usize,
) -> anyhow::Result<(zenoh::Session, String)> {
    open_router_with(port, secure, robots, RouterLimits::default()).await
}

/// How many sessions a router inside `swarm` takes.
#[derive(Debug, Clone, Copy)]
pub struct RouterLimits {
    /// Zenoh's limit on all the router's sessions together (`None`: Zenoh's own, 1000).
    pub max_sessions: Option<usize>,
    /// At most this many sessions per certificate, when secure (0: no cap).
    pub sessions_per_identity: usize,
}

impl Default for RouterLimits {
    fn default() -> Self {
        RouterLimits {
            max_sessions: None,
            sessions_per_identity: swarm_zenoh::session_cap::DEFAULT_SESSIONS_PER_IDENTITY,
        }
    }
}

/// [`open_router`] with `limits` on its sessions.
pub async fn open_router_with(
    port: u16,
    secure: Option<&Path>,
    robots: usize,
    limits: RouterLimits,
) -> anyhow::Result<(zenoh::Session, String)> {
    let proto = if secure.is_some() {
        swarm_zenoh::secure::SECURE_PROTOCOL
    } else {
        "tcp"
    };
    let endpoint = format!("{proto}/127.0.0.1:{port}");
    let mut zenoh = crate::router::router_zenoh(
        vec![endpoint.clone()],
        vec![],
        secure.map(|d| swarm_zenoh::secure::CertDir::of(d, "router").0),
        robots,
    )?;
    zenoh.max_sessions = limits.max_sessions;
    let session = crate::router::open(&zenoh, limits.sessions_per_identity).await?;
    Ok((session, endpoint))
}

#[cfg(test)]
mod tests {
    /// The kernel repeats ports across `bind(0)` calls (~150 in 2000 on Linux); this never does,
    /// and never gives one the kernel would pick for a `bind(0)` of its own.
    #[test]
    fn free_ports_are_never_handed_out_twice_nor_ephemeral() {
        let mut seen = std::collections::HashSet::new();
        let ephemeral_from = super::below_ephemeral().map(|(_, low)| low);
        for _ in 0..2000 {
            let p = super::free_port().unwrap();
            assert!(seen.insert(p), "port {p} handed out twice");
            if let Some(low) = ephemeral_from {
                assert!(p < low, "port {p} is in the ephemeral range");
            }
        }
    }
}
