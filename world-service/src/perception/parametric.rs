//! The parametric perception: identification as a coin flip per present person.

use super::model::Perception;
use crate::camera::FrameTruth;
use protocol::PersonId;
use rand::Rng;

/// Each present person is recognised with probability `p_detect` per frame; a recognised face is
/// given a wrong identity (another enrolled person) with probability `p_wrong`.
#[derive(Debug, Clone, PartialEq)]
pub struct ParametricPerception {
    pub p_detect: f64,
    pub p_wrong: f64,
    /// Everyone the gallery knows (wrong identities are drawn from here).
    pub roster: Vec<PersonId>,
}

impl Perception for ParametricPerception {
    fn identify(&mut self, frame: &FrameTruth, rng: &mut dyn rand::RngCore) -> Vec<PersonId> {
        let mut out = Vec::new();
        for person in &frame.present {
            if !rng.gen_bool(self.p_detect.clamp(0.0, 1.0)) {
                continue;
            }
            let others: Vec<&PersonId> = self.roster.iter().filter(|p| *p != person).collect();
            let id = if !others.is_empty() && rng.gen_bool(self.p_wrong.clamp(0.0, 1.0)) {
                others[rng.gen_range(0..others.len())].clone()
            } else {
                person.clone()
            };
            if !out.contains(&id) {
                out.push(id);
            }
        }
        out
    }

    fn describe(&self) -> String {
        format!(
            "parametric (p_detect = {} per present person per frame, p_wrong = {})",
            self.p_detect, self.p_wrong
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::{LocationId, RobotId, SimTime};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn detection_and_confusion_rates_follow_the_parameters() {
        let roster: Vec<PersonId> = ["a", "b", "c", "d"].iter().map(|s| (*s).into()).collect();
        let mut p = ParametricPerception {
            p_detect: 0.4,
            p_wrong: 0.1,
            roster: roster.clone(),
        };
        let frame = FrameTruth {
            robot: RobotId(0),
            frame_id: 1,
            taken_at: SimTime(0),
            location: Some(LocationId(1)),
            present: vec!["a".into()],
        };
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut right, mut wrong) = (0, 0);
        let n = 20_000;
        for _ in 0..n {
            for id in p.identify(&frame, &mut rng) {
                if id == roster[0] {
                    right += 1
                } else {
                    wrong += 1
                }
            }
        }
        let detected = (right + wrong) as f64 / n as f64;
        let wrong_frac = wrong as f64 / (right + wrong) as f64;
        assert!((detected - 0.4).abs() < 0.02, "{detected}");
        assert!((wrong_frac - 0.1).abs() < 0.015, "{wrong_frac}");
        let empty = FrameTruth {
            present: vec![],
            ..frame
        };
        assert!(p.identify(&empty, &mut rng).is_empty());
    }
}
