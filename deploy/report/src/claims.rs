//! The paper's stated results as checkable claims, and how far an experiment is from each.
//!
//! Every claim is one row of [`SPECS`] (`claim_specs.rs`): the paper's words (Sec. II), the
//! quantity measured, and the band that counts as agreeing, written once, before any sweep. A
//! claim is *met* when its point estimate lies in the band, and is judged on its 95 % bootstrap
//! interval too (runs resampled within each swarm size and environment): `holds` (the interval
//! inside the band), `consistent` (they overlap), `rejected` (apart) or `unknown` (too few runs).
//! A claim's distance is 0 at the band's centre and 1 at its edge (0 inside a one-sided band);
//! the score of an experiment is the root mean square of its claims' distances.
//!
//! Bands: a figure the paper states ("90 %", "65 %") +-5 points; "approximately 70 %" +-10; a
//! bound on the smallest swarm that the paper rounds down ("more than 65 %" for all sizes, "more
//! than 50 %" where the curve ends near 50 %) gets an upper band of 10 points; "typically 250 s"
//! a factor of 1.5 either way; "larger swarms achieving shorter detection delays" needs the mean
//! detection delays strictly ordered 4 > 8 > 12 (means: medians sit below the camera period).

use super::aggregate::{
    by_environment, median, percentile_interval, resample, BOOTSTRAP_RESAMPLES,
};
use super::claim_specs::{fmt_value, unmeasured_distance, ALL_SIZES};
pub use super::claim_specs::{Band, ClaimSpec, Quantity, SPECS, WITHIN_S};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use swarm_sim::experiment::RunResult;
use swarm_sim::metrics::EventOutcome;

/// Fewer runs than this in some (size, environment) and no claim gets an interval.
pub const MIN_RUNS_FOR_INTERVAL: usize = 2;

/// The events of each swarm size: one slice per run.
type BySize<'a> = BTreeMap<usize, Vec<&'a [EventOutcome]>>;

fn events<'a>(by: &'a BySize, n: usize) -> impl Iterator<Item = &'a EventOutcome> + 'a {
    by.get(&n).into_iter().flatten().flat_map(|r| r.iter())
}

fn fraction<'a>(
    it: impl Iterator<Item = &'a EventOutcome>,
    hit: impl Fn(&EventOutcome) -> bool,
) -> Option<f64> {
    let (mut num, mut den) = (0usize, 0usize);
    for o in it {
        den += 1;
        num += usize::from(hit(o));
    }
    (den > 0).then(|| num as f64 / den as f64)
}

/// The lowest fraction of events `hit` over the sizes of `sizes` that ran.
fn worst(by: &BySize, sizes: &[usize], hit: impl Fn(&EventOutcome) -> bool) -> Option<f64> {
    sizes
        .iter()
        .filter_map(|n| fraction(events(by, *n), &hit))
        .reduce(f64::min)
}

fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for x in v {
        sum += x;
        n += 1;
    }
    (n > 0).then(|| sum / n as f64)
}

impl Quantity {
    /// The quantity on these events; None when it cannot be measured (no such size, no event).
    pub fn measure(self, by: &BySize) -> Option<f64> {
        match self {
            Quantity::Detected(sizes) => worst(by, sizes, |o| o.detect.is_some()),
            Quantity::DetectedWithin50s(sizes) => {
                worst(by, sizes, |o| o.detect.is_some_and(|d| d <= WITHIN_S))
            }
            Quantity::Reached(n, level) => fraction(events(by, n), |o| o.reach[level].is_some()),
            Quantity::SizesOrdered => {
                let m = [4, 8, 12].map(|n| mean(events(by, n).filter_map(|o| o.detect)));
                let [Some(a), Some(b), Some(c)] = m else {
                    return None;
                };
                Some((a - b).min(b - c))
            }
            Quantity::TypicalDelay(level) => median(
                [4, 8, 12]
                    .iter()
                    .flat_map(|n| events(by, *n).filter_map(|o| o.reach[level]))
                    .collect(),
            ),
        }
    }

    /// Whether the sizes it reads ran: the ordering needs all three, the others any of theirs.
    fn applies(self, by: &BySize) -> bool {
        let ran = |n: &usize| by.contains_key(n);
        match self {
            Quantity::Detected(sizes) | Quantity::DetectedWithin50s(sizes) => sizes.iter().any(ran),
            Quantity::Reached(n, _) => ran(&n),
            Quantity::SizesOrdered => ALL_SIZES.iter().all(ran),
            Quantity::TypicalDelay(_) => ALL_SIZES.iter().any(ran),
        }
    }
}

/// How a claim's 95 % interval sits against its band.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Interval {
    /// The whole interval is in the band.
    Holds,
    /// The interval and the band overlap: the runs cannot tell.
    Consistent,
    /// The interval misses the band.
    Rejected,
    /// No interval: too few runs per environment and size to resample, or the quantity was
    /// mostly unmeasurable in the resamples.
    Unknown,
}

impl Interval {
    pub fn name(self) -> &'static str {
        match self {
            Interval::Holds => "holds",
            Interval::Consistent => "consistent",
            Interval::Rejected => "rejected",
            Interval::Unknown => "unknown",
        }
    }
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Claim {
    /// [`ClaimSpec::id`].
    pub id: String,
    /// What we check, shortened.
    pub claim: String,
    /// The band that agrees with the paper, as text.
    pub band: String,
    /// What we measured, as text.
    pub measured: String,
    /// The point estimate, when measurable.
    pub value: Option<f64>,
    /// Its 95 % bootstrap interval over runs (within each size).
    pub ci: Option<(f64, f64)>,
    pub interval: Interval,
    /// The point estimate is in the band.
    pub met: bool,
    /// 0 = the band's centre, 1 = its edge.
    pub distance: f64,
}

/// Each (swarm size, environment)'s runs: the bootstrap's strata.
type Strata<'a> = Vec<(usize, Vec<&'a [EventOutcome]>)>;

fn strata<'a>(
    results: &'a [RunResult],
    select: &impl Fn(&RunResult) -> &[EventOutcome],
) -> Strata<'a> {
    let mut by_size: BTreeMap<usize, Vec<&RunResult>> = BTreeMap::new();
    for r in results {
        by_size.entry(r.robots).or_default().push(r);
    }
    by_size
        .into_iter()
        .flat_map(|(n, runs)| {
            by_environment(&runs)
                .into_values()
                .map(|rs| (n, rs.into_iter().map(select).collect()))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// The events of each size, from strata (or a resample of them).
fn by_size<'a>(strata: impl IntoIterator<Item = (usize, &'a [EventOutcome])>) -> BySize<'a> {
    let mut by = BySize::new();
    for (n, run) in strata {
        by.entry(n).or_default().push(run);
    }
    by
}

/// The claims that apply to the swarm sizes of `results` (4, 8, 12), on the outcomes
/// `select` picks from each run.
pub fn check_by(
    results: &[RunResult],
    select: impl Fn(&RunResult) -> &[EventOutcome],
) -> Vec<Claim> {
    let strata = strata(results, &select);
    let by = by_size(
        strata
            .iter()
            .flat_map(|(n, runs)| runs.iter().map(|r| (*n, *r))),
    );
    let specs: Vec<&ClaimSpec> = SPECS.iter().filter(|s| s.quantity.applies(&by)).collect();
    let intervals = bootstrap(&strata, &specs);
    specs
        .iter()
        .zip(intervals)
        .map(|(spec, ci)| judge(spec, spec.quantity.measure(&by), ci))
        .collect()
}

/// Under the runs' own reading of when an event ends.
pub fn check(results: &[RunResult]) -> Vec<Claim> {
    check_by(results, |r| &r.outcomes)
}

fn judge(spec: &ClaimSpec, value: Option<f64>, ci: Option<(f64, f64)>) -> Claim {
    let (met, distance, measured) = match value {
        Some(v) => (
            spec.band.contains(v),
            spec.band.distance(v),
            fmt_value(spec.quantity, v),
        ),
        None => (false, unmeasured_distance(), "never reached".into()),
    };
    let interval = match ci.map(|(lo, hi)| spec.band.overlap(lo, hi)) {
        Some((_, true)) => Interval::Holds,
        Some((true, false)) => Interval::Consistent,
        Some((false, _)) => Interval::Rejected,
        None => Interval::Unknown,
    };
    Claim {
        id: spec.id.into(),
        claim: spec.check.into(),
        band: spec.band.describe(spec.quantity),
        measured,
        value,
        ci,
        interval,
        met,
        distance,
    }
}

/// Each claim's 95 % percentile interval, resampling runs within each (size, environment). A
/// fixed seed: reports are reproducible. None where a stratum has fewer than
/// [`MIN_RUNS_FOR_INTERVAL`] runs (every resample would be the same few runs).
fn bootstrap(strata: &Strata, specs: &[&ClaimSpec]) -> Vec<Option<(f64, f64)>> {
    if strata
        .iter()
        .any(|(_, runs)| runs.len() < MIN_RUNS_FOR_INTERVAL)
    {
        return vec![None; specs.len()];
    }
    let mut rng = ChaCha8Rng::seed_from_u64(0xC1A1);
    let runs: Vec<Vec<(usize, &[EventOutcome])>> = strata
        .iter()
        .map(|(n, runs)| runs.iter().map(|r| (*n, *r)).collect())
        .collect();
    let mut draws: Vec<Vec<f64>> = vec![Vec::with_capacity(BOOTSTRAP_RESAMPLES); specs.len()];
    for _ in 0..BOOTSTRAP_RESAMPLES {
        let sample = by_size(resample(&runs, &mut rng).into_iter().copied());
        for (d, spec) in draws.iter_mut().zip(specs) {
            if let Some(v) = spec.quantity.measure(&sample) {
                d.push(v);
            }
        }
    }
    draws
        .into_iter()
        // Mostly unmeasurable: no interval worth the name.
        .map(|d| (d.len() >= BOOTSTRAP_RESAMPLES / 2).then(|| percentile_interval(d)))
        .collect()
}

/// Root mean square of the claims' distances: 0 is the paper exactly.
pub fn score(claims: &[Claim]) -> f64 {
    if claims.is_empty() {
        return f64::NAN;
    }
    (claims.iter().map(|c| c.distance * c.distance).sum::<f64>() / claims.len() as f64).sqrt()
}

/// The claims as a markdown table: claim, band, measured with its interval, met, interval.
pub fn markdown_table(claims: &[Claim]) -> String {
    let mut s = String::from(
        "| claim | paper's band | measured [95 %] | met | interval |\n|---|---|---:|---|---|\n",
    );
    for c in claims {
        let met = if c.met { "yes" } else { "no" };
        let spec = SPECS.iter().find(|s| s.id == c.id);
        let ci = match (c.ci, spec) {
            (Some((lo, hi)), Some(spec)) => {
                format!(
                    " [{} - {}]",
                    fmt_value(spec.quantity, lo),
                    fmt_value(spec.quantity, hi)
                )
            }
            _ => String::new(),
        };
        s += &format!(
            "| {} | {} | {}{ci} | {met} | {} |\n",
            c.claim,
            c.band,
            c.measured,
            c.interval.name()
        );
    }
    s
}

pub fn met(claims: &[Claim]) -> usize {
    claims.iter().filter(|c| c.met).count()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::claim_specs::FIGURE;

    #[test]
    fn intervals_hold_overlap_or_miss() {
        let b = Band::Around {
            target: 0.65,
            tolerance: FIGURE,
        };
        let verdict = |lo, hi| {
            let spec = ClaimSpec {
                band: b,
                ..SPECS[9]
            };
            judge(&spec, Some(0.5 * (lo + hi)), Some((lo, hi))).interval
        };
        assert_eq!(verdict(0.62, 0.68), Interval::Holds);
        assert_eq!(verdict(0.55, 0.65), Interval::Consistent);
        assert_eq!(verdict(0.40, 0.55), Interval::Rejected);
    }
}
