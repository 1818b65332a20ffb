//! Plain-Rust NHWC forward pass of FaceRecognitionNet, written straight from the face-api.js / TF ops.
//!
//! Why it exists: it is the independent oracle for the ONNX conversion, so it deliberately shares no
//! code with the graph builder and computes every op literally (conv, + bias, * scale, + offset).
//! Accumulates in f64 so its own rounding is negligible next to ONNX Runtime's.

use anyhow::{ensure, Result};

use super::facerec::{TfWeights, INPUT_SIZE};

/// One image, NHWC without the N: `data[(y * w + x) * c + ch]`.
#[derive(Clone)]
struct Map {
    h: usize,
    w: usize,
    c: usize,
    data: Vec<f32>,
}

impl Map {
    fn zeros(h: usize, w: usize, c: usize) -> Map {
        Map {
            h,
            w,
            c,
            data: vec![0.0; h * w * c],
        }
    }
    fn at(&self, y: usize, x: usize) -> &[f32] {
        let i = (y * self.w + x) * self.c;
        &self.data[i..i + self.c]
    }
}

/// tf.conv2d with explicit top/left padding (TF 'same' for 3x3/1 is 1; 'valid' is 0).
fn conv2d(x: &Map, f: &[f32], k: usize, cout: usize, stride: usize, pad: usize) -> Map {
    let (oh, ow) = (
        (x.h + 2 * pad - k) / stride + 1,
        (x.w + 2 * pad - k) / stride + 1,
    );
    let mut out = Map::zeros(oh, ow, cout);
    let mut acc = vec![0f64; cout];
    for oy in 0..oh {
        for ox in 0..ow {
            acc.iter_mut().for_each(|a| *a = 0.0);
            for ky in 0..k {
                let iy = (oy * stride + ky) as isize - pad as isize;
                if iy < 0 || iy >= x.h as isize {
                    continue;
                }
                for kx in 0..k {
                    let ix = (ox * stride + kx) as isize - pad as isize;
                    if ix < 0 || ix >= x.w as isize {
                        continue;
                    }
                    let px = x.at(iy as usize, ix as usize);
                    // Filter layout [kh, kw, in, out]: the `out` run is contiguous, like `acc`.
                    let base = (ky * k + kx) * x.c * cout;
                    for (ci, &v) in px.iter().enumerate() {
                        let row = &f[base + ci * cout..base + (ci + 1) * cout];
                        let v = f64::from(v);
                        for (a, &wv) in acc.iter_mut().zip(row) {
                            *a += v * f64::from(wv);
                        }
                    }
                }
            }
            let i = (oy * ow + ox) * cout;
            for (o, a) in out.data[i..i + cout].iter_mut().zip(&acc) {
                *o = *a as f32;
            }
        }
    }
    out
}

/// face-api.js `convLayer`: conv2d + bias, then `scale` (x * weights + biases), optional relu.
fn conv_layer(
    w: &TfWeights,
    x: &Map,
    prefix: &str,
    stride: usize,
    same: bool,
    relu: bool,
) -> Result<Map> {
    let f = w.get(&format!("{prefix}/conv/filters"))?;
    ensure!(
        f.shape.len() == 4 && f.shape[0] == f.shape[1] && f.shape[2] == x.c,
        "{prefix}: filters {:?}",
        f.shape
    );
    let (k, cout) = (f.shape[0], f.shape[3]);
    let bias = &w.get_shaped(&format!("{prefix}/conv/bias"), &[cout])?.data;
    let sw = &w
        .get_shaped(&format!("{prefix}/scale/weights"), &[cout])?
        .data;
    let sb = &w
        .get_shaped(&format!("{prefix}/scale/biases"), &[cout])?
        .data;
    let pad = if same {
        // TF 'same' keeps the size at stride 1; for a 3x3 kernel that is 1 pixel on each side.
        ensure!(
            k == 3 && stride == 1,
            "{prefix}: 'same' only implemented for 3x3 stride 1"
        );
        1
    } else {
        ensure!(x.h >= k && x.w >= k, "{prefix}: input too small");
        0
    };
    let mut out = conv2d(x, &f.data, k, cout, stride, pad);
    for px in out.data.chunks_exact_mut(cout) {
        for c in 0..cout {
            let mut v = (px[c] + bias[c]) * sw[c] + sb[c];
            if relu {
                v = v.max(0.0);
            }
            px[c] = v;
        }
    }
    Ok(out)
}

/// tf.maxPool / tf.avgPool with 'valid' padding.
fn pool(x: &Map, k: usize, stride: usize, max: bool) -> Map {
    let (oh, ow) = ((x.h - k) / stride + 1, (x.w - k) / stride + 1);
    let mut out = Map::zeros(oh, ow, x.c);
    for oy in 0..oh {
        for ox in 0..ow {
            let i = (oy * ow + ox) * x.c;
            let o = &mut out.data[i..i + x.c];
            o.iter_mut()
                .for_each(|v| *v = if max { f32::NEG_INFINITY } else { 0.0 });
            for ky in 0..k {
                for kx in 0..k {
                    let px = x.at(oy * stride + ky, ox * stride + kx);
                    for (ov, &pv) in o.iter_mut().zip(px) {
                        *ov = if max { ov.max(pv) } else { *ov + pv };
                    }
                }
            }
            if !max {
                o.iter_mut().for_each(|v| *v /= (k * k) as f32);
            }
        }
    }
    out
}

fn residual(w: &TfWeights, x: Map, block: &str) -> Result<Map> {
    let out = conv_layer(w, &x, &format!("{block}/conv1"), 1, true, true)?;
    let mut out = conv_layer(w, &out, &format!("{block}/conv2"), 1, true, false)?;
    ensure!(out.data.len() == x.data.len(), "{block}: shape mismatch");
    for (o, &v) in out.data.iter_mut().zip(&x.data) {
        *o = (*o + v).max(0.0);
    }
    Ok(out)
}

fn residual_down(w: &TfWeights, x: Map, block: &str) -> Result<Map> {
    let out = conv_layer(w, &x, &format!("{block}/conv1"), 2, false, true)?;
    let mut out = conv_layer(w, &out, &format!("{block}/conv2"), 1, true, false)?;
    let pooled = pool(&x, 2, 2, false);
    if (pooled.h, pooled.w) != (out.h, out.w) {
        // tf.concat a zero row at the bottom, then a zero column at the right.
        let mut grown = Map::zeros(out.h + 1, out.w + 1, out.c);
        for y in 0..out.h {
            let dst = y * grown.w * out.c;
            grown.data[dst..dst + out.w * out.c]
                .copy_from_slice(&out.data[y * out.w * out.c..(y + 1) * out.w * out.c]);
        }
        out = grown;
    }
    ensure!(
        (pooled.h, pooled.w) == (out.h, out.w) && pooled.c <= out.c,
        "{block}: cannot match shortcut"
    );
    // Shortcut channels beyond pooled.c are the concatenated zeros, so they add nothing.
    for (o, p) in out
        .data
        .chunks_exact_mut(out.c)
        .zip(pooled.data.chunks_exact(pooled.c))
    {
        for (c, ov) in o.iter_mut().enumerate() {
            let pv = if c < p.len() { p[c] } else { 0.0 };
            *ov = (*ov + pv).max(0.0);
        }
    }
    Ok(out)
}

/// Descriptor (128 floats, not normalized) for one normalized 150x150x3 HWC image.
pub fn forward(w: &TfWeights, input_hwc: &[f32]) -> Result<Vec<f32>> {
    let n = INPUT_SIZE * INPUT_SIZE * 3;
    ensure!(
        input_hwc.len() == n,
        "input has {} floats, expected {n}",
        input_hwc.len()
    );
    let x = Map {
        h: INPUT_SIZE,
        w: INPUT_SIZE,
        c: 3,
        data: input_hwc.to_vec(),
    };
    let x = conv_layer(w, &x, "conv32_down", 2, false, true)?;
    let mut x = pool(&x, 3, 2, true);
    x = residual(w, x, "conv32_1")?;
    x = residual(w, x, "conv32_2")?;
    x = residual(w, x, "conv32_3")?;
    x = residual_down(w, x, "conv64_down")?;
    x = residual(w, x, "conv64_1")?;
    x = residual(w, x, "conv64_2")?;
    x = residual(w, x, "conv64_3")?;
    x = residual_down(w, x, "conv128_down")?;
    x = residual(w, x, "conv128_1")?;
    x = residual(w, x, "conv128_2")?;
    x = residual_down(w, x, "conv256_down")?;
    x = residual(w, x, "conv256_1")?;
    x = residual(w, x, "conv256_2")?;
    x = residual_down(w, x, "conv256_down_out")?;

    // mean over H, W
    let mut mean = vec![0f64; x.c];
    for px in x.data.chunks_exact(x.c) {
        mean.iter_mut()
            .zip(px)
            .for_each(|(m, &v)| *m += f64::from(v));
    }
    let count = (x.h * x.w) as f64;
    let fc = w.get("fc")?;
    ensure!(
        fc.shape.len() == 2 && fc.shape[0] == x.c,
        "fc has shape {:?}, expected [{}, _]",
        fc.shape,
        x.c
    );
    let dout = fc.shape[1];
    let mut out = vec![0f64; dout];
    for (i, m) in mean.iter().enumerate() {
        let g = (m / count) as f32; // tf.mean yields float32 before matMul
        for (o, &wv) in out.iter_mut().zip(&fc.data[i * dout..(i + 1) * dout]) {
            *o += f64::from(g) * f64::from(wv);
        }
    }
    Ok(out.into_iter().map(|v| v as f32).collect())
}
