//! Gathers identification requests from every robot into batches: a batch closes at
//! `max_batch` requests or `max_wait` after its first request, whichever comes first, and runs
//! on one worker thread that owns the pipeline. The queue is bounded, per robot and in all, and
//! served round-robin over robots ([`FairQueue`]): a full share is refused at once (the agents
//! back off) instead of piling up, and one robot flooding the service cannot starve the others.

use crate::fair_queue::{FairQueue, Refused};
use crate::gallery::Gallery;
use crate::pipeline::Pipeline;
use anyhow::{anyhow, Result};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::oneshot;

#[derive(Debug, Clone, Copy)]
pub struct BatchConfig {
    pub max_batch: usize,
    pub max_wait: Duration,
    pub queue: usize,
    /// Of which one robot may hold at most this many (an agent has at most 2 frames pending).
    pub per_robot: usize,
    /// Worker threads, each with its own pipeline.
    pub workers: usize,
}

impl Default for BatchConfig {
    fn default() -> Self {
        BatchConfig {
            max_batch: 4,
            max_wait: Duration::from_millis(10),
            queue: 256,
            per_robot: 8,
            workers: 2,
        }
    }
}

struct Job {
    jpeg: Vec<u8>,
    reply: oneshot::Sender<Result<Vec<protocol::Face>>>,
}

#[derive(Debug, Default)]
pub struct BatchStats {
    pub batches: AtomicU64,
    pub images: AtomicU64,
    pub refused: AtomicU64,
    pub failed: AtomicU64,
}

/// Closes the queue when the last [`Batcher`] handle goes, which ends the workers.
struct Closer(Arc<FairQueue<Job>>);

impl Drop for Closer {
    fn drop(&mut self) {
        self.0.close();
    }
}

#[derive(Clone)]
pub struct Batcher {
    queue: Arc<Closer>,
    pub stats: Arc<BatchStats>,
}

impl Batcher {
    /// Starts one worker thread per pipeline; they end when every handle is dropped. Workers
    /// take turns gathering a batch from the shared queue, so one gathers while the others
    /// compute.
    pub fn spawn(pipelines: Vec<Pipeline>, gallery: Gallery, config: BatchConfig) -> Batcher {
        let queue = Arc::new(FairQueue::new(config.per_robot, config.queue));
        let rx = Arc::new((queue.clone(), Mutex::new(())));
        let gallery = Arc::new(gallery);
        let stats = Arc::new(BatchStats::default());
        for (i, pipeline) in pipelines.into_iter().enumerate() {
            let (rx, gallery, stats) = (rx.clone(), gallery.clone(), stats.clone());
            std::thread::Builder::new()
                .name(format!("face-worker-{i}"))
                .spawn(move || worker(pipeline, &gallery, &rx, config, &stats))
                .expect("spawning a face worker thread");
        }
        Batcher {
            queue: Arc::new(Closer(queue)),
            stats,
        }
    }

    /// Identify the faces in `jpeg`, a frame of robot `robot` (its share of the queue).
    pub async fn identify(&self, robot: u32, jpeg: Vec<u8>) -> Result<Vec<protocol::Face>> {
        let (reply, rx) = oneshot::channel();
        match self.queue.0.push(robot, Job { jpeg, reply }) {
            Ok(()) => {}
            Err((Refused::SenderFull, _)) => {
                self.stats.refused.fetch_add(1, Ordering::Relaxed);
                return Err(anyhow!(
                    "face service overloaded: robot {robot} has its share of the queue"
                ));
            }
            Err((Refused::Full, _)) => {
                self.stats.refused.fetch_add(1, Ordering::Relaxed);
                return Err(anyhow!("face service overloaded: queue full"));
            }
            Err((Refused::Closed, _)) => return Err(anyhow!("face batcher stopped")),
        }
        rx.await.map_err(|_| anyhow!("face batcher stopped"))?
    }
}

/// The queue, and the turn to gather from it (one worker gathers while the others compute).
type Shared = (Arc<FairQueue<Job>>, Mutex<()>);

/// Closes a batch at `max_batch` jobs or `max_wait` after the first; None once closed.
fn gather(rx: &Shared, config: BatchConfig) -> Option<Vec<Job>> {
    let _turn = rx.1.lock().unwrap_or_else(|p| p.into_inner());
    let first = rx.0.pop(None)?;
    let deadline = Instant::now() + config.max_wait;
    let mut jobs = vec![first];
    while jobs.len() < config.max_batch.max(1) {
        match rx.0.pop(Some(deadline)) {
            Some(job) => jobs.push(job),
            None => break,
        }
    }
    Some(jobs)
}

fn worker(
    mut pipeline: Pipeline,
    gallery: &Gallery,
    rx: &Shared,
    config: BatchConfig,
    stats: &BatchStats,
) {
    while let Some(jobs) = gather(rx, config) {
        let jpegs: Vec<&[u8]> = jobs.iter().map(|j| j.jpeg.as_slice()).collect();
        // A panic deep in a decoder must cost this batch, not the worker (and with it the
        // service, which would stay registered but never answer).
        let results = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            pipeline.identify_jpegs(gallery, &jpegs)
        })) {
            Ok(r) => r,
            Err(_) => {
                tracing::error!(
                    images = jobs.len(),
                    "the pipeline panicked on a batch; refusing it"
                );
                jobs.iter()
                    .map(|_| Err(anyhow!("the face pipeline failed on this batch")))
                    .collect()
            }
        };
        stats.batches.fetch_add(1, Ordering::Relaxed);
        stats.images.fetch_add(jobs.len() as u64, Ordering::Relaxed);
        for (job, result) in jobs.into_iter().zip(results) {
            if result.is_err() {
                stats.failed.fetch_add(1, Ordering::Relaxed);
            }
            let _ = job.reply.send(result);
        }
    }
}
