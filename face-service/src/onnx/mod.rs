//! ONNX export of the face-api.js networks: a tiny protobuf writer, the FaceRecognitionNet converter
//! and an independent plain-Rust reference forward pass used to validate it.

pub mod facerec;
pub mod proto;
pub mod reference;

pub use facerec::{to_onnx, TfWeights, DESCRIPTOR_LEN, DIVISOR, INPUT_SIZE, MEAN_RGB};
