//! `swarm chaos --random`: a fault schedule drawn from a seed, as FoundationDB's simulation
//! draws its faults. Pure: the same seed, minutes and swarm size give the same schedule, so a
//! failing seed reproduces (the timing of the processes around it is the machine's).
//!
//! The schedule is a run of epochs. In each, one to three faults of different kinds and victims
//! start within its first seconds and overlap, each lasting its own drawn time; the epoch ends
//! when the last has healed, the history checker then runs, and a quiet gap follows.

use crate::Scenario;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// One fault of the schedule.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Planned {
    pub epoch: usize,
    /// Seconds after its epoch began.
    pub at_s: f64,
    pub fault: Scenario,
    /// The robot it hits, for faults of one robot.
    pub victim: Option<u32>,
    pub duration_s: f64,
    /// clock-skew: the offset, ms; power-loss: the disk operation the power goes at.
    pub param: Option<i64>,
}

impl Planned {
    pub fn end_s(&self) -> f64 {
        self.at_s + self.duration_s
    }
}

/// The epochs' wall seconds of faults (not counting the checker's wait) add up to `minutes`;
/// the faults are drawn from `kinds` (the same seed and kinds give the same schedule).
pub fn draw(seed: u64, minutes: f64, robots: usize, kinds_from: &[Scenario]) -> Vec<Planned> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x00C4_A05C_4ED0);
    let mut plan = Vec::new();
    let mut total = 0.0;
    let mut epoch = 0;
    while total < minutes * 60.0 {
        let n = rng.gen_range(1..=3usize);
        let mut kinds: Vec<Scenario> = Vec::new();
        let mut victims: Vec<u32> = Vec::new();
        let mut span: f64 = 0.0;
        while kinds.len() < n {
            let kind = kinds_from[rng.gen_range(0..kinds_from.len())];
            if kinds.contains(&kind) {
                continue;
            }
            let victim = if kind.of_one_robot() {
                let free: Vec<u32> = (0..robots as u32)
                    .filter(|v| !victims.contains(v))
                    .collect();
                if free.is_empty() {
                    break;
                }
                let v = free[rng.gen_range(0..free.len())];
                victims.push(v);
                Some(v)
            } else {
                None
            };
            let param = match kind {
                Scenario::ClockSkew => {
                    let ms = [500, 5000][rng.gen_range(0..2)];
                    Some(if rng.gen_bool(0.5) { ms } else { -ms })
                }
                // Within the first ten saves (a save is 4 operations).
                Scenario::PowerLoss => Some(rng.gen_range(4..40)),
                _ => None,
            };
            let at_s = (rng.gen_range(0.0..3.0f64) * 10.0).round() / 10.0;
            let duration_s = (rng.gen_range(2.0..15.0f64) * 10.0).round() / 10.0;
            span = span.max(at_s + duration_s);
            kinds.push(kind);
            plan.push(Planned {
                epoch,
                at_s,
                fault: kind,
                victim,
                duration_s,
                param,
            });
        }
        total += span + 2.0;
        epoch += 1;
    }
    plan
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seed_gives_one_schedule_of_overlapping_faults_on_distinct_victims() {
        let a = draw(7, 2.0, 4, &Scenario::RANDOM);
        assert_eq!(a, draw(7, 2.0, 4, &Scenario::RANDOM), "reproducible");
        assert_ne!(a, draw(8, 2.0, 4, &Scenario::RANDOM), "the seed matters");
        let epochs = a.last().unwrap().epoch + 1;
        assert!(epochs >= 8, "{epochs} epochs in 2 minutes");
        assert!(
            (0..epochs).any(|e| a.iter().filter(|p| p.epoch == e).count() > 1),
            "some faults overlap"
        );
        for e in 0..epochs {
            let victims: Vec<_> = a
                .iter()
                .filter(|p| p.epoch == e)
                .filter_map(|p| p.victim)
                .collect();
            let mut unique = victims.clone();
            unique.dedup();
            unique.sort();
            unique.dedup();
            assert_eq!(unique.len(), victims.len(), "epoch {e}: {victims:?}");
        }
        let kinds: std::collections::HashSet<_> = draw(1, 10.0, 4, &Scenario::RANDOM)
            .into_iter()
            .map(|p| p.fault)
            .collect();
        assert_eq!(
            kinds.len(),
            Scenario::RANDOM.len(),
            "ten minutes draw every kind"
        );
        // With the root and face faults (`--kinds all`): the same kind of draw, those included
        // (CI's seed, 1, has a blackhole, a disk-full and a face outage in its first minute).
        let all: Vec<Scenario> = Scenario::RANDOM
            .into_iter()
            .chain(Scenario::RANDOM_ROOT)
            .chain(Scenario::RANDOM_FACES)
            .collect();
        let root = draw(1, 1.0, 4, &all);
        for kind in [
            Scenario::Blackhole,
            Scenario::DiskFull,
            Scenario::FaceOutage,
        ] {
            assert!(root.iter().any(|p| p.fault == kind), "{kind}: {root:?}");
        }
        assert!(root
            .iter()
            .filter(|p| p.fault.needs_root())
            .all(|p| p.victim.is_some()));
    }
}
