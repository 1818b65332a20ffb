//! `swarm chaos`: crashes of agents, the world and the router, cut radio links, a partition, bad
//! input, overload and a face-service outage on the real processes. Everything survives (or is
//! brought back), reconnects, and no record is lost.

use std::process::Command;

#[test]
fn the_swarm_survives_every_fault_without_losing_records() {
    let o = Command::new(swarm_tests::bin("swarm"))
        .args(["chaos", "--json", "--robots", "4", "--speed", "10"])
        .env("RUST_LOG", "error")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let faults = r["faults"].as_array().unwrap();
    // Ten scenarios; random loss needs root and iptables (CI has both) and is skipped without.
    let expected = if unsafe { libc::geteuid() } == 0 {
        10
    } else {
        9
    };
    assert_eq!(faults.len(), expected, "{r}");
    for f in faults {
        let name = f["fault"].as_str().unwrap();
        assert!(f["injected"].as_u64().unwrap() > 0, "{f}");
        assert_eq!(
            f["survived"], f["processes"],
            "{name}: not every process is up: {f}"
        );
        assert_eq!(f["records_lost"].as_u64(), Some(0), "{name}: {f}");
        if name != "bad-input" && name != "overload" {
            assert!(
                f["reconnect_ms_max"].as_f64().is_some(),
                "{name}: something never came back: {f}"
            );
        }
    }
    let tried = r["bad_inputs_tried"].as_u64().unwrap();
    assert!(tried > 100);
    assert_eq!(r["bad_inputs_rejected"].as_u64(), Some(tried), "{r}");
    // The face service was down for 30 simulated s: nobody was named meanwhile, and the agents'
    // backoff kept the failed queries few (4 agents, a few seconds of wall time).
    assert_eq!(r["sightings_during_face_outage"].as_u64(), Some(0), "{r}");
    let failed = r["face_queries_failed"].as_u64().unwrap();
    assert!(
        failed <= 4 * 15,
        "agents hammered the dead face service: {r}"
    );
}
