//! The README's and docs/results' figures are what the commands print today: this test runs the
//! commands and compares. `SWARM_BLESS=1 cargo test --release -p deploy --test readme_results`
//! writes them instead (after a change that moves a figure, then review the diff).

use std::path::{Path, PathBuf};

mod common;
use common::{swarm, TempDir};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn run(args: &[&str]) {
    let o = swarm(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// One row of the presets table from an experiment's `summary.json`.
fn preset_row(what: &str, summary: &serde_json::Value) -> String {
    let pct = |v: &serde_json::Value| format!("{:.1}", 100.0 * v.as_f64().unwrap_or(f64::NAN));
    let size = |n: &str, k: &str| pct(&summary["by_size"][n][k]);
    let claims = &summary["paper_claims"];
    let measured = |id: &str| {
        claims["claims"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["id"] == id)
            .map(|c| c["measured"].as_str().unwrap().to_string())
            .unwrap_or_default()
    };
    format!(
        "| {what} | {} / {} | {:.2} | {} / {} / {} % | {} / {} / {} % | {} / {} |",
        claims["met"],
        claims["total"],
        claims["score"].as_f64().unwrap(),
        size("4", "detected"),
        size("8", "detected"),
        size("12", "detected"),
        size("12", "reach25"),
        size("12", "reach50"),
        size("12", "reach75"),
        measured("typical50"),
        measured("typical75"),
    )
}

/// The lines of the first markdown table in `md` whose header starts with `head`.
fn table(md: &str, head: &str) -> String {
    let mut lines = md.lines().skip_while(|l| !l.starts_with(head));
    let mut out = String::new();
    for l in lines.by_ref().take_while(|l| l.starts_with('|')) {
        out += l;
        out.push('\n');
    }
    assert!(!out.is_empty(), "no table {head:?} in\n{md}");
    out
}

/// Replace what stands between `<!-- results:NAME -->` and `<!-- /results -->` in `text`.
fn splice(text: &str, name: &str, block: &str) -> String {
    let open = format!("<!-- results:{name} -->\n");
    let start = text
        .find(&open)
        .unwrap_or_else(|| panic!("README has no {open:?}"))
        + open.len();
    let end = start
        + text[start..]
            .find("<!-- /results -->")
            .expect("a closing marker");
    format!("{}{block}{}", &text[..start], &text[end..])
}

/// `expected` is what `path` must hold; with SWARM_BLESS=1 it is written there.
fn compare_or_bless(path: &Path, expected: &[u8]) {
    if std::env::var_os("SWARM_BLESS").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, expected).unwrap();
        return;
    }
    let found = std::fs::read(path).unwrap_or_default();
    assert!(
        found == expected,
        "{} is stale: rerun with SWARM_BLESS=1 and review the diff",
        path.display()
    );
}

#[test]
fn the_readme_and_docs_results_are_what_the_commands_print() {
    let tmp = TempDir::new("readme-results");
    let out = |n: &str| Path::new(tmp.path()).join(n);
    let o = |n: &str| out(n).to_str().unwrap().to_string();
    run(&["experiment", "--preset", "paper", "--out", &o("paper")]);
    run(&[
        "experiment",
        "--preset",
        "paper",
        "--no-cutoff",
        "--out",
        &o("paper-nc"),
    ]);
    run(&[
        "experiment",
        "--preset",
        "calibrated",
        "--out",
        &o("calibrated"),
    ]);
    // The calibrated point on the seeds it was fitted on and on seeds it never saw.
    run(&[
        "sweep",
        "--preset",
        "calibrated",
        "--against",
        "paper",
        "--seeds",
        "1,2,3",
        "--holdout-seeds",
        "4,5,6,7,8",
        "--grid",
        "people-rate=any-move",
        "--out",
        &o("holdout"),
    ]);
    let mut presets = String::from(
        "| preset, reading (seed 1) | claims met | score | detected 4 / 8 / 12 | 12 robots: 25 / 50 / 75 % | typical time to 50 / 75 % |\n\
         |---|---:|---:|---|---|---|\n",
    );
    for (what, dir) in [
        ("`paper`, event ends at the next move", "paper"),
        ("`paper --no-cutoff`", "paper-nc"),
        ("`calibrated` (no cut-off)", "calibrated"),
    ] {
        presets += &preset_row(what, &json(&out(dir).join("summary.json")));
        presets.push('\n');
    }
    let holdout = table(
        &std::fs::read_to_string(out("holdout").join("sweep.md")).unwrap(),
        "| seeds",
    );
    let readme_path = repo().join("README.md");
    let readme = std::fs::read_to_string(&readme_path).unwrap();
    let fresh = splice(&splice(&readme, "presets", &presets), "holdout", &holdout);
    compare_or_bless(&readme_path, fresh.as_bytes());
    for (dir, files) in [
        ("paper", &["report.md", "ecdf.png", "environments.png"][..]),
        (
            "calibrated",
            &["report.md", "ecdf.png", "environments.png"][..],
        ),
    ] {
        for f in files {
            let made = std::fs::read(out(dir).join(f)).unwrap();
            compare_or_bless(&repo().join("docs/results").join(dir).join(f), &made);
        }
    }
}
