//! `sweep.csv` (one row per grid point) and `sweep.md`.

use super::grid::{describe, Axis};
use super::point::{best, PointResult};
use super::SweepPlan;
use crate::report::aggregate::SizeSummary;
use crate::report::claims::{self, Claim};
use std::collections::BTreeSet;
use std::fmt::Write as _;

fn sizes(points: &[PointResult]) -> Vec<usize> {
    let set: BTreeSet<usize> = points
        .iter()
        .flat_map(|p| p.summaries.iter().map(|s| s.robots))
        .collect();
    set.into_iter().collect()
}

fn opt(v: Option<f64>) -> String {
    v.map(|s| format!("{s:.1}")).unwrap_or_default()
}

fn frac(v: f64) -> String {
    format!("{v:.4}")
}

/// `sweep.csv`: the axes, then per swarm size N the events, fractions with their 95 % intervals
/// and median delays, then mixing and (with `--against paper`) the calibration score.
pub fn csv(axes: &[Axis], points: &[PointResult], against_paper: bool) -> String {
    let sizes = sizes(points);
    let mut head: Vec<String> = vec!["point".into()];
    head.extend(axes.iter().map(|a| a.flag.clone()));
    head.push("runs".into());
    for n in &sizes {
        head.push(format!("events_{n}"));
        for m in ["detected", "reach25", "reach50", "reach75"] {
            head.push(format!("{m}_{n}"));
            head.push(format!("{m}_{n}_lo"));
            head.push(format!("{m}_{n}_hi"));
        }
        for m in ["detect", "reach25", "reach50", "reach75"] {
            head.push(format!("median_{m}_s_{n}"));
        }
        head.push(format!("detected_within_50s_{n}"));
        head.push(format!("detected_within_50s_of_all_{n}"));
        head.push(format!("mean_detect_s_{n}"));
    }
    head.push("location_changes_per_robot_hour".into());
    head.push("least_occupied".into());
    if against_paper {
        for h in [
            "claims_met",
            "claims_total",
            "score",
            "claims_met_other_reading",
            "score_other_reading",
        ] {
            head.push(h.into());
        }
    }
    let mut out = head.join(",") + "\n";
    for (i, p) in points.iter().enumerate() {
        let mut row: Vec<String> = vec![i.to_string()];
        row.extend(
            axes.iter()
                .map(|a| p.value(&a.flag).unwrap_or_default().to_string()),
        );
        row.push(p.runs.to_string());
        for n in &sizes {
            match p.size(*n) {
                Some(s) => row.extend(size_fields(s)),
                None => row.extend(vec![String::new(); 20]),
            }
        }
        row.push(format!("{:.2}", p.location_changes_per_robot_hour));
        row.push(frac(p.least_occupied));
        if against_paper {
            row.push(claims::met(&p.claims).to_string());
            row.push(p.claims.len().to_string());
            row.push(format!("{:.3}", p.score()));
            row.push(claims::met(&p.other_claims).to_string());
            row.push(format!("{:.3}", claims::score(&p.other_claims)));
        }
        out += &(row.join(",") + "\n");
    }
    out
}

fn size_fields(s: &SizeSummary) -> Vec<String> {
    let mut f = vec![s.events.to_string()];
    let fracs = [
        (s.detected, s.detected_ci),
        (s.reach[0], s.reach_ci[0]),
        (s.reach[1], s.reach_ci[1]),
        (s.reach[2], s.reach_ci[2]),
    ];
    for (v, ci) in fracs {
        f.extend([frac(v), frac(ci.0), frac(ci.1)]);
    }
    f.push(opt(s.median_detect_s));
    f.extend(s.median_reach_s.iter().map(|m| opt(*m)));
    f.push(frac(s.detected_within_50s));
    f.push(frac(s.detected_within_50s_of_all));
    f.push(opt(s.mean_detect_s));
    f
}

fn pct(v: f64) -> String {
    format!("{:.0}", 100.0 * v)
}

fn secs(v: Option<f64>) -> String {
    v.map(|s| format!("{s:.0}")).unwrap_or_else(|| "-".into())
}

fn claims_table(s: &mut String, claims: &[Claim]) {
    s.push_str(&claims::markdown_table(claims));
}

fn seeds(s: &[u64]) -> String {
    s.iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

/// The closest point on the seeds it was chosen on and on the held-out ones, side by side.
pub fn fit_and_holdout(plan: &SweepPlan, best: &PointResult, held: Option<&PointResult>) -> String {
    let mut s = String::from("| seeds | runs | claims met | score | claims met, other reading | score, other reading |\n");
    s += "|---|---:|---:|---:|---:|---:|\n";
    let row = |s: &mut String, what: String, p: &PointResult| {
        let _ = writeln!(
            s,
            "| {what} | {} | {} / {} | {:.2} | {} / {} | {:.2} |",
            p.runs,
            claims::met(&p.claims),
            p.claims.len(),
            p.score(),
            claims::met(&p.other_claims),
            p.other_claims.len(),
            claims::score(&p.other_claims)
        );
    };
    row(&mut s, format!("fitting: {}", seeds(&plan.seeds)), best);
    if let Some(h) = held {
        row(
            &mut s,
            format!("held out: {}", seeds(&plan.holdout_seeds)),
            h,
        );
    }
    s
}

/// `sweep.md`: every point's headline numbers, and the point closest to the paper.
pub fn markdown(plan: &SweepPlan, points: &[PointResult], held: Option<&PointResult>) -> String {
    let (base, axes, against_paper) = (&plan.base, &plan.axes, plan.against_paper);
    let sizes = sizes(points);
    let largest = sizes.last().copied().unwrap_or(0);
    let mut s = String::from("# Sweep\n\n");
    let _ = writeln!(
        s,
        "Base flags: `{}`. Axes: {}. {} points; every point runs the same seeds ({}, pooled).\n",
        if base.is_empty() {
            "(none)".to_string()
        } else {
            base.join(" ")
        },
        axes.iter()
            .map(|a| format!("`{}` = {}", a.flag, a.values.join(", ")))
            .collect::<Vec<_>>()
            .join("; "),
        points.len(),
        seeds(&plan.seeds)
    );
    let sizes_txt = sizes
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join("/");
    let mut head = format!(
        "| # | point | detected % ({sizes_txt}) | reached 25 / 50 / 75 % ({largest}) | median to 50 / 75 % ({largest}), s | changes / robot-h | least occupied |"
    );
    let mut rule = String::from("|---:|---|---|---|---|---:|---:|");
    if against_paper {
        head += " claims met | score | score, other reading |";
        rule += "---:|---:|---:|";
    }
    let _ = writeln!(s, "{head}\n{rule}");
    for (i, p) in points.iter().enumerate() {
        let detected = sizes
            .iter()
            .map(|n| p.size(*n).map(|m| pct(m.detected)).unwrap_or_default())
            .collect::<Vec<_>>()
            .join(" / ");
        let (reach, medians) = match p.size(largest) {
            Some(m) => (
                m.reach.map(pct).join(" / "),
                format!(
                    "{} / {}",
                    secs(m.median_reach_s[1]),
                    secs(m.median_reach_s[2])
                ),
            ),
            None => (String::new(), String::new()),
        };
        let _ = write!(
            s,
            "| {i} | {} | {detected} | {reach} | {medians} | {:.1} | {}% |",
            describe(&p.point),
            p.location_changes_per_robot_hour,
            pct(p.least_occupied)
        );
        if against_paper {
            let _ = write!(
                s,
                " {}/{} | {:.2} | {:.2} |",
                claims::met(&p.claims),
                p.claims.len(),
                p.score(),
                claims::score(&p.other_claims)
            );
        }
        let _ = writeln!(s);
    }
    if against_paper {
        if let Some(b) = best(points) {
            let all = claims::met(&b.claims) == b.claims.len();
            let _ = writeln!(
                s,
                "\n## Closest to the paper: {}\n\nScore {:.2} (root mean square of the claims' \
                 distances, 0 = each band's centre, 1 = its edge; see `deploy/report/src/claim_specs.rs`); \
                 {} of {} claims met{}.\n",
                describe(&b.point),
                b.score(),
                claims::met(&b.claims),
                b.claims.len(),
                if all {
                    ": every claim"
                } else {
                    "; no point of this grid meets them all"
                }
            );
            s.push_str(&fit_and_holdout(plan, b, held));
            let _ = writeln!(s, "\nIts claims on the fitting seeds:\n");
            claims_table(&mut s, &b.claims);
            if let Some(h) = held {
                let _ = writeln!(
                    s,
                    "\nIts claims on the held-out seeds {} (never seen by the choice):\n",
                    seeds(&plan.holdout_seeds)
                );
                claims_table(&mut s, &h.claims);
            }
            let _ = writeln!(
                s,
                "\nThe same point under the other reading of when an event ends (score {:.2}):\n",
                claims::score(&b.other_claims)
            );
            claims_table(&mut s, &b.other_claims);
        }
    }
    s
}
