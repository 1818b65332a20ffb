//! Reordering and duplication: gossip captured on the radio network for a while, then published
//! again out of order (shuffled with the run's seed) and twice each. The merge rule makes stale
//! and repeated records harmless; the history checker confirms no agent went back.

use super::harness::Harness;
use super::report::FaultRow;
use super::Scenario;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How long gossip is captured before being replayed.
const CAPTURE: Duration = Duration::from_secs(3);

/// Captured gossip: key and payload of each sample.
type Captured = Arc<Mutex<Vec<(String, Vec<u8>)>>>;

impl Harness {
    pub(super) async fn reorder_duplicate(&mut self) -> anyhow::Result<FaultRow> {
        let captured: Captured = Arc::default();
        let c = captured.clone();
        let sub = self.radio_observers[0]
            .declare_subscriber(self.keys.all_gossip())
            .callback(move |s| {
                c.lock()
                    .expect("captured")
                    .push((s.key_expr().to_string(), s.payload().to_bytes().to_vec()));
            })
            .await
            .map_err(|e| anyhow::anyhow!("capturing gossip: {e}"))?;
        tokio::time::sleep(CAPTURE).await;
        drop(sub);
        let mut messages = std::mem::take(&mut *captured.lock().expect("captured"));
        anyhow::ensure!(!messages.is_empty(), "no gossip to replay");
        let doubled = messages.to_vec();
        messages.extend(doubled);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.spec.seed);
        messages.shuffle(&mut rng);
        let mut replayed = 0u64;
        for (key, payload) in &messages {
            for o in &self.radio_observers {
                o.put(key.as_str(), payload.clone())
                    .await
                    .map_err(|e| anyhow::anyhow!("replaying gossip: {e}"))?;
                replayed += 1;
            }
        }
        tracing::info!(captured = messages.len() / 2, replayed, "gossip replayed");
        self.finish(
            Scenario::ReorderDuplicate.name(),
            replayed,
            self.processes(),
            vec![],
        )
        .await
    }
}
