//! MediaPipe BlazeFace (the "back" 256x256 model): letterboxed RGB in [-1, 1], 896 anchors,
//! sigmoid scores, boxes and six keypoints regressed relative to the anchor centres, merged by
//! weighted non-maximum suppression.

use crate::image_ops::letterbox;
use anyhow::{anyhow, bail, Result};
use image::RgbImage;
use ort::session::Session;
use ort::value::Tensor;

/// Keypoint order of the model.
pub const RIGHT_EYE: usize = 0;
pub const LEFT_EYE: usize = 1;

#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    pub score: f32,
    /// `[x, y, w, h]` in source pixels.
    pub bbox: [f32; 4],
    /// Right eye, left eye, nose tip, mouth, right ear, left ear, in source pixels.
    pub keypoints: [[f32; 2]; 6],
}

pub struct Detector {
    session: Session,
    size: u32,
    anchors: Vec<[f32; 2]>,
    pub min_score: f32,
    pub nms_iou: f32,
}

/// 16x16 cells with 2 anchors each, then 8x8 cells with 6, centres at ((x+0.5)/g, (y+0.5)/g).
pub fn anchors() -> Vec<[f32; 2]> {
    let mut a = Vec::with_capacity(896);
    for (grid, per_cell) in [(16usize, 2usize), (8, 6)] {
        for y in 0..grid {
            for x in 0..grid {
                for _ in 0..per_cell {
                    a.push([
                        (x as f32 + 0.5) / grid as f32,
                        (y as f32 + 0.5) / grid as f32,
                    ]);
                }
            }
        }
    }
    a
}

const OUTPUTS: [&str; 4] = ["Identity:0", "Identity_1:0", "Identity_2:0", "Identity_3:0"];

impl Detector {
    pub fn new(session: Session) -> Result<Detector> {
        let names: Vec<&str> = session.outputs().iter().map(|o| o.name()).collect();
        for want in OUTPUTS {
            if !names.contains(&want) {
                bail!("detector model lacks output {want} (has {names:?}): not the BlazeFace back model");
            }
        }
        Ok(Detector {
            session,
            size: 256,
            anchors: anchors(),
            min_score: 0.6,
            nms_iou: 0.3,
        })
    }

    pub fn detect(&mut self, img: &RgbImage) -> Result<Vec<Detection>> {
        let lb = letterbox(img, self.size);
        let input: Vec<f32> = lb
            .pixels
            .as_raw()
            .iter()
            .map(|&v| v as f32 / 127.5 - 1.0)
            .collect();
        let s = self.size as usize;
        let tensor = Tensor::from_array(([1usize, s, s, 3], input)).map_err(|e| anyhow!("{e}"))?;
        let outputs = self
            .session
            .run(ort::inputs!["input:0" => tensor])
            .map_err(|e| anyhow!("detector: {e}"))?;
        let get = |name: &str| -> Result<Vec<f32>> {
            Ok(outputs[name]
                .try_extract_tensor::<f32>()
                .map_err(|e| anyhow!("detector output {name}: {e}"))?
                .1
                .to_vec())
        };
        let mut scores = get(OUTPUTS[0])?;
        scores.extend(get(OUTPUTS[1])?);
        let mut regs = get(OUTPUTS[2])?;
        regs.extend(get(OUTPUTS[3])?);
        if scores.len() != self.anchors.len() || regs.len() != self.anchors.len() * 16 {
            bail!("detector outputs have unexpected sizes");
        }
        let mut raw = Vec::new();
        let inv = 1.0 / self.size as f32;
        for (i, (&logit, anchor)) in scores.iter().zip(&self.anchors).enumerate() {
            let score = 1.0 / (1.0 + (-logit.clamp(-80.0, 80.0)).exp());
            // NaN fails this test too, so a broken output never becomes a detection.
            if score.is_nan() || score < self.min_score {
                continue;
            }
            let r = &regs[i * 16..i * 16 + 16];
            // Normalised [0,1] of the letterbox, then back to source pixels.
            let to_src = |v: f32| v * self.size as f32 / lb.scale;
            let (cx, cy) = (r[0] * inv + anchor[0], r[1] * inv + anchor[1]);
            let (w, h) = (r[2] * inv, r[3] * inv);
            let mut keypoints = [[0.0; 2]; 6];
            for (k, kp) in keypoints.iter_mut().enumerate() {
                *kp = [
                    to_src(r[4 + 2 * k] * inv + anchor[0]),
                    to_src(r[5 + 2 * k] * inv + anchor[1]),
                ];
            }
            let ok = w > 0.0
                && h > 0.0
                && cx.is_finite()
                && cy.is_finite()
                && keypoints.iter().flatten().all(|v| v.is_finite());
            if !ok {
                continue;
            }
            raw.push(Detection {
                score,
                bbox: [
                    to_src(cx - w / 2.0),
                    to_src(cy - h / 2.0),
                    to_src(w),
                    to_src(h),
                ],
                keypoints,
            });
        }
        Ok(weighted_nms(raw, self.nms_iou))
    }
}

pub fn iou(a: &[f32; 4], b: &[f32; 4]) -> f32 {
    let x0 = a[0].max(b[0]);
    let y0 = a[1].max(b[1]);
    let x1 = (a[0] + a[2]).min(b[0] + b[2]);
    let y1 = (a[1] + a[3]).min(b[1] + b[3]);
    let inter = (x1 - x0).max(0.0) * (y1 - y0).max(0.0);
    let union = a[2] * a[3] + b[2] * b[3] - inter;
    if union <= 0.0 {
        0.0
    } else {
        inter / union
    }
}

/// MediaPipe's weighted NMS: each cluster of overlapping candidates becomes one detection whose
/// box and keypoints are the score-weighted mean of the cluster, scored by its best member.
pub fn weighted_nms(mut dets: Vec<Detection>, threshold: f32) -> Vec<Detection> {
    dets.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut out = Vec::new();
    while !dets.is_empty() {
        let best = dets[0].bbox;
        // The best candidate always leads its own cluster (even a degenerate box that does not
        // overlap itself).
        let mut cluster = Vec::new();
        let mut rest = Vec::new();
        for (i, d) in dets.into_iter().enumerate() {
            if i == 0 || iou(&best, &d.bbox) > threshold {
                cluster.push(d);
            } else {
                rest.push(d);
            }
        }
        dets = rest;
        let total: f32 = cluster.iter().map(|d| d.score).sum();
        let mut merged = Detection {
            score: cluster[0].score,
            bbox: [0.0; 4],
            keypoints: [[0.0; 2]; 6],
        };
        for d in &cluster {
            let w = d.score / total;
            for k in 0..4 {
                merged.bbox[k] += d.bbox[k] * w;
            }
            for k in 0..6 {
                merged.keypoints[k][0] += d.keypoints[k][0] * w;
                merged.keypoints[k][1] += d.keypoints[k][1] * w;
            }
        }
        out.push(merged);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anchor_layout() {
        let a = anchors();
        assert_eq!(a.len(), 896);
        assert_eq!(a[0], [0.5 / 16.0, 0.5 / 16.0]);
        assert_eq!(a[2], [1.5 / 16.0, 0.5 / 16.0]);
        assert_eq!(a[512], [0.5 / 8.0, 0.5 / 8.0]);
        assert_eq!(a[895], [7.5 / 8.0, 7.5 / 8.0]);
    }

    #[test]
    fn nms_merges_overlaps_and_keeps_separate_faces() {
        let d = |score, x: f32| Detection {
            score,
            bbox: [x, 0.0, 10.0, 10.0],
            keypoints: [[x, 0.0]; 6],
        };
        let out = weighted_nms(vec![d(0.9, 0.0), d(0.6, 1.0), d(0.8, 50.0)], 0.3);
        assert_eq!(out.len(), 2);
        assert_eq!(out[0].score, 0.9);
        assert!((out[0].bbox[0] - 0.4).abs() < 1e-5);
        assert_eq!(out[1].bbox[0], 50.0);
    }
}
