//! The paper's experiment in one process: environments x swarm sizes x runs, in parallel.

use crate::driver::{self, Sensing, SimConfig, SimStats};
use crate::metrics::{self, EventOutcome};
use crate::seeds;
use protocol::FloorPlan;
use rayon::prelude::*;
use robot_agent::BrainConfig;
use std::sync::Arc;
use world_service::PerceptionModel;
use world_service::WorldConfig;

#[derive(Debug, Clone)]
pub struct ExperimentSpec {
    pub environments: Vec<Arc<FloorPlan>>,
    pub sizes: Vec<usize>,
    pub runs: usize,
    pub duration_ms: u64,
    pub base_seed: u64,
    pub world: WorldConfig,
    pub brain: BrainConfig,
    pub camera_period_ms: u64,
    pub perception: PerceptionModel,
    pub excluded_tail_ms: u64,
    /// What the environments' geometry was changed by (already applied to `environments`).
    pub geometry: protocol::PlanGeometry,
    /// When an event stops counting.
    pub cutoff: metrics::Cutoff,
}

/// One (environment, size, run) cell of the experiment.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub environment: String,
    pub robots: usize,
    pub run: usize,
    pub seed: u64,
    pub location_names: Vec<String>,
    /// Events under the spec's reading of when an event ends.
    pub outcomes: Vec<EventOutcome>,
    /// The same events under the other reading (reported beside it).
    pub other_reading: Vec<EventOutcome>,
    pub stats: SimStats,
}

impl ExperimentSpec {
    /// Every run's coordinates and seed, in output order.
    pub fn jobs(&self) -> Vec<(usize, usize, usize, u64)> {
        let mut jobs = Vec::new();
        for (e, _) in self.environments.iter().enumerate() {
            for &size in &self.sizes {
                for run in 0..self.runs {
                    let seed = seeds::derive(self.base_seed, &[e as u64, size as u64, run as u64]);
                    jobs.push((e, size, run, seed));
                }
            }
        }
        jobs
    }

    pub fn sim_seconds(&self) -> f64 {
        self.jobs().len() as f64 * self.duration_ms as f64 / 1000.0
    }
}

/// Run every cell (in parallel on rayon's pool), calling `on_done` after each; results come back
/// in `jobs()` order whatever the scheduling, so output files are deterministic.
pub fn run(spec: &ExperimentSpec, on_done: impl Fn() + Sync) -> anyhow::Result<Vec<RunResult>> {
    anyhow::ensure!(
        spec.perception.in_process(),
        "--perception images sends real JPEGs to a face service: it needs the distributed runtime \
         (`swarm run`, `swarm experiment --distributed`); in-process, use --perception recorded"
    );
    spec.jobs()
        .into_par_iter()
        .map(|(e, robots, run, seed)| {
            let plan = spec.environments[e].clone();
            let cfg = SimConfig {
                plan: plan.clone(),
                robots,
                duration_ms: spec.duration_ms,
                seed,
                world: spec.world.clone(),
                brain: spec.brain.clone(),
                camera_period_ms: spec.camera_period_ms,
                sensing: Sensing::AsRead,
            };
            let mut perception = spec.perception.clone();
            let (trace, stats) = driver::run(&cfg, &mut perception).map_err(|err| {
                anyhow::anyhow!("environment {}, {robots} robots: {err}", plan.name)
            })?;
            let evaluate = |cutoff| {
                metrics::evaluate_with(&trace, |l| plan.is_room(l), spec.excluded_tail_ms, cutoff)
            };
            let outcomes = evaluate(spec.cutoff);
            let other_reading = evaluate(spec.cutoff.other());
            on_done();
            Ok(RunResult {
                environment: plan.name.clone(),
                robots,
                run,
                seed,
                location_names: plan.locations.iter().map(|l| l.name.clone()).collect(),
                outcomes,
                other_reading,
                stats,
            })
        })
        .collect()
}
