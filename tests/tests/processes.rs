//! The real system as separate processes: router (inside `swarm`), world-service and four
//! robot-agents on a free loopback port, 60 simulated seconds at 20x.

use std::process::Command;
use swarm_tests::bin;

/// Processes whose command line mentions `needle` (other than this test).
fn processes_mentioning(needle: &str) -> Vec<String> {
    let me = std::process::id().to_string();
    std::fs::read_dir("/proc")
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| {
            e.file_name()
                .to_string_lossy()
                .chars()
                .all(|c| c.is_ascii_digit())
        })
        .filter(|e| e.file_name().to_string_lossy() != me)
        .filter_map(|e| std::fs::read(e.path().join("cmdline")).ok())
        .map(|c| String::from_utf8_lossy(&c).replace('\0', " "))
        .filter(|c| c.contains(needle))
        .collect()
}

#[test]
fn four_agents_gossip_across_processes_and_nothing_is_left_behind() {
    let out = std::env::temp_dir().join(format!("swarm-proc-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let run_name = format!("proctest-{}", std::process::id());
    let o = Command::new(bin("swarm"))
        .env("SWARM_PERCEPTION", "parametric")
        .args([
            "run",
            "--no-viewer",
            "--env",
            "A",
            "--robots",
            "4",
            // Robots start in different rooms: the first record crosses after 4-20 s of
            // simulated time in most runs, but once not within 60 s.
            "--duration",
            "180",
            "--speed",
            "20",
        ])
        .args(["--seed", "3", "--run-name", &run_name, "--out"])
        .arg(&out)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "swarm run failed: {stderr}");

    // Gossip crossed between processes: some robot holds a record another robot made.
    let beliefs = std::fs::read_to_string(out.join("beliefs.csv")).unwrap();
    let relayed = beliefs.lines().skip(1).filter(|l| {
        let f: Vec<&str> = l.split(',').collect();
        f[1] != f[5]
    });
    assert!(
        relayed.count() > 0,
        "no record crossed between agents:\n{beliefs}"
    );

    // Every agent and the world reported; some agent changed cells and still heard gossip
    // afterwards (its re-declared subscriptions work).
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("processes.json")).unwrap())
            .unwrap();
    let agents: Vec<&serde_json::Value> = (0..4).map(|i| &stats[format!("robot-{i}")]).collect();
    assert!(
        agents
            .iter()
            .all(|a| a["sensor_readings"].as_u64().unwrap() > 100),
        "{stats}"
    );
    assert!(
        stats["world"]["sim_seconds"].as_f64().unwrap() >= 60.0,
        "{stats}"
    );
    assert!(
        agents
            .iter()
            .any(|a| a["cell_changes"].as_u64().unwrap() > 0
                && a["gossip_after_cell_change"].as_u64().unwrap() > 0),
        "no agent heard gossip after changing cells: {stats}"
    );
    assert!(agents
        .iter()
        .all(|a| a["messages_rejected"].as_u64().unwrap() == 0));

    // The same report files as the in-process experiment.
    for f in [
        "events.csv",
        "summary.json",
        "report.md",
        "ecdf.svg",
        "ecdf.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let left = processes_mentioning(&run_name);
    assert!(left.is_empty(), "processes left behind: {left:?}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_taken_router_port_is_a_clear_error() {
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = l.local_addr().unwrap().port().to_string();
    let o = Command::new(bin("swarm"))
        .env("SWARM_PERCEPTION", "parametric")
        .args([
            "run",
            "--no-viewer",
            "--robots",
            "1",
            "--duration",
            "1",
            "--router-port",
            &port,
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("already in use"), "{err}");
}

#[test]
fn missing_binaries_are_a_clear_error() {
    let empty = std::env::temp_dir().join(format!("swarm-nobin-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let o = Command::new(bin("swarm"))
        .env("SWARM_PERCEPTION", "parametric")
        .args([
            "run",
            "--no-viewer",
            "--robots",
            "1",
            "--duration",
            "1",
            "--bin-dir",
        ])
        .arg(&empty)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("world-service") && err.contains("not found"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&empty);
}

/// Pids of processes whose command line contains every needle.
fn pids_matching(needles: &[&str]) -> Vec<u32> {
    let me = std::process::id();
    std::fs::read_dir("/proc")
        .unwrap()
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().to_string_lossy().parse::<u32>().ok())
        .filter(|pid| *pid != me)
        .filter(|pid| {
            std::fs::read(format!("/proc/{pid}/cmdline")).is_ok_and(|c| {
                let c = String::from_utf8_lossy(&c).replace('\0', " ");
                needles.iter().all(|n| c.contains(n))
            })
        })
        .collect()
}

fn wait_for(what: &str, limit: std::time::Duration, mut f: impl FnMut() -> bool) {
    let start = std::time::Instant::now();
    while !f() {
        assert!(start.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
}

#[test]
fn up_restarts_killed_processes_and_stops_everything_on_sigterm() {
    let run_name = format!("uptest-{}", std::process::id());
    let port = swarm_tests::free_port().to_string();
    // State is kept by default; here in a temp folder, checked below and removed.
    let state = std::env::temp_dir().join(format!("swarm-up-state-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&state);
    let up = Command::new(bin("swarm"))
        .env("SWARM_PERCEPTION", "parametric")
        .args(["up", "--state-dir", state.to_str().unwrap()])
        .args([
            "--no-viewer",
            "--robots",
            "2",
            "--speed",
            "10",
            "--run",
            &run_name,
            "--router-port",
            &port,
        ])
        .args(["--restart", "on-failure", "--status-every", "1"])
        .env("RUST_LOG", "warn")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // If an assertion fails, the guard still stops `swarm up` (and so its children).
    let mut up = KillOnDrop(Some(up));
    let limit = std::time::Duration::from_secs(20);
    let agent1 = [run_name.as_str(), "robot-agent", "--id=1"];
    wait_for("all processes to start", limit, || {
        pids_matching(&[&run_name, "robot-agent"]).len() == 2
            && pids_matching(&[&run_name, "world-service"]).len() == 1
    });
    let victim = pids_matching(&agent1)[0];
    // SAFETY: signalling a process this test found by its command line.
    unsafe { libc::kill(victim as i32, libc::SIGKILL) };
    wait_for("the killed agent to come back", limit, || {
        let now = pids_matching(&agent1);
        now.len() == 1 && now[0] != victim
    });
    // Kill the world: it comes back resuming the run's clock, not from zero.
    let world = [run_name.as_str(), "world-service"];
    let old_world = pids_matching(&world)[0];
    std::thread::sleep(std::time::Duration::from_millis(1500));
    // SAFETY: as above.
    unsafe { libc::kill(old_world as i32, libc::SIGKILL) };
    wait_for("the world to come back", limit, || {
        let now = pids_matching(&world);
        now.len() == 1 && now[0] != old_world
    });
    let new_world = pids_matching(&world)[0];
    let cmdline =
        String::from_utf8_lossy(&std::fs::read(format!("/proc/{new_world}/cmdline")).unwrap())
            .replace('\0', " ");
    let resumed: f64 = cmdline
        .split("--start-at=")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("restarted world without --start-at: {cmdline}"));
    assert!(resumed > 0.0, "{cmdline}");
    let mut up = up.0.take().unwrap();
    // SAFETY: signalling our own child.
    unsafe { libc::kill(up.id() as i32, libc::SIGTERM) };
    let status = up.wait().unwrap();
    assert!(status.success(), "swarm up exited with {status}");
    wait_for(
        "every child to be gone",
        std::time::Duration::from_secs(5),
        || processes_mentioning(&run_name).is_empty(),
    );
    // The robots kept their records in the run's state folder.
    let saved = std::fs::read_dir(state.join(&run_name))
        .map(|d| {
            d.flatten()
                .filter(|e| e.file_name().to_string_lossy().ends_with(".records"))
                .count()
        })
        .unwrap_or(0);
    let _ = std::fs::remove_dir_all(&state);
    assert!(saved > 0, "swarm up kept no state file");
}

/// The compose file is valid, and so are the ones for real DDS robots (`swarm compose
/// --dds-robots`, secure and `--insecure`); CI installs Debian's docker-compose to check them
/// offline.
#[test]
fn docker_compose_file_validates() {
    let checked_in =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy/docker-compose.yml");
    let mut files = vec![checked_in];
    let mut written = Vec::new();
    for (tag, flags) in [("dds", &["--insecure"][..]), ("dds-secure", &[][..])] {
        let path =
            std::env::temp_dir().join(format!("swarm-{tag}-compose-{}.yml", std::process::id()));
        let o = Command::new(bin("swarm"))
            .args(["compose", "--robots", "3", "--dds-robots"])
            .args(flags)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::write(&path, &o.stdout).unwrap();
        files.push(path.clone());
        written.push(path);
    }
    for compose in &files {
        match Command::new("docker-compose")
            .arg("-f")
            .arg(compose)
            .args(["config", "-q"])
            .output()
        {
            Err(_) => eprintln!("docker-compose is not installed: skipping (CI installs it)"),
            Ok(o) => assert!(
                o.status.success(),
                "{}: {}",
                compose.display(),
                String::from_utf8_lossy(&o.stderr)
            ),
        }
    }
    for path in written {
        let _ = std::fs::remove_file(path);
    }
}

/// Stops a child process when dropped (SIGTERM, then SIGKILL).
struct KillOnDrop(Option<std::process::Child>);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            // SAFETY: signalling our own child.
            unsafe { libc::kill(c.id() as i32, libc::SIGTERM) };
            std::thread::sleep(std::time::Duration::from_secs(2));
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// `swarm bench keepup` on tiled floors: the plan it writes is the one every process reads, and
/// a row reports the copies and the gossip each agent heard. With a baseline (here the same
/// binaries) every point runs with both, baseline first; the agents run on Zenoh's own thread
/// pools (`--threads pools`), the path every other test here leaves out. (Whether it keeps up
/// depends on the machine; not asserted.)
#[test]
fn keepup_runs_the_swarm_on_tiled_copies() {
    let bin_dir = bin("swarm").parent().unwrap().to_path_buf();
    let o = Command::new(bin("swarm"))
        .args([
            "bench",
            "keepup",
            "--robots",
            "4",
            "--speeds",
            "5",
            "--wall-seconds",
            "2",
            "--robots-per-copy",
            "2",
            "--agent-threads",
            "pools",
            "--json",
            "--baseline-bin-dir",
        ])
        .arg(&bin_dir)
        .env("RUST_LOG", "warn")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let pid = o.id();
    let o = o.wait_with_output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows: Vec<serde_json::Value> = serde_json::from_str(&out).unwrap();
    let who: Vec<&str> = rows
        .iter()
        .map(|r| r["binaries"].as_str().unwrap())
        .collect();
    assert_eq!(who, ["baseline", "current"], "{out}");
    for r in &rows {
        assert_eq!(
            (r["robots"].as_u64(), r["floor_copies"].as_u64()),
            (Some(4), Some(2)),
            "4 robots on 2 copies: {out}"
        );
        let heard = r["gossip_heard_per_sim_s"].as_f64().unwrap();
        assert!(heard.is_finite() && heard >= 0.0, "{out}");
        assert!(
            r["achieved_speed"].as_f64().unwrap() > 0.0,
            "the world ran: {out}"
        );
        assert!(
            r["command_ratio"].as_f64().unwrap() > 0.0,
            "agents on Zenoh's pools drive their robots: {out}"
        );
    }
    let plans = std::env::temp_dir().join(format!("swarm-keepup-plans-{pid}"));
    assert!(!plans.exists(), "the tiled plans are removed");
}
