//! Perception from the image pool: `recorded` samples the real pipeline's recorded outcome for
//! a drawn pool frame (in-process, at simulation speed); [`ImagePool`] draws the frame's JPEG
//! itself, for the world-service to send to robots that identify it through the face service.

use crate::camera::FrameTruth;
use crate::perception::Perception;
use anyhow::{bail, Context, Result};
use protocol::pool::{parse_outcomes, PoolAccuracy, PoolIndex, CURRENT_OUTCOMES};
use protocol::PersonId;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

const FETCH_HINT: &str = "run `swarm models fetch` for the default pool, or `face-service record --pool DIR` for your own";

fn load_index(pool: &Path) -> Result<PoolIndex> {
    Ok(PoolIndex::new(swarm_net::load_pool_frames(pool)?))
}

#[derive(Debug, Clone)]
pub struct RecordedPerception {
    index: Arc<PoolIndex>,
    identities: Arc<Vec<Vec<PersonId>>>,
    pub p_visible: f64,
    accuracy: PoolAccuracy,
    source: String,
}

impl RecordedPerception {
    pub fn load(pool: &Path, p_visible: f64) -> Result<RecordedPerception> {
        let index = load_index(pool)?;
        let current = std::fs::read_to_string(pool.join(CURRENT_OUTCOMES)).with_context(|| {
            format!(
                "the pool {} has no recorded outcomes ({FETCH_HINT})",
                pool.display()
            )
        })?;
        let file = pool.join(current.trim());
        let outcomes = parse_outcomes(
            &std::fs::read_to_string(&file)
                .with_context(|| format!("reading {}", file.display()))?,
        )?;
        let by_file: HashMap<&str, &Vec<PersonId>> = outcomes
            .iter()
            .map(|o| (o.file.as_str(), &o.identities))
            .collect();
        let mut identities = Vec::with_capacity(index.frames.len());
        for f in &index.frames {
            match by_file.get(f.file.as_str()) {
                Some(ids) => identities.push((*ids).clone()),
                None => bail!(
                    "{} has no outcome for {} ({FETCH_HINT})",
                    file.display(),
                    f.file
                ),
            }
        }
        let accuracy = PoolAccuracy::of(&index.frames, &outcomes);
        Ok(RecordedPerception {
            index: Arc::new(index),
            identities: Arc::new(identities),
            p_visible,
            accuracy,
            source: file.display().to_string(),
        })
    }

    pub fn accuracy(&self) -> PoolAccuracy {
        self.accuracy
    }
}

impl Perception for RecordedPerception {
    fn identify(&mut self, frame: &FrameTruth, rng: &mut dyn rand::RngCore) -> Vec<PersonId> {
        match self
            .index
            .draw(frame.location, &frame.present, self.p_visible, rng)
        {
            Some(i) => self.identities[i].clone(),
            None => Vec::new(),
        }
    }

    fn describe(&self) -> String {
        format!(
            "recorded (the real face pipeline's outcomes on {} pool frames, {}: {:.1} % of visible faces named right, {:.1} % of names wrong; each present person in view with p = {})",
            self.accuracy.frames,
            self.source,
            100.0 * self.accuracy.recall(),
            100.0 * self.accuracy.false_rate(),
            self.p_visible
        )
    }
}

/// A drawn pool frame: its JPEG and who it shows.
pub struct PoolShot {
    pub jpeg: Arc<Vec<u8>>,
    pub people: Vec<PersonId>,
}

/// The pool's JPEGs, read on first use and kept.
pub struct ImagePool {
    dir: PathBuf,
    index: PoolIndex,
    cache: Vec<Option<Arc<Vec<u8>>>>,
    pub p_visible: f64,
}

impl ImagePool {
    pub fn load(pool: &Path, p_visible: f64) -> Result<ImagePool> {
        let index = load_index(pool)?;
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
