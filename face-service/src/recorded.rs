//! Recorded perception: every pool frame through the real pipeline once, the identities it
//! reported cached per frame (keyed by the frame's SHA-256 and, in the file name, a digest of the
//! models, the pipeline's options and the gallery), so the in-process experiment can sample real
//! outcomes at simulation speed.

use crate::gallery::Gallery;
use crate::models::{sha256_file, ModelPaths};
use crate::pipeline::Pipeline;
use anyhow::Result;
use protocol::pool::{parse_outcomes, write_outcomes, Outcome, PoolAccuracy};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

pub fn outcomes_path(pool: &Path, key: &str) -> PathBuf {
    pool.join(format!("outcomes-{key}.csv"))
}

/// What the outcomes depend on: the models and options the pipeline runs with, and the gallery
/// (its descriptors, threshold and match mode).
pub fn outcomes_key(pipeline: &Pipeline, gallery: &Gallery) -> Result<String> {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update(pipeline.fingerprint()?.as_bytes());
    h.update(serde_json::to_vec(gallery)?);
    Ok(h.finalize()[..8]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

/// Runs the frames whose outcome is missing or stale; returns the outcomes file and accuracy.
pub fn record(
    _paths: &ModelPaths,
    pipeline: &mut Pipeline,
    gallery: &Gallery,
    pool: &Path,
    progress: &dyn Fn(usize, usize),
) -> Result<(PathBuf, PoolAccuracy)> {
    let frames = swarm_files::pool_frames(pool)?;
    let path = outcomes_path(pool, &outcomes_key(pipeline, gallery)?);
    let known: HashMap<String, Outcome> = std::fs::read_to_string(&path)
        .ok()
        .and_then(|t| parse_outcomes(&t).ok())
        .unwrap_or_default()
        .into_iter()
        .map(|o| (o.file.clone(), o))
        .collect();
    let mut outcomes = Vec::with_capacity(frames.len());
    let mut todo = Vec::new();
    for f in &frames {
        let sha = sha256_file(&pool.join(&f.file))?;
        match known.get(&f.file) {
            Some(o) if o.sha256 == sha => outcomes.push(o.clone()),
            _ => todo.push((f.file.clone(), sha)),
        }
    }
    for (n, chunk) in todo.chunks(8).enumerate() {
        progress(n * 8, todo.len());
        let bytes: Vec<Vec<u8>> = chunk
            .iter()
            .map(|(file, _)| std::fs::read(pool.join(file)))
            .collect::<std::io::Result<_>>()?;
        let refs: Vec<&[u8]> = bytes.iter().map(|b| b.as_slice()).collect();
        for ((file, sha), result) in chunk.iter().zip(pipeline.identify_jpegs(gallery, &refs)) {
            // A frame the pipeline cannot read names nobody (the world skips it too).
            let faces = result.unwrap_or_else(|e| {
                tracing::warn!(file = %file, error = %e, "pool frame unreadable");
                Vec::new()
            });
            outcomes.push(Outcome {
                file: file.clone(),
                sha256: sha.clone(),
                identities: crate::pipeline::named_people(faces),
            });
        }
    }
    if !todo.is_empty() {
        crate::models::write_atomic(&path, write_outcomes(&outcomes).as_bytes())?;
    }
    // Which outcomes belong to the models now installed: what simulators read.
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or_default();
    crate::models::write_atomic(
        &pool.join(protocol::pool::CURRENT_OUTCOMES),
        format!("{name}\n").as_bytes(),
    )?;
    Ok((path.clone(), PoolAccuracy::of(&frames, &outcomes)))
}
