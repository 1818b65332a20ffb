//! Helpers shared by the end-to-end tests in `tests/`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

/// A binary of the workspace (`swarm`, `world-service`, `robot-agent`): they live beside the
/// test's `deps/` directory, built by `cargo test --release --workspace`.
pub fn bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let dir = exe.parent().and_then(|d| d.parent()).expect("target dir");
    let p = dir.join(name);
    assert!(
        p.is_file(),
        "{} is missing: run the tests with `cargo test --release --workspace`",
        p.display()
    );
    p
}

/// A free TCP port on loopback (bound and released), never one this test binary was given
/// before (see `swarm_supervise::child::free_port`: two asked for back to back may otherwise be
/// one).
pub fn free_port() -> u16 {
    swarm_supervise::child::free_port().expect("a free port")
}

/// A child process stopped when dropped, so a failing assertion leaves nothing behind: SIGTERM
/// first (a `swarm` then stops its own children in order), SIGKILL after 10 s.
pub struct Reaper(pub std::process::Child);

impl Drop for Reaper {
    fn drop(&mut self) {
        // SAFETY: signalling our own child.
        unsafe {
            libc::kill(self.0.id() as i32, libc::SIGTERM);
        }
        let t0 = std::time::Instant::now();
        while t0.elapsed() < std::time::Duration::from_secs(10) {
            if self.0.try_wait().ok().flatten().is_some() {
                return;
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A Zenoh client config for a router on loopback `port`, with user/password credentials if
/// given (multicast scouting off, as everywhere in the tests).
pub fn zenoh_client(port: u16, credentials: Option<(&str, &str)>) -> zenoh::Config {
    let mut c = zenoh::Config::default();
    let set = |c: &mut zenoh::Config, k: &str, v: String| {
        c.insert_json5(k, &v)
            .unwrap_or_else(|e| panic!("zenoh config {k}: {e}"))
    };
    set(&mut c, "mode", "\"client\"".into());
    set(
        &mut c,
        "connect/endpoints",
        format!("[\"tcp/127.0.0.1:{port}\"]"),
    );
    set(&mut c, "scouting/multicast/enabled", "false".into());
    if let Some((user, password)) = credentials {
        set(&mut c, "transport/auth/usrpwd/user", format!("{user:?}"));
        set(
            &mut c,
            "transport/auth/usrpwd/password",
            format!("{password:?}"),
        );
    }
    c
}

/// Opens a session, retrying for up to 30 s while the router starts.
pub async fn open_retrying(config: impl Fn() -> zenoh::Config) -> zenoh::Session {
    let t0 = std::time::Instant::now();
    loop {
        match zenoh::open(config()).await {
            Ok(s) => return s,
            Err(e) => {
                assert!(
                    t0.elapsed() < std::time::Duration::from_secs(30),
                    "router unreachable: {e}"
                );
                tokio::time::sleep(std::time::Duration::from_millis(200)).await;
            }
        }
    }
}

/// Whether a Zenoh session with this configuration opens within a few seconds (no retrying:
/// a refused session fails at once).
pub async fn opens(mut c: zenoh::Config) -> bool {
    c.insert_json5("connect/timeout_ms", "3000")
        .expect("a valid key");
    c.insert_json5("connect/exit_on_failure", "true")
        .expect("a valid key");
    matches!(
        tokio::time::timeout(std::time::Duration::from_secs(10), zenoh::open(c)).await,
        Ok(Ok(_))
    )
}

/// The python of a virtual environment `name` under the target directory with `packages`
/// (pinned) installed, made once per target directory; None (and a SKIPPED line) if this machine
/// has no python3 with venv (CI installs python3-venv, so there it always exists).
pub fn venv(name: &str, packages: &[&str]) -> Option<PathBuf> {
    static MAKING: Mutex<()> = Mutex::new(());
    let _one = MAKING.lock().unwrap_or_else(|p| p.into_inner());
    let target = bin("swarm")
        .parent()
        .and_then(Path::parent)
        .expect("target dir")
        .to_path_buf();
    let venv = target.join(name);
    let py = venv.join("bin/python");
    let ready = venv.join(".installed");
    let wanted = packages.join("\n") + "\n";
    if std::fs::read_to_string(&ready).ok().as_deref() == Some(wanted.as_str()) {
        return Some(py);
    }
    let made = Command::new("python3")
        .args(["-m", "venv"])
        .arg(&venv)
        .status();
    if !matches!(made, Ok(s) if s.success()) {
        eprintln!("SKIPPED: no python3 with venv here (install python3-venv)");
        return None;
    }
    let o = Command::new(&py)
        .args(["-m", "pip", "install", "--quiet"])
        .args(packages)
        .output()
        .expect("running pip");
    assert!(
        o.status.success(),
        "pip could not install {packages:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::write(&ready, wanted).expect("writing the venv's marker");
    Some(py)
}

/// The last line of `text` that is JSON: what a program reports on stdout after whatever its
/// libraries logged there first.
pub fn last_json(text: &[u8]) -> Option<serde_json::Value> {
    String::from_utf8_lossy(text)
        .lines()
        .rev()
        .find_map(|l| serde_json::from_str(l).ok())
}

/// Stop an agent started with `--stats-json` and piped stdout and stderr (SIGTERM), and collect
/// what it said: its statistics if it exited cleanly (None if it failed), and its stderr.
pub fn stop_agent(agent: &mut Reaper) -> (Option<serde_json::Value>, String) {
    // SAFETY: signalling our own child.
    unsafe {
        libc::kill(agent.0.id() as i32, libc::SIGTERM);
    }
    let (stdout, stderr) = (
        agent.0.stdout.take().expect("piped stdout"),
        agent.0.stderr.take().expect("piped stderr"),
    );
    let status = agent.0.wait().expect("waiting for the agent");
    let lines = std::io::read_to_string(stdout).expect("the agent's stdout");
    let stderr = std::io::read_to_string(stderr).expect("the agent's stderr");
    let stats = status
        .success()
        .then(|| last_json(lines.as_bytes()).expect("the agent's statistics"));
    (stats, stderr)
}

/// The error an agent stops with on a ROS 2 robot whose cmd_vel takes Twist while it was told
/// to send TwistStamped (`--ros-distro jazzy`): it names both types.
pub fn assert_names_both_cmd_vel_types(stderr: &str) {
    assert!(
        stderr.contains("sends cmd_vel as geometry_msgs/msg/TwistStamped")
            && stderr.contains("takes geometry_msgs/msg/Twist:"),
        "{stderr}"
    );
}
