//! face-api.js FaceRecognitionNet (a dlib-style ResNet-34 variant, 150x150 -> 128-D) converted from its
//! TF.js weights into an ONNX graph.
//!
//! The graph folds each `scale` layer into the preceding conv (W' = W*s, b' = b*s + offset), which the
//! literal reference in [`super::reference`] does not, so the test compares two independent derivations.

use std::collections::HashMap;

use anyhow::{bail, ensure, Context, Result};
use serde::Deserialize;

use super::proto::{Attribute, Dim, Graph, Model, Node, TensorProto, ValueInfo, DT_FLOAT};

pub const INPUT_SIZE: usize = 150;
/// Per-channel RGB mean the caller subtracts before dividing by [`DIVISOR`] (face-api.js `normalize`).
pub const MEAN_RGB: [f32; 3] = [122.782, 117.001, 104.298];
pub const DIVISOR: f32 = 255.0;
pub const DESCRIPTOR_LEN: usize = 128;

/// A dequantized TF.js weight: row-major `data` with TF's `shape` (filters are [kh, kw, in, out]).
#[derive(Debug, Clone)]
pub struct Tensor {
    pub shape: Vec<usize>,
    pub data: Vec<f32>,
}

/// All tensors of a TF.js weights manifest, by name.
#[derive(Debug, Clone)]
pub struct TfWeights {
    tensors: HashMap<String, Tensor>,
}

#[derive(Deserialize)]
struct Group {
    // "paths" is ignored: the caller passes the shards already concatenated.
    weights: Vec<Spec>,
}

#[derive(Deserialize)]
struct Spec {
    name: String,
    shape: Vec<usize>,
    dtype: String,
    quantization: Option<Quant>,
}

#[derive(Deserialize)]
struct Quant {
    dtype: String,
    scale: f64,
    min: f64,
}

impl TfWeights {
    /// Parses the manifest and decodes `bin` (all shards of all groups, concatenated in manifest order).
    pub fn load(manifest_json: &str, bin: &[u8]) -> Result<TfWeights> {
        let groups: Vec<Group> =
            serde_json::from_str(manifest_json).context("parsing TF.js weights manifest")?;
        let mut tensors = HashMap::new();
        let mut off = 0usize;
        for spec in groups.into_iter().flat_map(|g| g.weights) {
            ensure!(
                spec.dtype == "float32",
                "tensor {}: unsupported dtype {}",
                spec.name,
                spec.dtype
            );
            let n: usize = spec.shape.iter().product();
            let width = match &spec.quantization {
                None => 4,
                Some(q) if q.dtype == "uint8" => 1,
                Some(q) => bail!(
                    "tensor {}: unsupported quantization dtype {}",
                    spec.name,
                    q.dtype
                ),
            };
            let bytes = bin.get(off..off + n * width).with_context(|| {
                format!(
                    "tensor {} needs bytes {}..{} but the bin has only {}",
                    spec.name,
                    off,
                    off + n * width,
                    bin.len()
                )
            })?;
            off += n * width;
            let data: Vec<f32> = match &spec.quantization {
                // Same arithmetic as tfjs `decodeWeights`: computed in f64, stored as f32.
                Some(q) => bytes
                    .iter()
                    .map(|&b| (f64::from(b) * q.scale + q.min) as f32)
                    .collect(),
                None => bytes
                    .chunks_exact(4)
                    .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                    .collect(),
            };
            let name = spec.name;
            ensure!(
                !tensors.contains_key(&name),
                "tensor {name} appears twice in the manifest"
            );
            tensors.insert(
                name,
                Tensor {
                    shape: spec.shape,
                    data,
                },
            );
        }
        ensure!(
            off == bin.len(),
            "manifest describes {off} bytes but the bin has {}",
            bin.len()
        );
        Ok(TfWeights { tensors })
    }

    pub fn get(&self, name: &str) -> Result<&Tensor> {
        self.tensors
            .get(name)
            .with_context(|| format!("weight tensor {name} is missing"))
    }

    /// [`Self::get`] plus a shape check, so a wrong model fails with a clear message, not a panic.
    pub fn get_shaped(&self, name: &str, shape: &[usize]) -> Result<&Tensor> {
        let t = self.get(name)?;
        ensure!(
            t.shape == shape,
            "weight tensor {name} has shape {:?}, expected {shape:?}",
            t.shape
        );
        Ok(t)
    }

    pub fn len(&self) -> usize {
        self.tensors.len()
    }

    pub fn is_empty(&self) -> bool {
        self.tensors.is_empty()
    }
}

/// A value in the graph being built, with its static channel count and (square) spatial size.
struct Val {
    name: String,
    c: usize,
    hw: usize,
}

struct Builder<'w> {
    w: &'w TfWeights,
    graph: Graph,
    counter: usize,
}

impl Builder<'_> {
    /// Adds a single-output node and returns its output name (unique through the counter).
    fn node(
        &mut self,
        tag: &str,
        op: &str,
        inputs: Vec<String>,
        attributes: Vec<Attribute>,
    ) -> String {
        self.counter += 1;
        let name = format!("{tag}/{op}_{}", self.counter);
        self.graph.nodes.push(Node {
            inputs,
            outputs: vec![name.clone()],
            name: name.clone(),
            op_type: op.into(),
            attributes,
        });
        name
    }

    /// TF `convLayer` with the scale folded in: Conv(W*s, b*s + offset) [+ Relu].
    fn conv(
        &mut self,
        x: &Val,
        prefix: &str,
        stride: usize,
        pad: usize,
        relu: bool,
    ) -> Result<Val> {
        let f = self.w.get(&format!("{prefix}/conv/filters"))?;
        ensure!(
            f.shape.len() == 4 && f.shape[0] == f.shape[1],
            "{prefix}: filters shape {:?}",
            f.shape
        );
        let (k, cin, cout) = (f.shape[0], f.shape[2], f.shape[3]);
        ensure!(
            cin == x.c,
            "{prefix}: filters expect {cin} input channels, got {}",
            x.c
        );
        let b = &self
            .w
            .get_shaped(&format!("{prefix}/conv/bias"), &[cout])?
            .data;
        let s = &self
            .w
            .get_shaped(&format!("{prefix}/scale/weights"), &[cout])?
            .data;
        let o = &self
            .w
            .get_shaped(&format!("{prefix}/scale/biases"), &[cout])?
            .data;
        ensure!(
            x.hw + 2 * pad >= k,
            "{prefix}: input {} too small for kernel {k}",
            x.hw
        );

        // [kh, kw, in, out] -> [out, in, kh, kw], scaled per output channel.
        let mut wt = vec![0f32; f.data.len()];
        for ky in 0..k {
            for kx in 0..k {
                for ci in 0..cin {
                    for co in 0..cout {
                        wt[((co * cin + ci) * k + ky) * k + kx] =
                            f.data[((ky * k + kx) * cin + ci) * cout + co] * s[co];
                    }
                }
            }
        }
        let bias: Vec<f32> = (0..cout).map(|c| b[c] * s[c] + o[c]).collect();
        let (wn, bn) = (format!("{prefix}/W"), format!("{prefix}/B"));
        self.graph
            .initializers
            .push(TensorProto::f32(&wn, &[cout, cin, k, k], wt));
        self.graph
            .initializers
            .push(TensorProto::f32(&bn, &[cout], bias));
        let (p, st, kk) = (pad as i64, stride as i64, k as i64);
        let attrs = vec![
            Attribute::ints("kernel_shape", &[kk, kk]),
            Attribute::ints("strides", &[st, st]),
            Attribute::ints("pads", &[p, p, p, p]),
        ];
        let mut name = self.node(prefix, "Conv", vec![x.name.clone(), wn, bn], attrs);
        if relu {
            name = self.node(prefix, "Relu", vec![name], vec![]);
        }
        Ok(Val {
            name,
            c: cout,
            hw: (x.hw + 2 * pad - k) / stride + 1,
        })
    }

    /// Zero padding; `pads` is ONNX order [N, C, H, W begins, N, C, H, W ends].
    fn pad(&mut self, tag: &str, x: &str, pads: [i64; 8]) -> String {
        self.counter += 1;
        let pn = format!("{tag}/pads_{}", self.counter);
        self.graph
            .initializers
            .push(TensorProto::i64(&pn, &[8], pads.to_vec()));
        self.node(
            tag,
            "Pad",
            vec![x.into(), pn],
            vec![Attribute::string("mode", "constant")],
        )
    }

    /// relu(x + conv2(conv1(x))) with 3x3 'same' convs.
    fn residual(&mut self, x: Val, block: &str) -> Result<Val> {
        let a = self.conv(&x, &format!("{block}/conv1"), 1, 1, true)?;
        let b = self.conv(&a, &format!("{block}/conv2"), 1, 1, false)?;
        ensure!(
            b.c == x.c && b.hw == x.hw,
            "{block}: residual shape mismatch"
        );
        let sum = self.node(block, "Add", vec![b.name, x.name], vec![]);
        Ok(Val {
            name: self.node(block, "Relu", vec![sum], vec![]),
            ..b
        })
    }

    /// face-api.js `residualDown`: strided main path, 2x2 avg-pooled shortcut, zero-padded to match.
    fn residual_down(&mut self, x: Val, block: &str) -> Result<Val> {
        let a = self.conv(&x, &format!("{block}/conv1"), 2, 0, true)?;
        let mut main = self.conv(&a, &format!("{block}/conv2"), 1, 1, false)?;
        let attrs = vec![
            Attribute::ints("kernel_shape", &[2, 2]),
            Attribute::ints("strides", &[2, 2]),
        ];
        let mut pooled = Val {
            name: self.node(block, "AveragePool", vec![x.name], attrs),
            c: x.c,
            hw: x.hw / 2,
        };
        if pooled.hw != main.hw {
            // TF appends one zero row (bottom) and one zero column (right) to the main path.
            ensure!(
                main.hw + 1 == pooled.hw,
                "{block}: main {} vs pooled {}",
                main.hw,
                pooled.hw
            );
            main.name = self.pad(block, &main.name, [0, 0, 0, 0, 0, 0, 1, 1]);
            main.hw += 1;
        }
        if pooled.c != main.c {
            // Shortcut gets zero channels appended after its own.
            ensure!(
                pooled.c < main.c,
                "{block}: shortcut has more channels than main path"
            );
            let extra = (main.c - pooled.c) as i64;
            pooled.name = self.pad(block, &pooled.name, [0, 0, 0, 0, 0, extra, 0, 0]);
            pooled.c = main.c;
        }
        let sum = self.node(block, "Add", vec![pooled.name, main.name], vec![]);
        Ok(Val {
            name: self.node(block, "Relu", vec![sum], vec![]),
            ..main
        })
    }
}

/// Builds the ONNX model: input "input" f32 [N,3,150,150] (normalized NCHW), output "descriptor" f32 [N,128].
pub fn to_onnx(w: &TfWeights) -> Result<Vec<u8>> {
    let mut b = Builder {
        w,
        graph: Graph {
            name: "face_recognition_net".into(),
            ..Default::default()
        },
        counter: 0,
    };
    let input = Val {
        name: "input".into(),
        c: 3,
        hw: INPUT_SIZE,
    };
    let mut x = b.conv(&input, "conv32_down", 2, 0, true)?;
    let attrs = vec![
        Attribute::ints("kernel_shape", &[3, 3]),
        Attribute::ints("strides", &[2, 2]),
    ];
    x = Val {
        name: b.node("stem", "MaxPool", vec![x.name], attrs),
        c: x.c,
        hw: (x.hw - 3) / 2 + 1,
    };
    for block in [
        "conv32_1",
        "conv32_2",
        "conv32_3",
        "conv64_down",
        "conv64_1",
        "conv64_2",
        "conv64_3",
        "conv128_down",
        "conv128_1",
        "conv128_2",
        "conv256_down",
        "conv256_1",
        "conv256_2",
        "conv256_down_out",
    ] {
        x = if block.contains("_down") {
            b.residual_down(x, block)?
        } else {
            b.residual(x, block)?
        };
    }
    let attrs = vec![
        Attribute::ints("axes", &[2, 3]),
        Attribute::int("keepdims", 0),
    ];
    let gap = b.node("head", "ReduceMean", vec![x.name], attrs);
    let fc = w.get_shaped("fc", &[x.c, DESCRIPTOR_LEN])?;
    b.graph
        .initializers
        .push(TensorProto::f32("fc", &fc.shape, fc.data.clone()));
    b.graph.nodes.push(Node {
        inputs: vec![gap, "fc".into()],
        outputs: vec!["descriptor".into()],
        name: "head/MatMul".into(),
        op_type: "MatMul".into(),
        attributes: vec![],
    });

    let n = || Dim::Param("N".into());
    let sz = INPUT_SIZE as i64;
    b.graph.inputs.push(ValueInfo {
        name: "input".into(),
        elem_type: DT_FLOAT,
        dims: vec![n(), Dim::Value(3), Dim::Value(sz), Dim::Value(sz)],
    });
    b.graph.outputs.push(ValueInfo {
        name: "descriptor".into(),
        elem_type: DT_FLOAT,
        dims: vec![n(), Dim::Value(DESCRIPTOR_LEN as i64)],
    });
    let model = Model {
        ir_version: 8,
        opset: vec![(String::new(), 13)],
        producer_name: "face-service".into(),
        graph: b.graph,
    };
    Ok(model.encode())
}

#[cfg(test)]
mod tests {
    use super::*;

    const MANIFEST: &str = r#"[{"paths":["x.bin"],"weights":[
        {"name":"a","shape":[2],"dtype":"float32","quantization":{"dtype":"uint8","scale":0.5,"min":-1.0}},
        {"name":"b","shape":[1],"dtype":"float32"}]}]"#;

    #[test]
    fn load_dequantizes_and_checks_size() {
        let mut bin = vec![0u8, 4];
        bin.extend_from_slice(&2.5f32.to_le_bytes());
        let w = TfWeights::load(MANIFEST, &bin).unwrap();
        assert_eq!(w.get("a").unwrap().data, vec![-1.0, 1.0]);
        assert_eq!(w.get("b").unwrap().data, vec![2.5]);
        assert!(w.get("c").is_err());
        assert!(w.get_shaped("a", &[3]).is_err());
        let short = TfWeights::load(MANIFEST, &bin[..5])
            .unwrap_err()
            .to_string();
        assert!(short.contains("tensor b"), "{short}");
        bin.push(0);
        assert!(TfWeights::load(MANIFEST, &bin).is_err());
    }
}
