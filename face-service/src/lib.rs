//! Face identification: BlazeFace detection, eye alignment onto a face chip, a 128-D descriptor
//! network (face-api.js FaceRecognitionNet converted to ONNX by [`onnx`]) and gallery matching,
//! all through ONNX Runtime (`ort`). The service batches the requests of every robot.
//!
//! Without default features only the pure parts build (photo folders, image geometry, the
//! blur, the fair queue, gallery matching, the model converter): no ONNX Runtime, no tokio, no
//! clap, no Zenoh (CI checks it: `tests/tests/sans_io.rs`). `runtime` adds the models and the
//! batcher, `cli` the process's flags ([`cli::ServeArgs`]), `shell` the Zenoh binary.

#[cfg(feature = "runtime")]
pub mod batcher;
#[cfg(feature = "runtime")]
pub mod bench;
#[cfg(feature = "cli")]
pub mod cli;
pub mod dataset;
#[cfg(feature = "runtime")]
pub mod detector;
#[cfg(feature = "runtime")]
pub mod embedder;
#[cfg(feature = "runtime")]
pub mod eval;
pub mod exact_blur;
pub mod fair_queue;
pub mod gallery;
pub mod image_ops;
#[cfg(feature = "runtime")]
pub mod models;
pub mod onnx;
#[cfg(feature = "runtime")]
pub mod pipeline;
#[cfg(feature = "runtime")]
pub mod pool;
#[cfg(feature = "runtime")]
pub mod provision;
#[cfg(feature = "runtime")]
pub mod recorded;
#[cfg(feature = "runtime")]
pub mod runtime;

pub use gallery::{Gallery, MatchMode};
#[cfg(feature = "runtime")]
pub use models::ModelPaths;
#[cfg(feature = "runtime")]
pub use pipeline::{Pipeline, PipelineOptions};
