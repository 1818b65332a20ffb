//! Which run and which floor plan: the flags every process of a swarm shares.

use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, Clone, PartialEq, Args, Serialize)]
pub struct SwarmArgs {
    /// Run name: all keys live under swarm/<run>/.
    #[arg(long, default_value = "default", env = "SWARM_RUN")]
    pub run: String,
    /// Built-in environment (A, B, C, D).
    #[arg(long, default_value = "A", env = "SWARM_ENV")]
    pub env: String,
    /// A floor plan file instead of a built-in environment.
    #[arg(long = "floor-plan")]
    pub floor_plan: Option<PathBuf>,
    /// Scale the floor plan about its origin (every process of a swarm must agree).
    #[arg(long = "floor-scale", default_value_t = 1.0)]
    pub floor_scale: f64,
    /// Make every door this wide, m, about its centre (after scaling).
    #[arg(long = "door-width")]
    pub door_width: Option<f64>,
}

impl Default for SwarmArgs {
    fn default() -> Self {
        SwarmArgs {
            run: "default".into(),
            env: "A".into(),
            floor_plan: None,
            floor_scale: 1.0,
            door_width: None,
        }
    }
}

impl SwarmArgs {
    pub fn keys(&self) -> anyhow::Result<protocol::KeySpace> {
        Ok(protocol::KeySpace::new(&self.run)?)
    }

    /// The floor plan: the file if given, else the built-in environment, with the geometry
    /// flags applied.
    pub fn plan(&self) -> anyhow::Result<std::sync::Arc<protocol::FloorPlan>> {
        let source = swarm_files::PlanSource::from_flags(&self.env, self.floor_plan.as_deref());
        let geometry = self.geometry();
        if geometry.is_identity() {
            return source.load();
        }
        let file = geometry.apply(source.read()?).map_err(anyhow::Error::msg)?;
        protocol::FloorPlan::from_file(file)
            .map(std::sync::Arc::new)
            .map_err(|e| anyhow::anyhow!("{} with {}: {e}", source.describe(), geometry.describe()))
    }

    pub fn geometry(&self) -> protocol::PlanGeometry {
        protocol::PlanGeometry {
            scale: self.floor_scale,
            door_width: self.door_width,
        }
    }

    /// These flags for a plan source (`PlanSource::flags`'s typed twin).
    pub fn with_plan(mut self, plan: &swarm_files::PlanSource) -> SwarmArgs {
        match plan {
            swarm_files::PlanSource::Builtin(env) => {
                self.env = env.clone();
                self.floor_plan = None;
            }
            swarm_files::PlanSource::File(path) => self.floor_plan = Some(path.clone()),
        }
        self
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn shared_flags_round_trip() {
        crate::round_trip::check::<super::SwarmArgs>(300, 1).unwrap();
        crate::round_trip::check::<crate::ZenohArgs>(300, 2).unwrap();
    }
}
