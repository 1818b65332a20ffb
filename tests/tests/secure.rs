//! The secure swarm over real TLS (1.3, over QUIC): a router made by `swarm router --secure` admits only sessions
//! with a certificate from the swarm's CA, speaks no plain TCP, and lets each role write only its
//! own keys (robot 7's certificate cannot steer robot 3, pause the world, fake a camera frame or
//! answer the face service's queries).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;
use swarm_tests::{bin, free_port, opens, Reaper};
use swarm_zenoh::ZenohArgs;
use swarm_zenoh::ZenohSession;

fn certs(dir: &Path) {
    let o = Command::new(bin("swarm"))
        .args(["certs", "--robots", "8", "--out"])
        .arg(dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A session as `name` with its folder of the certificates `dir`, retrying while the router
/// starts.
async fn open_as(port: u16, dir: &Path, name: &str) -> zenoh::Session {
    let args = ZenohArgs {
        connect: vec![format!("quic/127.0.0.1:{port}")],
        secure: Some(dir.join(name)),
        identity: Some(name.into()),
        ..ZenohArgs::default()
    };
    tokio::time::timeout(Duration::from_secs(30), args.open())
        .await
        .expect("the router admits a certificate of its CA")
        .unwrap()
}

fn client(endpoint: &str) -> zenoh::Config {
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"client\"").unwrap();
    c.insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    c.insert_json5("connect/endpoints", &format!("[{endpoint:?}]"))
        .unwrap();
    c
}

#[test]
fn only_the_swarms_certificates_get_in_and_each_role_writes_only_its_keys() {
    let base = std::env::temp_dir().join(format!("swarm-secure-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let (ours, theirs) = (base.join("ours"), base.join("theirs"));
    certs(&ours);
    certs(&theirs);
    let port = free_port();
    let _router = Reaper(
        Command::new(bin("swarm"))
            .args([
                "router",
                "--listen",
                &format!("quic/127.0.0.1:{port}"),
                "--robots",
                "8",
                "--secure",
            ])
            .arg(ours.join("router"))
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let rt = tokio::runtime::Runtime::new().unwrap();
    rt.block_on(async {
        let observer = open_as(port, &ours, "observer").await;
        let sub = observer.declare_subscriber("swarm/sec/**").await.unwrap();
        let robot7 = open_as(port, &ours, "robot-7").await;
        tokio::time::sleep(Duration::from_millis(500)).await;
        // Robot 7 tries to answer the face service's queries with lies.
        let liar = robot7
            .declare_queryable("swarm/sec/face/identify")
            .callback(|q| {
                tokio::spawn(async move {
                    let _ = q.reply(q.key_expr().clone(), vec![1u8]).await;
                });
            })
            .await
            .unwrap();
        for key in [
            "swarm/sec/robot/3/cmd",
            "swarm/sec/control",
            "swarm/sec/robot/3/camera",
            "swarm/sec/robot/3/belief",
            "swarm/sec/truth/events",
            "swarm/sec/robot/7/cmd",
        ] {
            robot7.put(key, vec![0u8; 8]).await.unwrap();
        }
        let mut arrived = Vec::new();
        while let Ok(Ok(s)) = tokio::time::timeout(Duration::from_secs(2), sub.recv_async()).await {
            arrived.push(s.key_expr().to_string());
        }
        // Its own command passes (the router is up and routing): the refusals below mean something.
        assert_eq!(arrived, vec!["swarm/sec/robot/7/cmd"], "{arrived:?}");
        let replies = observer
            .get("swarm/sec/face/identify")
            .timeout(Duration::from_secs(2))
            .await
            .unwrap();
        assert!(
            replies.recv_async().await.is_err(),
            "a robot answered the face service's queries"
        );
        drop(liar);

        // No certificate, another CA's certificate, plain TCP: no session.
        let mut no_cert = client(&format!("quic/127.0.0.1:{port}"));
        no_cert
            .insert_json5(
                "transport/link/tls/root_ca_certificate",
                &format!("{:?}", ours.join("ca/ca.pem").display().to_string()),
            )
            .unwrap();
        assert!(
            !opens(no_cert).await,
            "a session without a certificate got in"
        );
        let mut foreign = ZenohArgs {
            connect: vec![format!("quic/127.0.0.1:{port}")],
            secure: Some(theirs.join("robot-7")),
            identity: Some("robot-7".into()),
            ..ZenohArgs::default()
        }
        .config()
        .unwrap();
        // Trusting our CA but presenting theirs: only the client certificate is wrong.
        foreign
            .insert_json5(
                "transport/link/tls/root_ca_certificate",
                &format!("{:?}", ours.join("ca/ca.pem").display().to_string()),
            )
            .unwrap();
        assert!(!opens(foreign).await, "another CA's certificate got in");
        assert!(
            !opens(client(&format!("tcp/127.0.0.1:{port}"))).await,
            "plain TCP got in"
        );
        robot7.close().await.unwrap();
        observer.close().await.unwrap();
    });
    let _ = std::fs::remove_dir_all(&base);
}

/// The whole swarm over TLS with its access control and signed sightings: the world, four agents
/// and the collector do their work (sensors in, commands out, gossip, beliefs) with nothing
/// denied that they need, and every relayed sighting verifies.
#[test]
fn a_secure_run_works_end_to_end() {
    let base = std::env::temp_dir().join(format!("swarm-secure-run-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let (certs, out) = (base.join("certs"), base.join("out"));
    std::fs::create_dir_all(&certs).unwrap();
    let o = Command::new(bin("swarm"))
        .args([
            "run",
            "--robots",
            "4",
            "--duration",
            "240",
            "--speed",
            "20",
            "--perception",
            "parametric",
            "--no-viewer",
            "--secure",
        ])
        .arg(&certs)
        .arg("--out")
        .arg(&out)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        certs.join("robot-3/cert.pem").is_file() && !certs.join("robot-3/ca.key").exists(),
        "the empty directory got its certificates"
    );
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("processes.json")).unwrap())
            .unwrap();
    assert!(
        stats["world"]["commands_received"].as_u64().unwrap() > 100,
        "{stats}"
    );
    let mut merged = 0;
    for r in 0..4 {
        let a = &stats[format!("robot-{r}")];
        assert!(a["sensor_readings"].as_u64().unwrap() > 100, "{a}");
        // Every sighting is signed by its robot and verifies at every other.
        assert_eq!(
            a["brain"]["records_rejected_signature"].as_u64(),
            Some(0),
            "{a}"
        );
        merged += a["brain"]["records_merged"].as_u64().unwrap();
    }
    assert!(
        merged > 0,
        "no signed record crossed the secure router: {stats}"
    );
    let beliefs = std::fs::read_to_string(out.join("beliefs.csv")).unwrap();
    assert!(beliefs.lines().count() > 1, "the collector saw no belief");
    let _ = std::fs::remove_dir_all(&base);
}

/// Two hosts' secure routers joined: a robot on one reaches an observer on the other, and the
/// first router's access control still refuses what the robot may not write.
#[test]
fn secure_routers_of_two_hosts_relay_for_each_other() {
    let base = std::env::temp_dir().join(format!("swarm-secure-hosts-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    certs(&base);
    let (pa, pb) = (free_port(), free_port());
    let router = |listen: u16, connect: Option<u16>| {
        let mut c = Command::new(bin("swarm"));
        c.args(["router", "--listen", &format!("quic/127.0.0.1:{listen}")]);
        if let Some(p) = connect {
            c.args(["--connect", &format!("quic/127.0.0.1:{p}")]);
        }
        c.args(["--robots", "8", "--secure"])
            .arg(base.join("router"))
            .stdout(Stdio::null());
        Reaper(c.spawn().unwrap())
    };
    let _a = router(pa, None);
    let _b = router(pb, Some(pa));
    tokio::runtime::Runtime::new().unwrap().block_on(async {
        let observer = open_as(pb, &base, "observer").await;
        let sub = observer.declare_subscriber("swarm/hosts/**").await.unwrap();
        let robot = open_as(pa, &base, "robot-3").await;
        let mut arrived = Vec::new();
        // The routers find each other: keep sending until the relay carries it.
        for _ in 0..50 {
            robot
                .put("swarm/hosts/robot/3/cmd", vec![1u8])
                .await
                .unwrap();
            robot
                .put("swarm/hosts/robot/4/cmd", vec![1u8])
                .await
                .unwrap();
            if let Ok(Ok(s)) =
                tokio::time::timeout(Duration::from_millis(200), sub.recv_async()).await
            {
                arrived.push(s.key_expr().to_string());
                break;
            }
        }
        while let Ok(Ok(s)) =
            tokio::time::timeout(Duration::from_millis(500), sub.recv_async()).await
        {
            arrived.push(s.key_expr().to_string());
        }
        assert!(!arrived.is_empty(), "nothing crossed the two routers");
        assert!(
            arrived.iter().all(|k| k == "swarm/hosts/robot/3/cmd"),
            "{arrived:?}"
        );
        robot.close().await.unwrap();
        observer.close().await.unwrap();
    });
    let _ = std::fs::remove_dir_all(&base);
}
