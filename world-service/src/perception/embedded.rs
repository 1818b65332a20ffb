//! The default image pool's index and the real pipeline's outcomes on it, compiled in, so the
//! in-process experiment needs neither the models nor the JPEGs. `swarm models fetch` records the
//! outcomes again with the real pipeline and checks them against this copy (and so does a test).

use protocol::pool::{parse_manifest, parse_outcomes, Outcome, PoolFrame};

const MANIFEST: &str = include_str!("../../data/default-pool/manifest.csv");
const OUTCOMES: &str = include_str!("../../data/default-pool/outcomes.csv");

/// The default pool's frames (location, people shown, file), in the generated manifest's order.
pub fn embedded_frames() -> anyhow::Result<Vec<PoolFrame>> {
    parse_manifest(MANIFEST).map_err(|e| anyhow::anyhow!("embedded pool manifest: {e}"))
}

/// What the real pipeline named in each default pool frame (with the frame's SHA-256).
pub fn embedded_outcomes() -> anyhow::Result<Vec<Outcome>> {
    parse_outcomes(OUTCOMES).map_err(|e| anyhow::anyhow!("embedded pool outcomes: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_embedded_frame_has_an_outcome() {
        let frames = embedded_frames().unwrap();
        let outcomes = embedded_outcomes().unwrap();
        assert!(frames.len() >= 100, "{} frames", frames.len());
        for f in &frames {
            assert!(outcomes.iter().any(|o| o.file == f.file), "{}", f.file);
        }
    }
}
