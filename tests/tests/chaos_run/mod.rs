//! What the chaos tests share: one scenario at a time, and how to run one.
#![allow(dead_code)] // each test binary uses some of these

use std::process::Command;
use std::sync::Mutex;

pub static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Network namespaces, iptables and mounts need root and iptables (CI has both); without them
/// the test says so and is skipped.
pub fn root_available() -> bool {
    match deploy::chaos::netns::unavailable() {
        None => true,
        Some(why) => {
            println!("skipped: {why}");
            false
        }
    }
}

/// Run one scenario (with extra flags); its JSON report.
pub fn chaos(name: &str, extra: &[&str]) -> serde_json::Value {
    chaos_logged(name, extra).0
}

/// Run one scenario (with extra flags); its JSON report and the last lines the processes logged
/// (errors only), to name what went wrong when a check fails.
pub fn chaos_logged(name: &str, extra: &[&str]) -> (serde_json::Value, String) {
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let o = Command::new(swarm_tests::bin("swarm"))
        .args(["chaos", "--json", "--robots", "4", "--speed", "10"])
        .args(if name.is_empty() {
            vec![]
        } else {
            vec!["--only", name]
        })
        .args(extra)
        .env("RUST_LOG", "error")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let log = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = log.lines().collect();
    let tail = lines[lines.len().saturating_sub(40)..].join("\n");
    (serde_json::from_slice(&o.stdout).unwrap(), tail)
}

/// Run one scenario that must fail (a sabotaged one whose check stops the run); what it said.
pub fn chaos_fails(name: &str, extra: &[&str]) -> String {
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let o = Command::new(swarm_tests::bin("swarm"))
        .args([
            "chaos", "--json", "--robots", "4", "--speed", "10", "--only", name,
        ])
        .args(extra)
        .env("RUST_LOG", "error")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        !o.status.success(),
        "{name} {extra:?} passed: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    stderr
}
