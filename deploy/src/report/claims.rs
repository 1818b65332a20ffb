//! The paper's stated results as checkable claims, and how far an experiment is from each.
//!
//! Each claim is read off the paper's text (Sec. II) with a tolerance fixed here, before any
//! sweep: fractions it states as a figure ("90 %", "65 %") within 5 points, "approximately 70 %"
//! within 10, lower bounds ("more than 65 %") strictly, and "typically 250 s" within a factor of
//! 1.5 (167-375 s). A claim's distance is 0 when met exactly and 1 at its tolerance; the score of
//! an experiment is the root mean square of its claims' distances (lower is closer).

use super::aggregate::{median, SizeSummary};
use swarm_sim::experiment::RunResult;
use swarm_sim::metrics::EventOutcome;

/// Tolerance for a fraction the paper states as a figure (it rounds to 5 %).
const FIGURE_TOLERANCE: f64 = 0.05;
/// Tolerance for "approximately".
const APPROX_TOLERANCE: f64 = 0.10;
/// "Typically 250 s": met within this factor either way.
const TIME_FACTOR: f64 = 1.5;
const PAPER_TYPICAL_S: f64 = 250.0;

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Claim {
    /// The paper's words, shortened.
    pub claim: String,
    /// What we measured, as text.
    pub measured: String,
    pub met: bool,
    /// 0 = exactly the paper, 1 = at the tolerance.
    pub distance: f64,
}

fn pct(v: f64) -> String {
    format!("{:.0} %", 100.0 * v)
}

fn lower_bound(claim: String, v: f64, bound: f64) -> Claim {
    Claim {
        claim,
        measured: pct(v),
        met: v > bound,
        distance: ((bound - v).max(0.0)) / FIGURE_TOLERANCE,
    }
}

fn about(claim: String, v: f64, target: f64, tolerance: f64) -> Claim {
    let distance = (v - target).abs() / tolerance;
    Claim {
        claim,
        measured: pct(v),
        met: distance <= 1.0 + 1e-9,
        distance,
    }
}

fn typical_time(claim: String, v: Option<f64>) -> Claim {
    match v {
        Some(v) if v > 0.0 => {
            let distance = (v / PAPER_TYPICAL_S).ln().abs() / TIME_FACTOR.ln();
            Claim {
                claim,
                measured: format!("{v:.0} s"),
                met: distance <= 1.0 + 1e-9,
                distance,
            }
        }
        _ => Claim {
            claim,
            measured: "never reached".into(),
            met: false,
            // As far as the worst measurable miss we would call "an order of magnitude".
            distance: 10f64.ln() / TIME_FACTOR.ln(),
        },
    }
}

/// The paper's claims that apply to the swarm sizes of `summaries` (4, 8, 12).
pub fn check(results: &[RunResult], summaries: &[SizeSummary]) -> Vec<Claim> {
    check_by(results, summaries, |r| &r.outcomes)
}

/// [`check`] on the outcomes `select` picks from each run (the summaries must be of the same).
pub fn check_by(
    results: &[RunResult],
    summaries: &[SizeSummary],
    select: impl Fn(&RunResult) -> &[EventOutcome],
) -> Vec<Claim> {
    let size = |n: usize| summaries.iter().find(|s| s.robots == n);
    let mut claims = Vec::new();
    for s in summaries.iter().filter(|s| [4, 8, 12].contains(&s.robots)) {
        claims.push(lower_bound(
            format!("{} robots detect more than 65 % of events", s.robots),
            s.detected,
            0.65,
        ));
    }
    if let Some(s) = size(12) {
        claims.push(about(
            "12 robots detect 90 %".into(),
            s.detected,
            0.90,
            FIGURE_TOLERANCE,
        ));
    }
    for s in summaries.iter().filter(|s| [4, 8, 12].contains(&s.robots)) {
        claims.push(lower_bound(
            format!(
                "most events detected within 50 s ({} robots, of those detected)",
                s.robots
            ),
            s.detected_within_50s,
            0.5,
        ));
    }
    if let (Some(a), Some(b), Some(c)) = (size(4), size(8), size(12)) {
        let d = [a, b, c].map(|s| s.median_detect_s.unwrap_or(f64::INFINITY));
        let met = d[0] > d[1] && d[1] > d[2];
        claims.push(Claim {
            claim: "larger swarms detect sooner (median, 4 > 8 > 12 robots)".into(),
            measured: d
                .iter()
                .map(|v| format!("{v:.1}"))
                .collect::<Vec<_>>()
                .join(" / ")
                + " s",
            met,
            distance: if met { 0.0 } else { 1.5 },
        });
    }
    for n in [8, 12] {
        if let Some(s) = size(n) {
            claims.push(about(
                format!("{n} robots: 25 % of the swarm reached ~70 % of the time"),
                s.reach[0],
                0.70,
                APPROX_TOLERANCE,
            ));
        }
    }
    if let Some(s) = size(12) {
        claims.push(about(
            "12 robots: 50 % of the swarm reached 65 % of the time".into(),
            s.reach[1],
            0.65,
            FIGURE_TOLERANCE,
        ));
        claims.push(lower_bound(
            "12 robots: 75 % of the swarm reached more than 50 % of the time".into(),
            s.reach[2],
            0.50,
        ));
    }
    for (level, name) in [(1, "50 %"), (2, "75 %")] {
        let delays: Vec<f64> = results
            .iter()
            .filter(|r| [4, 8, 12].contains(&r.robots))
            .flat_map(|r| select(r).iter().filter_map(|o| o.reach[level]))
            .collect();
        claims.push(typical_time(
            format!("typically 250 s to {name} of the swarm (median, all sizes)"),
            median(delays),
        ));
    }
    claims
}

/// Root mean square of the claims' distances: 0 is the paper exactly.
pub fn score(claims: &[Claim]) -> f64 {
    if claims.is_empty() {
        return f64::NAN;
    }
    (claims.iter().map(|c| c.distance * c.distance).sum::<f64>() / claims.len() as f64).sqrt()
}

/// The claims as a markdown table: claim, measured, met.
pub fn markdown_table(claims: &[Claim]) -> String {
    let mut s = String::from("| claim | measured | met |\n|---|---:|---|\n");
    for c in claims {
        let met = if c.met { "yes" } else { "no" };
        s += &format!("| {} | {} | {met} |\n", c.claim, c.measured);
    }
    s
}

pub fn met(claims: &[Claim]) -> usize {
    claims.iter().filter(|c| c.met).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerances_decide_met() {
        assert!(about("x".into(), 0.74, 0.70, APPROX_TOLERANCE).met);
        assert!(!about("x".into(), 0.81, 0.70, APPROX_TOLERANCE).met);
        assert!(!lower_bound("x".into(), 0.65, 0.65).met);
        assert!(lower_bound("x".into(), 0.66, 0.65).met);
        assert!(typical_time("x".into(), Some(300.0)).met);
        assert!(!typical_time("x".into(), Some(30.0)).met);
        assert!(!typical_time("x".into(), None).met);
        let t = typical_time("x".into(), Some(375.0));
        assert!((t.distance - 1.0).abs() < 1e-9);
    }
}
