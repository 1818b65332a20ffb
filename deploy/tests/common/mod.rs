//! Helpers of the `swarm` CLI tests: the binary, and temporary folders removed on drop.

use std::path::PathBuf;
use std::process::{Command, Output};

pub fn swarm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args(args)
        .env("RUST_LOG", "warn")
        // The user's perception and pool would change every result.
        .env_remove("SWARM_PERCEPTION")
        .env_remove("SWARM_POOL")
        .output()
        .expect("swarm binary runs")
}

/// A fresh directory under the system temp dir, removed on drop.
pub struct TempDir(pub PathBuf);
impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        let p = std::env::temp_dir().join(format!("swarm-cli-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        TempDir(p)
    }
    pub fn path(&self) -> &str {
        self.0.to_str().unwrap()
    }
}
impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
