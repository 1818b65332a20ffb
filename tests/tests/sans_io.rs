//! The pure crates stay pure: built without their default features, none of them reaches Zenoh,
//! tokio or clap, and each still compiles. A `use zenoh::...` slipped into the world model or
//! the brain fails here, not in review.
//!
//! Runs cargo itself (`cargo tree`, then `cargo check` into a target folder of its own, so it
//! never waits on the build that runs it). `cargo test --release -p swarm-tests --test sans_io`.

use std::path::PathBuf;
use std::process::Command;

/// The crates that perform no network I/O: the protocol, the brain, the world model, the
/// experiment core, the reports, the ROS 2 wire, the file formats, and face-service's matching
/// and image geometry.
const PURE: [&str; 8] = [
    "protocol",
    "swarm-files",
    "swarm-ros2",
    "robot-agent",
    "world-service",
    "swarm-sim",
    "swarm-report",
    "face-service",
];

/// What none of them may depend on, by package name (or its prefix, e.g. tokio-util).
const FORBIDDEN: [&str; 3] = ["zenoh", "tokio", "clap"];

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    c
}

/// The target folder beside the one this test was built in.
fn own_target_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let target = exe
        .ancestors()
        .nth(3)
        .expect("target/<profile>/deps/<test>");
    target.join("sans-io")
}

fn forbidden_in(tree: &str) -> Vec<String> {
    tree.lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| {
            FORBIDDEN.iter().any(|f| {
                *name == *f
                    || name.starts_with(&format!("{f}-"))
                    || name.starts_with(&format!("{f}_"))
            })
        })
        .map(str::to_string)
        .collect()
}

#[test]
fn no_pure_crate_depends_on_zenoh_tokio_or_clap() {
    for krate in PURE {
        let out = cargo()
            .args(["tree", "--offline", "-e", "normal", "--no-default-features"])
            .args(["--prefix", "none", "--format", "{p}", "-p", krate])
            .output()
            .expect("running cargo tree");
        assert!(
            out.status.success(),
            "cargo tree -p {krate}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let mut bad = forbidden_in(&String::from_utf8_lossy(&out.stdout));
        bad.sort();
        bad.dedup();
        assert!(
            bad.is_empty(),
            "{krate} without default features depends on {bad:?}: it must stay sans-IO \
             (put the dependency behind a feature, as `shell` and `cli` are)"
        );
    }
}

#[test]
fn every_pure_crate_builds_without_its_features() {
    let mut check = cargo();
    check.args([
        "check",
        "--offline",
        "--lib",
        "--no-default-features",
        "--quiet",
    ]);
    for krate in PURE {
        check.args(["-p", krate]);
    }
    let out = check
        .arg("--target-dir")
        .arg(own_target_dir())
        .env("CARGO_TERM_COLOR", "never")
        .output()
        .expect("running cargo check");
    assert!(
        out.status.success(),
        "the pure crates do not build without their default features:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_forbidden_names_are_found_in_a_tree() {
    let tree =
        "world-service v0.1.0\nnalgebra v0.33.2\nzenoh-util v1.10.0\ntokio v1.48.0\nclapper v1\n";
    assert_eq!(forbidden_in(tree), ["zenoh-util", "tokio"]);
}
