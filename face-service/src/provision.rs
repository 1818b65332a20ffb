//! Everything a fresh machine needs, in order: models, the default image pool, and the pool's
//! recorded outcomes. What exists and is current is kept.

use crate::models::ModelPaths;
use crate::pipeline::{Pipeline, PipelineOptions};
use crate::{pool, recorded};
use anyhow::{Context, Result};
use protocol::pool::PoolAccuracy;
use std::path::PathBuf;

pub struct Provisioned {
    pub outcomes: PathBuf,
    pub accuracy: PoolAccuracy,
}

impl std::fmt::Display for Provisioned {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "pool outcomes {}: {} frames, {:.1} % of visible faces named right, {:.1} % of names wrong",
            self.outcomes.display(),
            self.accuracy.frames,
            100.0 * self.accuracy.recall(),
            100.0 * self.accuracy.false_rate()
        )
    }
}

/// Threshold the pool's outcomes are recorded with (the service's default).
pub const DEFAULT_THRESHOLD: f32 = 0.55;

/// Idempotent, and safe to run from several processes at once: they take turns on a lock file
/// in the cache, and whoever comes second finds the work done.
pub fn provision(paths: &ModelPaths) -> Result<Provisioned> {
    std::fs::create_dir_all(&paths.dir)
        .with_context(|| format!("cannot create the model cache {}", paths.dir.display()))?;
    let lock = std::fs::File::create(paths.dir.join(".lock"))?;
    lock.lock()
        .with_context(|| format!("cannot lock {}", paths.dir.join(".lock").display()))?;
    paths.fetch()?;
    let mut pipeline = Pipeline::load(paths, PipelineOptions::default())?;
    pool::ensure_default(paths, &mut pipeline)?;
    let gallery = pool::pool_gallery(&mut pipeline, &paths.pool_gallery(), DEFAULT_THRESHOLD)?;
    let (outcomes, accuracy) = recorded::record(
        paths,
        &mut pipeline,
        &gallery,
        &paths.pool_dir(),
        &|done, total| tracing::info!(done, total, "recording pool outcomes"),
    )?;
    Ok(Provisioned { outcomes, accuracy })
}
