//! The robot-agent binary refuses bad configuration clearly (and is built for the process tests).

use std::process::Command;

fn agent(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_robot-agent"))
        .args(args)
        .env_remove("SWARM_ROBOT_ID")
        .output()
        .expect("robot-agent runs")
}

#[test]
fn bad_flags_are_clear_errors() {
    for (args, expected) in [
        (
            &["--id", "1", "--range", "0"][..],
            "--range must be a positive number",
        ),
        (
            &["--id", "1", "--cell-size", "1"][..],
            "--cell-size must be at least the range",
        ),
        (&["--id", "1", "--env", "Q"][..], "unknown environment"),
        (
            &["--id", "1", "--front-angle", "120"][..],
            "--front-angle must be within (0, 90]",
        ),
        (
            &["--id", "1", "--floor-plan", "/nonexistent.toml"][..],
            "cannot read floor plan",
        ),
    ] {
        let o = agent(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
    }
    assert!(agent(&["--help"]).status.success());
}
