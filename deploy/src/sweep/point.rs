//! What a sweep keeps of one grid point's experiment.

use crate::report::aggregate::{summarize, summarize_other_reading, SizeSummary};
use crate::report::claims::{self, Claim};
use crate::report::mixing;
use swarm_sim::experiment::RunResult;

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct PointResult {
    /// `(flag, value)` of each axis.
    pub point: Vec<(String, String)>,
    pub runs: usize,
    /// By swarm size, under the point's reading of when an event ends, and under the other.
    pub summaries: Vec<SizeSummary>,
    pub other: Vec<SizeSummary>,
    pub claims: Vec<Claim>,
    pub other_claims: Vec<Claim>,
    pub location_changes_per_robot_hour: f64,
    /// The least-occupied location's fraction of the run with a robot in it, averaged over
    /// (environment, swarm size).
    pub least_occupied: f64,
}

impl PointResult {
    pub fn new(point: Vec<(String, String)>, results: &[RunResult]) -> PointResult {
        let summaries = summarize(results);
        let other = summarize_other_reading(results);
        let claims = claims::check(results);
        let other_claims = claims::check_by(results, |r| &r.other_reading);
        let mix = mixing::mixing(results);
        let least_occupied = if mix.is_empty() {
            0.0
        } else {
            mix.iter()
                .map(|m| {
                    m.occupancy
                        .iter()
                        .map(|(_, f)| *f)
                        .fold(f64::INFINITY, f64::min)
                })
                .sum::<f64>()
                / mix.len() as f64
        };
        PointResult {
            point,
            runs: results.len(),
            summaries,
            other,
            claims,
            other_claims,
            location_changes_per_robot_hour: mixing::overall_changes_per_robot_hour(results)
                .unwrap_or(0.0),
            least_occupied,
        }
    }

    pub fn score(&self) -> f64 {
        claims::score(&self.claims)
    }

    pub fn size(&self, robots: usize) -> Option<&SizeSummary> {
        self.summaries.iter().find(|s| s.robots == robots)
    }

    /// The value of an axis at this point.
    pub fn value(&self, flag: &str) -> Option<&str> {
        self.point
            .iter()
            .find(|(f, _)| f == flag)
            .map(|(_, v)| v.as_str())
    }
}

/// The point closest to the paper (lowest score; the first in grid order on ties).
pub fn best(points: &[PointResult]) -> Option<&PointResult> {
    points
        .iter()
        .filter(|p| p.score().is_finite())
        .min_by(|a, b| a.score().total_cmp(&b.score()))
}
