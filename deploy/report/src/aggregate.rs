//! Per swarm size: fractions of events detected / propagated, aggregated over environments (as
//! the paper does), with 95 % bootstrap confidence intervals over runs.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use swarm_sim::experiment::RunResult;
use swarm_sim::metrics::EventOutcome;
use swarm_sim::seeds;

/// Resamples for every bootstrap (these intervals and the claims').
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SizeSummary {
    pub robots: usize,
    pub runs: usize,
    pub events: usize,
    /// Fractions of all events: detected, then reached 25 / 50 / 75 %.
    pub detected: f64,
    pub reach: [f64; 3],
    /// 95 % percentile-bootstrap intervals over runs, same order.
    pub detected_ci: (f64, f64),
    pub reach_ci: [(f64, f64); 3],
    /// Median delay over the events that got there (None if none did).
    pub median_detect_s: Option<f64>,
    pub median_reach_s: [Option<f64>; 3],
    /// Of the detected events, the fraction detected within 50 s.
    pub detected_within_50s: f64,
    /// Of all events, the fraction detected within 50 s (the paper's "most events were detected
    /// within 50 s").
    pub detected_within_50s_of_all: f64,
    /// Mean detection delay over the detected events (sizes are told apart by it: medians sit
    /// below the camera period).
    pub mean_detect_s: Option<f64>,
}

/// Per-run counts: events, detected, reached at each level.
#[derive(Clone, Copy, Default)]
struct Counts([usize; 5]);

fn counts(outcomes: &[EventOutcome]) -> Counts {
    let mut c = Counts::default();
    for o in outcomes {
        c.0[0] += 1;
        c.0[1] += usize::from(o.detect.is_some());
        for (i, v) in o.reach.iter().enumerate() {
            c.0[2 + i] += usize::from(v.is_some());
        }
    }
    c
}

fn fraction(num: usize, den: usize) -> f64 {
    if den == 0 {
        0.0
    } else {
        num as f64 / den as f64
    }
}

/// The median (the mean of the two middle values of an even count); None when empty.
pub fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let (n, mid) = (v.len(), v.len() / 2);
    let (low, hi, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    let hi = *hi;
    if n % 2 == 1 {
        return Some(hi);
    }
    Some(0.5 * (low.iter().copied().fold(f64::NEG_INFINITY, f64::max) + hi))
}

/// One bootstrap resample: from each stratum (the runs of one swarm size in one environment, as
/// the paper balances its environments), as many runs as it holds, drawn with replacement. Runs
/// are the independent units; events within a run are not.
pub fn resample<'a, T>(strata: &'a [Vec<T>], rng: &mut ChaCha8Rng) -> Vec<&'a T> {
    strata
        .iter()
        .flat_map(|s| {
            (0..s.len())
                .map(|_| &s[rng.gen_range(0..s.len())])
                .collect::<Vec<_>>()
        })
        .collect()
}

/// The 95 % percentile interval of bootstrap statistics.
pub fn percentile_interval(mut stats: Vec<f64>) -> (f64, f64) {
    if stats.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    stats.sort_by(f64::total_cmp);
    let at = |q: f64| stats[((q * (stats.len() - 1) as f64).round() as usize).min(stats.len() - 1)];
    (at(0.025), at(0.975))
}

/// Percentile bootstrap of a fraction over the runs of each stratum.
fn bootstrap(strata: &[Vec<Counts>], column: usize, rng: &mut ChaCha8Rng) -> (f64, f64) {
    if strata.iter().all(|s| s.is_empty()) {
        return (0.0, 0.0);
    }
    let stats: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
        .map(|_| {
            let (mut num, mut den) = (0, 0);
            for c in resample(strata, rng) {
                num += c.0[column];
                den += c.0[0];
            }
            fraction(num, den)
        })
        .collect();
    percentile_interval(stats)
}

/// Runs grouped by environment, in name order: the bootstrap's strata.
pub fn by_environment<'a>(runs: &[&'a RunResult]) -> BTreeMap<&'a str, Vec<&'a RunResult>> {
    let mut by: BTreeMap<&str, Vec<&RunResult>> = BTreeMap::new();
    for r in runs {
        by.entry(r.environment.as_str()).or_default().push(r);
    }
    by
}

/// Summaries by swarm size, ascending, under the runs' reading of when an event ends.
pub fn summarize(results: &[RunResult]) -> Vec<SizeSummary> {
    summarize_by(results, |r| &r.outcomes)
}

/// Summaries by swarm size under the other reading (`RunResult::other_reading`).
pub fn summarize_other_reading(results: &[RunResult]) -> Vec<SizeSummary> {
    summarize_by(results, |r| &r.other_reading)
}

/// Summaries by swarm size of the outcomes `select` picks from each run.
pub fn summarize_by(
    results: &[RunResult],
    select: impl Fn(&RunResult) -> &[EventOutcome],
) -> Vec<SizeSummary> {
    let mut by_size: BTreeMap<usize, Vec<&RunResult>> = BTreeMap::new();
    for r in results {
        by_size.entry(r.robots).or_default().push(r);
    }
    by_size
        .into_iter()
        .map(|(robots, runs)| {
            let per_run: Vec<Counts> = runs.iter().map(|r| counts(select(r))).collect();
            let strata: Vec<Vec<Counts>> = by_environment(&runs)
                .into_values()
                .map(|rs| rs.iter().map(|r| counts(select(r))).collect())
                .collect();
            let mut total = Counts::default();
            for c in &per_run {
                for i in 0..5 {
                    total.0[i] += c.0[i];
                }
            }
            // A fixed seed per size: the intervals are reproducible too.
            let mut rng = ChaCha8Rng::seed_from_u64(seeds::derive(0xB007, &[robots as u64]));
            let outcomes = || runs.iter().flat_map(|r| select(r).iter());
            let events = total.0[0];
            let within_50s = outcomes()
                .filter(|o| o.detect.is_some_and(|d| d <= super::claim_specs::WITHIN_S))
                .count();
            let detects: Vec<f64> = outcomes().filter_map(|o| o.detect).collect();
            SizeSummary {
                robots,
                runs: runs.len(),
                events,
                detected: fraction(total.0[1], events),
                reach: [0, 1, 2].map(|i| fraction(total.0[2 + i], events)),
                detected_ci: bootstrap(&strata, 1, &mut rng),
                reach_ci: [0, 1, 2].map(|i| bootstrap(&strata, 2 + i, &mut rng)),
                mean_detect_s: (!detects.is_empty())
                    .then(|| detects.iter().sum::<f64>() / detects.len() as f64),
                median_detect_s: median(detects),
                median_reach_s: [0, 1, 2]
                    .map(|i| median(outcomes().filter_map(|o| o.reach[i]).collect())),
                detected_within_50s: fraction(within_50s, total.0[1]),
                detected_within_50s_of_all: fraction(within_50s, events),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::{LocationId, SimTime};
    use swarm_sim::SimStats;

    fn run_with(robots: usize, detected: &[Option<f64>]) -> RunResult {
        RunResult {
            environment: "A".into(),
            robots,
            run: 0,
            seed: 0,
            location_names: vec![],
            outcomes: detected
                .iter()
                .map(|d| EventOutcome {
                    person: "a".into(),
                    location: LocationId(1),
                    t_event: SimTime(0),
                    detect: *d,
                    reach: [*d, None, None],
                })
                .collect(),
            other_reading: vec![],
            stats: SimStats::default(),
        }
    }

    #[test]
    fn fractions_medians_and_intervals() {
        let results = vec![
            run_with(4, &[Some(10.0), None]),
            run_with(4, &[Some(30.0), Some(20.0)]),
            run_with(8, &[Some(5.0)]),
        ];
        let s = summarize(&results);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].robots, 4);
        assert_eq!(s[0].events, 4);
        assert_eq!(s[0].detected, 0.75);
        assert_eq!(s[0].median_detect_s, Some(20.0));
        assert!(s[0].detected_ci.0 <= 0.75 && s[0].detected_ci.1 >= 0.75);
        assert!(
            s[0].detected_ci.0 >= 0.5,
            "resampling runs: worst case is run 0 twice"
        );
        assert_eq!(s[1].detected_ci, (1.0, 1.0));
        assert_eq!(s[0].reach[1], 0.0);
    }
}
