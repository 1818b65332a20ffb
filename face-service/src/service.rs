//! The Zenoh face service: a queryable on `swarm/<run>/face/identify` in front of the batcher.
//! Several instances may serve one swarm; each query is answered by one of them. A malformed
//! request gets an error reply and is counted; it never reaches the pipeline.

use face_service::batcher::Batcher;
use protocol::{IdentifyReply, IdentifyRequest, KeySpace};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;
use zenoh::Session;

#[derive(Debug, Default)]
pub struct ServiceStats {
    pub queries: AtomicU64,
    pub malformed: AtomicU64,
    pub answered: AtomicU64,
    pub errors: AtomicU64,
}

pub async fn serve(
    session: &Session,
    keys: &KeySpace,
    batcher: Batcher,
    stats: Arc<ServiceStats>,
    stop: impl std::future::Future<Output = ()>,
) -> anyhow::Result<()> {
    let key = keys.face_identify();
    let queryable = session
        .declare_queryable(&key)
        .complete(true)
        .await
        .map_err(|e| anyhow::anyhow!("cannot declare the queryable {key}: {e}"))?;
    tracing::info!(key, "face service ready");
    let report = {
        let stats = stats.clone();
        let batcher = batcher.clone();
        tokio::spawn(async move {
            let mut tick = tokio::time::interval(Duration::from_secs(10));
            tick.tick().await;
            loop {
                tick.tick().await;
                tracing::info!(
                    queries = stats.queries.load(Ordering::Relaxed),
                    answered = stats.answered.load(Ordering::Relaxed),
                    malformed = stats.malformed.load(Ordering::Relaxed),
                    errors = stats.errors.load(Ordering::Relaxed),
                    batches = batcher.stats.batches.load(Ordering::Relaxed),
                    images = batcher.stats.images.load(Ordering::Relaxed),
                    refused = batcher.stats.refused.load(Ordering::Relaxed),
                    "face service stats"
                );
            }
        })
    };
    tokio::pin!(stop);
    loop {
        let query = tokio::select! {
            q = queryable.recv_async() => match q {
                Ok(q) => q,
                Err(_) => break,
            },
            _ = &mut stop => break,
        };
        stats.queries.fetch_add(1, Ordering::Relaxed);
        let request: Option<IdentifyRequest> = query
            .payload()
            .and_then(|p| protocol::decode(&p.to_bytes()).ok());
        let Some(request) = request else {
            stats.malformed.fetch_add(1, Ordering::Relaxed);
            tracing::debug!("malformed identify request");
            let _ = query.reply_err("malformed IdentifyRequest").await;
            continue;
        };
        let batcher = batcher.clone();
        let stats = stats.clone();
        tokio::spawn(async move {
            match batcher.identify(request.robot.0, request.jpeg).await {
                Ok(faces) => {
                    let reply = IdentifyReply {
                        frame_id: request.frame_id,
                        faces,
                    };
                    if query
                        .reply(query.key_expr().clone(), protocol::encode(&reply))
                        .await
                        .is_ok()
                    {
                        stats.answered.fetch_add(1, Ordering::Relaxed);
                    }
                }
                Err(e) => {
                    stats.errors.fetch_add(1, Ordering::Relaxed);
                    let _ = query.reply_err(format!("{e:#}")).await;
                }
            }
        });
    }
    report.abort();
    Ok(())
}

/// What the service did, for `--stats-json`.
pub fn stats_json(stats: &ServiceStats, batcher: &Batcher) -> serde_json::Value {
    let l = |a: &AtomicU64| a.load(Ordering::Relaxed);
    let batches = l(&batcher.stats.batches);
    let images = l(&batcher.stats.images);
    serde_json::json!({
        "queries": l(&stats.queries),
        "answered": l(&stats.answered),
        "malformed": l(&stats.malformed),
        "errors": l(&stats.errors),
        "batches": batches,
        "images": images,
        "refused": l(&batcher.stats.refused),
        "failed": l(&batcher.stats.failed),
        "mean_batch": if batches == 0 { 0.0 } else { images as f64 / batches as f64 },
    })
}
