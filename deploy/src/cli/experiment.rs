//! `swarm experiment`'s flags and the experiment they describe.

use super::model::check_positive;
use super::{BodyArgs, GeometryArgs, ModelArgs, Preset};
use clap::Args;
use std::path::PathBuf;
use swarm_files::PlanSource;
use swarm_sim::metrics::DEFAULT_EXCLUDED_TAIL_MS;
use swarm_sim::ExperimentSpec;

#[derive(Debug, Args)]
pub struct ExperimentArgs {
    /// Base configuration; the other flags override it.
    #[arg(long, value_enum, default_value_t = Preset::Paper)]
    pub preset: Preset,
    /// Output directory.
    #[arg(long, default_value = "out/experiment")]
    pub out: PathBuf,
    /// Runs per (environment, swarm size) [default: the preset's: 5; quick 2].
    #[arg(long)]
    pub runs: Option<usize>,
    /// Run length, simulated seconds [default: 600].
    #[arg(long)]
    pub duration: Option<f64>,
    /// Swarm sizes, comma-separated [default: the preset's: 4,8,12; quick 4,12].
    #[arg(long, value_delimiter = ',')]
    pub robots: Option<Vec<usize>>,
    /// Built-in environments (A, B, C, D), comma-separated [default: the preset's: A,B,C,D;
    /// quick A].
    #[arg(long, value_delimiter = ',')]
    pub env: Option<Vec<String>>,
    /// Floor plans from TOML files instead of built-in environments (repeatable).
    #[arg(long = "floor-plan")]
    pub floor_plans: Vec<PathBuf>,
    /// Base seed; every run's seed derives from it.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run every configuration as real processes over Zenoh (`swarm run`), one after another.
    #[arg(long)]
    pub distributed: bool,
    /// With --distributed: simulated seconds per real second.
    #[arg(long, default_value_t = 20.0)]
    pub speed: f64,
    /// With --distributed: directory holding world-service and robot-agent.
    #[arg(long = "bin-dir")]
    pub bin_dir: Option<PathBuf>,
    /// With --distributed: the agents' body.
    #[command(flatten)]
    pub body: BodyArgs,
    #[command(flatten)]
    pub geometry: GeometryArgs,
    /// Let an event count past the person's next move (the paper does not say when an event
    /// ends; by default it ends when the person moves on).
    #[arg(long = "no-cutoff")]
    pub no_cutoff: bool,
}

impl ExperimentArgs {
    pub fn spec(&self) -> anyhow::Result<ExperimentSpec> {
        self.model.validate()?;
        let (envs, sizes, runs, duration) = match self.preset {
            Preset::Paper | Preset::Calibrated => {
                (vec!["A", "B", "C", "D"], vec![4, 8, 12], 5, 600.0)
            }
            Preset::Quick => (vec!["A"], vec![4, 12], 2, 600.0),
        };
        let sources: Vec<PlanSource> = if !self.floor_plans.is_empty() {
            self.floor_plans
                .iter()
                .map(|p| PlanSource::File(p.clone()))
                .collect()
        } else {
            let names: Vec<String> = self
                .env
                .clone()
                .unwrap_or_else(|| envs.iter().map(|s| s.to_string()).collect());
            names.into_iter().map(PlanSource::Builtin).collect()
        };
        let geometry = self.geometry.over(protocol::PlanGeometry::default())?;
        let environments = sources
            .iter()
            .map(|s| {
                let file = geometry.apply(s.read()?).map_err(anyhow::Error::msg)?;
                protocol::FloorPlan::from_file(file)
                    .map(std::sync::Arc::new)
                    .map_err(|e| {
                        anyhow::anyhow!("{} with {}: {e}", s.describe(), geometry.describe())
                    })
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let sizes = self.robots.clone().unwrap_or(sizes);
        anyhow::ensure!(
            !sizes.is_empty() && sizes.iter().all(|s| *s > 0),
            "--robots needs positive swarm sizes"
        );
        let runs = self.runs.unwrap_or(runs);
        anyhow::ensure!(runs > 0, "--runs must be at least 1");
        let duration = self.duration.unwrap_or(duration);
        check_positive("duration", duration)?;
        let world = self.model.world();
        Ok(ExperimentSpec {
            perception: self.model.perception(&world)?,
            environments,
            sizes,
            runs,
            duration_ms: (duration * 1000.0).round() as u64,
            base_seed: self.seed,
            brain: self.model.brain()?,
            camera_period_ms: self.model.camera_period_ms(),
            world,
            excluded_tail_ms: DEFAULT_EXCLUDED_TAIL_MS,
            geometry,
            cutoff: if self.no_cutoff {
                swarm_sim::metrics::Cutoff::None
            } else {
                swarm_sim::metrics::Cutoff::NextMove
            },
        })
    }
}
