//! The simulated world's command-line parameters (people, camera, parametric perception),
//! shared by the `world-service` binary and every `swarm` command that simulates.

use crate::config::WorldConfig;
use crate::perception::ParametricPerception;
use clap::Args;

#[derive(Debug, Clone, Args)]
pub struct SimArgs {
    /// Camera period per robot, simulated s.
    #[arg(long = "camera-period", default_value_t = 1.0)]
    pub camera_period: f64,
    /// Parametric perception: probability that a present person is identified in a frame.
    #[arg(long = "p-detect", default_value_t = 0.5)]
    pub p_detect: f64,
    /// Parametric perception: probability that an identified face gets a wrong identity.
    #[arg(long = "p-wrong", default_value_t = 0.02)]
    pub p_wrong: f64,
    /// People: probability of leaving a room at each 20 s step.
    #[arg(long = "p-leave-room", default_value_t = 0.1)]
    pub p_leave_room: f64,
    /// People: probability of leaving the corridor at each 20 s step.
    #[arg(long = "p-leave-corridor", default_value_t = 0.8)]
    pub p_leave_corridor: f64,
}

impl SimArgs {
    pub fn validate(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            self.camera_period.is_finite() && self.camera_period > 0.0,
            "--camera-period must be a positive number, got {}",
            self.camera_period
        );
        for (n, p) in [
            ("p-detect", self.p_detect),
            ("p-wrong", self.p_wrong),
            ("p-leave-room", self.p_leave_room),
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
        w.people.p_leave_room = self.p_leave_room;
        w.people.p_leave_corridor = self.p_leave_corridor;
        w
    }

    pub fn perception(&self, world: &WorldConfig) -> ParametricPerception {
        ParametricPerception {
            p_detect: self.p_detect,
            p_wrong: self.p_wrong,
            roster: world.people.names.clone(),
        }
    }

    pub fn camera_period_ms(&self) -> u64 {
        (self.camera_period * 1000.0).round() as u64
    }

    /// The same parameters as `world-service` flags.
    pub fn flags(&self) -> Vec<String> {
        [
            ("--camera-period", self.camera_period),
            ("--p-detect", self.p_detect),
            ("--p-wrong", self.p_wrong),
            ("--p-leave-room", self.p_leave_room),
            ("--p-leave-corridor", self.p_leave_corridor),
        ]
        .iter()
        .flat_map(|(k, v)| [k.to_string(), v.to_string()])
        .collect()
    }
}
