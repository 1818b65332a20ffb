//! Converts FaceRecognitionNet to ONNX, runs it through ONNX Runtime and checks it against the
//! independent plain-Rust reference. The weights and the ORT library come from the project's own
//! provisioning (`ModelPaths::fetch`, idempotent; the registries must be reachable once).

use std::time::Instant;

use anyhow::{anyhow, Context, Result};
use face_service::onnx::{reference, to_onnx, TfWeights, DESCRIPTOR_LEN, INPUT_SIZE};

const BATCH: usize = 2;

/// Deterministic inputs in [-0.5, 0.5] (Numerical Recipes LCG; no rand dependency in tests).
fn lcg_image(seed: u32) -> Vec<f32> {
    let mut s = seed;
    (0..INPUT_SIZE * INPUT_SIZE * 3)
        .map(|_| {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / (1u32 << 24) as f32 - 0.5
        })
        .collect()
}

fn hwc_to_chw(hwc: &[f32]) -> Vec<f32> {
    let hw = INPUT_SIZE * INPUT_SIZE;
    let mut chw = vec![0f32; hwc.len()];
    for (p, px) in hwc.chunks_exact(3).enumerate() {
        for c in 0..3 {
            chw[c * hw + p] = px[c];
        }
    }
    chw
}

fn max_abs(v: &[f32]) -> f32 {
    v.iter().fold(0f32, |m, x| m.max(x.abs()))
}

#[test]
fn facerec_onnx_matches_reference() -> Result<()> {
    let paths = face_service::ModelPaths::new(None);
    paths.fetch()?;
    let dir = paths.face_api_model_dir();
    let dylib = paths.ort_library();
    let manifest =
        std::fs::read_to_string(dir.join("face_recognition_model-weights_manifest.json"))
            .with_context(|| format!("reading manifest in {}", dir.display()))?;
    let bin = std::fs::read(dir.join("face_recognition_model.bin"))?;
    let weights = TfWeights::load(&manifest, &bin)?;
    let model = to_onnx(&weights)?;
    println!(
        "ONNX model: {} bytes, {} weight tensors",
        model.len(),
        weights.len()
    );

    let images: Vec<Vec<f32>> = (0..BATCH as u32)
        .map(|i| lcg_image(0x9e37_79b9 ^ i))
        .collect();
    let mut refs = Vec::new();
    for img in &images {
        let t = Instant::now();
        refs.push(reference::forward(&weights, img)?);
        println!(
            "reference forward: {:.1} ms",
            t.elapsed().as_secs_f64() * 1e3
        );
    }

    let env = ort::init_from(&dylib)
        .map_err(|e| anyhow!("{e}"))?
        .build()?;
    let mut session = ort::session::Session::builder(&env)?
        .with_intra_threads(1)
        .map_err(|e| anyhow!("{e}"))?
        .with_intra_op_spinning(false)
        .map_err(|e| anyhow!("{e}"))?
        .commit_from_memory(&model)?;
    let input: Vec<f32> = images.iter().flat_map(|img| hwc_to_chw(img)).collect();
    let tensor = ort::value::Tensor::from_array(([BATCH, 3, INPUT_SIZE, INPUT_SIZE], input))?;
    let outputs = session.run(ort::inputs!["input" => tensor])?;
    let (shape, got) = outputs["descriptor"].try_extract_tensor::<f32>()?;
    assert_eq!(&shape[..], &[BATCH as i64, DESCRIPTOR_LEN as i64]);

    for (i, r) in refs.iter().enumerate() {
        let o = &got[i * DESCRIPTOR_LEN..(i + 1) * DESCRIPTOR_LEN];
        let diff = o.iter().zip(r).fold(0f32, |m, (a, b)| m.max((a - b).abs()));
        let tol = 1e-4 * max_abs(r).max(1.0);
        println!(
            "image {i}: max|ref| = {:.4}, max|ort - ref| = {diff:.3e} (tol {tol:.1e})",
            max_abs(r)
        );
        assert!(
            diff <= tol,
            "image {i}: ONNX differs from reference by {diff}"
        );
    }
    let spread = refs[0]
        .iter()
        .zip(&refs[1])
        .fold(0f32, |m, (a, b)| m.max((a - b).abs()));
    println!("max|desc0 - desc1| = {spread:.4}");
    assert!(
        spread > 1e-3,
        "descriptors of different inputs are identical ({spread})"
    );
    Ok(())
}
