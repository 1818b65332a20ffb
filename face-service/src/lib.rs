//! Face identification service.
//!
//! Not implemented yet. The in-process experiment identifies people through the parametric model in
//! `deploy::perception`; the face-service issue fills this crate with the real ort pipeline
//! (detector, aligner, embedder, gallery, batcher) behind the same `Perception` seam.
