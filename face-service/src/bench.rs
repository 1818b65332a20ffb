//! `face-service bench`: end-to-end images/s (decode, detect, align, embed, match) one image
//! at a time against the batcher under load from concurrent clients, on a built-in workload of
//! real faces cut from the face-api package's demo photos.

use crate::batcher::{BatchConfig, Batcher};
use crate::gallery::{Gallery, MatchMode};
use crate::image_ops::encode_jpeg;
use crate::models::ModelPaths;
use crate::pipeline::Pipeline;
use anyhow::{bail, Result};
use serde::Serialize;
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    pub images_per_s_unbatched: f64,
    pub images_per_s_batched: f64,
    pub p50_ms: f64,
    pub p99_ms: f64,
    pub speedup: f64,
    pub unbatched_p50_ms: f64,
    pub clients: usize,
    pub max_batch: usize,
    pub max_wait_ms: u64,
    pub mean_batch: f64,
    pub workload_images: usize,
    pub threads: usize,
    pub workers: usize,
}

/// Crops around each face of the demo photos (the face plus its surroundings, like a robot's
/// frame of one person), as JPEGs, and a gallery enrolled from them.
pub fn workload(paths: &ModelPaths, pipeline: &mut Pipeline) -> Result<(Vec<Vec<u8>>, Gallery)> {
    let mut jpegs = Vec::new();
    let mut gallery = Gallery::new(0.55, MatchMode::Nearest);
    for (i, img, faces) in crate::pool::demo_faces(paths, pipeline)? {
        for (k, f) in faces.iter().enumerate() {
            let [x, y, w, h] = f.detection.bbox;
            let side = (w.max(h) * 2.5).max(32.0);
            let (cx, cy) = (x + w / 2.0, y + h / 2.0);
            let x0 = (cx - side / 2.0).clamp(0.0, img.width() as f32 - 1.0) as u32;
            let y0 = (cy - side / 2.0).clamp(0.0, img.height() as f32 - 1.0) as u32;
            let cw = (side as u32).min(img.width() - x0);
            let ch = (side as u32).min(img.height() - y0);
            if cw < 8 || ch < 8 {
                continue;
            }
            let crop = image::imageops::crop_imm(&img, x0, y0, cw, ch).to_image();
            let crop = image::imageops::resize(
                &crop,
                240,
                240 * ch / cw.max(1),
                image::imageops::FilterType::Triangle,
            );
            jpegs.push(encode_jpeg(&crop, 85)?);
            gallery.enrol(&format!("demo{}-{k}", i + 1), f.descriptor.clone());
        }
    }
    if jpegs.is_empty() {
        bail!("no faces found in the demo photos");
    }
    Ok((jpegs, gallery))
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

pub struct BenchOptions {
    pub clients: usize,
    pub duration: Duration,
    pub batch: BatchConfig,
    pub threads: usize,
}

pub fn run(
    paths: &ModelPaths,
    mut pipeline: Pipeline,
    workers: Vec<Pipeline>,
    o: &BenchOptions,
) -> Result<BenchReport> {
    let (jpegs, gallery) = workload(paths, &mut pipeline)?;
    // Warm up, then batch 1.
    for j in jpegs.iter().take(3) {
        pipeline.identify_jpegs(&gallery, &[j]);
    }
    let mut lat = Vec::new();
    let t0 = Instant::now();
    let mut n = 0usize;
    while t0.elapsed() < o.duration {
        let j = &jpegs[n % jpegs.len()];
        let t = Instant::now();
        for r in pipeline.identify_jpegs(&gallery, &[j]) {
            r?;
        }
        lat.push(t.elapsed().as_secs_f64() * 1e3);
        n += 1;
    }
    let unbatched = n as f64 / t0.elapsed().as_secs_f64();
    lat.sort_by(f64::total_cmp);
    let unbatched_p50 = percentile(&lat, 0.5);

    drop(pipeline);
    let batcher = Batcher::spawn(workers, gallery, o.batch);
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let duration = o.duration;
    let clients = o.clients;
    let phase = Instant::now();
    let (count, mut lat) = rt.block_on(async {
        let t0 = Instant::now();
        let mut tasks = Vec::new();
        for c in 0..clients {
            let batcher = batcher.clone();
            let jpegs = jpegs.clone();
            tasks.push(tokio::spawn(async move {
                let mut lat = Vec::new();
                let mut i = c;
                while t0.elapsed() < duration {
                    let t = Instant::now();
                    batcher
                        .identify(c as u32, jpegs[i % jpegs.len()].clone())
                        .await?;
                    lat.push(t.elapsed().as_secs_f64() * 1e3);
                    i += clients;
                }
                anyhow::Ok(lat)
            }));
        }
        let mut all = Vec::new();
        for t in tasks {
            all.extend(t.await??);
        }
        anyhow::Ok((all.len(), all))
    })?;
    // Until the last in-flight request returned, like the batch-1 phase.
    let elapsed = phase.elapsed().as_secs_f64();
    lat.sort_by(f64::total_cmp);
    let batched = count as f64 / elapsed;
    let stats = &batcher.stats;
    let batches = stats
        .batches
        .load(std::sync::atomic::Ordering::Relaxed)
        .max(1);
    let images = stats.images.load(std::sync::atomic::Ordering::Relaxed);
    Ok(BenchReport {
        images_per_s_unbatched: unbatched,
        images_per_s_batched: batched,
        p50_ms: percentile(&lat, 0.5),
        p99_ms: percentile(&lat, 0.99),
        speedup: batched / unbatched.max(1e-9),
        unbatched_p50_ms: unbatched_p50,
        clients: o.clients,
        max_batch: o.batch.max_batch,
        max_wait_ms: o.batch.max_wait.as_millis() as u64,
        mean_batch: images as f64 / batches as f64,
        workload_images: jpegs.len(),
        threads: o.threads,
        workers: o.batch.workers,
    })
}
