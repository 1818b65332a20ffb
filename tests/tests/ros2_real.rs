//! `robot-agent --body ros2 --ros-keys bridge` against a real ROS 2 stack: an rclpy TurtleBot
//! (`tests/ros2_real/turtlebot_rclpy.py`) over Fast DDS, from the ros-jazzy-* wheels, bridged to
//! Zenoh by `swarm-ros2-bridge` (eclipse-zenoh's zenoh-plugin-ros2dds, CycloneDDS underneath),
//! with namespace `robot3`, the per-robot layout the docs recommend.
//!
//! Everything runs inside a network namespace this test makes, holding only lo, with DDS
//! discovery kept to localhost: no DDS packet leaves it. Needs root (CI is root); elsewhere the
//! test says SKIPPED.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use swarm_tests::{assert_names_both_cmd_vel_types, bin, last_json, stop_agent, venv, Reaper};

/// The ROS 2 Jazzy wheels the node needs (rclpy 7.1, Fast DDS 2.14), pinned.
const ROS_WHEELS: [&str; 6] = [
    "ros-jazzy-rclpy==7.1.6",
    "ros-jazzy-rmw-fastrtps-cpp==8.4.3",
    "ros-jazzy-geometry-msgs==5.3.6",
    "ros-jazzy-nav-msgs==5.3.6",
    "ros-jazzy-sensor-msgs==5.3.6",
    "ros-jazzy-rosgraph-msgs==2.0.3",
];

fn ros_python() -> Option<PathBuf> {
    static VENV: OnceLock<Option<PathBuf>> = OnceLock::new();
    VENV.get_or_init(|| venv("ros2-real-venv", &ROS_WHEELS))
        .clone()
}

/// A network namespace holding only lo, removed on drop (with whatever still runs in it).
struct Netns(String);

impl Netns {
    fn create(tag: &str) -> Option<Netns> {
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            eprintln!("SKIPPED: needs root (a network namespace of its own for DDS)");
            return None;
        }
        let name = format!("swarm-ros2-{tag}-{}", std::process::id());
        let ip = |args: &[&str]| {
            let o = Command::new("ip").args(args).output().expect("running ip");
            assert!(
                o.status.success(),
                "ip {args:?}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        };
        let _ = Command::new("ip").args(["netns", "del", &name]).output();
        ip(&["netns", "add", &name]);
        let ns = Netns(name);
        ip(&["netns", "exec", &ns.0, "ip", "link", "set", "lo", "up"]);
        Some(ns)
    }

    /// `program` to be run inside, with DDS discovery kept to this host.
    fn command(&self, program: impl AsRef<std::ffi::OsStr>) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.0])
            .arg(program)
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .env("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
            .env("RUST_LOG", "warn");
        c
    }
}

impl Drop for Netns {
    fn drop(&mut self) {
        let _ = Command::new("ip").args(["netns", "del", &self.0]).output();
    }
}

struct Outcome {
    robot: serde_json::Value,
    /// The agent's statistics, if it ran to the end.
    agent: Option<serde_json::Value>,
    agent_stderr: String,
}

/// The rclpy robot subscribing `cmd_type`, its bridge on `distro`, the agent with
/// `--ros-distro agent_distro` (None: left out); with `certs` (a `swarm certs --bridges`
/// folder), mutual TLS and the router's access control, each process with its own identity.
fn drive(
    tag: &str,
    cmd_type: &str,
    distro: &str,
    agent_distro: Option<&str>,
    clock: bool,
    certs: Option<&Path>,
) -> Option<Outcome> {
    let py = ros_python()?;
    let ns = Netns::create(tag)?;
    // The namespace is ours alone: the router's port cannot be taken.
    let endpoint = if certs.is_some() {
        "quic/127.0.0.1:7447"
    } else {
        "tcp/127.0.0.1:7447"
    };
    let secure = |c: &mut Command, identity: &str| {
        if let Some(dir) = certs {
            c.arg("--secure").arg(dir.join(identity));
        }
    };
    let mut router = ns.command(bin("swarm"));
    router.args(["router", "--listen", endpoint, "--robots", "4"]);
    secure(&mut router, "router");
    let _router = Reaper(router.stdout(Stdio::null()).spawn().unwrap());
    let mut bridge = ns.command(bin("swarm-ros2-bridge"));
    bridge
        .args(["--namespace", "robot3", "--connect", endpoint])
        .args(["--discovery-range", "LOCALHOST", "--ros-distro", distro]);
    secure(&mut bridge, "bridge-3");
    let _bridge = Reaper(bridge.stdout(Stdio::null()).spawn().unwrap());
    let mut agent = ns.command(bin("robot-agent"));
    secure(&mut agent, "robot-3");
    if let Some(d) = agent_distro {
        agent.args(["--ros-distro", d]);
    }
    let mut agent = Reaper(
        agent
            .args(["--connect", endpoint, "--run", "rosreal", "--id", "3"])
            .args([
                "--body",
                "ros2",
                "--ros-keys",
                "bridge",
                "--ros-namespace",
                "robot3",
            ])
            .args(["--ros-start-pose", "7,4.5,0", "--stats-json"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("ros2_real/turtlebot_rclpy.py");
    let mut robot = ns.command(&py);
    robot
        .arg(script)
        .args(["--cmd-type", cmd_type, "--seconds", "15"]);
    if clock {
        robot.arg("--clock");
    }
    let o = robot.output().unwrap();
    assert!(
        o.status.success(),
        "the rclpy robot failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The last line is the node's report (Fast DDS may log on stdout before it).
    let robot = last_json(&o.stdout).unwrap_or_else(|| panic!("no report from the robot: {o:?}"));
    let (agent, agent_stderr) = stop_agent(&mut agent);
    Some(Outcome {
        robot,
        agent,
        agent_stderr,
    })
}

/// It drove the real robot: commands arrived, it turned away from the wall it faced, never hit
/// it, and nothing it received was refused.
fn check(tag: &str, cmd_type: &str, distro: &str, agent_distro: Option<&str>, clock: bool) {
    checked(
        drive(tag, cmd_type, distro, agent_distro, clock, None),
        cmd_type,
        clock,
    );
}

fn checked(outcome: Option<Outcome>, cmd_type: &str, clock: bool) {
    let Some(Outcome {
        robot,
        agent,
        agent_stderr,
    }) = outcome
    else {
        return;
    };
    let agent = agent.unwrap_or_else(|| panic!("the agent failed: {agent_stderr}"));
    let ros = &agent["ros2"];
    let all = format!("robot: {robot}\nagent: {agent}");
    assert!(robot["commands"].as_u64().unwrap() > 20, "{all}");
    assert!(
        ros["commands_sent"].as_u64().unwrap() >= robot["commands"].as_u64().unwrap(),
        "{all}"
    );
    assert!(
        robot["max_heading_change"].as_f64().unwrap() > 1.0,
        "never turned: {all}"
    );
    assert!(
        robot["min_distance_to_wall"].as_f64().unwrap() > 0.1,
        "hit the wall: {all}"
    );
    for refused in ["rejected_cdr", "rejected_values"] {
        assert_eq!(ros[refused], 0, "{refused}: {all}");
    }
    if cmd_type == "twist-stamped" {
        assert_eq!(
            robot["frame_ids"],
            serde_json::json!(["base_link"]),
            "{all}"
        );
    }
    if clock {
        // /clock reached the agent as robot3/clock, and its time is what commands carry.
        assert!(ros["clocks_received"].as_u64().unwrap() > 50, "{all}");
        if cmd_type == "twist-stamped" {
            let (first, last) = (
                robot["first_stamp_s"].as_f64().unwrap(),
                robot["last_stamp_s"].as_f64().unwrap(),
            );
            let end = robot["sim_clock_end_s"].as_f64().unwrap();
            assert!(
                (1000.0..=end).contains(&first) && (first..=end).contains(&last),
                "stamps not on /clock: {all}"
            );
        }
    }
}

#[test]
fn jazzy_twist_stamped_with_clock() {
    check("js", "twist-stamped", "jazzy", Some("jazzy"), true);
}

/// A Humble-style robot (Twist; the wheels are Jazzy's, so the bridge is too) with the agent
/// left to find the type: it adopts the bridge's announced route type.
#[test]
fn humble_style_twist_adopted() {
    check("ht", "twist", "jazzy", None, false);
}

/// The wrong type fixed by --ros-distro: the agent stops naming both, instead of sending into
/// the void (what it did before: 0 of 38 commands arrived).
#[test]
fn distro_mismatch_stops_the_agent() {
    let Some(o) = drive("mm", "twist", "jazzy", Some("jazzy"), false, None) else {
        return;
    };
    assert!(o.agent.is_none(), "the agent ran on: {:?}", o.agent);
    assert_names_both_cmd_vel_types(&o.agent_stderr);
    assert_eq!(o.robot["commands"], 0, "{}", o.robot);
}

/// A secure DDS robot, as `swarm compose --dds-robots` deploys it: the bridge is `bridge-3`
/// (`swarm certs --bridges`), the agent `robot-3`, over QUIC with mutual TLS, and the router's
/// access control lets each through to robot 3's topics only (the agent, without `--ros-distro`,
/// adopts `cmd_vel`'s type from the bridge's route token through it). Revoked, the same bridge gets
/// nothing through: no command reaches the robot.
#[test]
fn secure_bridge_under_access_control() {
    if ros_python().is_none() {
        return;
    }
    let certs = std::env::temp_dir().join(format!("swarm-ros2-certs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&certs);
    let swarm = |args: &[&str]| {
        let o = Command::new(bin("swarm")).args(args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let dir = certs.to_str().unwrap();
    swarm(&["certs", "--out", dir, "--robots", "4", "--bridges"]);
    checked(
        drive("sec", "twist-stamped", "jazzy", None, false, Some(&certs)),
        "twist-stamped",
        false,
    );
    swarm(&["certs", "revoke", dir, "bridge-3"]);
    let revoked = drive(
        "rev",
        "twist-stamped",
        "jazzy",
        Some("jazzy"),
        false,
        Some(&certs),
    );
    let _ = std::fs::remove_dir_all(&certs);
    let Some(o) = revoked else { return };
    assert_eq!(
        o.robot["commands"], 0,
        "a revoked bridge got commands through: {}",
        o.robot
    );
}

/// The simulated fleet seen from ROS 2: `swarm run --body ros2 --ros-keys bridge` (the world
/// posing as bridged TurtleBots, agents driving them, the face service identifying), one
/// `swarm-ros2-bridge` at namespace `/`, and an rclpy observer reading every robot's odometry,
/// scan and cmd_vel over DDS, as `ros2 topic echo` would.
#[test]
fn the_fleet_seen_from_ros2() {
    let Some(py) = ros_python() else { return };
    let Some(ns) = Netns::create("fleet") else {
        return;
    };
    // The face models, fetched here: the namespace has no way out.
    let fetched = Command::new(bin("swarm"))
        .args(["models", "fetch"])
        .output()
        .unwrap();
    assert!(
        fetched.status.success(),
        "{}",
        String::from_utf8_lossy(&fetched.stderr)
    );
    let robots = 3;
    let out = std::env::temp_dir().join(format!("swarm-ros2-fleet-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut run = Reaper(
        ns.command(bin("swarm"))
            .args([
                "run",
                "--no-viewer",
                "--body",
                "ros2",
                "--ros-keys",
                "bridge",
            ])
            .args(["--perception", "images", "--robots", &robots.to_string()])
            .args(["--duration", "80", "--speed", "2", "--seed", "4"])
            .args(["--router-port", "7447", "--out"])
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let _bridge = Reaper(
        ns.command(bin("swarm-ros2-bridge"))
            .args(["--namespace", "/", "--connect", "tcp/127.0.0.1:7447"])
            .args([
                "--discovery-range",
                "LOCALHOST",
                "--allow",
                "/robot[0-9]+/.*",
            ])
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("ros2_real/fleet_observer.py");
    let o = ns
        .command(&py)
        .arg(script)
        .args(["--robots", &robots.to_string(), "--seconds", "25"])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "the observer failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let seen = last_json(&o.stdout).unwrap_or_else(|| panic!("no report from the observer: {o:?}"));
    eprintln!("the observer saw: {seen}");
    let status = run.0.wait().unwrap();
    let stderr = std::io::read_to_string(run.0.stderr.take().unwrap()).unwrap();
    assert!(status.success(), "swarm run failed: {stderr}");
    for r in 0..robots {
        let s = &seen[r.to_string()];
        // At 2x for 25 s: odometry 10 Hz simulated, scans and commands likewise.
        assert!(s["odom"].as_u64().unwrap() > 100, "robot {r}: {seen}");
        assert!(s["scan"].as_u64().unwrap() > 50, "robot {r}: {seen}");
        assert!(s["beams"].as_u64().unwrap() > 10, "robot {r}: {seen}");
        assert!(s["cmd_vel"].as_u64().unwrap() > 100, "robot {r}: {seen}");
        assert!(
            s["travelled"].as_f64().unwrap() > 1.0,
            "robot {r} never moved: {seen}"
        );
        let speed = s["max_speed"].as_f64().unwrap();
        assert!(speed > 0.0 && speed < 1.0, "robot {r}: {seen}");
    }
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("processes.json")).unwrap())
            .unwrap();
    for r in 0..robots {
        let ros = &stats[format!("robot-{r}")]["ros2"];
        assert!(ros["clocks_received"].as_u64().unwrap() > 100, "{ros}");
        assert_eq!(ros["rejected_cdr"], 0, "{ros}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
