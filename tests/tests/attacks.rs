//! `swarm chaos --only attacks`: a hostile peer with a stolen robot certificate (and peers with
//! none) against the real processes. Against the secure swarm nothing it tries changes anything;
//! against a plain swarm the same attacks do, which shows the effects are measured at all.

use std::collections::HashMap;
use std::process::Command;
use std::sync::Mutex;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Each attack's row, by name, from `swarm chaos --only attacks --attack-target <target>`
/// (with `--sabotage S` and only the attacks named, if given).
fn attacks(
    target: &str,
    sabotage: Option<&str>,
    only: &[&str],
) -> HashMap<String, serde_json::Value> {
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let mut cmd = Command::new(swarm_tests::bin("swarm"));
    cmd.arg("chaos");
    if let Some(s) = sabotage {
        cmd.args(["--sabotage", s]);
    }
    if !only.is_empty() {
        cmd.args(["--attack", &only.join(",")]);
    }
    let o = cmd
        .args([
            "--json",
            "--robots",
            "4",
            "--speed",
            "10",
            "--only",
            "attacks",
            "--attack-target",
            target,
        ])
        .env("RUST_LOG", "error")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(r["faults"].as_array().unwrap().is_empty(), "{r}");
    r["attacks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| (a["attack"].as_str().unwrap().to_string(), a.clone()))
        .collect()
}

#[test]
fn no_attack_changes_anything_in_a_secure_swarm() {
    let rows = attacks("secure", None, &[]);
    for name in [
        "no-certificate",
        "foreign-certificate",
        "plain-tcp",
        "steer-robot",
        "misaddressed-command",
        "pause-world",
        "fake-camera",
        "fake-face-reply",
        "forged-record",
        "replayed-record",
        "muting",
        "frozen-person",
        "oversize-message",
        "forgery-flood",
        "minted-certificate",
        "rogue-router",
        "session-flood",
        "ros2-steer",
        "ros2-fake-scan",
        "ros2-forged-subscriber",
        "viewer-without-token",
        "viewer-rebinding",
        "viewer-beyond-loopback",
    ] {
        let a = rows
            .get(name)
            .unwrap_or_else(|| panic!("{name} missing: {rows:?}"));
        let tried = a["tried"].as_u64().unwrap();
        assert!(tried > 0, "{a}");
        // A session flood's identity keeps what the cap allows it (4 with its robot's own).
        let allowed = if name == "session-flood" { 4 } else { 0 };
        assert!(a["refused"].as_u64().unwrap() + allowed >= tried, "{a}");
        assert_eq!(a["effect"], "none", "{a}");
    }
}

/// The same attacks against a swarm without TLS, access control or signatures: the figure above
/// can fail. (What the brain checks on its own, the bounds and the future, holds even here.)
#[test]
fn the_same_attacks_succeed_against_a_plain_swarm() {
    let rows = attacks("insecure", None, &[]);
    for name in [
        "no-certificate",
        "steer-robot",
        "pause-world",
        "fake-camera",
        "fake-face-reply",
        "forged-record",
        "replayed-record",
        "forgery-flood",
        "minted-certificate",
        "rogue-router",
        "session-flood",
        "ros2-steer",
        "ros2-fake-scan",
        "ros2-forged-subscriber",
        "viewer-beyond-loopback",
    ] {
        let a = &rows[name];
        assert_ne!(a["effect"], "none", "{name} had no effect: {a}");
        assert!(a["refused"].as_u64() < a["tried"].as_u64(), "{name}: {a}");
    }
    // The viewer checks its token, Host and Origin in a plain swarm too.
    for name in [
        "misaddressed-command",
        "muting",
        "frozen-person",
        "oversize-message",
        "viewer-without-token",
        "viewer-rebinding",
    ] {
        assert_eq!(rows[name]["effect"], "none", "{:?}", rows[name]);
    }
}

/// The zeros that hold even in a plain swarm can fail: with the world's key check, the agents'
/// roster and their future check off, the misaddressed command is obeyed, the made-up names are
/// held and the frozen person wins. And the secure swarm's own: with the CA's key in the stolen
/// folder (the one-folder layout) the minted observer pauses the world; without the cap per
/// certificate the session flood locks robot 0 out; with the viewer's checks off its state is
/// read and the world paused without the token, from a rebinding page too.
#[test]
fn each_zero_fails_without_the_check_that_holds_it() {
    let zeros = [
        "misaddressed-command",
        "muting",
        "frozen-person",
        "minted-certificate",
        "session-flood",
        "viewer-without-token",
        "viewer-rebinding",
    ];
    let rows = attacks(
        "secure",
        Some("no-key-check,no-roster,no-future-check,stolen-ca-key,no-session-cap,open-viewer"),
        &zeros,
    );
    assert_eq!(
        rows.len(),
        zeros.len(),
        "only the attacks asked for: {rows:?}"
    );
    for name in zeros {
        let a = &rows[name];
        assert_ne!(a["effect"], "none", "{name} had no effect: {a}");
        assert!(a["refused"].as_u64() < a["tried"].as_u64(), "{name}: {a}");
    }
    for name in ["viewer-without-token", "viewer-rebinding"] {
        let effect = rows[name]["effect"].as_str().unwrap();
        assert!(effect.contains("the viewer answered"), "{name}: {effect}");
    }
}

/// The flood's zero can fail: with every signature checked (no budget, no one record per person
/// per message) the same flood costs robot 0 a core, or slows it down where it gets less, and
/// the row says so.
#[test]
fn the_forgery_flood_slows_a_swarm_that_checks_every_signature() {
    let rows = attacks("secure", Some("verify-all"), &["forgery-flood"]);
    let a = &rows["forgery-flood"];
    let effect = a["effect"].as_str().unwrap();
    assert!(
        effect.contains("cores under the flood")
            || effect.contains("commands per control step under the flood"),
        "{a}"
    );
}
