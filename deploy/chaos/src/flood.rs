//! Attack-sized input against the fault swarm: a phantom robot flooding the face service (its
//! frames, and decompression bombs among them), and 64 MiB payloads on every kind of key.
//!
//! - face-flood: robot 99 asks through [`FLOOD_IN_FLIGHT`] lanes for [`FLOOD_FOR`], each lane
//!   one identify query at a time and at most one per [`FLOOD_LANE_PERIOD`] (more open queries
//!   than the whole queue, the same offered load whichever the queue policy), one in ten a
//!   solid 4096 x 4096 JPEG. The service serves robots in turn with a share of the
//!   queue each, so the flood is refused beyond its share and the real robots keep being
//!   identified: their sightings during the flood are compared with as long a stretch before.
//!   Bombs are refused from their header (the pixel limit).
//! - payload-64mib: 64 MiB puts on a robot's sensors, camera, belief and gossip keys and an
//!   identify query of 64 MiB, from a session whose own transport would carry them. Every
//!   process must survive and none may grow by the payload: the peak RSS growth is reported.

use super::harness::Harness;
use super::report::FaultRow;
use super::Scenario;
use protocol::{encode, Cell, IdentifyRequest, RobotId};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

const FLOOD_FOR: Duration = Duration::from_secs(10);
/// More than the service's whole queue (256), so that a first-come queue would be full of it.
const FLOOD_IN_FLIGHT: usize = 320;
/// Each lane asks at most once per period, answered or refused, so the flood offers the same
/// load (at most 320 queries/s) to both queue policies: refused at once, a lane that retried at
/// once would offer several times more and measure the machine's CPU, not the queue.
const FLOOD_LANE_PERIOD: Duration = Duration::from_secs(1);
const FLOODER: RobotId = RobotId(99);
const PAYLOAD: usize = 64 << 20;

#[derive(Default)]
struct FloodCounts {
    sent: AtomicU64,
    answered: AtomicU64,
    refused: AtomicU64,
    bombs: AtomicU64,
    bombs_refused: AtomicU64,
}

impl Harness {
    fn sightings_between(&self, from: protocol::SimTime, to: protocol::SimTime) -> u64 {
        let seen = self.seen.lock().expect("seen");
        seen.sightings
            .range((from, RobotId(0))..(to, RobotId(0)))
            .count() as u64
    }

    pub(super) async fn face_flood(&mut self) -> anyhow::Result<FaultRow> {
        anyhow::ensure!(
            self.face.is_some(),
            "face-flood needs the harness started with a face service"
        );
        let clock = || self.seen.lock().expect("seen").clock;
        let before_start = clock();
        tokio::time::sleep(FLOOD_FOR).await;
        let flood_start = clock();
        let frame = face_service::image_ops::solid_jpeg(640, 480);
        let bomb = face_service::image_ops::solid_jpeg(4096, 4096);
        let counts = Arc::new(FloodCounts::default());
        let mut tasks = Vec::new();
        let started = Instant::now();
        for lane in 0..FLOOD_IN_FLIGHT {
            let (session, key) = (self.observer.clone(), self.keys.face_identify());
            let (frame, bomb, c) = (frame.clone(), bomb.clone(), counts.clone());
            tasks.push(tokio::spawn(async move {
                let mut k = lane as u64;
                // Lanes spread over the first period rather than all at once.
                let mut next = tokio::time::Instant::now()
                    + FLOOD_LANE_PERIOD.mul_f64(lane as f64 / FLOOD_IN_FLIGHT as f64);
                loop {
                    tokio::time::sleep_until(next).await;
                    if started.elapsed() >= FLOOD_FOR {
                        break;
                    }
                    // After a slow answer the lane asks at once, not in a burst of catching up.
                    next = (next + FLOOD_LANE_PERIOD).max(tokio::time::Instant::now());
                    let is_bomb = k.is_multiple_of(10);
                    let jpeg = if is_bomb { bomb.clone() } else { frame.clone() };
                    let req = IdentifyRequest {
                        robot: FLOODER,
                        frame_id: k,
                        jpeg,
                    };
                    k += FLOOD_IN_FLIGHT as u64;
                    c.sent.fetch_add(1, Ordering::Relaxed);
                    c.bombs.fetch_add(u64::from(is_bomb), Ordering::Relaxed);
                    let Ok(replies) = session
                        .get(&key)
                        .payload(encode(&req))
                        .timeout(Duration::from_secs(5))
                        .await
                    else {
                        continue;
                    };
                    while let Ok(reply) = replies.recv_async().await {
                        match reply.result() {
                            Ok(_) => c.answered.fetch_add(1, Ordering::Relaxed),
                            Err(e) => {
                                let why = e.payload().try_to_string().unwrap_or_default();
                                if is_bomb && why.contains("limit") {
                                    c.bombs_refused.fetch_add(1, Ordering::Relaxed);
                                }
                                c.refused.fetch_add(1, Ordering::Relaxed)
                            }
                        };
                    }
                }
            }));
        }
        for t in tasks {
            let _ = t.await;
        }
        let flood_end = clock();
        // As long a stretch before and during the flood, in simulated time.
        let span = flood_end.0.saturating_sub(flood_start.0);
        let before_from = protocol::SimTime(flood_start.0.saturating_sub(span).max(before_start.0));
        let before = self.sightings_between(before_from, flood_start);
        let during = self.sightings_between(flood_start, flood_end);
        let l = |a: &AtomicU64| a.load(Ordering::Relaxed);
        let counters = BTreeMap::from([
            ("flood_queries".to_string(), l(&counts.sent)),
            ("flood_answered".to_string(), l(&counts.answered)),
            ("flood_refused".to_string(), l(&counts.refused)),
            ("bombs_sent".to_string(), l(&counts.bombs)),
            ("bombs_refused".to_string(), l(&counts.bombs_refused)),
            ("robots_sightings_before".to_string(), before),
            ("robots_sightings_during".to_string(), during),
        ]);
        tracing::info!(?counters, "face flood over");
        let mut row = self
            .finish(
                Scenario::FaceFlood.name(),
                l(&counts.sent),
                self.processes(),
                Vec::new(),
            )
            .await?;
        row.counters = counters;
        Ok(row)
    }

    pub(super) async fn payload_64mib(&mut self) -> anyhow::Result<FaultRow> {
        let rss_before = self.peak_rss();
        let mut sent = 0u64;
        let victim = RobotId(0);
        let body = super::attack_swarm::unbounded_session(&self.launcher.recipe.endpoint).await?;
        let payload = vec![0x5au8; PAYLOAD];
        for key in [
            self.keys.sensors(victim),
            self.keys.camera(victim),
            self.keys.belief(victim),
        ] {
            body.put(key, payload.clone())
                .congestion_control(zenoh::qos::CongestionControl::Block)
                .await
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            sent += 1;
        }
        let _ = body
            .get(self.keys.face_identify())
            .payload(payload.clone())
            .timeout(Duration::from_secs(5))
            .await;
        sent += 1;
        for ep in self.radio.endpoints.clone() {
            let radio = super::attack_swarm::unbounded_session(&ep).await?;
            radio
                .put(self.keys.gossip(Cell { cx: 0, cy: 0 }), payload.clone())
                .congestion_control(zenoh::qos::CongestionControl::Block)
                .await
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            sent += 1;
            let _ = radio.close().await;
        }
        drop(payload);
        tokio::time::sleep(Duration::from_secs(2)).await;
        let _ = body.close().await;
        let rss_after = self.peak_rss();
        let mut counters = BTreeMap::new();
        let mut worst = 0.0f64;
        for a in &rss_after {
            let b = rss_before
                .iter()
                .find(|b| b.name == a.name)
                .map_or(0.0, |b| b.peak_rss_mb);
            worst = worst.max(a.peak_rss_mb - b);
        }
        counters.insert("peak_rss_growth_mb_max".to_string(), worst.ceil() as u64);
        counters.insert("payload_mib".to_string(), (PAYLOAD >> 20) as u64);
        tracing::info!(worst_growth_mb = worst, "64 MiB payloads over");
        let mut row = self
            .finish(
                Scenario::Payload64Mib.name(),
                sent,
                self.processes(),
                Vec::new(),
            )
            .await?;
        row.counters = counters;
        Ok(row)
    }
}
