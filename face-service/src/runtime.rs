//! The process-wide ONNX Runtime environment, loaded from the provisioned library, and the
//! session options every model uses.

use anyhow::{anyhow, Context, Result};
use ort::environment::Environment;
use ort::session::Session;
use std::path::Path;
use std::sync::OnceLock;

static ENV: OnceLock<Environment> = OnceLock::new();

/// Loads `libonnxruntime` once; later calls reuse it (whatever path they pass).
pub fn environment(library: &Path) -> Result<&'static Environment> {
    if let Some(env) = ENV.get() {
        return Ok(env);
    }
    if !library.is_file() {
        anyhow::bail!(
            "ONNX Runtime library {} is missing: run `swarm models fetch`",
            library.display()
        );
    }
    let env = ort::init_from(library)
        .map_err(|e| anyhow!("cannot load ONNX Runtime from {}: {e}", library.display()))?
        .with_name("face-service")
        .build()
        .map_err(|e| anyhow!("cannot start ONNX Runtime: {e}"))?;
    Ok(ENV.get_or_init(|| env))
}

/// A session with `threads` intra-op threads and spinning off: spinning threads made two
/// threads slower than one on a 2-core machine.
pub fn session(env: &Environment, model: &Path, threads: usize) -> Result<Session> {
    let bytes = std::fs::read(model).with_context(|| {
        format!(
            "cannot read model {}: run `swarm models fetch`",
            model.display()
        )
    })?;
    Session::builder(env)
        .map_err(|e| anyhow!("{e}"))?
        .with_intra_threads(threads.max(1))
        .map_err(|e| anyhow!("{e}"))?
        .with_inter_threads(1)
        .map_err(|e| anyhow!("{e}"))?
        .with_intra_op_spinning(false)
        .map_err(|e| anyhow!("{e}"))?
        .with_inter_op_spinning(false)
        .map_err(|e| anyhow!("{e}"))?
        .commit_from_memory(&bytes)
        .map_err(|e| anyhow!("cannot load model {}: {e}", model.display()))
}
