//! How every figure of a report is written, for `report.md`, `report.html` and the table a command
//! prints: one formatter per kind of number, so the terminal and the report cannot disagree.
//! Fractions and delays keep one decimal: the paper's claims turn on bands such as "> 65 %", and a
//! whole number would write 64.86 % as "65 %" beside "met: no".

use super::aggregate::SizeSummary;
use std::fmt::Write as _;
use swarm_sim::experiment::RunResult;

/// A fraction as a percentage with one decimal: `64.9 %`.
pub fn pct(v: f64) -> String {
    format!("{:.1} %", 100.0 * v)
}

/// A fraction with its 95 % interval, or the reason it has none: with fewer than
/// `claims::MIN_RUNS_FOR_INTERVAL` runs per environment the bootstrap has nothing to resample.
pub fn pct_ci(v: f64, ci: (f64, f64), has_interval: bool) -> String {
    if has_interval {
        format!("{} [{:.1}-{:.1}]", pct(v), 100.0 * ci.0, 100.0 * ci.1)
    } else {
        format!("{} [no interval]", pct(v))
    }
}

/// A delay in seconds with one decimal, `-` when no event got there.
pub fn secs(v: Option<f64>) -> String {
    v.map(|s| format!("{s:.1} s")).unwrap_or_else(|| "-".into())
}

/// The caveat every output carries when its runs are too few for an interval.
pub fn single_run_caveat(fewest_runs: usize) -> String {
    let runs = if fewest_runs == 1 { "run" } else { "runs" };
    format!(
        "{fewest_runs} {runs} per environment and swarm size: no interval can be drawn (the \
         bootstrap resamples runs) and the claims are judged on the point estimate only; run \
         more (`--runs`) for an interval."
    )
}

/// The fewest runs any (swarm size, environment) has.
pub fn fewest_runs_per_stratum(results: &[RunResult]) -> Option<usize> {
    let mut count: std::collections::BTreeMap<(usize, &str), usize> = Default::default();
    for r in results {
        *count.entry((r.robots, r.environment.as_str())).or_default() += 1;
    }
    count.into_values().min()
}

/// The summary a command prints when it finishes: the same cells as `report.md`'s first two
/// tables (fractions of all events; median delays to detection, 50 % and 75 %), the same
/// formatting.
pub fn terminal_table(summaries: &[SizeSummary], fewest_runs: Option<usize>) -> String {
    let has_interval = fewest_runs.is_none_or(|n| n >= super::claims::MIN_RUNS_FOR_INTERVAL);
    let mut rows = vec![[
        "robots",
        "events",
        "detected",
        "reach25",
        "reach50",
        "reach75",
        "median_detect",
        "median_50",
        "median_75",
    ]
    .map(String::from)];
    for m in summaries {
        rows.push([
            m.robots.to_string(),
            m.events.to_string(),
            pct_ci(m.detected, m.detected_ci, has_interval),
            pct_ci(m.reach[0], m.reach_ci[0], has_interval),
            pct_ci(m.reach[1], m.reach_ci[1], has_interval),
            pct_ci(m.reach[2], m.reach_ci[2], has_interval),
            secs(m.median_detect_s),
            secs(m.median_reach_s[1]),
            secs(m.median_reach_s[2]),
        ]);
    }
    let widths: Vec<usize> = (0..rows[0].len())
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    let mut s = String::new();
    for row in &rows {
        let cells: Vec<String> = row
            .iter()
            .zip(&widths)
            .map(|(cell, w)| format!("{cell:>w$}"))
            .collect();
        let _ = writeln!(s, "{}", cells.join("  "));
    }
    if let Some(n) = fewest_runs.filter(|_| !has_interval) {
        let _ = writeln!(s, "{}", single_run_caveat(n));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fraction_near_a_band_keeps_its_decimal() {
        assert_eq!(pct(0.6486), "64.9 %");
        assert_eq!(pct(0.65), "65.0 %");
        assert_eq!(secs(Some(0.84)), "0.8 s");
        assert_eq!(secs(None), "-");
    }

    #[test]
    fn one_run_has_no_interval_to_show() {
        assert_eq!(pct_ci(1.0, (1.0, 1.0), false), "100.0 % [no interval]");
        assert_eq!(pct_ci(0.5, (0.25, 0.75), true), "50.0 % [25.0-75.0]");
        assert!(single_run_caveat(1).starts_with("1 run per environment"));
    }
}
