//! The perception seam: what a robot's camera frame yields as identities.
//!
//! A simulator calls a [`Perception`] with a frame's ground truth (location and people present):
//! the in-process experiment directly, the world-service to fill `CameraFrame::identities`. The
//! parametric model stands in until the real face pipeline's recorded outcomes are plugged in
//! behind the same trait (the face-service issue).

use crate::camera::FrameTruth;
use protocol::PersonId;
use rand::Rng;

pub trait Perception: Send {
    /// Identities the pipeline reports for this frame.
    fn identify(&mut self, frame: &FrameTruth, rng: &mut dyn rand::RngCore) -> Vec<PersonId>;
    /// One line for reports: which perception was used and with what parameters.
    fn describe(&self) -> String;
}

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

/// The perceptions an in-process simulation can run: cloneable, one per run.
#[derive(Debug, Clone)]
pub enum PerceptionModel {
    Parametric(ParametricPerception),
    Recorded(crate::pool_perception::RecordedPerception),
    /// Real JPEGs identified by face-service processes: only a distributed run has those, so an
    /// in-process simulation refuses it ([`PerceptionModel::in_process`]). Holds its description.
    FaceService(String),
}

impl PerceptionModel {
    /// Whether an in-process simulation can run this perception.
    pub fn in_process(&self) -> bool {
        !matches!(self, PerceptionModel::FaceService(_))
    }
}

impl Perception for PerceptionModel {
    fn identify(&mut self, frame: &FrameTruth, rng: &mut dyn rand::RngCore) -> Vec<PersonId> {
        match self {
            PerceptionModel::Parametric(p) => p.identify(frame, rng),
            PerceptionModel::Recorded(p) => p.identify(frame, rng),
            PerceptionModel::FaceService(_) => Vec::new(),
        }
    }

    fn describe(&self) -> String {
        match self {
            PerceptionModel::Parametric(p) => p.describe(),
            PerceptionModel::Recorded(p) => p.describe(),
            PerceptionModel::FaceService(d) => d.clone(),
        }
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
