//! The paper's claims as data: for each, its words (Sec. II), the quantity measured and the band
//! that agrees with it, written once, before any sweep; and how a value sits against a band.
//! What a run measures of each quantity and how claims are judged: [`super::claims`].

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

pub(crate) const FIGURE: f64 = 0.05;
const APPROX: f64 = 0.10;
const ROUNDED_DOWN: f64 = 0.10;

/// The paper's sizes: a sentence about "swarms of all sizes" is judged on the worst of them.
pub(crate) const ALL_SIZES: &[usize] = &[4, 8, 12];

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
pub(crate) fn unmeasured_distance() -> f64 {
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
    pub(crate) fn overlap(self, lo: f64, hi: f64) -> (bool, bool) {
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

pub(crate) fn fmt_value(q: Quantity, v: f64) -> String {
    match q {
        Quantity::SizesOrdered | Quantity::TypicalDelay(_) => format!("{v:.1} s"),
        _ => format!("{:.1} %", 100.0 * v),
    }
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
    fn every_claim_is_written_once() {
        for (i, a) in SPECS.iter().enumerate() {
            assert!(SPECS[..i].iter().all(|b| b.id != a.id), "{} twice", a.id);
            assert!(!a.paper.is_empty() && !a.check.is_empty());
        }
    }
}
