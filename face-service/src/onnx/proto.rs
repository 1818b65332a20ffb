//! Minimal protobuf writer for the handful of ONNX messages we emit.
//!
//! Why hand-rolled: we only ever *write* a small, fixed subset of `onnx.proto`, so a few dozen lines
//! beat pulling in prost + a build-time schema. Field numbers follow `onnx/onnx.proto` (IR v8).

/// Protobuf wire types.
const VARINT: u8 = 0;
const LEN: u8 = 2;
const FIXED32: u8 = 5;

fn put_varint(buf: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        buf.push((v as u8) | 0x80);
        v >>= 7;
    }
    buf.push(v as u8);
}

/// One encoded message under construction (fields are appended in call order).
#[derive(Default, Debug, Clone)]
pub struct Msg(Vec<u8>);

impl Msg {
    fn key(&mut self, field: u32, wire: u8) {
        put_varint(&mut self.0, (u64::from(field) << 3) | u64::from(wire));
    }
    /// int32/int64/enum field. Negative values are sign-extended to 10 bytes, as protobuf requires.
    pub fn int(&mut self, field: u32, v: i64) -> &mut Self {
        self.key(field, VARINT);
        put_varint(&mut self.0, v as u64);
        self
    }
    pub fn bytes(&mut self, field: u32, b: &[u8]) -> &mut Self {
        self.key(field, LEN);
        put_varint(&mut self.0, b.len() as u64);
        self.0.extend_from_slice(b);
        self
    }
    pub fn string(&mut self, field: u32, s: &str) -> &mut Self {
        self.bytes(field, s.as_bytes())
    }
    pub fn message(&mut self, field: u32, m: &Msg) -> &mut Self {
        self.bytes(field, &m.0)
    }
    pub fn float(&mut self, field: u32, f: f32) -> &mut Self {
        self.key(field, FIXED32);
        self.0.extend_from_slice(&f.to_le_bytes());
        self
    }
    /// Packed repeated int64 (parsers accept packed even for proto2 `repeated` fields).
    pub fn packed_i64(&mut self, field: u32, v: &[i64]) -> &mut Self {
        let mut p = Vec::with_capacity(v.len());
        v.iter().for_each(|&x| put_varint(&mut p, x as u64));
        self.bytes(field, &p)
    }
    pub fn packed_f32(&mut self, field: u32, v: &[f32]) -> &mut Self {
        let p: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.bytes(field, &p)
    }
    pub fn as_bytes(&self) -> &[u8] {
        &self.0
    }
    pub fn into_bytes(self) -> Vec<u8> {
        self.0
    }
}

/// `TensorProto.DataType` values we use.
pub const DT_FLOAT: i64 = 1;
pub const DT_INT64: i64 = 7;

/// TensorProto with little-endian `raw_data`.
#[derive(Debug, Clone)]
pub struct TensorProto {
    pub name: String,
    pub dims: Vec<i64>,
    pub data: TensorData,
}

#[derive(Debug, Clone)]
pub enum TensorData {
    F32(Vec<f32>),
    I64(Vec<i64>),
}

impl TensorProto {
    pub fn f32(name: impl Into<String>, dims: &[usize], data: Vec<f32>) -> Self {
        Self {
            name: name.into(),
            dims: dims.iter().map(|&d| d as i64).collect(),
            data: TensorData::F32(data),
        }
    }
    pub fn i64(name: impl Into<String>, dims: &[usize], data: Vec<i64>) -> Self {
        Self {
            name: name.into(),
            dims: dims.iter().map(|&d| d as i64).collect(),
            data: TensorData::I64(data),
        }
    }
    pub fn encode(&self) -> Msg {
        let (dt, raw): (i64, Vec<u8>) = match &self.data {
            TensorData::F32(v) => (DT_FLOAT, v.iter().flat_map(|x| x.to_le_bytes()).collect()),
            TensorData::I64(v) => (DT_INT64, v.iter().flat_map(|x| x.to_le_bytes()).collect()),
        };
        let mut m = Msg::default();
        if !self.dims.is_empty() {
            m.packed_i64(1, &self.dims);
        }
        m.int(2, dt).string(8, &self.name).bytes(9, &raw);
        m
    }
}

#[derive(Debug, Clone)]
pub enum AttrValue {
    Float(f32),
    Int(i64),
    String(String),
    Tensor(TensorProto),
    Floats(Vec<f32>),
    Ints(Vec<i64>),
}

#[derive(Debug, Clone)]
pub struct Attribute {
    pub name: String,
    pub value: AttrValue,
}

impl Attribute {
    pub fn ints(name: &str, v: &[i64]) -> Self {
        Self {
            name: name.into(),
            value: AttrValue::Ints(v.to_vec()),
        }
    }
    pub fn int(name: &str, v: i64) -> Self {
        Self {
            name: name.into(),
            value: AttrValue::Int(v),
        }
    }
    pub fn string(name: &str, v: &str) -> Self {
        Self {
            name: name.into(),
            value: AttrValue::String(v.into()),
        }
    }
    pub fn encode(&self) -> Msg {
        let mut m = Msg::default();
        m.string(1, &self.name);
        // AttributeProto.type (field 20): FLOAT=1, INT=2, STRING=3, TENSOR=4, FLOATS=6, INTS=7.
        let ty = match &self.value {
            AttrValue::Float(f) => {
                m.float(2, *f);
                1
            }
            AttrValue::Int(i) => {
                m.int(3, *i);
                2
            }
            AttrValue::String(s) => {
                m.string(4, s);
                3
            }
            AttrValue::Tensor(t) => {
                m.message(5, &t.encode());
                4
            }
            AttrValue::Floats(v) => {
                m.packed_f32(7, v);
                6
            }
            AttrValue::Ints(v) => {
                m.packed_i64(8, v);
                7
            }
        };
        m.int(20, ty);
        m
    }
}

#[derive(Debug, Clone, Default)]
pub struct Node {
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    pub name: String,
    pub op_type: String,
    pub attributes: Vec<Attribute>,
}

impl Node {
    pub fn encode(&self) -> Msg {
        let mut m = Msg::default();
        self.inputs.iter().for_each(|s| {
            m.string(1, s);
        });
        self.outputs.iter().for_each(|s| {
            m.string(2, s);
        });
        m.string(3, &self.name).string(4, &self.op_type);
        self.attributes.iter().for_each(|a| {
            m.message(5, &a.encode());
        });
        m
    }
}

/// One tensor dimension: fixed size or a symbolic name (e.g. batch "N").
#[derive(Debug, Clone)]
pub enum Dim {
    Value(i64),
    Param(String),
}

/// ValueInfoProto for a dense tensor (graph inputs/outputs).
#[derive(Debug, Clone)]
pub struct ValueInfo {
    pub name: String,
    pub elem_type: i64,
    pub dims: Vec<Dim>,
}

impl ValueInfo {
    pub fn encode(&self) -> Msg {
        let mut shape = Msg::default();
        for d in &self.dims {
            let mut dm = Msg::default();
            match d {
                Dim::Value(v) => dm.int(1, *v),
                Dim::Param(p) => dm.string(2, p),
            };
            shape.message(1, &dm);
        }
        let mut tensor = Msg::default();
        tensor.int(1, self.elem_type).message(2, &shape);
        let mut ty = Msg::default();
        ty.message(1, &tensor);
        let mut m = Msg::default();
        m.string(1, &self.name).message(2, &ty);
        m
    }
}

#[derive(Debug, Clone, Default)]
pub struct Graph {
    pub name: String,
    pub nodes: Vec<Node>,
    pub initializers: Vec<TensorProto>,
    pub inputs: Vec<ValueInfo>,
    pub outputs: Vec<ValueInfo>,
}

impl Graph {
    pub fn encode(&self) -> Msg {
        let mut m = Msg::default();
        self.nodes.iter().for_each(|n| {
            m.message(1, &n.encode());
        });
        m.string(2, &self.name);
        self.initializers.iter().for_each(|t| {
            m.message(5, &t.encode());
        });
        self.inputs.iter().for_each(|v| {
            m.message(11, &v.encode());
        });
        self.outputs.iter().for_each(|v| {
            m.message(12, &v.encode());
        });
        m
    }
}

/// ModelProto. `opset` is (domain, version); "" is the default ONNX domain.
#[derive(Debug, Clone)]
pub struct Model {
    pub ir_version: i64,
    pub opset: Vec<(String, i64)>,
    pub producer_name: String,
    pub graph: Graph,
}

impl Model {
    pub fn encode(&self) -> Vec<u8> {
        let mut m = Msg::default();
        m.int(1, self.ir_version)
            .string(2, &self.producer_name)
            .message(7, &self.graph.encode());
        for (domain, version) in &self.opset {
            let mut op = Msg::default();
            op.string(1, domain).int(2, *version);
            m.message(8, &op);
        }
        m.into_bytes()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varint_and_keys_match_protobuf_spec() {
        let mut m = Msg::default();
        m.int(1, 300); // canonical example from the protobuf docs: 08 ac 02
        assert_eq!(m.as_bytes(), &[0x08, 0xac, 0x02]);
        let mut m = Msg::default();
        m.int(3, -1); // sign-extended: ten bytes
        assert_eq!(m.as_bytes().len(), 11);
        assert_eq!(m.as_bytes()[10], 0x01);
        let mut m = Msg::default();
        m.string(2, "hi").float(20, 1.0);
        assert_eq!(
            m.as_bytes(),
            &[0x12, 2, b'h', b'i', 0xa5, 0x01, 0, 0, 0x80, 0x3f]
        );
        let mut m = Msg::default();
        m.packed_i64(1, &[1, 150]);
        assert_eq!(m.as_bytes(), &[0x0a, 3, 1, 0x96, 0x01]);
    }
}
