//! `face-service eval`: enrol a gallery, identify probes, and report rank-1 accuracy and the
//! error rates at the gallery's threshold.

use crate::dataset::PersonPhotos;
use crate::gallery::Gallery;
use crate::image_ops::load_image;
use crate::pipeline::{best_face, Pipeline};
use anyhow::Result;
use serde::Serialize;
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    pub probes: usize,
    /// Over probes whose person is enrolled: the nearest person is the right one.
    pub rank1: f64,
    /// Over all probes: matched to the wrong person, or a non-enrolled face accepted.
    pub false_accept: f64,
    /// Over probes whose person is enrolled: not accepted as anyone (or no face found).
    /// `faces_per_s`: faces found per second of pipeline time over the probes.
    pub false_reject: f64,
    pub faces_per_s: f64,
    pub threshold: f32,
    pub enrolled_people: usize,
    pub enrolled_photos: usize,
    pub probes_without_face: usize,
    /// Largest distance between a probe and its own person, smallest to any other person.
    pub same_person_max: f32,
    pub other_person_min: f32,
}

struct Timer {
    faces: usize,
    spent: Duration,
}

fn describe(
    pipeline: &mut Pipeline,
    path: &std::path::Path,
    timer: &mut Timer,
) -> Result<Option<crate::pipeline::FoundFace>> {
    let img = load_image(path);
    // The pipeline's time only (reading the file is not the service's cost).
    let t0 = Instant::now();
    let faces = pipeline
        .describe_images(std::slice::from_ref(&img))
        .pop()
        .unwrap_or_else(|| Ok(Vec::new()));
    timer.spent += t0.elapsed();
    // An unreadable photo counts as one without a face; it does not end the evaluation.
    let faces = match faces {
        Ok(f) => f,
        Err(e) => {
            tracing::warn!(photo = %path.display(), error = %e, "unreadable photo");
            Vec::new()
        }
    };
    timer.faces += faces.len();
    Ok(best_face(faces))
}

/// Enrols `gallery` into `into` (which carries the threshold and match mode).
pub fn enrol(
    pipeline: &mut Pipeline,
    people: &[PersonPhotos],
    into: &mut Gallery,
) -> Result<usize> {
    let mut timer = Timer {
        faces: 0,
        spent: Duration::ZERO,
    };
    let mut n = 0;
    for person in people {
        for photo in &person.photos {
            match describe(pipeline, photo, &mut timer)? {
                Some(face) => {
                    into.enrol(&person.name, face.descriptor);
                    n += 1;
                }
                None => tracing::warn!(photo = %photo.display(), "no face found; not enrolled"),
            }
        }
    }
    Ok(n)
}

pub fn evaluate(
    pipeline: &mut Pipeline,
    gallery_people: &[PersonPhotos],
    probe_people: &[PersonPhotos],
    mut gallery: Gallery,
    progress: &dyn Fn(usize),
) -> Result<EvalReport> {
    let mut timer = Timer {
        faces: 0,
        spent: Duration::ZERO,
    };
    let enrolled_photos = enrol(pipeline, gallery_people, &mut gallery)?;
    let names = gallery.names();
    let (mut probes, mut known, mut rank1, mut fa, mut fr, mut no_face) = (0, 0, 0, 0, 0, 0);
    let mut same_max = 0.0f32;
    let mut other_min = f32::INFINITY;
    for person in probe_people {
        let enrolled = names.contains(&person.name);
        for photo in &person.photos {
            probes += 1;
            progress(probes);
            known += enrolled as usize;
            let Some(face) = describe(pipeline, photo, &mut timer)? else {
                no_face += 1;
                fr += enrolled as usize;
                continue;
            };
            let m = gallery.identify(&face.descriptor);
            if enrolled && m.nearest.as_deref() == Some(person.name.as_str()) {
                rank1 += 1;
            }
            match m.person.as_deref() {
                Some(p) if p == person.name => {}
                Some(_) => fa += 1,
                None => fr += enrolled as usize,
            }
            for p in &gallery.people {
                let d = p
                    .descriptors
                    .iter()
                    .map(|e| crate::embedder::distance(e, &face.descriptor))
                    .fold(f32::INFINITY, f32::min);
                if p.name == person.name {
                    same_max = same_max.max(d);
                } else {
                    other_min = other_min.min(d);
                }
            }
        }
    }
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    Ok(EvalReport {
        probes,
        rank1: ratio(rank1, known),
        false_accept: ratio(fa, probes),
        false_reject: ratio(fr, known),
        faces_per_s: timer.faces as f64 / timer.spent.as_secs_f64().max(1e-9),
        threshold: gallery.threshold,
        enrolled_people: names.len(),
        enrolled_photos,
        probes_without_face: no_face,
        same_person_max: same_max,
        other_person_min: other_min,
    })
}
