//! The generated image pool: real faces cut from the face-api package's demo photos,
//! composited into synthetic room backgrounds with varied scale, position, blur, brightness,
//! noise and JPEG quality, one set of frames for every (location, subset of people). Also the
//! gallery those people enrol from, and the recorded outcomes of running every frame through
//! the real pipeline.

use crate::detector::{LEFT_EYE, RIGHT_EYE};
use crate::embedder::distance;
use crate::gallery::Gallery;
use crate::image_ops::{encode_jpeg, load_image};
use crate::models::{ModelPaths, DEMO_PHOTOS};
use crate::pipeline::Pipeline;
use anyhow::{bail, Context, Result};
use image::{Rgb, RgbImage};
use protocol::pool::{write_manifest, PoolFrame};
use protocol::PersonId;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// Bumped whenever the generator makes other pixels from the same seed: a pool in the cache
/// from another version is generated again.
pub const GENERATOR_VERSION: u32 = 2;
const VERSION_FILE: &str = "generator-version";

/// Whether `dir` holds a whole pool made by this generator.
pub fn is_current(dir: &Path) -> bool {
    dir.join("manifest.csv").is_file()
        && std::fs::read_to_string(dir.join(VERSION_FILE))
            .is_ok_and(|v| v.trim() == GENERATOR_VERSION.to_string())
}

pub const FRAME_W: u32 = 320;
pub const FRAME_H: u32 = 240;

#[derive(Debug, Clone)]
pub struct PoolSpec {
    pub people: Vec<PersonId>,
    pub locations: u16,
    /// Frames per (location, subset of people).
    pub per_key: usize,
    pub seed: u64,
}

impl Default for PoolSpec {
    fn default() -> Self {
        PoolSpec {
            people: ["alice", "bob", "carol", "dave"]
                .iter()
                .map(|n| PersonId(n.to_string()))
                .collect(),
            locations: 8,
            per_key: 3,
            seed: 7,
        }
    }
}

/// A face to paste: the photo region around it and where its eyes are in that region.
struct FaceSource {
    crop: RgbImage,
    eyes: [[f32; 2]; 2],
    origin: String,
}

/// Where a face is cut from a demo photo: whole pixels, so that the cut is the same wherever it
/// is made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cut {
    /// Demo photo index (`demo/sample{photo + 1}.jpg`) and the face's rank in the detector's
    /// output when it was chosen.
    pub photo: usize,
    pub face: usize,
    /// x, y, width, height in the photo.
    pub rect: [u32; 4],
    /// Right and left eye in the crop.
    pub eyes: [[u32; 2]; 2],
}

/// The default pool's four faces, as [`choose_cuts`] chose them from the demo photos. Pinned,
/// because the detector's last bits differ between machines (ONNX Runtime's CPU kernels, libm's
/// `exp`): a keypoint on a rounding edge, or two faces ranked nearly alike, would otherwise make
/// another pool elsewhere. A test checks that the detector still chooses these.
pub const DEFAULT_CUTS: [Cut; 4] = [
    Cut::new(2, 1, [943, 131, 488, 488], [[178, 185], [282, 211]]),
    Cut::new(5, 1, [1026, 233, 472, 472], [[198, 191], [296, 198]]),
    Cut::new(5, 0, [131, 427, 440, 440], [[191, 180], [284, 169]]),
    Cut::new(5, 2, [1356, 204, 468, 468], [[171, 176], [265, 192]]),
];

impl Cut {
    const fn new(photo: usize, face: usize, rect: [u32; 4], eyes: [[u32; 2]; 2]) -> Cut {
        Cut {
            photo,
            face,
            rect,
            eyes,
        }
    }
}

/// Each demo photo with the faces the pipeline finds in it.
pub fn demo_faces(
    paths: &ModelPaths,
    pipeline: &mut Pipeline,
) -> Result<Vec<(usize, RgbImage, Vec<crate::pipeline::FoundFace>)>> {
    let mut out = Vec::new();
    for i in 0..DEMO_PHOTOS {
        let img = load_image(&paths.demo_photo(i))?;
        let faces = pipeline
            .describe_images(&[Ok(img.clone())])
            .pop()
            .unwrap_or_else(|| Ok(Vec::new()))?;
        out.push((i, img, faces));
    }
    Ok(out)
}

/// The clearest faces of the demo photos, `n` of them, all of different people (descriptors at
/// least 0.6 apart), most clear first: a face's eye distance times its score ranks it.
pub fn choose_cuts(paths: &ModelPaths, pipeline: &mut Pipeline, n: usize) -> Result<Vec<Cut>> {
    let mut candidates = Vec::new();
    for (i, img, faces) in demo_faces(paths, pipeline)? {
        for (k, f) in faces.into_iter().enumerate() {
            let clarity = crate::pipeline::eye_distance(&f.detection) * f.detection.score;
            candidates.push((clarity, i, k, f, img.dimensions()));
        }
    }
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut chosen: Vec<(Vec<f32>, Cut)> = Vec::new();
    for (_, photo, face, f, (iw, ih)) in candidates {
        if chosen.len() == n {
            break;
        }
        if chosen.iter().any(|(d, _)| distance(d, &f.descriptor) < 0.6) {
            continue;
        }
        let [x, y, w, h] = f.detection.bbox.map(f32::round);
        let side = w.max(h) * 2.0;
        let (cx, cy) = (x + w / 2.0, y + h / 2.0);
        let x0 = ((cx - side / 2.0).max(0.0) as u32).min(iw - 1);
        let y0 = ((cy - side / 2.0).max(0.0) as u32).min(ih - 1);
        let cw = (side as u32).min(iw - x0);
        let ch = (side as u32).min(ih - y0);
        if cw < 8 || ch < 8 {
            continue;
        }
        let eye = |p: [f32; 2]| {
            [
                (p[0].round().max(0.0) as u32).saturating_sub(x0),
                (p[1].round().max(0.0) as u32).saturating_sub(y0),
            ]
        };
        let kp = f.detection.keypoints;
        chosen.push((
            f.descriptor,
            Cut {
                photo,
                face,
                rect: [x0, y0, cw, ch],
                eyes: [eye(kp[RIGHT_EYE]), eye(kp[LEFT_EYE])],
            },
        ));
    }
    if chosen.len() < n {
        bail!(
            "the demo photos hold only {} distinct clear faces; {n} people asked for",
            chosen.len()
        );
    }
    Ok(chosen.into_iter().map(|(_, c)| c).collect())
}

/// The faces for `n` people: the pinned cuts for up to four (the choice is greedy, so the first
/// n of four are the n it would choose), the detector's choice beyond.
fn face_sources(paths: &ModelPaths, pipeline: &mut Pipeline, n: usize) -> Result<Vec<FaceSource>> {
    let cuts = if n <= DEFAULT_CUTS.len() {
        DEFAULT_CUTS[..n].to_vec()
    } else {
        choose_cuts(paths, pipeline, n)?
    };
    cuts.iter()
        .map(|c| {
            let img = load_image(&paths.demo_photo(c.photo))?;
            let [x0, y0, w, h] = c.rect;
            if x0 + w > img.width() || y0 + h > img.height() {
                bail!(
                    "demo photo {} is smaller than the pinned cut {c:?}",
                    c.photo + 1
                );
            }
            Ok(FaceSource {
                crop: image::imageops::crop_imm(&img, x0, y0, w, h).to_image(),
                eyes: c.eyes.map(|e| e.map(|v| v as f32)),
                origin: format!(
                    "demo/sample{}.jpg face {} at {x0},{y0} {w}x{h}",
                    c.photo + 1,
                    c.face
                ),
            })
        })
        .collect()
}

/// A room: wall and floor in the location's colours, a door, a window, furniture, noise.
fn background(location: u16, rng: &mut ChaCha8Rng) -> RgbImage {
    let hue = |k: u32| ((location as u32 * 67 + k * 29) % 160 + 60) as f32;
    let wall = [hue(0), hue(1), hue(2)];
    let floor = [hue(3) * 0.6, hue(4) * 0.5, hue(5) * 0.4];
    let horizon = FRAME_H as f32 * rng.gen_range(0.55..0.7);
    let mut img = RgbImage::from_fn(FRAME_W, FRAME_H, |_, y| {
        let c = if (y as f32) < horizon { wall } else { floor };
        let shade = 1.0 - 0.25 * (y as f32 / FRAME_H as f32);
        Rgb([
            (c[0] * shade) as u8,
            (c[1] * shade) as u8,
            (c[2] * shade) as u8,
        ])
    });
    for _ in 0..rng.gen_range(2..5) {
        let w = rng.gen_range(30..110);
        let h = rng.gen_range(20..90);
        let x = rng.gen_range(0..FRAME_W - w);
        let y = rng.gen_range(0..FRAME_H - h);
        let c = Rgb([rng.gen(), rng.gen(), rng.gen()]);
        for yy in y..y + h {
            for xx in x..x + w {
                img.put_pixel(xx, yy, c);
            }
        }
    }
    img
}

/// Pastes `src` scaled so its eyes are `eye_px` apart, centred at (cx, cy), through a soft
/// elliptical mask, with a brightness factor.
fn paste_face(dst: &mut RgbImage, src: &FaceSource, eye_px: f32, cx: f32, cy: f32, gain: f32) {
    let e = src.eyes;
    let src_eye = ((e[1][0] - e[0][0]).powi(2) + (e[1][1] - e[0][1]).powi(2))
        .sqrt()
        .max(1.0);
    let s = eye_px / src_eye;
    let (sw, sh) = (src.crop.width() as f32 * s, src.crop.height() as f32 * s);
    let scaled = image::imageops::resize(
        &src.crop,
        sw.max(1.0) as u32,
        sh.max(1.0) as u32,
        image::imageops::FilterType::Triangle,
    );
    let x0 = cx - sw / 2.0;
    let y0 = cy - sh / 2.0;
    for (x, y, p) in scaled.enumerate_pixels() {
        let (dx, dy) = ((x as f32 + x0) as i64, (y as f32 + y0) as i64);
        if dx < 0 || dy < 0 || dx >= dst.width() as i64 || dy >= dst.height() as i64 {
            continue;
        }
        let nx = (x as f32 / sw - 0.5) * 2.0;
        let ny = (y as f32 / sh - 0.5) * 2.0;
        let r = (nx * nx / 0.8 + ny * ny).sqrt();
        let alpha = ((1.0 - r) / 0.25).clamp(0.0, 1.0);
        if alpha <= 0.0 {
            continue;
        }
        let d = dst.get_pixel_mut(dx as u32, dy as u32);
        for c in 0..3 {
            let v = (p[c] as f32 * gain).min(255.0);
            d[c] = (d[c] as f32 * (1.0 - alpha) + v * alpha) as u8;
        }
    }
}

fn degrade(img: &mut RgbImage, rng: &mut ChaCha8Rng) {
    let sigma = rng.gen_range(0.0..1.4f32);
    if sigma > 0.3 {
        *img = crate::exact_blur::blur(img, sigma);
    }
    let noise = rng.gen_range(0.0..10.0f32);
    for p in img.pixels_mut() {
        for c in 0..3 {
            let n: f32 = (rng.gen::<f32>() - 0.5) * 2.0 * noise;
            p[c] = (p[c] as f32 + n).clamp(0.0, 255.0) as u8;
        }
    }
}

/// Every subset of `people`, smallest first.
fn subsets(people: &[PersonId]) -> Vec<Vec<PersonId>> {
    let mut out: Vec<Vec<PersonId>> = (0..1u32 << people.len())
        .map(|mask| {
            let mut s: Vec<PersonId> = people
                .iter()
                .enumerate()
                .filter(|(i, _)| mask & (1 << i) != 0)
                .map(|(_, p)| p.clone())
                .collect();
            s.sort();
            s
        })
        .collect();
    out.sort_by_key(|s| s.len());
    out
}

pub struct PoolSummary {
    pub frames: usize,
    pub sources: Vec<(PersonId, String)>,
}

/// Writes `<dir>/manifest.csv`, `<dir>/frames/*.jpg`, `<dir>/gallery/<person>/*.jpg` and
/// `<dir>/sources.txt` (which demo face each person is).
pub fn generate(
    paths: &ModelPaths,
    pipeline: &mut Pipeline,
    spec: &PoolSpec,
    dir: &Path,
) -> Result<PoolSummary> {
    if spec.people.len() > 6 {
        bail!("the generated pool supports at most 6 people (all subsets are rendered)");
    }
    let sources = face_sources(paths, pipeline, spec.people.len())?;
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let tmp = dir.with_extension(format!("partial-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(tmp.join("frames"))?;

    for (person, src) in spec.people.iter().zip(&sources) {
        let gdir = tmp.join("gallery").join(&person.0);
        std::fs::create_dir_all(&gdir)?;
        for k in 0..3 {
            let mut img = RgbImage::from_pixel(200, 200, Rgb([128, 128, 128]));
            paste_face(&mut img, src, 60.0, 100.0, 100.0, [1.0, 0.85, 1.15][k]);
            std::fs::write(gdir.join(format!("enrol{k}.jpg")), encode_jpeg(&img, 92)?)?;
        }
    }

    let mut frames = Vec::new();
    for location in 0..spec.locations {
        for set in subsets(&spec.people) {
            for k in 0..spec.per_key {
                let mut img = background(location, &mut rng);
                let slot = FRAME_W as f32 / set.len().max(1) as f32;
                for (j, person) in set.iter().enumerate() {
                    let i = spec.people.iter().position(|p| p == person).unwrap();
                    let eye_px = rng.gen_range(12.0..30.0f32).min(slot * 0.3);
                    let cx = slot * (j as f32 + 0.5) + rng.gen_range(-0.15..0.15) * slot;
                    let cy = rng.gen_range(0.3..0.6) * FRAME_H as f32;
                    paste_face(
                        &mut img,
                        &sources[i],
                        eye_px,
                        cx,
                        cy,
                        rng.gen_range(0.6..1.3),
                    );
                }
                degrade(&mut img, &mut rng);
                let names: Vec<&str> = set.iter().map(|p| p.0.as_str()).collect();
                let who = if names.is_empty() {
                    "nobody".to_string()
                } else {
                    names.join("+")
                };
                let file = format!("frames/l{location}_{who}_{k}.jpg");
                let quality = rng.gen_range(35..92);
                std::fs::write(tmp.join(&file), encode_jpeg(&img, quality)?)?;
                frames.push(PoolFrame {
                    location,
                    people: set.clone(),
                    file,
                });
            }
        }
    }
    std::fs::write(tmp.join("manifest.csv"), write_manifest(&frames))?;
    let source_list: Vec<(PersonId, String)> = spec
        .people
        .iter()
        .cloned()
        .zip(sources.iter().map(|s| s.origin.clone()))
        .collect();
    let text: String = source_list
        .iter()
        .map(|(p, o)| format!("{} = {o}\n", p.0))
        .collect();
    std::fs::write(tmp.join("sources.txt"), text)?;
    std::fs::write(tmp.join(VERSION_FILE), format!("{GENERATOR_VERSION}\n"))?;
    let _ = std::fs::remove_dir_all(dir);
    if let Err(e) = std::fs::rename(&tmp, dir) {
        // Another process installed the same pool first: keep theirs.
        let _ = std::fs::remove_dir_all(&tmp);
        if !is_current(dir) {
            return Err(e).with_context(|| format!("installing the pool at {}", dir.display()));
        }
    }
    Ok(PoolSummary {
        frames: frames.len(),
        sources: source_list,
    })
}

/// Ensures the default pool exists (generating it on first use).
pub fn ensure_default(paths: &ModelPaths, pipeline: &mut Pipeline) -> Result<()> {
    if is_current(&paths.pool_dir()) {
        return Ok(());
    }
    tracing::info!(dir = %paths.pool_dir().display(), "generating the image pool");
    generate(paths, pipeline, &PoolSpec::default(), &paths.pool_dir())?;
    Ok(())
}

/// Enrols the pool's gallery.
pub fn pool_gallery(
    pipeline: &mut Pipeline,
    gallery_dir: &Path,
    threshold: f32,
) -> Result<Gallery> {
    let people = crate::dataset::list_people(gallery_dir)?;
    let mut g = Gallery::new(threshold, crate::gallery::MatchMode::Nearest);
    crate::eval::enrol(pipeline, &people, &mut g)?;
    Ok(g)
}
