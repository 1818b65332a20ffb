//! The paper's stated results as checkable claims, and how far an experiment is from each.
//!
//! Every claim is one row of [`SPECS`]: the paper's words (Sec. II), the quantity measured, and
//! the band that counts as agreeing, written once, before any sweep. A claim is *met* when its
//! point estimate lies in the band, and is judged on its 95 % bootstrap interval too (runs
//! resampled within each swarm size): `holds` (the interval inside the band), `consistent` (they
//! overlap) or `rejected` (apart). A claim's distance is 0 at the band's centre and 1 at its
//! edge; the score of an experiment is the root mean square of its claims' distances.
//!
//! Bands: a figure the paper states ("90 %", "65 %") +-5 points; "approximately 70 %" +-10; a
//! bound on the smallest swarm that the paper rounds down ("more than 65 %" for all sizes, "more
//! than 50 %" where the curve ends near 50 %) gets an upper band of 10 points; "typically 250 s"
//! a factor of 1.5 either way; "larger swarms achieving shorter detection delays" needs the mean
//! detection delays strictly ordered 4 > 8 > 12 (means: medians sit below the camera period).

use super::aggregate::{
    by_environment, median, percentile_interval, resample, BOOTSTRAP_RESAMPLES,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use swarm_sim::experiment::RunResult;
use swarm_sim::metrics::EventOutcome;

/// Fewer runs than this in some (size, environment) and no claim gets an interval.
pub const MIN_RUNS_FOR_INTERVAL: usize = 2;
/// A detection "within 50 s" (the paper's "most events were detected within 50 s").
pub const WITHIN_S: f64 = 50.0;

/// What a claim measures, on the events of each swarm size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Quantity {
    /// Fraction of all events detected, the lowest over these sizes.
    Detected(&'static [usize]),
    /// Fraction of all events detected within [`WITHIN_S`], the lowest over these sizes.
    DetectedWithin50s(&'static [usize]),
    /// Fraction of all events that reached `LEVELS[level]` of the swarm.
    Reached(usize, usize),
    /// The smaller of (mean detection delay of 4 robots - of 8) and (8 - 12), s: positive when
    /// larger swarms detect sooner.
    SizesOrdered,
    /// Median delay to `LEVELS[level]` over the events of every size that got there, s.
    TypicalDelay(usize),
}

/// The values that agree with the paper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Band {
    /// `target +- tolerance`, both ends included.
    Around { target: f64, tolerance: f64 },
    /// Strictly above `bound`, at most `upper` (a bound the paper rounds down).
    Above { bound: f64, upper: f64 },
    /// Strictly above `bound`, any height ("most", "shorter"); `scale` is how far below it
    /// counts as one more unit of distance.
    Over { bound: f64, scale: f64 },
    /// Within `target / factor ..= target * factor`.
    Factor { target: f64, factor: f64 },
}

/// One of the paper's claims.
#[derive(Debug, Clone, Copy)]
pub struct ClaimSpec {
    /// A stable key (scripts read it).
    pub id: &'static str,
    /// The paper's words.
    pub paper: &'static str,
    /// What we check, shortened.
    pub check: &'static str,
    pub quantity: Quantity,
    pub band: Band,
}

const FIGURE: f64 = 0.05;
const APPROX: f64 = 0.10;
const ROUNDED_DOWN: f64 = 0.10;

/// The paper's sizes: a sentence about "swarms of all sizes" is judged on the worst of them.
const ALL_SIZES: &[usize] = &[4, 8, 12];

/// The paper's claims, each with its band: the one place they are written. One claim per number
/// the paper states: a sentence about every size is one claim on the worst size, not one per size
/// (which would count it three times).
pub const SPECS: [ClaimSpec; 10] = [
    ClaimSpec {
        id: "detect_all",
        paper: "swarms of all sizes can detect a person's change of location more than 65% of the time",
        check: "every size detects more than 65 % of events (the worst size; rounded down: 65-75 %)",
        quantity: Quantity::Detected(ALL_SIZES),
        band: Band::Above { bound: 0.65, upper: 0.65 + ROUNDED_DOWN },
    },
    ClaimSpec {
        id: "detect_12",
        paper: "with the 12-robot swarm achieving a 90% detection rate",
        check: "12 robots detect 90 % of events (+-5)",
        quantity: Quantity::Detected(&[12]),
        band: Band::Around { target: 0.90, tolerance: FIGURE },
    },
    ClaimSpec {
        id: "within50",
        paper: "Most events were detected within 50 s after their occurrence",
        check: "most events (of all) detected within 50 s (the worst size)",
        quantity: Quantity::DetectedWithin50s(ALL_SIZES),
        band: Band::Over { bound: 0.5, scale: FIGURE },
    },
    ClaimSpec {
        id: "sizes_ordered",
        paper: "with larger swarms achieving shorter detection delays",
        check: "larger swarms detect sooner (mean delay, 4 > 8 > 12 robots)",
        quantity: Quantity::SizesOrdered,
        band: Band::Over { bound: 0.0, scale: 10.0 },
    },
    ClaimSpec {
        id: "reach25_8",
        paper: "The first step of propagation (25% of the swarm) is reached approximately 70% of the time for both 8- and 12-robot swarms",
        check: "8 robots: 25 % of the swarm reached ~70 % of the time (+-10)",
        quantity: Quantity::Reached(8, 0),
        band: Band::Around { target: 0.70, tolerance: APPROX },
    },
    ClaimSpec {
        id: "reach25_12",
        paper: "The first step of propagation (25% of the swarm) is reached approximately 70% of the time for both 8- and 12-robot swarms",
        check: "12 robots: 25 % of the swarm reached ~70 % of the time (+-10)",
        quantity: Quantity::Reached(12, 0),
        band: Band::Around { target: 0.70, tolerance: APPROX },
    },
    ClaimSpec {
        id: "reach50_12",
        paper: "the 12-robot swarm can still propagate information to 50% of its members 65% of the time",
        check: "12 robots: 50 % of the swarm reached 65 % of the time (+-5)",
        quantity: Quantity::Reached(12, 1),
        band: Band::Around { target: 0.65, tolerance: FIGURE },
    },
    ClaimSpec {
        id: "reach75_12",
        paper: "and to 75% of its members more than 50% of the time",
        check: "12 robots: 75 % of the swarm reached more than 50 % of the time (rounded down: 50-60 %)",
        quantity: Quantity::Reached(12, 2),
        band: Band::Above { bound: 0.50, upper: 0.50 + ROUNDED_DOWN },
    },
    ClaimSpec {
        id: "typical50",
        paper: "Typically, it takes 250 s for an event to propagate to 50% and 75% of the swarm",
        check: "typically 250 s to 50 % of the swarm (median, all sizes, x/1.5)",
        quantity: Quantity::TypicalDelay(1),
        band: Band::Factor { target: 250.0, factor: 1.5 },
    },
    ClaimSpec {
        id: "typical75",
        paper: "Typically, it takes 250 s for an event to propagate to 50% and 75% of the swarm",
        check: "typically 250 s to 75 % of the swarm (median, all sizes, x/1.5)",
        quantity: Quantity::TypicalDelay(2),
        band: Band::Factor { target: 250.0, factor: 1.5 },
    },
];

/// Distance of a quantity that could not be measured (no event got there): as far as a miss
/// by an order of magnitude in time.
fn unmeasured_distance() -> f64 {
    10f64.ln() / 1.5f64.ln()
}

impl Band {
    pub fn contains(self, v: f64) -> bool {
        match self {
            Band::Around { target, tolerance } => (v - target).abs() <= tolerance + 1e-9,
            Band::Above { bound, upper } => v > bound && v <= upper + 1e-9,
            Band::Over { bound, .. } => v > bound,
            Band::Factor { target, factor } => {
                v > 0.0 && (v / target).ln().abs() <= factor.ln() + 1e-9
            }
        }
    }

    /// 0 at the centre, 1 at the edge, growing outside; a one-sided band (`Over`): 0 inside.
    pub fn distance(self, v: f64) -> f64 {
        match self {
            Band::Around { target, tolerance } => (v - target).abs() / tolerance,
            Band::Above { bound, upper } => {
                let half = 0.5 * (upper - bound);
                (v - (bound + half)).abs() / half
            }
            Band::Over { bound, scale } => {
                if v > bound {
                    0.0
                } else {
                    1.0 + (bound - v) / scale
                }
            }
            Band::Factor { target, factor } if v > 0.0 => (v / target).ln().abs() / factor.ln(),
            Band::Factor { .. } => unmeasured_distance(),
        }
    }

    /// Whether some value of `[lo, hi]` is in the band, and whether all are.
    fn overlap(self, lo: f64, hi: f64) -> (bool, bool) {
        let (a, b) = match self {
            Band::Around { target, tolerance } => (target - tolerance, target + tolerance),
            Band::Above { bound, upper } => (bound, upper),
            Band::Over { bound, .. } => (bound, f64::INFINITY),
            Band::Factor { target, factor } => (target / factor, target * factor),
        };
        let open_low = matches!(self, Band::Above { .. } | Band::Over { .. });
        let above_low = |v: f64| if open_low { v > a } else { v >= a - 1e-9 };
        let any = above_low(hi) && lo <= b + 1e-9;
        let all = above_low(lo) && hi <= b + 1e-9;
        (any, all)
    }

    /// The band as text, in the quantity's unit.
    pub fn describe(self, quantity: Quantity) -> String {
        let unit = |v: f64| fmt_value(quantity, v);
        match self {
            Band::Around { target, tolerance } => {
                format!(
                    "{} - {}",
                    unit(target - tolerance),
                    unit(target + tolerance)
                )
            }
            Band::Above { bound, upper } => format!("> {}, <= {}", unit(bound), unit(upper)),
            Band::Over { bound, .. } => format!("> {}", unit(bound)),
            Band::Factor { target, factor } => {
                format!("{} - {}", unit(target / factor), unit(target * factor))
            }
        }
    }
}

fn fmt_value(q: Quantity, v: f64) -> String {
    match q {
        Quantity::SizesOrdered | Quantity::TypicalDelay(_) => format!("{v:.1} s"),
        _ => format!("{:.1} %", 100.0 * v),
    }
}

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

    #[test]
    fn bands_decide_met_and_distance() {
        let about = Band::Around {
            target: 0.70,
            tolerance: APPROX,
        };
        assert!(about.contains(0.74) && about.contains(0.80) && !about.contains(0.81));
        let near = Band::Above {
            bound: 0.50,
            upper: 0.60,
        };
        assert!(!near.contains(0.50), "strictly above");
        assert!(near.contains(0.55) && !near.contains(0.80), "an upper band");
        assert!((near.distance(0.60) - 1.0).abs() < 1e-9);
        assert!(near.distance(0.55) < 1e-9);
        let time = Band::Factor {
            target: 250.0,
            factor: 1.5,
        };
        assert!(time.contains(300.0) && !time.contains(30.0));
        assert!((time.distance(375.0) - 1.0).abs() < 1e-9);
        let ordered = Band::Over {
            bound: 0.0,
            scale: 10.0,
        };
        assert!(ordered.contains(0.1) && !ordered.contains(0.0));
        assert!((ordered.distance(-10.0) - 2.0).abs() < 1e-9);
        let most = Band::Over {
            bound: 0.5,
            scale: FIGURE,
        };
        assert_eq!(
            most.distance(1.0),
            0.0,
            "all within 50 s is as good as most"
        );
        assert!((most.distance(0.45) - 2.0).abs() < 1e-9);
    }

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

    #[test]
    fn every_claim_is_written_once() {
        for (i, a) in SPECS.iter().enumerate() {
            assert!(SPECS[..i].iter().all(|b| b.id != a.id), "{} twice", a.id);
            assert!(!a.paper.is_empty() && !a.check.is_empty());
        }
    }
}
