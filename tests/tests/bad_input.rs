//! Garbage on every key the agents and the world subscribe to: counted, survived, and no valid
//! record overwritten.

use protocol::*;
use std::process::Command;
use std::time::Duration;
use swarm_tests::bin;
use swarm_zenoh::ZenohSession;

/// Every kind of malformed payload for a key whose valid message is `valid`.
fn garbage<T: serde::Serialize>(valid: &T, seed: u64) -> Vec<Vec<u8>> {
    deploy::chaos::garbage::malformed(valid, &mut deploy::chaos::garbage::Noise::new(seed))
}

#[test]
fn garbage_on_every_key_is_counted_and_survived() {
    let port = swarm_tests::free_port();
    let run_name = format!("badinput-{}", std::process::id());
    let out = std::env::temp_dir().join(format!("swarm-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let swarm = Command::new(bin("swarm"))
        .env("SWARM_PERCEPTION", "parametric")
        .args([
            "run",
            "--no-viewer",
            "--env",
            "A",
            "--robots",
            "3",
            "--duration",
            "40",
            "--speed",
            "10",
        ])
        .args([
            "--run-name",
            &run_name,
            "--router-port",
            &port.to_string(),
            "--out",
        ])
        .arg(&out)
        .env("RUST_LOG", "error")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();

    let rt = tokio::runtime::Runtime::new().unwrap();
    let injected = rt.block_on(async {
        let args = swarm_zenoh::ZenohArgs {
            connect: vec![format!("tcp/127.0.0.1:{port}")],
            ..Default::default()
        };
        let s = args.open().await.unwrap();
        let keys = KeySpace::new(&run_name).unwrap();
        // Inject once the world runs and the robots know where they are (a robot without a pose
        // drops gossip before judging its records, which would hide what this test checks).
        let clock = s.declare_subscriber(keys.clock()).await.unwrap();
        let started = std::time::Instant::now();
        loop {
            let sample = tokio::time::timeout(Duration::from_secs(30), clock.recv_async())
                .await
                .expect("the world never started")
                .unwrap();
            let c: protocol::Clock = protocol::decode(&sample.payload().to_bytes()).unwrap();
            if c.now >= SimTime(3000) || started.elapsed() > Duration::from_secs(30) {
                break;
            }
        }
        drop(clock);
        let rec = |person: &str, location: u16, seen_at: u64| Record {
            person: person.into(),
            location: LocationId(location),
            seen_at: SimTime(seen_at),
            seen_by: RobotId(99),
            signature: None,
        };
        let mut n = 0u64;
        for round in 0..6u64 {
            for r in 0..3u32 {
                let id = RobotId(r);
                let pose = Pose::new(3.0, 1.0, 0.0);
                let reading = SensorReading {
                    robot: id,
                    at: SimTime(0),
                    pose,
                    lidar: LidarScan::default(),
                    imu: Imu::default(),
                };
                let cmd = protocol::Command {
                    robot: id,
                    at: SimTime(0),
                    velocity: Velocity::STOP,
                };
                let frame = CameraFrame {
                    robot: id,
                    frame_id: 1,
                    taken_at: SimTime(0),
                    jpeg: vec![],
                    identities: None,
                };
                let mut bad: Vec<(String, Vec<u8>)> = Vec::new();
                bad.extend(
                    garbage(&reading, round * 7 + 1)
                        .into_iter()
                        .map(|g| (keys.sensors(id), g)),
                );
                bad.extend(
                    garbage(&frame, round * 7 + 2)
                        .into_iter()
                        .map(|g| (keys.camera(id), g)),
                );
                bad.extend(
                    garbage(&cmd, round * 7 + 3)
                        .into_iter()
                        .map(|g| (keys.cmd(id), g)),
                );
                for (k, g) in bad {
                    s.put(k, g).await.unwrap();
                    n += 1;
                }
                // Well-formed but hostile: NaN command, NaN gossip pose, records from the future,
                // records for a location that does not exist, an absurd person name.
                let nan_cmd = protocol::Command {
                    robot: id,
                    at: SimTime(0),
                    velocity: Velocity {
                        linear: f64::NAN,
                        angular: f64::INFINITY,
                    },
                };
                s.put(keys.cmd(id), encode(&nan_cmd)).await.unwrap();
                let unknown_robot = protocol::Command {
                    robot: RobotId(4242),
                    at: SimTime(0),
                    velocity: Velocity::STOP,
                };
                s.put(keys.cmd(RobotId(4242)), encode(&unknown_robot))
                    .await
                    .unwrap();
                n += 2;
            }
            for cx in -1..=4 {
                for cy in -3..=3 {
                    let cell = Cell { cx, cy };
                    let g = |pose: Pose, records: Vec<Record>| Gossip {
                        sender: RobotId(99),
                        sender_pose: pose,
                        sent_at: SimTime(0),
                        records,
                    };
                    let msgs = [
                        g(Pose::new(f64::NAN, 1.0, 0.0), vec![rec("intruder", 1, 1)]),
                        g(
                            Pose::new(cx as f64 * 2.5 + 1.0, cy as f64 * 2.5 + 1.0, 0.0),
                            vec![rec("alice", 1, u64::MAX / 2)],
                        ),
                        g(
                            Pose::new(cx as f64 * 2.5 + 1.0, cy as f64 * 2.5 + 1.0, 0.0),
                            vec![rec("bob", 999, 1000)],
                        ),
                        g(
                            Pose::new(cx as f64 * 2.5 + 1.0, cy as f64 * 2.5 + 1.0, 0.0),
                            vec![rec(&"x".repeat(10_000), 1, 1000)],
                        ),
                    ];
                    for m in msgs {
                        s.put(keys.gossip(cell), encode(&m)).await.unwrap();
                        n += 1;
                    }
                    for b in garbage(&m_dummy(), (cx * 31 + cy) as u64) {
                        s.put(keys.gossip(cell), b).await.unwrap();
                        n += 1;
                    }
                }
            }
            tokio::time::sleep(Duration::from_millis(400)).await;
        }
        swarm_zenoh::close(s).await.unwrap();
        n
    });
    let o = swarm.wait_with_output().unwrap();
    assert!(
        o.status.success(),
        "the run did not survive: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(injected > 1000);

    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("processes.json")).unwrap())
            .unwrap();
    assert!(
        stats["world"]["commands_rejected"].as_u64().unwrap() > 0,
        "{stats}"
    );
    for r in 0..3 {
        let a = &stats[format!("robot-{r}")];
        assert!(
            a["messages_rejected"].as_u64().unwrap() > 0,
            "robot {r} counted no bad message: {a}"
        );
        let b = &a["brain"];
        assert!(b["gossip_bad_pose"].as_u64().unwrap() > 0, "{a}");
        let refused = b["records_rejected_future"].as_u64().unwrap()
            + b["records_rejected_location"].as_u64().unwrap()
            + b["records_rejected_bounds"].as_u64().unwrap();
        assert!(refused > 0, "{a}");
    }
    // Nothing hostile made it into any table.
    let beliefs = std::fs::read_to_string(out.join("beliefs.csv")).unwrap();
    for line in beliefs.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        assert_ne!(f[5], "99", "a hostile record was accepted: {line}");
        assert!(
            f[4].parse::<f64>().unwrap() <= 45.0,
            "a record from the future: {line}"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

fn m_dummy() -> Gossip {
    Gossip {
        sender: RobotId(98),
        sender_pose: Pose::default(),
        sent_at: SimTime(0),
        records: vec![],
    }
}
