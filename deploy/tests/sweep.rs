//! `swarm sweep` and `swarm calibrate` as users run them: deterministic files, mixing and the
//! calibration columns, both readings of the metric, and clear errors.

use std::process::Output;

mod common;
use common::{swarm, TempDir};

fn sweep(out: &str) -> Output {
    sweep_with(out, &[])
}

fn sweep_with(out: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "sweep",
        "--preset",
        "quick",
        "--runs",
        "1",
        "--duration",
        "300",
        "--grid",
        "floor-scale=1,2",
        "--grid",
        "turn=away,automode",
        "--against",
        "paper",
        "--out",
        out,
    ];
    args.extend_from_slice(extra);
    swarm(&args)
}

const SWEEP_FILES: [&str; 6] = [
    "sweep.csv",
    "sweep.md",
    "sweep.svg",
    "sweep.png",
    "heatmap.svg",
    "heatmap.png",
];

/// Two machines each run a shard (points 0, 2 and 1, 3) into one folder; the merge writes the
/// files the sweep on one machine writes, byte for byte. A missing shard is a clear error.
#[test]
fn two_shards_merged_equal_the_unsharded_sweep() {
    let (whole, shards, merged) = (
        TempDir::new("sweep-whole"),
        TempDir::new("sweep-shards"),
        TempDir::new("sweep-merged"),
    );
    let ok = |o: Output| assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    ok(sweep(whole.path()));
    ok(sweep_with(shards.path(), &["--shard", "0/2"]));
    let missing = swarm(&["sweep", "--merge", shards.path(), "--out", merged.path()]);
    assert!(!missing.status.success());
    let e = String::from_utf8_lossy(&missing.stderr);
    assert!(e.contains("shards [1] of 2 are missing"), "{e}");
    ok(sweep_with(shards.path(), &["--shard", "1/2"]));
    ok(swarm(&[
        "sweep",
        "--merge",
        shards.path(),
        "--out",
        merged.path(),
    ]));
    for f in SWEEP_FILES {
        assert!(
            std::fs::read(whole.0.join(f)).unwrap() == std::fs::read(merged.0.join(f)).unwrap(),
            "{f}: the merged shards differ from the sweep on one machine"
        );
    }
    let again = sweep_with(shards.path(), &["--shard", "2/2"]);
    assert!(!again.status.success(), "a shard outside 0..N is refused");
}

fn column(csv: &str, name: &str) -> Vec<String> {
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = head
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no column {name} in {head:?}"));
    lines
        .map(|l| l.split(',').nth(i).unwrap().to_string())
        .collect()
}

#[test]
fn a_sweep_is_deterministic_and_reports_mixing_and_the_paper_score() {
    let (a, b) = (TempDir::new("sweep-a"), TempDir::new("sweep-b"));
    for d in [&a, &b] {
        let o = sweep(d.path());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for f in SWEEP_FILES {
        let x = std::fs::read(a.0.join(f)).unwrap();
        assert!(!x.is_empty(), "{f} is empty");
        assert!(
            x == std::fs::read(b.0.join(f)).unwrap(),
            "{f} differs between two sweeps with the same seed"
        );
    }
    let csv = std::fs::read_to_string(a.0.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5, "a header and one row per point");
    assert_eq!(column(&csv, "floor-scale"), ["1", "1", "2", "2"]);
    assert_eq!(
        column(&csv, "turn"),
        ["away", "automode", "away", "automode"]
    );
    for m in column(&csv, "location_changes_per_robot_hour") {
        assert!(m.parse::<f64>().unwrap() > 0.0, "robots change rooms: {m}");
    }
    for m in column(&csv, "least_occupied") {
        let f: f64 = m.parse().unwrap();
        assert!((0.0..=1.0).contains(&f), "{f}");
    }
    for s in column(&csv, "score") {
        assert!(s.parse::<f64>().unwrap() >= 0.0);
    }
    // The points differ: the grid really changed the experiment.
    let delays = column(&csv, "median_reach50_s_12");
    assert_ne!(delays[0], delays[2], "floor scale 1 vs 2: {delays:?}");
    let md = std::fs::read_to_string(a.0.join("sweep.md")).unwrap();
    assert!(md.contains("## Closest to the paper"), "{md}");
    assert!(md.contains("under the other reading"), "{md}");
}

#[test]
fn the_experiment_reports_both_readings_mixing_and_figure_1() {
    let d = TempDir::new("sweep-exp");
    let o = swarm(&[
        "experiment",
        "--preset",
        "quick",
        "--duration",
        "300",
        "--out",
        d.path(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.0.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["cutoff"], "next-move");
    assert_eq!(summary["other_reading"]["cutoff"], "none");
    for size in ["4", "12"] {
        let main = summary["by_size"][size]["reach75"].as_f64().unwrap();
        let other = summary["other_reading"]["by_size"][size]["reach75"]
            .as_f64()
            .unwrap();
        assert!(other >= main, "without the cut-off no event reaches less");
    }
    let mixing = summary["mixing"].as_array().unwrap();
    assert_eq!(mixing.len(), 2, "environment A x 2 sizes: {mixing:?}");
    for m in mixing {
        assert!(m["location_changes_per_robot_hour"].as_f64().unwrap() > 0.0);
        let occ = m["occupancy"].as_object().unwrap();
        assert_eq!(occ.len(), 5, "corridor and four rooms");
        assert!(occ
            .values()
            .all(|v| (0.0..=1.0).contains(&v.as_f64().unwrap())));
    }
    assert!(summary["paper_claims"]["total"].as_u64().unwrap() > 0);
    let report = std::fs::read_to_string(d.0.join("report.md")).unwrap();
    for needle in ["The other reading", "The paper's claims", "Mixing"] {
        assert!(report.contains(needle), "{needle} in {report}");
    }
    let png = std::fs::read(d.0.join("environments.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn bad_grids_are_clear_errors() {
    let cases: &[(&[&str], &str)] = &[
        (&["sweep"], "needs at least one --grid"),
        (
            &["sweep", "--grid", "warp=1,2"],
            "not a flag of `swarm experiment`",
        ),
        (&["sweep", "--grid", "floor-scale"], "expected FLAG=V1,V2"),
        (&["sweep", "--grid", "out=a,b"], "cannot vary"),
        (
            &["sweep", "--grid", "floor-scale=1,huge"],
            "grid point floor-scale=huge",
        ),
        (
            &[
                "sweep",
                "--grid",
                "floor-scale=1",
                "--grid",
                "floor-scale=2",
            ],
            "given twice",
        ),
        (
            &["sweep", "--grid", "floor-scale=50"],
            "--floor-scale must be within",
        ),
        (&["sweep", "--grid", "seed=1,2"], "cannot vary"),
        (
            &["sweep", "--grid", "floor-scale=1", "--seeds", "1,1"],
            "repeats a seed",
        ),
        (
            &[
                "sweep",
                "--grid",
                "floor-scale=1",
                "--seed",
                "2",
                "--seeds",
                "1,3",
            ],
            "--seed and --seeds both given",
        ),
        (
            &[
                "sweep",
                "--grid",
                "floor-scale=1",
                "--against",
                "paper",
                "--seeds",
                "1,2",
                "--holdout-seeds",
                "2,3",
            ],
            "never sees",
        ),
        (
            &["sweep", "--grid", "floor-scale=1", "--holdout-seeds", "4"],
            "add --against paper",
        ),
        (
            &[
                "calibrate",
                "--people-rate",
                "any-move",
                "--p-leave-corridor",
                "0.04",
                "--grid",
                "floor-scale=1",
            ],
            "leaves no room stay",
        ),
    ];
    for (args, expected) in cases {
        let o = swarm(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains(expected),
            "{args:?}: expected {expected:?} in {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}
