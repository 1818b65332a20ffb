//! The model's flags every simulating command shares: the brain's, the world's, the floor
//! plan's geometry, thread counts.

use clap::Args;
use robot_agent::{BrainArgs, BrainConfig};
use world_service::perception::{Perception, PerceptionModel};
use world_service::{SimArgs, WorldConfig};

/// What the paper leaves out of its floor plans: their scale and door width.
#[derive(Debug, Args, Clone)]
pub struct GeometryArgs {
    /// Scale every floor plan about its origin (rooms, doors and walls; the paper gives no sizes).
    #[arg(long = "floor-scale")]
    pub floor_scale: Option<f64>,
    /// Make every door this wide, m, about its centre (after scaling; default: as drawn).
    #[arg(long = "door-width")]
    pub door_width: Option<f64>,
}

impl GeometryArgs {
    /// The geometry, over a preset's.
    pub fn over(&self, preset: protocol::PlanGeometry) -> anyhow::Result<protocol::PlanGeometry> {
        let g = protocol::PlanGeometry {
            scale: self.floor_scale.unwrap_or(preset.scale),
            door_width: self.door_width.or(preset.door_width),
        };
        g.validate().map_err(anyhow::Error::msg)?;
        Ok(g)
    }
}

/// Model parameters shared by every command that simulates: the brain's and the world's, as
/// the `robot-agent` and `world-service` binaries define them.
#[derive(Debug, Args, Clone)]
pub struct ModelArgs {
    #[command(flatten)]
    pub brain: BrainArgs,
    #[command(flatten)]
    pub sim: SimArgs,
    /// face-service processes a distributed run starts with --perception images (they share
    /// the load: each query is answered by one).
    #[arg(long = "face-services", default_value_t = 1)]
    pub face_services: usize,
}

/// A thread count: a number, or `all` for one per core.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Threads {
    All,
    Count(usize),
}

impl Threads {
    pub fn count(self) -> usize {
        match self {
            Threads::All => std::thread::available_parallelism().map_or(1, |n| n.get()),
            Threads::Count(n) => n,
        }
    }
}

impl std::str::FromStr for Threads {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "all" => Ok(Threads::All),
            n => match n.parse::<usize>() {
                Ok(n) if n > 0 => Ok(Threads::Count(n)),
                _ => Err(format!(
                    "a thread count is a positive number or `all`, not {n:?}"
                )),
            },
        }
    }
}

pub(super) fn check_positive(name: &str, v: f64) -> anyhow::Result<()> {
    anyhow::ensure!(
        v.is_finite() && v > 0.0,
        "--{name} must be a positive number, got {v}"
    );
    Ok(())
}

impl ModelArgs {
    pub fn validate(&self) -> anyhow::Result<()> {
        self.brain.config()?;
        self.sim.validate()
    }

    pub fn world(&self) -> WorldConfig {
        self.sim.world()
    }

    /// The brain's configuration; its roster is the world's people unless `--people` says.
    pub fn brain(&self) -> anyhow::Result<BrainConfig> {
        self.brain_args().config()
    }

    /// The brain's flags as the agents get them: with the world's people as the roster.
    pub fn brain_args(&self) -> BrainArgs {
        let mut b = self.brain.clone();
        if b.people.is_empty() {
            b.people = self
                .world()
                .people
                .names
                .iter()
                .map(|p| p.0.clone())
                .collect();
        }
        b
    }

    /// The perception, provisioning the default pool first if it reads it.
    pub fn perception(&self, world: &WorldConfig) -> anyhow::Result<PerceptionModel> {
        self.ensure_provisioned()?;
        self.sim.perception(world)
    }

    /// Provisions the models and the default pool on first use, when the run needs them: real
    /// images or face services. The recorded outcomes of the default pool are embedded.
    pub fn ensure_provisioned(&self) -> anyhow::Result<()> {
        if self.sim.needs_default_pool() || self.face_services() > 0 {
            crate::provisioning::ensure_default_pool()?;
        }
        Ok(())
    }

    pub fn describe_perception(&self, world: &WorldConfig) -> anyhow::Result<String> {
        Ok(self.perception(world)?.describe())
    }

    /// How many face services a distributed run needs.
    pub fn face_services(&self) -> usize {
        if self.sim.perception == world_service::PerceptionKind::Images {
            self.face_services.max(1)
        } else {
            0
        }
    }

    pub fn camera_period_ms(&self) -> u64 {
        self.sim.camera_period_ms()
    }
}
