//! `swarm run --body ros2`: the world poses as a fleet of ROS 2 TurtleBots (rmw_zenoh's keys,
//! attachments and tokens; real JPEGs on the camera) and every agent speaks only ROS 2 to it.
//! The swarm still walks, identifies people through the face service, gossips and reports; the
//! same secured (mutual TLS, the router's access control with each robot's ROS 2 keys and
//! liveliness tokens, signed sightings).

use std::process::Command;
use swarm_tests::bin;

#[test]
fn the_whole_swarm_runs_over_ros2() {
    run_over_ros2(false);
}

#[test]
fn the_whole_swarm_runs_over_ros2_secured() {
    run_over_ros2(true);
}

fn run_over_ros2(secure: bool) {
    let out = std::env::temp_dir().join(format!(
        "swarm-ros2-run-{}-{}",
        if secure { "secure" } else { "plain" },
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&out);
    let mut cmd = Command::new(bin("swarm"));
    if secure {
        // An empty folder: `swarm run` makes the certificates there.
        cmd.arg("run").arg("--secure").arg(out.join("certs"));
    } else {
        cmd.arg("run");
    }
    let o = cmd
        .args([
            "--no-viewer",
            "--body",
            "ros2",
            "--perception",
            "images",
            "--robots",
            "4",
            "--duration",
            "150",
            "--speed",
            "5",
            "--seed",
            "2",
            "--out",
        ])
        .arg(&out)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("processes.json")).unwrap())
            .unwrap();
    let world = &stats["world"];
    assert!(world["ros2_bytes_sent"].as_u64().unwrap() > 0, "{world}");
    assert!(
        world["commands_received"].as_u64().unwrap() > 400,
        "{world}"
    );
    assert_eq!(world["commands_rejected"], 0, "{world}");
    let (mut sightings, mut merged) = (0, 0);
    for r in 0..4 {
        let a = &stats[format!("robot-{r}")];
        let ros = &a["ros2"];
        assert!(ros["commands_sent"].as_u64().unwrap() > 100, "{a}");
        assert!(a["sensor_readings"].as_u64().unwrap() > 100, "{a}");
        for refused in ["rejected_cdr", "rejected_values", "without_attachment"] {
            assert_eq!(ros[refused], 0, "{refused}: {a}");
        }
        // Every reading came from ROS 2 samples (scan, odometry, IMU, clock, camera).
        assert!(
            ros["samples_received"].as_u64().unwrap() > 3 * a["sensor_readings"].as_u64().unwrap(),
            "{a}"
        );
        sightings += a["brain"]["sightings"].as_u64().unwrap();
        merged += a["brain"]["records_merged"].as_u64().unwrap();
    }
    assert!(sightings > 0, "nobody identified anybody: {stats}");
    assert!(merged > 0, "no gossip merged: {stats}");
    assert!(
        stats["face-0"]["answered"].as_u64().unwrap() > 20,
        "{stats}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("ROS 2"), "{report}");
    let _ = std::fs::remove_dir_all(&out);
}
