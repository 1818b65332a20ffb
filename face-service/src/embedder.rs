//! A face descriptor network behind ONNX: any model that maps aligned face chips to a vector,
//! described by its input size, layout and normalisation (so a FaceNet export drops in with a
//! different config).

use crate::image_ops::Similarity;
use anyhow::{anyhow, bail, Result};
use ort::session::Session;
use ort::value::Tensor;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Layout {
    Nchw,
    Nhwc,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EmbedderConfig {
    pub input: String,
    pub output: String,
    pub input_size: u32,
    pub layout: Layout,
    /// Per channel (RGB): `(pixel - mean) / divisor`.
    pub mean: [f32; 3],
    pub divisor: [f32; 3],
    /// Where the eye centres go in the chip, as fractions of its side (image-left eye first).
    pub eyes: [[f32; 2]; 2],
}

impl EmbedderConfig {
    /// The converted face-api.js FaceRecognitionNet: 150x150 dlib-style chips (eyes from dlib's
    /// mean face with 25 % padding).
    pub fn face_recognition_net() -> EmbedderConfig {
        use crate::onnx::facerec::{DIVISOR, INPUT_SIZE, MEAN_RGB};
        EmbedderConfig {
            input: "input".into(),
            output: "descriptor".into(),
            input_size: INPUT_SIZE as u32,
            layout: Layout::Nchw,
            mean: MEAN_RGB,
            divisor: [DIVISOR; 3],
            eyes: [[0.3169, 0.3107], [0.6699, 0.3107]],
        }
    }

    /// The chip-to-image transform for a face whose image-left and image-right eyes are given.
    pub fn alignment(&self, left: [f32; 2], right: [f32; 2]) -> Option<Similarity> {
        let s = self.input_size as f32;
        let dst = [
            [self.eyes[0][0] * s, self.eyes[0][1] * s],
            [self.eyes[1][0] * s, self.eyes[1][1] * s],
        ];
        Similarity::from_pairs([left, right], dst)
    }
}

pub struct Embedder {
    session: Session,
    pub config: EmbedderConfig,
}

impl Embedder {
    pub fn new(session: Session, config: EmbedderConfig) -> Result<Embedder> {
        if !session.inputs().iter().any(|i| i.name() == config.input) {
            bail!("descriptor model has no input named {:?}", config.input);
        }
        if !session.outputs().iter().any(|o| o.name() == config.output) {
            bail!("descriptor model has no output named {:?}", config.output);
        }
        Ok(Embedder { session, config })
    }

    /// Descriptors for a batch of chips (each HWC RGB 0..255, `input_size` square).
    pub fn embed(&mut self, chips: &[Vec<f32>]) -> Result<Vec<Vec<f32>>> {
        if chips.is_empty() {
            return Ok(Vec::new());
        }
        let s = self.config.input_size as usize;
        let plane = s * s;
        let mut data = vec![0.0f32; chips.len() * plane * 3];
        for (n, chip) in chips.iter().enumerate() {
            if chip.len() != plane * 3 {
                bail!("chip has {} values, expected {}", chip.len(), plane * 3);
            }
            let base = n * plane * 3;
            for (p, px) in chip.chunks_exact(3).enumerate() {
                for (c, &value) in px.iter().enumerate() {
                    let v = (value - self.config.mean[c]) / self.config.divisor[c];
                    let at = match self.config.layout {
                        Layout::Nchw => base + c * plane + p,
                        Layout::Nhwc => base + p * 3 + c,
                    };
                    data[at] = v;
                }
            }
        }
        let shape = match self.config.layout {
            Layout::Nchw => [chips.len(), 3, s, s],
            Layout::Nhwc => [chips.len(), s, s, 3],
        };
        let tensor = Tensor::from_array((shape, data)).map_err(|e| anyhow!("{e}"))?;
        let input = self.config.input.clone();
        let outputs = self
            .session
            .run(ort::inputs![input => tensor])
            .map_err(|e| anyhow!("descriptor network: {e}"))?;
        let (shape, values) = outputs[self.config.output.as_str()]
            .try_extract_tensor::<f32>()
            .map_err(|e| anyhow!("descriptor output: {e}"))?;
        let dim = *shape.last().unwrap_or(&0) as usize;
        if dim == 0 || values.len() != dim * chips.len() {
            bail!(
                "descriptor output has shape {shape:?} for {} chips",
                chips.len()
            );
        }
        Ok(values.chunks_exact(dim).map(|c| c.to_vec()).collect())
    }
}

pub use crate::gallery::distance;
