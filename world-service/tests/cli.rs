//! The world-service binary refuses bad configuration clearly (and is built for the process tests).

use std::process::Command;

fn world(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_world-service"))
        .args(args)
        .output()
        .expect("world-service runs")
}

#[test]
fn bad_flags_are_clear_errors() {
    for (args, expected) in [
        (&["--robots", "0"][..], "--robots must be at least 1"),
        (&["--speed", "0"][..], "--speed must be a positive number"),
        (&["--env", "Q"][..], "unknown environment"),
        (&["--run", "a/b"][..], "run name"),
        (
            &["--p-detect", "1.5"][..],
            "--p-detect must be within [0, 1]",
        ),
        (
            &["--connect", "nonsense"][..],
            "an endpoint is PROTOCOL/ADDRESS",
        ),
    ] {
        let o = world(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
    }
    assert!(world(&["--help"]).status.success());
}
