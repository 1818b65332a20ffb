//! The brain's flags (walk, radio, roster), shared by the `robot-agent` binary and every `swarm`
//! command that simulates in process, so each is defined and checked in one place.

use crate::brain::BrainConfig;
use crate::walk::TurnModel;
use clap::{Args, ValueEnum};
use serde::Serialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
pub enum TurnArg {
    Away,
    Automode,
}

#[derive(Debug, Clone, PartialEq, Args, Serialize)]
pub struct BrainArgs {
    /// Radio range, m: gossip from farther senders is dropped.
    #[arg(long, default_value_t = 2.5)]
    pub range: f64,
    /// Cruise speed, m/s.
    #[arg(long = "speed-cruise", default_value_t = 0.2)]
    pub speed_cruise: f64,
    /// Ballistic motion: turn when an obstacle ahead is closer than this, m.
    #[arg(long = "avoid-distance", default_value_t = 0.35)]
    pub avoid_distance: f64,
    /// Ballistic motion: half-width of the watched front arc, degrees (at most 90).
    #[arg(long = "front-angle", default_value_t = 45.0)]
    pub front_angle: f64,
    /// Ballistic motion's turn: `away` (turn to the obstacle's opposite, +-90 deg) or `automode`
    /// (AutoMoDe's exploration: spin away from it for U[0, rwm] control steps).
    #[arg(long, value_enum, default_value = "away")]
    pub turn: TurnArg,
    /// With --turn automode: the longest spin, control steps (AutoMoDe's rwm, 0-100).
    #[arg(long, default_value_t = 50)]
    pub rwm: u32,
    /// Gossip period, simulated s.
    #[arg(long = "gossip-period", default_value_t = 1.0)]
    pub gossip_period: f64,
    /// The people this run tracks, comma-separated: records of anybody else are refused (default:
    /// any name; `swarm` passes the world's people).
    #[arg(long, value_delimiter = ',')]
    pub people: Vec<String>,
}

impl BrainArgs {
    /// The checked configuration (the other fields keep their defaults).
    pub fn config(&self) -> anyhow::Result<BrainConfig> {
        for (n, v) in [
            ("range", self.range),
            ("speed-cruise", self.speed_cruise),
            ("gossip-period", self.gossip_period),
            ("avoid-distance", self.avoid_distance),
        ] {
            anyhow::ensure!(
                v.is_finite() && v > 0.0,
                "--{n} must be a positive number, got {v}"
            );
        }
        anyhow::ensure!(
            self.front_angle > 0.0 && self.front_angle <= 90.0,
            "--front-angle must be within (0, 90] degrees, got {}",
            self.front_angle
        );
        anyhow::ensure!(
            self.people.iter().all(|p| !p.trim().is_empty()),
            "--people takes names separated by commas"
        );
        let roster = (!self.people.is_empty()).then(|| {
            std::sync::Arc::new(
                self.people
                    .iter()
                    .map(|p| protocol::PersonId(p.trim().to_string()))
                    .collect(),
            )
        });
        let mut b = BrainConfig {
            range: self.range,
            gossip_period_ms: (self.gossip_period * 1000.0).round() as u64,
            roster,
            ..BrainConfig::default()
        };
        b.walk.cruise_speed = self.speed_cruise;
        b.walk.avoid_distance = self.avoid_distance;
        b.walk.front_half_angle = self.front_angle.to_radians();
        anyhow::ensure!(
            self.rwm <= 1000,
            "--rwm must be at most 1000 steps, got {}",
            self.rwm
        );
        b.walk.turn = match self.turn {
            TurnArg::Away => TurnModel::Away,
            TurnArg::Automode => TurnModel::AutoMoDe { rwm: self.rwm },
        };
        Ok(b)
    }
}
