//! `swarm chaos`, one test per scenario, so a failure names the fault: crashes of agents, the
//! world and the router, cut radio links, random loss, slow links, a partition, bad input,
//! overload and a face-service outage on the real processes. Everything survives (or is brought
//! back), reconnects, and no record is lost.
//!
//! The scenarios run one at a time (each starts a whole swarm; two at once on a 2-core machine
//! would measure the machine, not the swarm).

mod chaos_run;
use chaos_run::*;

/// Run one scenario; the JSON report, after the checks every scenario must pass.
fn scenario(name: &str) -> serde_json::Value {
    let (r, log) = chaos_logged(name, &[]);
    let faults = r["faults"].as_array().unwrap();
    assert_eq!(faults.len(), 1, "{r}");
    let f = &faults[0];
    assert_eq!(f["fault"], name, "{r}");
    assert!(f["injected"].as_u64().unwrap() > 0, "{f}");
    assert_eq!(
        f["survived"], f["processes"],
        "{name}: not every process is up ({}): {f}\nthe processes' last errors:\n{log}",
        f["down"]
    );
    assert_eq!(f["records_lost"].as_u64(), Some(0), "{name}: {f}");
    assert_eq!(
        f["violations"].as_array().map(Vec::len),
        Some(0),
        "{name}: the history checker found violations: {f}"
    );
    assert!(
        f["converged_ms"].as_f64().is_some(),
        "{name}: the live agents never held every sighting: {f}"
    );
    let procs = r["processes"].as_array().unwrap();
    assert!(
        procs.len() >= 8,
        "every process's peak RSS is reported: {procs:?}"
    );
    assert!(procs
        .iter()
        .all(|p| p["peak_rss_mb"].as_f64().unwrap() > 1.0));
    if ![
        "bad-input",
        "overload",
        "reorder-duplicate",
        "face-flood",
        "payload-64mib",
    ]
    .contains(&name)
    {
        assert!(
            f["reconnect_ms_max"].as_f64().is_some(),
            "{name}: something never came back: {f}"
        );
    }
    r
}

#[test]
fn agent_crash() {
    scenario("agent-crash");
}

/// A sabotaged scenario's violations: there are some, each of one of `kinds` and naming only
/// robots of `robots` (the sabotaged ones).
fn caught_only<'a>(
    f: &'a serde_json::Value,
    kinds: &[&str],
    robots: &[u64],
) -> &'a [serde_json::Value] {
    let violations = f["violations"].as_array().expect("violations");
    assert!(!violations.is_empty(), "sabotage not caught: {f}");
    for v in violations {
        let kind = v["kind"].as_str().unwrap_or_default();
        assert!(
            kinds.contains(&kind),
            "a {kind} violation, not one of {kinds:?}: {f}"
        );
        let named = v["robots"].as_array().expect("robots");
        assert!(
            named
                .iter()
                .all(|r| r.as_u64().is_some_and(|r| robots.contains(&r))),
            "robots {named:?} named, only {robots:?} are sabotaged: {f}"
        );
    }
    violations
}

/// The checker's own failure test: robot 1 taking gossip in and merging none of it must show
/// as lost sightings naming robot 1 and, from its history's gossip lines, as messages heard and
/// not merged; nothing may converge.
#[test]
fn the_history_checker_catches_an_agent_that_does_not_merge() {
    let r = chaos("agent-crash", &["--sabotage", "no-merge"]);
    let f = &r["faults"][0];
    let violations = caught_only(f, &["lost", "unmerged"], &[1]);
    assert!(
        violations.iter().any(|v| v["kind"] == "unmerged"),
        "heard and not merged, from the gossip lines: {f}"
    );
    assert!(f["records_lost"].as_u64().unwrap() > 0, "{f}");
    assert!(f["converged_ms"].is_null(), "{f}");
}

/// `untold`'s and `unsaid`'s failure test: robot 1 relaying nothing it heard still holds
/// everything (every robot hears every other), so no table misses a sighting; but its gossip
/// never carries the others' sightings, and what it says is no table it held. Only the audit of
/// what was said can tell.
#[test]
fn the_history_checker_catches_an_agent_that_does_not_relay() {
    let r = chaos("agent-crash", &["--sabotage", "no-relay"]);
    let f = &r["faults"][0];
    let violations = caught_only(f, &["untold", "unsaid"], &[1]);
    for kind in ["untold", "unsaid"] {
        assert!(
            violations.iter().any(|v| v["kind"] == kind),
            "no {kind}: {f}"
        );
    }
    assert_eq!(f["records_lost"], 0, "{f}");
    assert!(f["converged_ms"].is_null(), "{f}");
}

/// The gossip lines' failure test: the overload's phantom gossip sent in robot 0's name is
/// heard by the others as messages robot 0 never said.
#[test]
fn the_history_checker_catches_gossip_in_another_robots_name() {
    let r = chaos("overload", &["--sabotage", "impersonate"]);
    let f = &r["faults"][0];
    let forged: Vec<&serde_json::Value> = f["violations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|v| v["kind"] == "forged")
        .collect();
    assert!(!forged.is_empty(), "sabotage not caught: {f}");
    assert!(forged.iter().all(|v| v["seen_by"] == 0), "{f}");
}

#[test]
fn world_crash() {
    scenario("world-crash");
}

#[test]
fn router_crash() {
    scenario("router-crash");
}

#[test]
fn radio_router_crash() {
    scenario("radio-router-crash");
}

#[test]
fn router_crash_under_load() {
    scenario("router-crash-under-load");
}

#[test]
fn slow_consumer() {
    scenario("slow-consumer");
}

#[test]
fn reorder_duplicate() {
    scenario("reorder-duplicate");
}

#[test]
fn state_corrupt() {
    scenario("state-corrupt");
}

#[test]
fn disk_full() {
    if !root_available() {
        return;
    }
    scenario("disk-full");
}

/// disk-full's zero can fail: a writer that gives up after the first refused save never saves
/// the table once the disk has room again, and the scenario says so.
#[test]
fn disk_full_catches_a_writer_that_never_retries() {
    if !root_available() {
        return;
    }
    let said = chaos_fails("disk-full", &["--sabotage", "no-save-retry"]);
    assert!(
        said.contains("never saved its table once the disk had room again"),
        "{said}"
    );
}

#[test]
fn power_loss() {
    let r = scenario("power-loss");
    assert_eq!(r["faults"][0]["injected"], 3, "{r}");
}

/// Robots 0.5 s and 5 s ahead and behind: the future tolerance refuses the far-ahead stamps for
/// a while, the hybrid clock restamps sightings after what was held, and no sighting loses to a
/// stale record. Without the hybrid clock (the sabotage) the robot 5 s behind loses some.
#[test]
fn clock_skew() {
    let counters = |r: &serde_json::Value, c: &str| r["faults"][0]["counters"][c].as_u64().unwrap();
    let r = scenario("clock-skew");
    assert!(counters(&r, "records_rejected_future") > 0, "{r}");
    assert!(counters(&r, "sightings_restamped") > 0, "{r}");
    assert_eq!(counters(&r, "own_sightings_outranked"), 0, "{r}");
    let sabotaged = chaos("clock-skew", &["--sabotage", "physical-clock"]);
    assert!(
        counters(&sabotaged, "own_sightings_outranked_at_-5000ms") > 0,
        "stamped by its own clock alone, the late robot's news must lose: {sabotaged}"
    );
}

/// A phantom robot floods the face service with more queries than its whole queue, bombs among
/// them: it is refused beyond its share, the bombs by the pixel limit, and the real robots keep
/// being identified: none of their queries fails (each has one in flight against a share of 8)
/// and their sightings go on. With one first-come queue (the sabotage) the flood holds the queue
/// and the robots' queries are refused.
///
/// The sightings during the flood over those before are reported, not compared between the two
/// runs: they count who happened to be in a camera's view in a 10 s window, which differs between
/// any two runs (one CI run saw 0.40 with turns against 0.85 first come, both with the flood
/// answered). What the turns guarantee is that no robot's query is refused.
#[test]
fn face_flood() {
    let c = |r: &serde_json::Value, k: &str| r["faults"][0]["counters"][k].as_u64().unwrap();
    let failed = |r: &serde_json::Value| r["face_queries_failed"].as_u64().unwrap();
    let share = |r: &serde_json::Value| {
        c(r, "robots_sightings_during") as f64 / c(r, "robots_sightings_before").max(1) as f64
    };
    let r = scenario("face-flood");
    assert!(c(&r, "bombs_refused") > 0, "{r}");
    assert!(c(&r, "flood_refused") > 0, "{r}");
    assert!(r["face_queries"].as_u64().unwrap() > 0, "{r}");
    assert_eq!(
        failed(&r),
        0,
        "a real robot's query failed under the flood: {r}"
    );
    assert!(c(&r, "robots_sightings_during") > 0, "{r}");
    let fifo = chaos("face-flood", &["--sabotage", "fifo-face"]);
    assert!(
        failed(&fifo) > 0,
        "first come must refuse the robots' queries: {} of them failed; sightings during the flood over before {:.2} with turns, {:.2} first come ({r} {fifo})",
        failed(&fifo),
        share(&r),
        share(&fifo)
    );
}

/// 64 MiB on a robot's sensors, camera, belief, gossip and an identify query: refused at the
/// transport; nobody grows by the payload.
#[test]
fn payload_64mib() {
    let r = scenario("payload-64mib");
    let growth = r["faults"][0]["counters"]["peak_rss_growth_mb_max"]
        .as_u64()
        .unwrap();
    assert!(growth < 32, "a process grew by {growth} MB: {r}");
}

/// payload-64mib's bound can fail: with every process's transport taking messages of any size
/// (the sabotage), some process grows by the whole payload.
#[test]
fn payload_64mib_grows_a_process_without_the_transport_bound() {
    let r = chaos("payload-64mib", &["--sabotage", "unbounded-transport"]);
    let growth = r["faults"][0]["counters"]["peak_rss_growth_mb_max"]
        .as_u64()
        .unwrap();
    assert!(
        growth >= 64,
        "no process took the 64 MiB in: {growth} MB, {r}"
    );
}

/// Three hosts (network namespaces on one LAN), each started with `swarm up --file host-K.toml`
/// and a `[host]` section, routers meshed, the world on host 0; host 2 cut off the LAN for 15 s
/// and reconnected: every robot on every host must hold every sighting.
#[test]
fn host_partition() {
    if !root_available() {
        return;
    }
    let r = chaos("host-partition", &[]);
    let f = &r["faults"][0];
    assert_eq!(f["fault"], "host-partition", "{r}");
    assert!(
        f["injected"].as_u64().unwrap() > 0,
        "no packet dropped: {f}"
    );
    assert_eq!(f["survived"], 3, "{f}");
    assert_eq!(f["violations"].as_array().map(Vec::len), Some(0), "{f}");
    assert!(f["converged_ms"].as_f64().is_some(), "{f}");
    assert_eq!(f["counters"]["robots_heard_after_the_heal"], 6, "{f}");
}

/// The three hosts over QUIC with mutual TLS and the access control, each host holding only
/// its own identities' certificates: the same partition, the same checks.
#[test]
fn secure_host_partition() {
    if !root_available() {
        return;
    }
    let r = chaos("secure-host-partition", &[]);
    let f = &r["faults"][0];
    assert_eq!(f["fault"], "secure-host-partition", "{r}");
    assert!(
        f["injected"].as_u64().unwrap() > 0,
        "no packet dropped: {f}"
    );
    assert_eq!(f["survived"], 3, "{f}");
    assert_eq!(f["violations"].as_array().map(Vec::len), Some(0), "{f}");
    assert!(f["converged_ms"].as_f64().is_some(), "{f}");
    assert_eq!(f["counters"]["robots_heard_after_the_heal"], 6, "{f}");
}

/// A host whose certificates come from another CA is refused by the others' routers: its
/// robots are never heard, and the scenario fails naming them.
#[test]
fn secure_host_partition_refuses_a_host_of_another_ca() {
    if !root_available() {
        return;
    }
    let err = chaos_fails("secure-host-partition", &["--sabotage", "foreign-ca"]);
    assert!(
        err.contains("robots [4, 5] were never heard"),
        "the foreign host's robots must be named: {err}"
    );
}

/// host-partition's zero can fail: with the cut-off host's robots ignoring gossip (the
/// sabotage), what the other hosts saw never reaches them, and the checker names them.
#[test]
fn host_partition_catches_a_cut_host_that_does_not_merge() {
    if !root_available() {
        return;
    }
    let r = chaos("host-partition", &["--sabotage", "no-merge"]);
    let f = &r["faults"][0];
    caught_only(f, &["lost", "unmerged"], &[4, 5]);
    assert!(f["converged_ms"].is_null(), "{f}");
}

#[test]
fn link_cut() {
    scenario("link-cut");
}

#[test]
fn random_loss() {
    if !root_available() {
        return;
    }
    scenario("random-loss");
}

#[test]
fn blackhole() {
    if !root_available() {
        return;
    }
    scenario("blackhole");
}

#[test]
fn slow_link() {
    scenario("slow-link");
}

#[test]
fn partition() {
    scenario("partition");
}

#[test]
fn bad_input() {
    let r = scenario("bad-input");
    let tried = r["bad_inputs_tried"].as_u64().unwrap();
    assert!(tried > 100, "{r}");
    assert_eq!(r["bad_inputs_rejected"].as_u64(), Some(tried), "{r}");
}

#[test]
fn overload() {
    scenario("overload");
}

#[test]
fn face_outage() {
    let r = scenario("face-outage");
    // The face service was down for 30 simulated s: nobody was named meanwhile, and the agents'
    // backoff kept the failed queries few (4 agents, a few seconds of wall time).
    assert_eq!(r["sightings_during_face_outage"].as_u64(), Some(0), "{r}");
    let failed = r["face_queries_failed"].as_u64().unwrap();
    assert!(
        failed <= 4 * 15,
        "agents hammered the dead face service: {r}"
    );
}
