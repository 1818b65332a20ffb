//! Perception from the image pool: sample the real pipeline's recorded outcome for a pool frame
//! drawn for what the robot sees (in-process, at simulation speed).

use super::model::Perception;
use crate::camera::FrameTruth;
use anyhow::{bail, Result};
use protocol::pool::{Outcome, PoolAccuracy, PoolFrame, PoolIndex};
use protocol::PersonId;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

const FETCH_HINT: &str = "run `swarm models fetch` for the default pool, or `face-service record --pool DIR` for your own";

#[derive(Debug, Clone)]
pub struct RecordedPerception {
    index: Arc<PoolIndex>,
    identities: Arc<Vec<Vec<PersonId>>>,
    pub p_visible: f64,
    accuracy: PoolAccuracy,
    source: String,
}

impl RecordedPerception {
    /// The default pool's outcomes, embedded in the binary: needs no models, no npm, no cache.
    pub fn embedded(p_visible: f64) -> Result<RecordedPerception> {
        RecordedPerception::new(
            super::embedded_frames()?,
            &super::embedded_outcomes()?,
            p_visible,
            "the default pool, embedded".into(),
        )
    }

    /// A pool folder and the outcomes recorded on it (`face-service record`).
    pub fn load(pool: &Path, p_visible: f64) -> Result<RecordedPerception> {
        let frames = swarm_files::pool_frames(pool)?;
        let (outcomes, file) = swarm_files::read_recorded_outcomes(pool)?;
        RecordedPerception::new(frames, &outcomes, p_visible, file.display().to_string())
    }

    /// Frames and their outcomes; every frame must have one. `source` names them in reports.
    pub fn new(
        frames: Vec<PoolFrame>,
        outcomes: &[Outcome],
        p_visible: f64,
        source: String,
    ) -> Result<RecordedPerception> {
        let index = PoolIndex::new(frames);
        let by_file: HashMap<&str, &Vec<PersonId>> = outcomes
            .iter()
            .map(|o| (o.file.as_str(), &o.identities))
            .collect();
        let mut identities = Vec::with_capacity(index.frames.len());
        for f in &index.frames {
            match by_file.get(f.file.as_str()) {
                Some(ids) => identities.push((*ids).clone()),
                None => bail!("{source} has no outcome for {} ({FETCH_HINT})", f.file),
            }
        }
        let accuracy = PoolAccuracy::of(&index.frames, outcomes);
        Ok(RecordedPerception {
            index: Arc::new(index),
            identities: Arc::new(identities),
            p_visible,
            accuracy,
            source,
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
