//! The identification pipeline: decode, detect, align, embed, match. Detection runs per image
//! (the detector takes batch 1); every face of every image in a batch goes through the
//! descriptor network in one call, which is where batching pays.

use crate::detector::{Detection, Detector, LEFT_EYE, RIGHT_EYE};
use crate::embedder::{Embedder, EmbedderConfig};
use crate::gallery::Gallery;
use crate::image_ops::{decode_jpeg, warp};
use crate::models::ModelPaths;
use crate::runtime;
use anyhow::Result;
use image::RgbImage;

/// Faces identified per image at most.
pub const MAX_FACES_PER_IMAGE: usize = 16;

#[derive(Debug, Clone)]
pub struct PipelineOptions {
    /// Intra-op threads per model.
    pub threads: usize,
    pub min_score: f32,
    /// Faces whose eyes are closer than this (source pixels) are too small to identify.
    pub min_eye_px: f32,
    pub embedder: EmbedderConfig,
    /// Overrides the provisioned descriptor model.
    pub embedder_model: Option<std::path::PathBuf>,
}

impl Default for PipelineOptions {
    fn default() -> Self {
        PipelineOptions {
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            min_score: 0.6,
            min_eye_px: 6.0,
            embedder: EmbedderConfig::face_recognition_net(),
            embedder_model: None,
        }
    }
}

#[derive(Debug, Clone)]
pub struct FoundFace {
    pub detection: Detection,
    pub descriptor: Vec<f32>,
}

pub struct Pipeline {
    detector: Detector,
    embedder: Embedder,
    options: PipelineOptions,
    /// The model files in use (hashed only when a cache of outcomes asks).
    models: [std::path::PathBuf; 2],
}

impl Pipeline {
    pub fn load(paths: &ModelPaths, options: PipelineOptions) -> Result<Pipeline> {
        paths.check()?;
        let env = runtime::environment(&paths.ort_library())?;
        let mut detector =
            Detector::new(runtime::session(env, &paths.detector(), options.threads)?)?;
        detector.min_score = options.min_score;
        let model = options
            .embedder_model
            .clone()
            .unwrap_or_else(|| paths.embedder());
        let embedder = Embedder::new(
            runtime::session(env, &model, options.threads)?,
            options.embedder.clone(),
        )?;
        Ok(Pipeline {
            detector,
            embedder,
            options,
            models: [paths.detector(), model],
        })
    }

    /// Everything that decides what this pipeline reports for an image (models by SHA-256,
    /// options), for caches of its outcomes. Reads the models: not for the request path.
    pub fn fingerprint(&self) -> Result<String> {
        Ok(format!(
            "detector {} embedder {} {:?} min_score {} min_eye_px {}",
            crate::models::sha256_file(&self.models[0])?,
            crate::models::sha256_file(&self.models[1])?,
            self.options.embedder,
            self.options.min_score,
            self.options.min_eye_px
        ))
    }

    /// Faces found in each image, with descriptors; an image that fails (undecodable, say)
    /// fails alone.
    pub fn describe_images(&mut self, images: &[Result<RgbImage>]) -> Vec<Result<Vec<FoundFace>>> {
        let mut per_image: Vec<Result<Vec<Detection>>> = Vec::with_capacity(images.len());
        let mut chips = Vec::new();
        let mut owners = Vec::new();
        for (i, img) in images.iter().enumerate() {
            let img = match img {
                Ok(img) => img,
                Err(e) => {
                    per_image.push(Err(anyhow::anyhow!("{e:#}")));
                    continue;
                }
            };
            match self.detector.detect(img) {
                Ok(dets) => {
                    let mut kept = Vec::new();
                    // Most confident first (NMS sorted them); a frame of a crowd is capped.
                    for d in dets.into_iter().take(MAX_FACES_PER_IMAGE) {
                        let (l, r) = (d.keypoints[RIGHT_EYE], d.keypoints[LEFT_EYE]);
                        if eye_distance(&d) < self.options.min_eye_px {
                            continue;
                        }
                        let Some(t) = self.embedder.config.alignment(l, r) else {
                            continue;
                        };
                        chips.push(warp(img, &t, self.embedder.config.input_size));
                        owners.push(i);
                        kept.push(d);
                    }
                    per_image.push(Ok(kept));
                }
                Err(e) => per_image.push(Err(e)),
            }
        }
        let descriptors = match self.embedder.embed(&chips) {
            Ok(d) => d,
            Err(e) => {
                let msg = format!("{e:#}");
                return images
                    .iter()
                    .map(|_| Err(anyhow::anyhow!("{msg}")))
                    .collect();
            }
        };
        let mut descriptors = descriptors.into_iter();
        per_image
            .into_iter()
            .map(|r| {
                r.map(|dets| {
                    dets.into_iter()
                        .map(|detection| FoundFace {
                            detection,
                            descriptor: descriptors.next().unwrap_or_default(),
                        })
                        .collect()
                })
            })
            .collect()
    }

    pub fn describe_jpegs(&mut self, jpegs: &[&[u8]]) -> Vec<Result<Vec<FoundFace>>> {
        let images: Vec<Result<RgbImage>> = jpegs.iter().map(|j| decode_jpeg(j)).collect();
        self.describe_images(&images)
    }

    /// The whole request path: JPEGs in, wire faces out.
    pub fn identify_jpegs(
        &mut self,
        gallery: &Gallery,
        jpegs: &[&[u8]],
    ) -> Vec<Result<Vec<protocol::Face>>> {
        self.describe_jpegs(jpegs)
            .into_iter()
            .map(|r| r.map(|faces| to_wire(gallery, &faces)))
            .collect()
    }
}

pub fn to_wire(gallery: &Gallery, faces: &[FoundFace]) -> Vec<protocol::Face> {
    faces
        .iter()
        .map(|f| {
            let m = gallery.identify(&f.descriptor);
            protocol::Face {
                person: m.person.map(protocol::PersonId),
                distance: m.distance,
                bbox: f.detection.bbox,
            }
        })
        .collect()
}

/// How near the pipeline's decisions on one image came to going the other way (each the
/// smallest over the image): any anchor's score to `min_score`, any face's eye distance to
/// `min_eye_px`, any face's match to the gallery's threshold or runner-up. Outcomes recorded on
/// two machines may differ only where one of these is within the last bits of arithmetic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    pub score: f32,
    pub eye_px: f32,
    pub distance: f32,
}

impl Margins {
    /// Within what another machine's kernels could move: 1e-3 of score or distance (ONNX
    /// Runtime's results differ by ~1e-6 relative between CPU kernels), 1e-2 px of eye distance.
    pub fn borderline(&self) -> bool {
        self.score < 1e-3 || self.distance < 1e-3 || self.eye_px < 1e-2
    }
}

impl Pipeline {
    /// The margins of the pipeline's decisions on one JPEG.
    pub fn margins(&mut self, gallery: &Gallery, jpeg: &[u8]) -> Result<Margins> {
        let img = decode_jpeg(jpeg)?;
        let (detections, score) = self.detector.detect_with_margin(&img)?;
        let eye_px = detections
            .iter()
            .take(MAX_FACES_PER_IMAGE)
            .map(|d| (eye_distance(d) - self.options.min_eye_px).abs())
            .fold(f32::INFINITY, f32::min);
        let faces = self
            .describe_images(&[Ok(img)])
            .pop()
            .unwrap_or_else(|| Ok(Vec::new()))?;
        let distance = faces
            .iter()
            .map(|f| gallery.margin(&f.descriptor))
            .fold(f32::INFINITY, f32::min);
        Ok(Margins {
            score,
            eye_px,
            distance,
        })
    }
}

fn eye_distance(d: &Detection) -> f32 {
    let (l, r) = (d.keypoints[RIGHT_EYE], d.keypoints[LEFT_EYE]);
    ((l[0] - r[0]).powi(2) + (l[1] - r[1]).powi(2)).sqrt()
}

/// The face to enrol from a photo of one person: the most confident detection.
pub fn best_face(faces: Vec<FoundFace>) -> Option<FoundFace> {
    faces
        .into_iter()
        .max_by(|a, b| a.detection.score.total_cmp(&b.detection.score))
}
