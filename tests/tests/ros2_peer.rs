//! `robot-agent --body ros2` against an independent implementation of the ROS 2 wire: a Python
//! TurtleBot (`tests/ros2_peer/turtlebot.py`) built from the PyPI packages eclipse-zenoh (the
//! Zenoh protocol) and rosbags (ROS 2 CDR and REP-2016 type hashes), installed by this test into
//! its own virtual environment under the target directory.
//!
//! For rmw_zenoh's keys and zenoh-bridge-ros2dds' keys, on Jazzy (TwistStamped, RIHS01 hashes) and
//! Humble (Twist, no hashes): the agent drives the robot away from the wall its scan shows, its
//! cmd_vel arrives on the exact key with rmw_zenoh's attachment, its liveliness tokens name its
//! node and its topics with the types and hashes rosbags computes, and bad input on every key is
//! counted and refused without a crash.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use swarm_tests::{assert_names_both_cmd_vel_types, bin, free_port, stop_agent, venv, Reaper};

/// The venv with the peer's packages (None: no python3 with venv here).
fn python() -> Option<PathBuf> {
    static VENV: OnceLock<Option<PathBuf>> = OnceLock::new();
    VENV.get_or_init(|| {
        venv(
            "ros2-peer-venv",
            &["eclipse-zenoh==1.10.2", "rosbags==0.11.9"],
        )
    })
    .clone()
}

struct Outcome {
    peer: serde_json::Value,
    /// The agent's statistics, if it ran to the end.
    agent: Option<serde_json::Value>,
    agent_stderr: String,
}

/// The peer on `distro`, the agent with `--ros-distro agent_distro` (None: left out).
fn drive(distro: &str, agent_distro: Option<&str>, keys: &str) -> Option<Outcome> {
    let py = python()?;
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let _router = Reaper(
        Command::new(bin("swarm"))
            .args(["router", "--listen", &endpoint])
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let mut agent = Command::new(bin("robot-agent"));
    if let Some(d) = agent_distro {
        agent.args(["--ros-distro", d]);
    }
    let mut agent = Reaper(
        agent
            .args([
                "--connect",
                &endpoint,
                "--run",
                "ros2peer",
                "--id",
                "0",
                "--body",
                "ros2",
                "--ros-keys",
                keys,
                "--ros-start-pose",
                "7,4.5,0",
                "--stats-json",
            ])
            .env("RUST_LOG", "warn")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("ros2_peer/turtlebot.py");
    let o = Command::new(py)
        .arg(script)
        .args([
            "--connect",
            &endpoint,
            "--distro",
            distro,
            "--keys",
            keys,
            "--seconds",
            "12",
        ])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "the peer failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let peer: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (agent, agent_stderr) = stop_agent(&mut agent);
    Some(Outcome {
        peer,
        agent,
        agent_stderr,
    })
}

fn check(distro: &str, agent_distro: Option<&str>, keys: &str) {
    let Some(Outcome {
        peer,
        agent,
        agent_stderr,
    }) = drive(distro, agent_distro, keys)
    else {
        return;
    };
    let agent = agent.unwrap_or_else(|| panic!("the agent failed: {agent_stderr}"));
    let ros = &agent["ros2"];
    let all = format!("peer: {peer}\nagent: {agent}");
    // It drove, on the exact key, decodable by rosbags.
    assert!(peer["commands"].as_u64().unwrap() > 20, "{all}");
    // Counted as sent only once the peer's subscriber announced itself (its token).
    let (sent, unannounced) = (
        ros["commands_sent"].as_u64().unwrap(),
        ros["commands_unannounced"].as_u64().unwrap(),
    );
    assert!(sent > 20 && unannounced < sent / 10, "{all}");
    assert_eq!(peer["wrong_keys"], 0, "{all}");
    assert_eq!(peer["undecodable"], 0, "{all}");
    // Away from the wall it started 0.6 m from, facing it.
    assert!(
        peer["max_heading_change"].as_f64().unwrap() > 1.0,
        "never turned: {all}"
    );
    assert!(
        peer["min_distance_to_wall"].as_f64().unwrap() > 0.1,
        "hit the wall: {all}"
    );
    // Bad input on every key: refused, counted, and the agent kept driving.
    assert!(peer["bad_inputs_sent"].as_u64().unwrap() >= 25, "{all}");
    assert!(ros["rejected_cdr"].as_u64().unwrap() >= 21, "{all}");
    assert!(ros["rejected_values"].as_u64().unwrap() >= 3, "{all}");
    assert!(ros["nan_beams"].as_u64().unwrap() >= 1, "{all}");
    assert!(
        peer["commands_after_bad_input"].as_u64().unwrap() > 5,
        "{all}"
    );
    let hashes = &peer["hashes"];
    let tokens: Vec<&str> = peer["tokens"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    if keys == "bridge" {
        assert!(tokens.is_empty(), "the bridge keeps the graph: {all}");
        // /clock under the bridge's namespace (robot0/clock): taken.
        assert!(ros["clocks_received"].as_u64().unwrap() > 50, "{all}");
        return;
    }
    assert!(ros["clocks_received"].as_u64().unwrap() > 50, "{all}");
    let cmd_type = if distro == "humble" {
        "geometry_msgs/msg/Twist"
    } else {
        "geometry_msgs/msg/TwistStamped"
    };
    // The cmd_vel publisher's token names what it sends, adopted or not, and it alone is there
    // (the token of the type it started with went when it adopted the other).
    let cmd_tokens: Vec<&&str> = tokens
        .iter()
        .filter(|t| t.contains("/MP/%/%robot0/swarm_agent/%robot0%cmd_vel/"))
        .collect();
    let (pkg, name) = cmd_type.split_once("/msg/").unwrap();
    let sent = format!(
        "/{pkg}::msg::dds_::{name}_/{}/",
        hashes[cmd_type].as_str().unwrap()
    );
    assert!(
        cmd_tokens.len() == 1 && cmd_tokens[0].contains(&sent),
        "cmd_vel publisher tokens {cmd_tokens:?}, want one naming {sent}"
    );
    if agent_distro.is_none() {
        return; // the subscriptions' tokens name the default distribution's hashes
    }
    assert_eq!(peer["bad_attachments"], 0, "{all}");
    assert_eq!(peer["sequence_gaps"], 0, "{all}");
    assert!(
        peer["last_sequence"].as_u64().unwrap() >= peer["commands"].as_u64().unwrap(),
        "{all}"
    );
    assert_eq!(ros["without_attachment"], 0, "{all}");
    assert!(
        tokens
            .iter()
            .any(|t| t.ends_with("/0/0/NN/%/%robot0/swarm_agent")),
        "no node token: {tokens:?}"
    );
    let entity = |kind: &str, topic: &str, typ: &str| {
        let (pkg, name) = typ.split_once("/msg/").unwrap();
        let tail = format!(
            "/{kind}/%/%robot0/swarm_agent/{topic}/{pkg}::msg::dds_::{name}_/{}/",
            hashes[typ].as_str().unwrap()
        );
        assert!(
            tokens.iter().any(|t| t.contains(&tail)),
            "no token ending in {tail}: {tokens:?}"
        );
    };
    entity("MP", "%robot0%cmd_vel", cmd_type);
    entity("MS", "%robot0%scan", "sensor_msgs/msg/LaserScan");
    entity("MS", "%robot0%odom", "nav_msgs/msg/Odometry");
    entity("MS", "%robot0%imu", "sensor_msgs/msg/Imu");
    entity(
        "MS",
        "%robot0%camera%image_raw%compressed",
        "sensor_msgs/msg/CompressedImage",
    );
    entity("MS", "%clock", "rosgraph_msgs/msg/Clock");
}

#[test]
fn rmw_zenoh_jazzy() {
    check("jazzy", Some("jazzy"), "rmw");
}

#[test]
fn rmw_zenoh_humble() {
    check("humble", Some("humble"), "rmw");
}

#[test]
fn bridge_jazzy() {
    check("jazzy", Some("jazzy"), "bridge");
}

#[test]
fn bridge_humble() {
    check("humble", Some("humble"), "bridge");
}

/// Without --ros-distro the agent sends what the robot's subscriber announced: Twist to a
/// Humble robot, on rmw_zenoh's key for it (type and hash) or the bridge's.
#[test]
fn adopts_a_humble_robot_s_twist() {
    check("humble", None, "rmw");
    check("humble", None, "bridge");
}

/// With --ros-distro naming the other type, the agent stops and says both, rather than send
/// commands no subscriber can take.
#[test]
fn stops_on_a_distribution_mismatch() {
    for keys in ["rmw", "bridge"] {
        let Some(o) = drive("humble", Some("jazzy"), keys) else {
            return;
        };
        assert!(o.agent.is_none(), "the agent ran on: {:?}", o.agent);
        assert_names_both_cmd_vel_types(&o.agent_stderr);
        assert_eq!(o.peer["undecodable"], 0, "{keys}: {}", o.peer);
    }
}
