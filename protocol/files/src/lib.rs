//! The swarm's files, with nothing but `std`: floor plans (a built-in name or a TOML file), image
//! pool folders, and the model cache folder. The sans-IO crates stay pure; the shells and the
//! command line read files through here, so each file format is read in one place.

mod plan;
mod pool;

pub use plan::PlanSource;
pub use pool::{pool_frames, read_recorded_outcomes};

use std::path::PathBuf;

/// The cache of provisioned models and the generated image pool: `$SWARM_MODELS_DIR`, else
/// `$XDG_CACHE_HOME/swarm-models`, else `~/.cache/swarm-models`. Outside git by design.
pub fn models_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("SWARM_MODELS_DIR") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("swarm-models");
    }
    let home = std::env::var_os("HOME").unwrap_or_else(|| ".".into());
    PathBuf::from(home).join(".cache").join("swarm-models")
}

/// The generated image pool inside the model cache.
pub fn default_pool_dir() -> PathBuf {
    models_dir().join("pool")
}
