//! The `swarm` binary as users run it.

use std::process::{Command, Output};

mod common;
use common::{swarm, TempDir};

fn quick(out: &str, seed: &str) -> Output {
    swarm(&[
        "experiment",
        "--preset",
        "quick",
        "--duration",
        "300",
        "--seed",
        seed,
        "--out",
        out,
    ])
}

#[test]
fn experiment_writes_every_file_deterministically() {
    let (a, b) = (TempDir::new("a"), TempDir::new("b"));
    for d in [&a, &b] {
        let o = quick(d.path(), "9");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for f in ["events.csv", "report.md", "ecdf.svg", "ecdf.png"] {
        let x = std::fs::read(a.0.join(f)).unwrap();
        let y = std::fs::read(b.0.join(f)).unwrap();
        assert!(!x.is_empty(), "{f} is empty");
        assert!(x == y, "{f} differs between two runs with the same seed");
    }
    let csv = std::fs::read_to_string(a.0.join("events.csv")).unwrap();
    assert!(csv.starts_with(
        "environment,robots,run,seed,person,location,t_event,t_detect,t_25,t_50,t_75\n"
    ));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.0.join("summary.json")).unwrap()).unwrap();
    assert!(summary["wall_seconds"].as_f64().unwrap() > 0.0);
    assert_eq!(summary["sim_seconds"].as_f64().unwrap(), 2.0 * 2.0 * 300.0);
    for size in ["4", "12"] {
        let s = &summary["by_size"][size];
        for k in [
            "events",
            "detected",
            "reach25",
            "reach50",
            "reach75",
            "median_detect_s",
        ] {
            assert!(!s[k].is_null(), "by_size.{size}.{k} missing: {s}");
        }
        let events = s["events"].as_u64().unwrap();
        let rows = csv
            .lines()
            .filter(|l| l.split(',').nth(1) == Some(size))
            .count();
        assert_eq!(events as usize, rows, "summary and events.csv agree");
    }
    let png = std::fs::read(a.0.join("ecdf.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn bad_input_is_a_clear_error_not_a_panic() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["experiment", "--p-detect", "2"],
            "--p-detect must be within [0, 1]",
        ),
        (&["experiment", "--env", "Z"], "unknown environment \"Z\""),
        (
            &["experiment", "--floor-plan", "/nonexistent/plan.toml"],
            "cannot read floor plan",
        ),
        (&["experiment", "--runs", "0"], "--runs must be at least 1"),
        // Checked before any work, not after the whole experiment.
        (
            &["experiment", "--out", "/proc/nope/x"],
            "--out /proc/nope/x: cannot create it",
        ),
        // Before any process starts (it used to restart 13 failing processes forever).
        (
            &["up", "--env", "Z", "--no-viewer"],
            "unknown environment \"Z\"",
        ),
        (
            &["experiment", "--range=-1"],
            "--range must be a positive number",
        ),
        (
            &[
                "bench",
                "sim",
                "--robots",
                "1000",
                "--robots-per-copy",
                "1000",
                "--sim-seconds",
                "1",
            ],
            "1000 robots would cover",
        ),
        (
            &["chaos", "--only", "attacks", "--attack", "steer-robt"],
            "no attack \"steer-robt\"; the attacks: no-certificate,",
        ),
        (
            &["chaos", "--attack", "steer-robot"],
            "--attack chooses among the attacks scenario's attacks: add --only attacks",
        ),
    ];
    for (args, expected) in cases {
        let o = swarm(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} should fail");
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains(expected),
            "{args:?}: expected {expected:?} in {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // A negative number is a value of its flag, refused with the flag's name.
    let o = swarm(&["experiment", "--robots", "-3"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--robots") && err.contains("-3"), "{err}");
    assert!(!err.contains("unexpected argument"), "{err}");
    // Refused while parsing the flags: clap's usage error (exit 2).
    let o = swarm(&["bench", "sim", "--threads", "0"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("a thread count is a positive number or `all`"),
        "{err}"
    );
}

#[test]
fn bench_reports_simulation_speed() {
    let o = swarm(&[
        "bench",
        "sim",
        "--robots",
        "4,100",
        "--sim-seconds",
        "20",
        "--threads",
        "1,2",
        "--baseline",
        "--full-scans",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    // A row per size and thread count (the bench itself fails if the traces differ).
    let shape: Vec<(u64, u64)> = rows
        .iter()
        .map(|r| {
            (
                r["robots"].as_u64().unwrap(),
                r["threads"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(shape, [(4, 1), (4, 2), (100, 1), (100, 2)]);
    for r in rows {
        assert!(r["sim_seconds_per_wall_second"].as_f64().unwrap() > 0.0);
        let rate = r["robot_steps_per_second"].as_f64().unwrap();
        let base = r["baseline_robot_steps_per_second"].as_f64().unwrap();
        let ratio = r["ratio_to_baseline"].as_f64().unwrap();
        assert!(
            base > 0.0 && (ratio - rate / base).abs() < 1e-9 * ratio,
            "{r}"
        );
        assert!(r["full_scans_robot_steps_per_second"].as_f64().unwrap() > 0.0);
    }
}

/// The README's first command needs nothing but the binary: no npm or pip on PATH, an empty model
/// cache, and the cache stays empty (the default pool's outcomes are embedded).
#[test]
fn the_experiment_needs_no_models_no_npm_and_no_cache() {
    let out = TempDir::new("bare-out");
    let cache = TempDir::new("bare-cache");
    std::fs::create_dir_all(&cache.0).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args(["experiment", "--preset", "quick", "--out", out.path()])
        .env_clear()
        .env("PATH", "/nonexistent")
        .env("HOME", cache.path())
        .env("SWARM_MODELS_DIR", cache.path())
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.0.join("events.csv").is_file());
    assert_eq!(
        std::fs::read_dir(&cache.0).unwrap().count(),
        0,
        "something was provisioned"
    );
    let report = std::fs::read_to_string(out.0.join("report.md")).unwrap();
    assert!(report.contains("the default pool, embedded"), "{report}");
    // Real images do need the models: without npm that is a clear error, not a panic.
    let o = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args([
            "run",
            "--perception",
            "images",
            "--robots",
            "1",
            "--no-viewer",
        ])
        .env_clear()
        .env("PATH", "/nonexistent")
        .env("SWARM_MODELS_DIR", cache.path())
        .env("RUST_LOG", "error")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("npm"), "{err}");
}

/// `swarm bench net --secure` measures both transports in one run; a signed record is bigger.
#[test]
fn bench_net_secure_measures_both_side_by_side() {
    let o = swarm(&["bench", "net", "--secure", "--round-trips", "20"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (plain, secure) = (&r["plain"], &r["secure"]);
    assert!(plain["one_way_us_p50"].as_f64().unwrap() > 0.0, "{r}");
    assert!(secure["one_way_us_p50"].as_f64().unwrap() > 0.0, "{r}");
    // Each record carries a 64-byte ed25519 signature in the secure swarm.
    let extra =
        secure["bytes_per_record"].as_f64().unwrap() - plain["bytes_per_record"].as_f64().unwrap();
    assert!(extra >= 64.0, "{r}");
}

/// A run that cannot count an event says so, and a single run's report says its intervals are
/// none; claims get no interval rather than a zero-width one.
#[test]
fn runs_that_cannot_give_what_is_asked_say_so() {
    let d = TempDir::new("short");
    let o = swarm(&[
        "experiment",
        "--env",
        "A",
        "--robots",
        "4",
        "--runs",
        "1",
        "--duration",
        "100",
        "--out",
        d.path(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no event can count"), "{err}");
    let report = std::fs::read_to_string(d.0.join("report.md")).unwrap();
    assert!(
        report.contains("1 run per environment and swarm size"),
        "{report}"
    );
    let o = swarm(&[
        "experiment",
        "--preset",
        "quick",
        "--runs",
        "1",
        "--out",
        d.path(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("no event can count"));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.0.join("summary.json")).unwrap()).unwrap();
    for c in summary["paper_claims"]["claims"].as_array().unwrap() {
        assert_eq!(c["interval"], "unknown", "{c}");
        assert!(c["ci95"].is_null(), "{c}");
    }
}

/// The cells of `report.md`'s table whose header starts with `head`, by swarm size.
fn report_rows(md: &str, head: &str) -> Vec<Vec<String>> {
    md.lines()
        .skip_while(|l| !l.starts_with(head))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

/// What the terminal says is what the report says, figure by figure (the same formatting, one
/// decimal), and both caveat runs too few for an interval.
#[test]
fn stdout_and_report_agree_on_every_figure() {
    for runs in ["1", "2"] {
        let d = TempDir::new("agree");
        let o = swarm(&[
            "experiment",
            "--preset",
            "quick",
            "--runs",
            runs,
            "--seed",
            "4",
            "--out",
            d.path(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let stdout = String::from_utf8_lossy(&o.stdout).to_string();
        let md = std::fs::read_to_string(d.0.join("report.md")).unwrap();
        let fractions = report_rows(&md, "| robots | runs | events | detected");
        let delays = report_rows(&md, "| robots | detect | 25 %");
        assert!(
            !fractions.is_empty() && fractions.len() == delays.len(),
            "{md}"
        );
        let header = stdout
            .lines()
            .position(|l| l.trim_start().starts_with("robots  events"))
            .unwrap_or_else(|| panic!("no summary table: {stdout}"));
        for (i, (f, d)) in fractions.iter().zip(&delays).enumerate() {
            let line = stdout.lines().nth(header + 1 + i).unwrap();
            // Terminal cells are separated by two spaces or more; a cell holds single spaces.
            let cells: Vec<&str> = line
                .split("  ")
                .map(str::trim)
                .filter(|c| !c.is_empty())
                .collect();
            let want = [
                &f[0], &f[2], &f[3], &f[5], &f[7], &f[9], &d[1], &d[3], &d[4],
            ];
            assert_eq!(cells.len(), want.len(), "{line}");
            for (c, w) in cells.iter().zip(want) {
                assert_eq!(c, w, "stdout {line:?} against report.md");
            }
            for pct in [&f[3], &f[5], &f[7], &f[9]] {
                let n = pct.split(' ').next().unwrap();
                assert!(n.contains('.'), "one decimal: {pct}");
                assert_eq!(runs == "1", pct.ends_with("[no interval]"), "{pct}");
            }
        }
        let caveat = "1 run per environment and swarm size";
        assert_eq!(runs == "1", stdout.contains(caveat), "{stdout}");
        assert_eq!(runs == "1", md.contains(caveat), "{md}");
    }
}
