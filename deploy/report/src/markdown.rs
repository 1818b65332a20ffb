//! `report.md`: our numbers beside the paper's headline results.

use super::aggregate::{summarize_other_reading, SizeSummary};
use super::context::ReportContext;
use super::format::{fewest_runs_per_stratum, pct, pct_ci, secs, single_run_caveat};
use super::{claims, mixing};
use std::fmt::Write as _;
use swarm_sim::experiment::RunResult;

/// The paper's headline figures (read off its text; it gives no confidence intervals).
fn paper(robots: usize, column: usize) -> &'static str {
    match (robots, column) {
        (12, 0) => "90 %",
        (_, 0) => "> 65 %",
        (8 | 12, 1) => "~70 %",
        (12, 2) => "65 %",
        (12, 3) => "> 50 %",
        _ => "n/a",
    }
}

pub fn render(
    results: &[RunResult],
    summaries: &[SizeSummary],
    checked: &[claims::Claim],
    ctx: &ReportContext,
) -> String {
    let fewest = fewest_runs_per_stratum(results);
    let has_interval = fewest.is_none_or(|n| n >= claims::MIN_RUNS_FOR_INTERVAL);
    let with_ci = |v, ci| pct_ci(v, ci, has_interval);
    let mut s = String::new();
    let _ = writeln!(s, "# {}\n", ctx.title);
    let _ = writeln!(
        s,
        "Fractions of all events (a person entering a room, excluding the last 180 s of each run), \
         aggregated over environments, with 95 % percentile-bootstrap intervals over runs in \
         brackets. \"paper\" is the headline figure of Kegeleirs et al. where the paper states one.\n"
    );
    let _ = writeln!(
        s,
        "| robots | runs | events | detected | paper | reached 25 % | paper | reached 50 % | paper | reached 75 % | paper |"
    );
    let _ = writeln!(s, "|---:|---:|---:|---|---|---|---|---|---|---|---|");
    for m in summaries {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            m.robots,
            m.runs,
            m.events,
            with_ci(m.detected, m.detected_ci),
            paper(m.robots, 0),
            with_ci(m.reach[0], m.reach_ci[0]),
            paper(m.robots, 1),
            with_ci(m.reach[1], m.reach_ci[1]),
            paper(m.robots, 2),
            with_ci(m.reach[2], m.reach_ci[2]),
            paper(m.robots, 3),
        );
    }
    if let Some(n) = fewest.filter(|_| !has_interval) {
        let _ = writeln!(s, "\n{}", single_run_caveat(n));
    }
    let _ = writeln!(
        s,
        "\nMedian delays over the events that got there (paper: most detections within 50 s; \
        50 % and 75 % typically ~250 s):\n"
    );
    let _ = writeln!(s, "| robots | detect | 25 % | 50 % | 75 % |");
    let _ = writeln!(s, "|---:|---:|---:|---:|---:|");
    for m in summaries {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            m.robots,
            secs(m.median_detect_s),
            secs(m.median_reach_s[0]),
            secs(m.median_reach_s[1]),
            secs(m.median_reach_s[2]),
        );
    }
    let _ = writeln!(
        s,
        "\nReading of the metric: {}; a robot is aware of an event when it holds a record of the \
         person in the new room photographed during that stay (at or after the move, before the \
         person's next); the fraction's denominator is the \
         whole swarm, the detector included.\n",
        ctx.cutoff.describe()
    );
    other_reading(&mut s, results, ctx);
    paper_claims(&mut s, checked);
    mixing_table(&mut s, results);
    let _ = writeln!(
        s,
        "\n![Figure 2: ECDFs of detection and propagation](ecdf.png)\n"
    );
    if ctx.figure_1 {
        let _ = writeln!(
            s,
            "![Figure 1: the environments at the start of a run](environments.png)\n"
        );
    }
    let _ = writeln!(s, "## How these numbers were produced\n");
    let _ = writeln!(s, "- Perception: {}", ctx.perception);
    let _ = writeln!(s, "- Simulated time: {:.0} s in all\n", ctx.sim_seconds);
    let _ = writeln!(s, "| parameter | value | why |");
    let _ = writeln!(s, "|---|---|---|");
    for (name, value, why) in &ctx.parameters {
        let _ = writeln!(s, "| {name} | {value} | {why} |");
    }
    s
}

/// The same events under the other reading of when an event ends.
fn other_reading(s: &mut String, results: &[RunResult], ctx: &ReportContext) {
    if results.iter().all(|r| r.other_reading.is_empty()) {
        return;
    }
    let other = summarize_other_reading(results);
    let has_interval =
        fewest_runs_per_stratum(results).is_none_or(|n| n >= claims::MIN_RUNS_FOR_INTERVAL);
    let with_ci = |v, ci| pct_ci(v, ci, has_interval);
    let _ = writeln!(
        s,
        "The other reading ({}), same runs:\n",
        ctx.cutoff.other().describe()
    );
    let _ = writeln!(
        s,
        "| robots | events | detected | reached 25 % | reached 50 % | reached 75 % | median to 50 % | median to 75 % |"
    );
    let _ = writeln!(s, "|---:|---:|---|---|---|---|---:|---:|");
    for m in &other {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            m.robots,
            m.events,
            with_ci(m.detected, m.detected_ci),
            with_ci(m.reach[0], m.reach_ci[0]),
            with_ci(m.reach[1], m.reach_ci[1]),
            with_ci(m.reach[2], m.reach_ci[2]),
            secs(m.median_reach_s[1]),
            secs(m.median_reach_s[2]),
        );
    }
    let _ = writeln!(s);
}

/// Each of the paper's stated results, met or not, on its point estimate and on its interval
/// (bands in `claims.rs`).
fn paper_claims(s: &mut String, checked: &[claims::Claim]) {
    if checked.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "The paper's claims ({} of {} met by the point estimate, {} rejected by the 95 % interval; \
         score {:.2}, the root mean square of each claim's distance, 0 = the band's centre, 1 = its \
         edge). `interval`: holds = the whole interval is in the band, consistent = they overlap, \
         rejected = it misses the band:\n",
        claims::met(checked),
        checked.len(),
        checked.iter().filter(|c| c.interval == claims::Interval::Rejected).count(),
        claims::score(checked)
    );
    s.push_str(&claims::markdown_table(checked));
    let _ = writeln!(s);
}

/// Location changes per robot-hour and the fraction of the run each location held a robot.
fn mixing_table(s: &mut String, results: &[RunResult]) {
    let rows = mixing::mixing(results);
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "Mixing: location changes per robot-hour, and the fraction of the run each location held \
         at least one robot:\n"
    );
    let _ = writeln!(
        s,
        "| environment | robots | changes / robot-h | occupancy |"
    );
    let _ = writeln!(s, "|---|---:|---:|---|");
    for m in &rows {
        let occupancy = m
            .occupancy
            .iter()
            .map(|(n, f)| format!("{n} {}", pct(*f)))
            .collect::<Vec<_>>()
            .join(", ");
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {} |",
            m.environment, m.robots, m.location_changes_per_robot_hour, occupancy
        );
    }
}
