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

/// How far another machine's arithmetic could move a decision: ONNX Runtime's CPU kernels and
/// libm differ in the last bits (~1e-6 relative); 1e-3 is far beyond that and far below what
/// separates decisions that are not on an edge.
pub const BORDERLINE: f32 = 1e-3;

impl Pipeline {
    /// Whether another machine could name other people in this JPEG: the names change with the
    /// detector's score threshold, the match threshold or the eye limit moved by
    /// [`BORDERLINE`] either way, or a named face's runner-up is within it.
    pub fn is_borderline(&mut self, gallery: &Gallery, jpeg: &[u8]) -> Result<bool> {
        let img = decode_jpeg(jpeg)?;
        let faces = self.describe_one(&img)?;
        if faces
            .iter()
            .any(|f| gallery.runner_up_gap(&f.descriptor) < BORDERLINE)
        {
            return Ok(true);
        }
        let base = named_people(to_wire(gallery, &faces));
        let (score, eye) = (self.detector.min_score, self.options.min_eye_px);
        for delta in [-BORDERLINE, BORDERLINE] {
            // The match threshold needs no new run: the same faces against a moved gallery.
            let mut moved = gallery.clone();
            moved.threshold += delta;
            if named_people(to_wire(&moved, &faces)) != base {
                return Ok(true);
            }
            self.detector.min_score = score + delta;
            let moved_score = self.describe_one(&img);
            self.detector.min_score = score;
            self.options.min_eye_px = eye + delta * 10.0;
            let moved_eye = self.describe_one(&img);
            self.options.min_eye_px = eye;
            for faces in [moved_score, moved_eye] {
                if named_people(to_wire(gallery, &faces?)) != base {
                    return Ok(true);
                }
            }
        }
        Ok(false)
    }

    fn describe_one(&mut self, img: &RgbImage) -> Result<Vec<FoundFace>> {
        self.describe_images(&[Ok(img.clone())])
            .pop()
            .unwrap_or_else(|| Ok(Vec::new()))
    }
}

/// Whom a frame's faces name, sorted, each once: a frame's outcome.
pub fn named_people(faces: Vec<protocol::Face>) -> Vec<protocol::PersonId> {
    let mut ids: Vec<protocol::PersonId> = faces.into_iter().filter_map(|f| f.person).collect();
    ids.sort();
    ids.dedup();
    ids
}

/// The distance between a detection's eyes, in source pixels.
pub fn eye_distance(d: &Detection) -> f32 {
    let (l, r) = (d.keypoints[RIGHT_EYE], d.keypoints[LEFT_EYE]);
    ((l[0] - r[0]).powi(2) + (l[1] - r[1]).powi(2)).sqrt()
}

/// The face to enrol from a photo of one person: the most confident detection.
pub fn best_face(faces: Vec<FoundFace>) -> Option<FoundFace> {
    faces
        .into_iter()
        .max_by(|a, b| a.detection.score.total_cmp(&b.detection.score))
}
