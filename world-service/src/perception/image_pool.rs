//! The pool's JPEGs, for a world whose robots identify frames through the face service.

use crate::camera::FrameTruth;
use anyhow::{Context, Result};
use protocol::pool::PoolIndex;
use protocol::PersonId;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A drawn pool frame: its JPEG and who it shows.
pub struct PoolShot {
    pub jpeg: Arc<Vec<u8>>,
    pub people: Vec<PersonId>,
}

/// The pool's JPEGs, read on first use and kept.
#[derive(Debug, Clone)]
pub struct ImagePool {
    dir: PathBuf,
    index: PoolIndex,
    cache: Vec<Option<Arc<Vec<u8>>>>,
    pub p_visible: f64,
}

impl ImagePool {
    pub fn load(pool: &Path, p_visible: f64) -> Result<ImagePool> {
        let index = PoolIndex::new(swarm_files::pool_frames(pool)?);
        let n = index.frames.len();
        Ok(ImagePool {
            dir: pool.to_path_buf(),
            index,
            cache: vec![None; n],
            p_visible,
        })
    }

    /// The JPEG for a frame and the people it shows.
    pub fn draw(
        &mut self,
        frame: &FrameTruth,
        rng: &mut dyn rand::RngCore,
    ) -> Result<Option<PoolShot>> {
        let Some(i) = self
            .index
            .draw(frame.location, &frame.present, self.p_visible, rng)
        else {
            return Ok(None);
        };
        if self.cache[i].is_none() {
            let path = self.dir.join(&self.index.frames[i].file);
            let bytes = std::fs::read(&path)
                .with_context(|| format!("reading pool frame {}", path.display()))?;
            // Bigger would be refused by every receiver as malformed: say so here instead.
            anyhow::ensure!(
                bytes.len() + 1024 < protocol::MAX_PAYLOAD_BYTES,
                "pool frame {} is {} bytes, over what a message may carry",
                path.display(),
                bytes.len()
            );
            self.cache[i] = Some(Arc::new(bytes));
        }
        Ok(self.cache[i].clone().map(|jpeg| PoolShot {
            jpeg,
            people: self.index.frames[i].people.clone(),
        }))
    }

    pub fn describe(&self) -> String {
        format!(
            "images ({} pool frames from {}, identified by the face service; each present person in view with p = {})",
            self.index.frames.len(),
            self.dir.display(),
            self.p_visible
        )
    }
}
