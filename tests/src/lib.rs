//! Helpers shared by the end-to-end tests in `tests/`.

use std::path::PathBuf;

/// A binary of the workspace (`swarm`, `world-service`, `robot-agent`): they live beside the
/// test's `deps/` directory, built by `cargo test --release --workspace`.
pub fn bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let dir = exe.parent().and_then(|d| d.parent()).expect("target dir");
    let p = dir.join(name);
    assert!(
        p.is_file(),
        "{} is missing: run the tests with `cargo test --release --workspace`",
        p.display()
    );
    p
}
