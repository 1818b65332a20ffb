//! One identity cannot crowd out the others: 1000 sessions attempted with robot 3's certificate
//! against a secure `swarm router` whose global session limit is small, and robot 0 must still
//! get in and be routed. Without the cap per certificate (`--sessions-per-identity 0`) the same
//! attack locks robot 0 out, so the test shows both sides.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;
use swarm_tests::{bin, free_port, Reaper};
use swarm_zenoh::{ZenohArgs, ZenohSession};

/// Attempted sessions of the one identity.
const ATTEMPTS: usize = 1000;
/// Zenoh's global limit on the router's sessions in this test (its default is 1000): small,
/// so the attack would fill it many times over.
const GLOBAL_MAX_SESSIONS: usize = 40;

fn temp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("swarm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A session config for `identity`, connecting once (no retry loop: a refused one fails).
fn config(dir: &Path, identity: &str, port: u16) -> zenoh::Config {
    config_waiting(dir, identity, port, 10_000)
}

/// The same, giving up on the router after `timeout_ms`.
fn config_waiting(dir: &Path, identity: &str, port: u16, timeout_ms: u64) -> zenoh::Config {
    let mut c = ZenohArgs {
        connect: vec![format!("quic/127.0.0.1:{port}")],
        secure: Some(dir.join(identity)),
        identity: Some(identity.into()),
        ..ZenohArgs::default()
    }
    .config()
    .expect("a valid config");
    for (k, v) in [
        ("connect/exit_on_failure", "true"),
        // Keep a closed attacker session from hammering the router at once (the cap holds
        // either way; this keeps the test's load on two cores modest).
        (
            "connect/retry",
            "{period_init_ms: 2000, period_max_ms: 8000, period_increase_factor: 2}",
        ),
    ] {
        c.insert_json5(k, v).expect("a valid key");
    }
    c.insert_json5("connect/timeout_ms", &timeout_ms.to_string())
        .expect("a valid key");
    c
}

/// Start a secure router with `cap` sessions per identity; returns it and its log file.
fn router(dir: &Path, port: u16, cap: usize) -> (Reaper, std::path::PathBuf) {
    let conf = dir.join("router.json5");
    std::fs::write(
        &conf,
        format!("{{ transport: {{ unicast: {{ max_sessions: {GLOBAL_MAX_SESSIONS} }} }} }}"),
    )
    .unwrap();
    let log = dir.join(format!("router-{cap}.log"));
    let child = Command::new(bin("swarm"))
        .args(["router", "--listen", &format!("quic/127.0.0.1:{port}")])
        .args(["--robots", "4", "--zenoh-config"])
        .arg(&conf)
        .args(["--sessions-per-identity", &cap.to_string(), "--secure"])
        .arg(dir.join("router"))
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    (Reaper(child), log)
}

/// Until the router takes a session (it has just been started), for at most 30 s.
async fn wait_for_router(dir: &Path, port: u16) {
    let t0 = std::time::Instant::now();
    loop {
        if let Ok(s) = zenoh::open(config(dir, "observer", port)).await {
            let _ = s.close().await;
            return;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "the router never came up"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// Whether robot 0 gets a session in and its own command through the router to the observer.
async fn robot0_is_routed(dir: &Path, port: u16) -> bool {
    let observer = match tokio::time::timeout(
        Duration::from_secs(10),
        zenoh::open(config(dir, "observer", port)),
    )
    .await
    {
        Ok(Ok(s)) => s,
        other => {
            eprintln!("the observer got no session: {:?}", other.map(|r| r.err()));
            return false;
        }
    };
    let sub = observer
        .declare_subscriber("swarm/cap/robot/0/cmd")
        .await
        .unwrap();
    let ok = match tokio::time::timeout(
        Duration::from_secs(10),
        zenoh::open(config(dir, "robot-0", port)),
    )
    .await
    {
        Ok(Ok(robot0)) => {
            let mut got = false;
            for _ in 0..20 {
                robot0
                    .put("swarm/cap/robot/0/cmd", vec![1u8])
                    .await
                    .unwrap();
                if let Ok(Ok(_)) =
                    tokio::time::timeout(Duration::from_millis(250), sub.recv_async()).await
                {
                    got = true;
                    break;
                }
            }
            let _ = robot0.close().await;
            got
        }
        other => {
            eprintln!("robot 0 got no session: {:?}", other.map(|r| r.err()));
            false
        }
    };
    let _ = observer.close().await;
    ok
}

/// The sessions that still have their router; the others are closed for good.
async fn still_connected(held: Vec<zenoh::Session>) -> Vec<zenoh::Session> {
    let mut still = Vec::new();
    for s in held {
        if s.info().routers_zid().await.next().is_some() {
            still.push(s);
        } else {
            let _ = s.close().await;
        }
    }
    still
}

/// `ATTEMPTS` sessions as robot 3, 50 at a time. The attacker keeps every session the router
/// keeps; one the router closed is dropped (a closed Zenoh client would otherwise reconnect on
/// its own forever, and each costs ~10 MB here). Then robot 0 tries its luck, while the attacker
/// still holds what it got. Returns the sessions held and whether robot 0 was routed.
async fn flood_then(dir: &Path, port: u16) -> (usize, bool) {
    let mut held: Vec<zenoh::Session> = Vec::new();
    for _ in 0..ATTEMPTS / 50 {
        let batch: Vec<_> = (0..50)
            .map(|_| {
                // A session the router closes is retried inside `open` until this runs out.
                let c = config_waiting(dir, "robot-3", port, 1000);
                tokio::spawn(async move { zenoh::open(c).await })
            })
            .collect();
        for h in batch {
            if let Ok(Ok(s)) = h.await {
                held.push(s);
            }
        }
        // The cap closes a session right after it is made: give it the time, then keep only
        // the sessions still connected.
        tokio::time::sleep(Duration::from_millis(200)).await;
        held = still_connected(held).await;
    }
    // A close the router has sent may not have reached its session yet on a loaded machine:
    // count once the number connected has stopped falling.
    for _ in 0..20 {
        let before = held.len();
        tokio::time::sleep(Duration::from_millis(250)).await;
        held = still_connected(held).await;
        if held.len() == before {
            break;
        }
    }
    let kept = held.len();
    let routed = robot0_is_routed(dir, port).await;
    for s in held {
        let _ = s.close().await;
    }
    (kept, routed)
}

#[test]
fn one_identity_cannot_crowd_out_the_others() {
    let dir = temp("session-cap");
    let o = Command::new(bin("swarm"))
        .args(["certs", "--robots", "4", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rt = tokio::runtime::Runtime::new().unwrap();

    // The cap (its default): robot 3 keeps at most a few sessions, robot 0 is served.
    let port = free_port();
    let (r, log) = router(&dir, port, 4);
    rt.block_on(async {
        wait_for_router(&dir, port).await;
        assert!(
            robot0_is_routed(&dir, port).await,
            "no swarm without an attack"
        );
        let (kept, routed) = flood_then(&dir, port).await;
        println!("under the cap: robot 3 kept {kept} of {ATTEMPTS} attempted sessions");
        assert!(kept <= 4, "robot 3 kept {kept} sessions under a cap of 4");
        assert!(
            routed,
            "robot 0 was crowded out by {ATTEMPTS} sessions of robot 3 under the cap"
        );
    });
    drop(r);
    let text = std::fs::read_to_string(&log).unwrap();
    let closed = text
        .lines()
        .filter(|l| l.contains("this identity already holds its cap"))
        .count();
    println!("the router closed {closed} sessions of robot 3 at its cap");
    assert!(
        closed > GLOBAL_MAX_SESSIONS,
        "the router closed only {closed} of robot 3's sessions:\n{text}"
    );
    assert!(
        !text.contains("identity=robot-0"),
        "robot 0 was refused:\n{text}"
    );

    // No cap: the same attack fills the router and robot 0 is locked out.
    let port = free_port();
    let (r, _log) = router(&dir, port, 0);
    rt.block_on(async {
        wait_for_router(&dir, port).await;
        assert!(
            robot0_is_routed(&dir, port).await,
            "no swarm without an attack"
        );
        let (kept, routed) = flood_then(&dir, port).await;
        println!("without the cap: robot 3 kept {kept}, robot 0 routed: {routed}");
        assert!(
            kept >= GLOBAL_MAX_SESSIONS - 2,
            "robot 3 held only {kept} sessions without the cap"
        );
        assert!(
            !routed,
            "without the cap robot 0 still got in: the test does not measure a crowding out"
        );
    });
    drop(r);
    let _ = std::fs::remove_dir_all(&dir);
}
