//! `swarm chaos --random`: fault schedules drawn from a seed, overlapping, with the history
//! checker after every epoch, soaked for two minutes with every fault kind (memory must not
//! grow), and the leak that shows that memory check failing.

mod chaos_run;
use chaos_run::*;

/// A random schedule with a fixed seed, soaked for two minutes (the hour-long soak is in
/// docs/reliability.md): overlapping crashes, freezes, cuts, partitions, router and world
/// crashes, power cuts and skewed clocks, and, as root, the faults that need root or the face
/// service too (`--kinds all`, the swarm on real images with a face service: seed 1 draws
/// blackholes, disk-fulls and face outages). Every epoch converges, nothing is lost or invented,
/// the report carries the seed and the schedule to rerun it, and memory does not grow.
#[test]
fn soak_with_every_fault_kind() {
    let root = root_available();
    let mut args = vec!["--random", "--seed", "1", "--minutes", "2"];
    if root {
        args.extend(["--kinds", "all"]);
    }
    let r = chaos("", &args);
    assert_eq!(r["seed"], 1, "{r}");
    let schedule = r["schedule"].as_array().unwrap();
    let epochs = r["faults"].as_array().unwrap();
    assert!(schedule.len() >= epochs.len() && epochs.len() >= 5, "{r}");
    assert!(
        (0..epochs.len()).any(|e| schedule.iter().filter(|p| p["epoch"] == e).count() > 1),
        "no faults overlap: {r}"
    );
    if root {
        assert_eq!(r["skipped"].as_array().map(Vec::len), Some(0), "{r}");
        for kind in ["blackhole", "disk-full", "face-outage"] {
            assert!(
                schedule.iter().any(|p| p["fault"] == kind),
                "no {kind} drawn: {r}"
            );
        }
        assert!(
            r["processes"]
                .as_array()
                .unwrap()
                .iter()
                .any(|p| p["name"] == "face-0"),
            "the schedule's swarm runs a face service: {r}"
        );
    }
    for f in epochs {
        assert_eq!(f["fault"], "random");
        assert_eq!(f["violations"].as_array().map(Vec::len), Some(0), "{f}");
        assert!(f["converged_ms"].as_f64().is_some(), "{f}");
        assert_eq!(f["survived"], f["processes"], "{f}");
    }
    if let Some(grew) = memory_grew(&r["memory_over_time"]) {
        panic!("{grew}: {}", r["memory_over_time"]);
    }
}

/// Whether any process's memory grew over the schedule: its resident memory in the last third
/// of the samples against its median in the first (a respawned process starts again low, so
/// growth is judged on what it holds, not on its peak).
fn memory_grew(samples: &serde_json::Value) -> Option<String> {
    let samples = samples.as_array()?;
    let third = samples.len() / 3;
    if third == 0 {
        return Some(format!("only {} memory samples", samples.len()));
    }
    let rss = |part: &[serde_json::Value], name: &str| -> Vec<f64> {
        part.iter()
            .flat_map(|s| s["processes"].as_array().into_iter().flatten())
            .filter(|p| p["name"] == name)
            .filter_map(|p| p["rss_mb"].as_f64())
            .collect()
    };
    let names: std::collections::BTreeSet<&str> = samples[0]["processes"]
        .as_array()?
        .iter()
        .filter_map(|p| p["name"].as_str())
        .collect();
    for name in names {
        let mut early = rss(&samples[..third], name);
        let late = rss(&samples[samples.len() - third..], name);
        early.sort_by(f64::total_cmp);
        let (Some(&median), Some(&worst)) = (
            early.get(early.len() / 2),
            late.iter().max_by(|a, b| a.total_cmp(b)),
        ) else {
            continue;
        };
        if worst > GROWTH_FACTOR * median + GROWTH_SLACK_MB {
            return Some(format!(
                "{name} grew: {median:.1} MB early (median), {worst:.1} MB late"
            ));
        }
    }
    None
}

/// The memory check can fail: with every agent leaking 32 KiB per sensor reading, the same
/// check on a one-minute schedule names an agent that grew.
#[test]
fn the_soak_catches_a_leaking_agent() {
    let r = chaos(
        "",
        &[
            "--random",
            "--seed",
            "7",
            "--minutes",
            "1",
            "--sabotage",
            "leak",
        ],
    );
    let grew = memory_grew(&r["memory_over_time"]);
    assert!(
        grew.as_deref().is_some_and(|g| g.starts_with("robot-")),
        "no agent seen growing: {grew:?}, {}",
        r["memory_over_time"]
    );
}

/// How much more a process may hold late in a soak than early, before it counts as growth.
const GROWTH_FACTOR: f64 = 1.5;
const GROWTH_SLACK_MB: f64 = 24.0;
