//! The bridge's command line: bad input is one clear line and a non-zero exit, before anything
//! connects or any DDS participant starts. (This test also makes `cargo test --workspace` build
//! the binary the ROS 2 interoperability tests run.)

use std::process::Command;

fn bridge(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_swarm-ros2-bridge"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("running swarm-ros2-bridge")
}

#[test]
fn bad_flags_are_one_clear_error() {
    for (args, says) in [
        (
            &["--namespace", "robot-3", "--connect", "tcp/127.0.0.1:1"][..],
            "a ROS namespace holds only letters, digits",
        ),
        (
            &["--connect", "garbage"][..],
            "an endpoint is PROTOCOL/ADDRESS",
        ),
        (&[][..], "no router to connect to"),
        (
            &["--ros-distro", "foxy", "--connect", "tcp/127.0.0.1:1"][..],
            "invalid value 'foxy'",
        ),
    ] {
        let o = bridge(args);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} was accepted");
        assert!(e.contains(says), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{args:?}: {e}");
    }
}

#[test]
fn help_names_the_ros_flags() {
    let o = bridge(&["--help"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    for flag in [
        "--namespace",
        "--ros-distro",
        "--discovery-range",
        "--allow",
        "--connect",
    ] {
        assert!(out.contains(flag), "{flag} missing from --help: {out}");
    }
}
