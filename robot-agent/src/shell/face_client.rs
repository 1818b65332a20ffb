//! The perception client: frames in, identities out. A frame that carries simulated identities
//! is answered at once; otherwise its JPEG goes to the face service (`face/identify`) with a
//! timeout, and after a failure the client backs off (skipping frames) instead of piling up
//! requests against a service that is down.

use super::Inbound;
use protocol::{CameraFrame, IdentifyReply, IdentifyRequest, KeySpace};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::mpsc;
use tokio::time::Instant;
use zenoh::Session;

const BACKOFF_MIN: Duration = Duration::from_millis(200);
const BACKOFF_MAX: Duration = Duration::from_secs(5);

pub struct Client {
    session: Session,
    keys: KeySpace,
    timeout: Duration,
    backoff: Duration,
    retry_at: Option<Instant>,
    failures: Arc<AtomicU64>,
}

impl Client {
    pub fn new(
        session: Session,
        keys: KeySpace,
        timeout: Duration,
        failures: Arc<AtomicU64>,
    ) -> Client {
        Client {
            session,
            keys,
            timeout,
            backoff: BACKOFF_MIN,
            retry_at: None,
            failures,
        }
    }

    pub async fn run(
        mut self,
        mut frames: mpsc::Receiver<CameraFrame>,
        results: mpsc::Sender<Inbound>,
    ) {
        while let Some(frame) = frames.recv().await {
            let frame_id = frame.frame_id;
            let people = match frame.identities {
                Some(ids) => Some(ids),
                None => self.identify(frame).await,
            };
            if let Some(people) = people {
                if results
                    .send(Inbound::Identified { frame_id, people })
                    .await
                    .is_err()
                {
                    return;
                }
            }
        }
    }

    async fn identify(&mut self, frame: CameraFrame) -> Option<Vec<protocol::PersonId>> {
        if self.retry_at.is_some_and(|t| Instant::now() < t) {
            return None;
        }
        match self.query(frame).await {
            Ok(reply) => {
                self.backoff = BACKOFF_MIN;
                self.retry_at = None;
                Some(reply.faces.into_iter().filter_map(|f| f.person).collect())
            }
            Err(e) => {
                self.failures.fetch_add(1, Ordering::Relaxed);
                tracing::debug!(error = %e, backoff_ms = self.backoff.as_millis() as u64, "face service unavailable");
                self.retry_at = Some(Instant::now() + self.backoff);
                self.backoff = (self.backoff * 2).min(BACKOFF_MAX);
                None
            }
        }
    }

    async fn query(&self, frame: CameraFrame) -> anyhow::Result<IdentifyReply> {
        let request = IdentifyRequest {
            robot: frame.robot,
            frame_id: frame.frame_id,
            jpeg: frame.jpeg,
        };
        let replies = self
            .session
            .get(self.keys.face_identify())
            .payload(protocol::encode(&request))
            .timeout(self.timeout)
            .await
            .map_err(|e| anyhow::anyhow!("query: {e}"))?;
        let reply = replies
            .recv_async()
            .await
            .map_err(|_| anyhow::anyhow!("no face service answered"))?;
        let sample = reply
            .into_result()
            .map_err(|e| anyhow::anyhow!("face service error: {:?}", e.payload().to_bytes()))?;
        Ok(protocol::decode(&sample.payload().to_bytes())?)
    }
}
