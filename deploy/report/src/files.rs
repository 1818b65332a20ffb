//! Writing the output files of an experiment or a run.

use super::aggregate::{summarize, summarize_other_reading, SizeSummary};
use super::context::ReportContext;
use super::{claims, ecdf_plot, markdown, mixing};
use anyhow::Context;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::Path;
use swarm_sim::experiment::RunResult;
use swarm_sim::metrics::Cutoff;

/// A CSV field, quoted when it needs to be (names come from user floor plans and galleries).
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn secs(v: Option<f64>) -> String {
    v.map(|s| format!("{s:.1}")).unwrap_or_default()
}

/// `events.csv`: one row per (run, event). `t_event` is seconds since the start of the run; the
/// other times are seconds after the event, empty when never reached.
pub fn events_csv(results: &[RunResult]) -> String {
    let mut out = String::from(
        "environment,robots,run,seed,person,location,t_event,t_detect,t_25,t_50,t_75\n",
    );
    for r in results {
        for o in &r.outcomes {
            let loc = r
                .location_names
                .get(o.location.0 as usize)
                .cloned()
                .unwrap_or_else(|| o.location.0.to_string());
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{:.1},{},{},{},{}",
                field(&r.environment),
                r.robots,
                r.run,
                r.seed,
                field(&o.person.0),
                field(&loc),
                o.t_event.as_secs_f64(),
                secs(o.detect),
                secs(o.reach[0]),
                secs(o.reach[1]),
                secs(o.reach[2]),
            );
        }
    }
    out
}

fn size_json(s: &SizeSummary) -> Value {
    let ci = |c: (f64, f64)| json!([c.0, c.1]);
    json!({
        "runs": s.runs,
        "events": s.events,
        "detected": s.detected,
        "reach25": s.reach[0],
        "reach50": s.reach[1],
        "reach75": s.reach[2],
        "median_detect_s": s.median_detect_s,
        "median_reach25_s": s.median_reach_s[0],
        "median_reach50_s": s.median_reach_s[1],
        "median_reach75_s": s.median_reach_s[2],
        "detected_within_50s": s.detected_within_50s,
        "detected_within_50s_of_all": s.detected_within_50s_of_all,
        "mean_detect_s": s.mean_detect_s,
        "detected_ci95": ci(s.detected_ci),
        "reach25_ci95": ci(s.reach_ci[0]),
        "reach50_ci95": ci(s.reach_ci[1]),
        "reach75_ci95": ci(s.reach_ci[2]),
    })
}

fn by_size(summaries: &[SizeSummary]) -> serde_json::Map<String, Value> {
    summaries
        .iter()
        .map(|s| (s.robots.to_string(), size_json(s)))
        .collect()
}

pub fn summary_json(
    results: &[RunResult],
    summaries: &[SizeSummary],
    checked: &[claims::Claim],
    ctx: &ReportContext,
) -> Value {
    json!({
        "wall_seconds": ctx.wall_seconds,
        "sim_seconds": ctx.sim_seconds,
        "perception": ctx.perception,
        "cutoff": cutoff_name(ctx.cutoff),
        "by_size": by_size(summaries),
        "other_reading": {
            "cutoff": cutoff_name(ctx.cutoff.other()),
            "by_size": by_size(&summarize_other_reading(results)),
        },
        "paper_claims": {
            "met": claims::met(checked),
            "total": checked.len(),
            "score": claims::score(checked),
            "claims": checked.iter().map(|c| json!({
                "id": c.id, "claim": c.claim, "band": c.band, "measured": c.measured,
                "value": c.value, "ci95": c.ci.map(|(lo, hi)| [lo, hi]), "met": c.met,
                "interval": c.interval, "distance": c.distance,
            })).collect::<Vec<_>>(),
        },
        "mixing": mixing::to_json(&mixing::mixing(results)),
    })
}

/// The JSON name of a reading of when an event ends.
pub fn cutoff_name(c: Cutoff) -> &'static str {
    match c {
        Cutoff::NextMove => "next-move",
        Cutoff::None => "none",
    }
}

/// Write `events.csv`, `summary.json`, `report.md`, `ecdf.svg`, `ecdf.png` and `report.html`
/// (the report with its figures embedded) into `dir`; Figure 1 must be there already if
/// `ctx.figure_1`.
pub fn write_all(
    dir: &Path,
    results: &[RunResult],
    ctx: &ReportContext,
) -> anyhow::Result<Vec<SizeSummary>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let summaries = summarize(results);
    let checked = claims::check(results);
    let write = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
    };
    write("events.csv", events_csv(results))?;
    write(
        "summary.json",
        serde_json::to_string_pretty(&summary_json(results, &summaries, &checked, ctx))? + "\n",
    )?;
    write(
        "report.md",
        markdown::render(results, &summaries, &checked, ctx),
    )?;
    ecdf_plot::write(
        results,
        &ctx.figure_label,
        &dir.join("ecdf.svg"),
        &dir.join("ecdf.png"),
    )
    .map_err(anyhow::Error::msg)?;
    super::html::write(dir)?;
    Ok(summaries)
}
