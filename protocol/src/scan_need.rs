//! What a controller will read of its next lidar scan, so that a simulator may cast only that.
//!
//! Not a wire message: a real lidar sends whole scans. In-process, the world asks each brain
//! before sensing; beams it does not cast read NaN (not measured), and beams that hit nothing
//! within a shortened range read infinity (nothing within what was cast).

use std::ops::Range;

#[derive(Debug, Clone, PartialEq)]
pub enum ScanNeed {
    /// The scan is not read this step.
    Nothing,
    /// Only these beams, and only hits nearer than `within` (m) exactly.
    Part {
        /// At most two runs of beam indices, ascending (two where the arc wraps past the last).
        runs: [Range<usize>; 2],
        within: f64,
    },
    /// Every beam to the lidar's range.
    All,
}

impl ScanNeed {
    /// The beams `beams` (ascending) within `within`: [`ScanNeed::All`] if they do not form at
    /// most two runs of consecutive indices.
    pub fn part(beams: impl IntoIterator<Item = usize>, within: f64) -> ScanNeed {
        let mut runs: Vec<Range<usize>> = Vec::new();
        for i in beams {
            match runs.last_mut() {
                Some(r) if r.end == i => r.end = i + 1,
                Some(r) if r.end > i => return ScanNeed::All,
                _ => runs.push(i..i + 1),
            }
        }
        match runs.len() {
            0 => ScanNeed::Nothing,
            1 => ScanNeed::Part {
                runs: [runs[0].clone(), 0..0],
                within,
            },
            2 => ScanNeed::Part {
                runs: [runs[0].clone(), runs[1].clone()],
                within,
            },
            _ => ScanNeed::All,
        }
    }

    /// Whether beam `i` is cast.
    pub fn covers(&self, i: usize) -> bool {
        match self {
            ScanNeed::Nothing => false,
            ScanNeed::Part { runs, .. } => runs.iter().any(|r| r.contains(&i)),
            ScanNeed::All => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beams_become_at_most_two_runs() {
        assert_eq!(
            ScanNeed::part([3, 4, 5], 0.4),
            ScanNeed::Part {
                runs: [3..6, 0..0],
                within: 0.4
            }
        );
        assert_eq!(
            ScanNeed::part([0, 1, 34, 35], 0.4),
            ScanNeed::Part {
                runs: [0..2, 34..36],
                within: 0.4
            }
        );
        assert_eq!(ScanNeed::part([0, 2, 4], 0.4), ScanNeed::All);
        assert_eq!(ScanNeed::part([4, 3], 0.4), ScanNeed::All);
        assert_eq!(ScanNeed::part([], 0.4), ScanNeed::Nothing);
        let need = ScanNeed::part([0, 1, 34, 35], 0.4);
        assert!(need.covers(35) && need.covers(0) && !need.covers(2));
    }
}
