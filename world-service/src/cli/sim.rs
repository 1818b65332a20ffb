//! The simulated world's model flags (people, camera, perception), shared by the
//! `world-service` binary and every `swarm` command that simulates in process.

use crate::config::{PeopleConfig, PeopleRate, WorldConfig};
use crate::perception::{ImagePool, ParametricPerception, PerceptionModel, RecordedPerception};
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

/// How a robot's camera frame becomes identities.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
pub enum PerceptionKind {
    /// Each present person identified with --p-detect, mistaken with --p-wrong.
    Parametric,
    /// A pool frame drawn for (location, people in view), with the identities the real face
    /// pipeline reported for it (embedded for the default pool; `face-service record` for yours).
    Recorded,
    /// The pool frame's JPEG itself, sent to the robot, identified by the face service.
    Images,
}

impl PerceptionKind {
    pub fn name(self) -> &'static str {
        match self {
            PerceptionKind::Parametric => "parametric",
            PerceptionKind::Recorded => "recorded",
            PerceptionKind::Images => "images",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Args, Serialize)]
pub struct SimArgs {
    /// Perception model (see --help of each value).
    #[arg(long, value_enum, default_value_t = PerceptionKind::Recorded, env = "SWARM_PERCEPTION")]
    pub perception: PerceptionKind,
    /// Image pool folder (manifest.csv: location,people,file); default: the generated pool in
    /// the model cache.
    #[arg(long, env = "SWARM_POOL")]
    pub pool: Option<PathBuf>,
    /// Pool perceptions: probability that a person present in the robot's location is in view.
    #[arg(long = "p-visible", default_value_t = 0.6)]
    pub p_visible: f64,
    /// Camera period per robot, simulated s.
    #[arg(long = "camera-period", default_value_t = 1.0)]
    pub camera_period: f64,
    /// Parametric perception: probability that a present person is identified in a frame.
    #[arg(long = "p-detect", default_value_t = 0.5)]
    pub p_detect: f64,
    /// Parametric perception: probability that an identified face gets a wrong identity.
    #[arg(long = "p-wrong", default_value_t = 0.02)]
    pub p_wrong: f64,
    /// People: how to read the paper's "average time for a person to move (200 s)": as the mean
    /// stay in a room, or as the mean time between any two moves (rooms and corridor alike).
    #[arg(long = "people-rate", value_enum, default_value_t = PeopleRate::RoomStay)]
    pub people_rate: PeopleRate,
    /// People: probability of leaving a room at each 20 s step (default: what --people-rate
    /// gives: 0.1 for room-stay, 0.053 for any-move).
    #[arg(long = "p-leave-room")]
    pub p_leave_room: Option<f64>,
    /// People: probability of leaving the corridor at each 20 s step.
    #[arg(long = "p-leave-corridor", default_value_t = 0.8)]
    pub p_leave_corridor: f64,
}

impl SimArgs {
    /// The probability of leaving a room per step: the flag's, else the people model's reading.
    pub fn p_leave_room(&self) -> f64 {
        self.p_leave_room.unwrap_or_else(|| {
            let d = PeopleConfig::default();
            self.people_rate
                .p_leave_room(d.step_ms, self.p_leave_corridor)
        })
    }

    pub fn validate(&self) -> anyhow::Result<()> {
        if self.p_leave_room.is_none() && self.people_rate == PeopleRate::AnyMove {
            let step_s = PeopleConfig::default().step_ms as f64 / 1000.0;
            let corridor_s = step_s / self.p_leave_corridor;
            anyhow::ensure!(
                2.0 * crate::config::PAPER_MEAN_MOVE_S - corridor_s >= step_s,
                "--people-rate any-move: a mean corridor stay of {corridor_s:.0} s \
                 (--p-leave-corridor {}) leaves no room stay for a mean of {} s between moves",
                self.p_leave_corridor,
                crate::config::PAPER_MEAN_MOVE_S
            );
        }
        anyhow::ensure!(
            self.camera_period.is_finite() && self.camera_period > 0.0,
            "--camera-period must be a positive number, got {}",
            self.camera_period
        );
        for (n, p) in [
            ("p-detect", self.p_detect),
            ("p-wrong", self.p_wrong),
            ("p-visible", self.p_visible),
            ("p-leave-room", self.p_leave_room()),
            ("p-leave-corridor", self.p_leave_corridor),
        ] {
            anyhow::ensure!(
                (0.0..=1.0).contains(&p),
                "--{n} must be within [0, 1], got {p}"
            );
        }
        Ok(())
    }

    pub fn world(&self) -> WorldConfig {
        let mut w = WorldConfig::default();
        w.people.p_leave_room = self.p_leave_room();
        w.people.p_leave_corridor = self.p_leave_corridor;
        w
    }

    pub fn parametric(&self, world: &WorldConfig) -> ParametricPerception {
        ParametricPerception {
            p_detect: self.p_detect,
            p_wrong: self.p_wrong,
            roster: world.people.names.clone(),
        }
    }

    pub fn pool_dir(&self) -> PathBuf {
        self.pool
            .clone()
            .unwrap_or_else(swarm_files::default_pool_dir)
    }

    /// The perception these flags choose. Only `images`, or a pool of the user's, reads files.
    pub fn perception(&self, world: &WorldConfig) -> anyhow::Result<PerceptionModel> {
        Ok(match self.perception {
            PerceptionKind::Parametric => PerceptionModel::Parametric(self.parametric(world)),
            PerceptionKind::Recorded => PerceptionModel::Recorded(match &self.pool {
                Some(dir) => RecordedPerception::load(dir, self.p_visible)?,
                None => RecordedPerception::embedded(self.p_visible)?,
            }),
            PerceptionKind::Images => PerceptionModel::Images(self.image_pool()?),
        })
    }

    /// Whether these flags need the provisioned models and JPEGs (`swarm models fetch`): real
    /// images from the default pool do; the embedded outcomes and the parametric model do not.
    pub fn needs_default_pool(&self) -> bool {
        self.perception == PerceptionKind::Images && self.pool.is_none()
    }

    pub fn image_pool(&self) -> anyhow::Result<ImagePool> {
        ImagePool::load(&self.pool_dir(), self.p_visible)
    }

    pub fn camera_period_ms(&self) -> u64 {
        (self.camera_period * 1000.0).round() as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Flags {
        #[command(flatten)]
        sim: SimArgs,
    }

    fn parse(args: &[&str]) -> SimArgs {
        Flags::try_parse_from(std::iter::once("world-service").chain(args.iter().copied()))
            .unwrap()
            .sim
    }

    /// What a supervisor hands the world process gives the same model.
    #[test]
    fn flags_round_trip_and_the_people_reading_sets_the_room_stay() {
        let any = parse(&["--people-rate", "any-move", "--p-visible", "0.15"]);
        let again: Vec<String> = swarm_args::to_args(&any).unwrap();
        let again = parse(&again.iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(again, any);
        assert_eq!(again.world(), any.world());
        assert_eq!(again.p_visible, 0.15);
        let stay = |a: &SimArgs| a.world().people.step_ms as f64 / 1000.0 / a.p_leave_room();
        assert!((stay(&any) - 375.0).abs() < 1e-9, "{}", stay(&any));
        assert!((stay(&parse(&[])) - 200.0).abs() < 1e-9);
        let explicit = parse(&["--people-rate", "any-move", "--p-leave-room", "0.2"]);
        assert_eq!(explicit.p_leave_room(), 0.2, "the explicit flag wins");
    }
}
