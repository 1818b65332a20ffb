//! Who may hold which key in the secure swarm: each process gets only its own identity's folder
//! and refuses any other (the whole swarm's, another identity's, one holding the CA's key); only
//! the router's certificate is a server's, so a robot's stolen certificate cannot pose as the
//! router; certificates expire; a revoked identity is refused everything by the router.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;
use swarm_tests::{bin, free_port, opens, Reaper};
use swarm_zenoh::{ZenohArgs, ZenohSession};

fn certs(dir: &Path, robots: &str) {
    let o = Command::new(bin("swarm"))
        .args(["certs", "--robots", robots, "--out"])
        .arg(dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn temp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("swarm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `program args` fails at once (before any network) with a message containing `expected`.
fn refused(program: &str, args: &[&str], secure: &Path, expected: &str) {
    let o = Command::new(bin(program))
        .args(args)
        .arg("--secure")
        .arg(secure)
        .args(["--connect", "quic/127.0.0.1:9"])
        .env("RUST_LOG", "off")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success(),
        "{program} {args:?} started with {secure:?}"
    );
    assert!(err.contains(expected), "{program} {args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn each_process_takes_only_its_own_folder() {
    let dir = temp("own-folder");
    certs(&dir, "4");
    // Nothing but the CA's folder holds the CA's key; every identity's key is its own.
    assert!(dir.join("ca/ca.key").is_file());
    for who in ["router", "world", "face", "observer", "robot-0", "robot-3"] {
        let own = dir.join(who);
        let names: Vec<String> = std::fs::read_dir(&own)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.contains(&"key.pem".to_string()), "{who}: {names:?}");
        assert_eq!(
            names.contains(&"sighting".into()),
            who.starts_with("robot-")
        );
        assert!(
            !names.iter().any(|n| n.ends_with(".key")),
            "{who}: {names:?}"
        );
        use std::os::unix::fs::PermissionsExt as _;
        let mode = std::fs::metadata(own.join("key.pem"))
            .unwrap()
            .permissions()
            .mode();
        assert_eq!(mode & 0o077, 0, "{who}'s key is readable by others");
    }
    let agent = ["--id", "0"];
    refused(
        "robot-agent",
        &agent,
        &dir,
        "whole swarm's certificate folder",
    );
    refused(
        "robot-agent",
        &agent,
        &dir.join("robot-3"),
        "holds \"robot-3\"'s certificate",
    );
    refused(
        "world-service",
        &[],
        &dir.join("robot-0"),
        "this process is \"world\"",
    );
    refused(
        "robot-agent",
        &["--id", "0", "--identity", "world"],
        &dir.join("robot-0"),
        "can only be robot-0",
    );
    std::fs::copy(dir.join("ca/ca.key"), dir.join("robot-0/ca.key")).unwrap();
    refused("robot-agent", &agent, &dir.join("robot-0"), "ca.key");
    std::fs::remove_file(dir.join("robot-0/ca.key")).unwrap();
    std::fs::copy(dir.join("robot-1/key.pem"), dir.join("robot-0/robot-1.pem")).unwrap();
    refused("robot-agent", &agent, &dir.join("robot-0"), "robot-1.pem");
    let _ = std::fs::remove_dir_all(&dir);
}

/// What `openssl x509` says about a certificate, or None without openssl.
fn x509(cert: &Path, args: &[&str]) -> Option<std::process::Output> {
    Command::new("openssl")
        .args(["x509", "-noout", "-in"])
        .arg(cert)
        .args(args)
        .output()
        .ok()
}

#[test]
fn only_the_router_is_a_server_and_certificates_expire() {
    let dir = temp("cert-kinds");
    certs(&dir, "2");
    let Some(router) = x509(&dir.join("router/cert.pem"), &["-text"]) else {
        println!("skipped: openssl is not installed");
        return;
    };
    let router = String::from_utf8_lossy(&router.stdout).to_string();
    let robot = x509(&dir.join("robot-1/cert.pem"), &["-text"]).unwrap();
    let robot = String::from_utf8_lossy(&robot.stdout).to_string();
    assert!(router.contains("TLS Web Server Authentication"), "{router}");
    assert!(router.contains("IP Address:127.0.0.1"), "{router}");
    assert!(robot.contains("TLS Web Client Authentication"), "{robot}");
    assert!(!robot.contains("Server Authentication"), "{robot}");
    assert!(!robot.contains("Subject Alternative Name"), "{robot}");
    // 90 days by default: valid in 89 days, expired in 91.
    let valid_in = |days: u64| {
        x509(
            &dir.join("robot-1/cert.pem"),
            &["-checkend", &(days * 86400).to_string()],
        )
        .unwrap()
        .status
        .success()
    };
    assert!(valid_in(89) && !valid_in(91));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A router of the attacker's, listening on `port` with `identity`'s certificate and key and no
/// access control: what a stolen robot could set up.
async fn rogue_router(dir: &Path, identity: &str, port: u16) -> zenoh::Session {
    let own = dir.join(identity);
    let mut c = zenoh::Config::default();
    let mut set = |k: &str, v: String| c.insert_json5(k, &v).unwrap();
    set("mode", "\"router\"".into());
    set("scouting/multicast/enabled", "false".into());
    set("listen/endpoints", format!("[\"quic/127.0.0.1:{port}\"]"));
    let path = |f: &str| format!("{:?}", own.join(f).display().to_string());
    set("transport/link/tls/root_ca_certificate", path("ca.pem"));
    set("transport/link/tls/listen_certificate", path("cert.pem"));
    set("transport/link/tls/listen_private_key", path("key.pem"));
    set("transport/link/tls/enable_mtls", "true".into());
    zenoh::open(c).await.unwrap()
}

#[test]
fn a_robot_certificate_cannot_pose_as_the_router() {
    let dir = temp("rogue-router");
    certs(&dir, "4");
    let robot0 = |port: u16| {
        ZenohArgs {
            connect: vec![format!("quic/127.0.0.1:{port}")],
            secure: Some(dir.join("robot-0")),
            identity: Some("robot-0".into()),
            ..ZenohArgs::default()
        }
        .config()
        .unwrap()
    };
    tokio::runtime::Runtime::new().unwrap().block_on(async {
        // The control: with the router's own certificate the same listener takes robot 0 ...
        let port = free_port();
        let real = rogue_router(&dir, "router", port).await;
        assert!(
            opens(robot0(port)).await,
            "robot 0 did not reach a real router"
        );
        real.close().await.unwrap();
        // ... with robot 3's it does not: robot 0 checks whom it reached.
        let port = free_port();
        let rogue = rogue_router(&dir, "robot-3", port).await;
        assert!(
            !opens(robot0(port)).await,
            "robot 0 connected to a router presenting robot 3's certificate"
        );
        rogue.close().await.unwrap();
    });
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_revoked_identity_is_refused_everything() {
    let dir = temp("revoked");
    certs(&dir, "8");
    let o = Command::new(bin("swarm"))
        .args(["certs", "revoke"])
        .arg(&dir)
        .arg("robot-7")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let port = free_port();
    let _router = Reaper(
        Command::new(bin("swarm"))
            .args(["router", "--listen", &format!("quic/127.0.0.1:{port}")])
            .args(["--robots", "8", "--secure"])
            .arg(dir.join("router"))
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let open_as = |name: &str| {
        let args = ZenohArgs {
            connect: vec![format!("quic/127.0.0.1:{port}")],
            secure: Some(dir.join(name)),
            identity: Some(name.into()),
            ..ZenohArgs::default()
        };
        async move {
            tokio::time::timeout(Duration::from_secs(30), args.open())
                .await
                .expect("the router is up")
                .unwrap()
        }
    };
    tokio::runtime::Runtime::new().unwrap().block_on(async {
        let observer = open_as("observer").await;
        let sub = observer.declare_subscriber("swarm/rv/**").await.unwrap();
        let (six, seven) = (open_as("robot-6").await, open_as("robot-7").await);
        tokio::time::sleep(Duration::from_millis(500)).await;
        let mut arrived = Vec::new();
        for _ in 0..5 {
            six.put("swarm/rv/robot/6/cmd", vec![1u8]).await.unwrap();
            seven.put("swarm/rv/robot/7/cmd", vec![1u8]).await.unwrap();
        }
        while let Ok(Ok(s)) = tokio::time::timeout(Duration::from_secs(2), sub.recv_async()).await {
            arrived.push(s.key_expr().to_string());
        }
        // Robot 6's own command passes (the router routes); revoked robot 7's own does not.
        assert!(
            arrived.contains(&"swarm/rv/robot/6/cmd".to_string()),
            "{arrived:?}"
        );
        assert!(!arrived.iter().any(|k| k.contains("/7/")), "{arrived:?}");
        for s in [six, seven, observer] {
            s.close().await.unwrap();
        }
    });
    let _ = std::fs::remove_dir_all(&dir);
}

/// The viewer is plain HTTP: in a secure swarm it is refused beyond loopback, before the run.
#[test]
fn a_secure_swarm_keeps_its_viewer_on_loopback() {
    let dir = temp("viewer-open");
    std::fs::create_dir_all(&dir).unwrap();
    let o = Command::new(bin("swarm"))
        .args([
            "run",
            "--robots",
            "2",
            "--duration",
            "10",
            "--perception",
            "parametric",
        ])
        .args(["--viewer", &format!("0.0.0.0:{}", free_port()), "--secure"])
        .arg(dir.join("certs"))
        .arg("--out")
        .arg(dir.join("out"))
        .env("RUST_LOG", "off")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("loopback only"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The ROS 2 keys are scoped like the swarm's: robot 1's certificate cannot command robot 2's
/// `cmd_vel` in either key layout (the bridge's or rmw_zenoh's), nor declare a token in robot
/// 2's namespace; robot 2's own command passes.
#[test]
fn a_ros2_robot_commands_only_itself() {
    let dir = temp("ros2-acl");
    certs(&dir, "3");
    let port = free_port();
    let _router = Reaper(
        Command::new(bin("swarm"))
            .args(["router", "--listen", &format!("quic/127.0.0.1:{port}")])
            .args(["--robots", "3", "--secure"])
            .arg(dir.join("router"))
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let open_as = |name: &str| {
        let args = ZenohArgs {
            connect: vec![format!("quic/127.0.0.1:{port}")],
            secure: Some(dir.join(name)),
            identity: Some(name.into()),
            ..ZenohArgs::default()
        };
        async move {
            tokio::time::timeout(Duration::from_secs(30), args.open())
                .await
                .expect("the router is up")
                .unwrap()
        }
    };
    tokio::runtime::Runtime::new().unwrap().block_on(async {
        // The world, posing as the fleet, subscribes to robot 2's cmd_vel in both layouts (the
        // access control admits a subscription only inside what the role may read).
        let world = open_as("world").await;
        let bridge = world.declare_subscriber("robot2/cmd_vel").await.unwrap();
        let rmw = world
            .declare_subscriber("0/robot2/cmd_vel/geometry_msgs::msg::dds_::TwistStamped_/*")
            .await
            .unwrap();
        let observer = open_as("observer").await;
        let (one, two) = (open_as("robot-1").await, open_as("robot-2").await);
        tokio::time::sleep(Duration::from_millis(500)).await;
        let rmw_key =
            |ns: &str| format!("0/{ns}/cmd_vel/geometry_msgs::msg::dds_::TwistStamped_/RIHS01_x");
        // Robot 2 watches its cmd_vel's subscribers as the agent does; the world announces one
        // (as the fleet's robot 2), robot 1 forges another in robot 2's namespace (distinct
        // keys: the router would fold two equal tokens into one announcement).
        let watch = "@ros2_lv/0/*/*/*/MS/*/*/*/%robot2%cmd_vel/**";
        let tokens = two.liveliness().declare_subscriber(watch).await.unwrap();
        let spy = one.liveliness().declare_subscriber(watch).await.unwrap();
        tokio::time::sleep(Duration::from_millis(300)).await;
        let token =
            |node: &str| format!("@ros2_lv/0/aa/0/1/MS/%/%robot2/{node}/%robot2%cmd_vel/t/h/q");
        let _announced = world
            .liveliness()
            .declare_token(token("world"))
            .await
            .unwrap();
        let _forged = one
            .liveliness()
            .declare_token(token("forged"))
            .await
            .unwrap();
        for _ in 0..5 {
            one.put("robot2/cmd_vel", vec![1u8]).await.unwrap();
            one.put(rmw_key("robot2"), vec![1u8]).await.unwrap();
            two.put("robot2/cmd_vel", vec![2u8]).await.unwrap();
            two.put(rmw_key("robot2"), vec![2u8]).await.unwrap();
        }
        let mut senders = Vec::new();
        for sub in [&bridge, &rmw] {
            while let Ok(Ok(s)) =
                tokio::time::timeout(Duration::from_secs(2), sub.recv_async()).await
            {
                senders.push((s.key_expr().to_string(), s.payload().to_bytes()[0]));
            }
        }
        assert!(
            senders
                .iter()
                .any(|(k, b)| k == "robot2/cmd_vel" && *b == 2),
            "{senders:?}"
        );
        assert!(
            senders
                .iter()
                .any(|(k, b)| k.starts_with("0/robot2/") && *b == 2),
            "{senders:?}"
        );
        assert!(
            !senders.iter().any(|(_, b)| *b == 1),
            "robot 1 commanded robot 2: {senders:?}"
        );
        // One token in robot 2's namespace arrives: robot 2's own (robot 1's is refused).
        let mut seen = Vec::new();
        while let Ok(Ok(t)) =
            tokio::time::timeout(Duration::from_secs(2), tokens.recv_async()).await
        {
            seen.push(t.key_expr().to_string());
        }
        assert_eq!(
            seen,
            [token("world")],
            "robot 2 saw these cmd_vel subscribers"
        );
        // Robot 1 may not watch robot 2's subscribers: it sees at most its own forgery (which
        // never left its session).
        let mut spied = Vec::new();
        while let Ok(Ok(t)) = tokio::time::timeout(Duration::from_secs(1), spy.recv_async()).await {
            spied.push(t.key_expr().to_string());
        }
        assert!(
            !spied.contains(&token("world")),
            "robot 1 watched robot 2's cmd_vel subscribers: {spied:?}"
        );
        for s in [one, two, observer, world] {
            s.close().await.unwrap();
        }
    });
    let _ = std::fs::remove_dir_all(&dir);
}
