//! Face identification: BlazeFace detection, eye alignment onto a face chip, a 128-D descriptor
//! network (face-api.js FaceRecognitionNet converted to ONNX by [`onnx`]) and gallery matching,
//! all through ONNX Runtime (`ort`). The service batches the requests of every robot.

pub mod batcher;
pub mod bench;
pub mod dataset;
pub mod detector;
pub mod embedder;
pub mod eval;
pub mod exact_blur;
pub mod fair_queue;
pub mod gallery;
pub mod image_ops;
pub mod models;
pub mod onnx;
pub mod pipeline;
pub mod pool;
pub mod provision;
pub mod recorded;
pub mod runtime;

pub use gallery::{Gallery, MatchMode};
pub use models::ModelPaths;
pub use pipeline::{Pipeline, PipelineOptions};
