//! Input faults: malformed messages on every key, hostile well-formed gossip, requests the face
//! service must refuse, and a flood of gossip and frames.

use super::garbage::{self, Noise};
use super::harness::Harness;
use super::report::FaultRow;
use super::Scenario;
use protocol::*;
use std::time::{Duration, Instant};

impl Harness {
    /// Garbage on every per-robot key (one subscriber each, so tried = deliveries) and on the
    /// commands; hostile well-formed gossip in every cell of the floor.
    /// Returns the row, the bad inputs tried, and those the face service refused (it answers
    /// each query, so its refusals are counted here rather than from its exit statistics).
    pub(super) async fn bad_input(&mut self) -> anyhow::Result<(FaultRow, u64, u64)> {
        let keys = KeySpace::new(&self.launcher.recipe.run)?;
        let mut noise = Noise::new(self.spec.seed);
        let mut tried = 0u64;
        // Blocking congestion control: every bad input is delivered, so tried = received.
        let put = |k: String, v: Vec<u8>| {
            let s = self.observer.clone();
            async move {
                s.put(k, v)
                    .congestion_control(zenoh::qos::CongestionControl::Block)
                    .await
                    .map_err(|e| anyhow::anyhow!("{e}"))
            }
        };
        for r in 0..self.agents.len() as u32 {
            let id = RobotId(r);
            let reading = SensorReading {
                robot: id,
                at: SimTime(0),
                pose: Pose::default(),
                lidar: LidarScan::default(),
                imu: Imu::default(),
            };
            let frame = CameraFrame {
                robot: id,
                frame_id: 0,
                taken_at: SimTime(0),
                jpeg: vec![],
                identities: None,
            };
            let cmd = protocol::Command {
                robot: id,
                at: SimTime(0),
                velocity: Velocity::STOP,
            };
            for (k, batch) in [
                (keys.sensors(id), garbage::malformed(&reading, &mut noise)),
                (keys.camera(id), garbage::malformed(&frame, &mut noise)),
                (keys.cmd(id), garbage::malformed(&cmd, &mut noise)),
            ] {
                for b in batch {
                    put(k.clone(), b).await?;
                    tried += 1;
                }
            }
        }
        let mut hostile = 0u64;
        for cx in -1..=4 {
            for cy in -3..=3 {
                let at = Pose::new(cx as f64 * 2.5 + 1.2, cy as f64 * 2.5 + 1.2, 0.0);
                for g in garbage::hostile_gossip(at) {
                    // Gossip travels on the radio network: inject it into both halves.
                    for o in &self.radio_observers {
                        o.put(keys.gossip(Cell { cx, cy }), encode(&g))
                            .congestion_control(zenoh::qos::CongestionControl::Block)
                            .await
                            .map_err(|e| anyhow::anyhow!("{e}"))?;
                        hostile += 1;
                    }
                }
            }
        }
        // The face service's queryable: malformed requests, and well-formed ones whose JPEG is
        // broken or empty. Each must get an error reply, never a crash or a made-up face.
        let mut face_refused = 0u64;
        if self.face.is_some() {
            let request = IdentifyRequest {
                robot: RobotId(0),
                frame_id: 0,
                jpeg: vec![0xff, 0xd8, 0xff, 0xe0, 0, 16, b'J', b'F', b'I', b'F'],
            };
            let mut queries = garbage::malformed(&request, &mut noise);
            queries.push(encode(&IdentifyRequest {
                jpeg: Vec::new(),
                ..request.clone()
            }));
            queries.push(encode(&request));
            for q in queries {
                tried += 1;
                let replies = self
                    .observer
                    .get(keys.face_identify())
                    .payload(q)
                    .timeout(Duration::from_secs(5))
                    .await
                    .map_err(|e| anyhow::anyhow!("{e}"))?;
                if let Ok(reply) = replies.recv_async().await {
                    face_refused += u64::from(reply.result().is_err());
                }
            }
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
        let row = self
            .finish(
                Scenario::BadInput.name(),
                tried + hostile,
                self.processes(),
                vec![],
            )
            .await?;
        Ok((row, tried, face_refused))
    }

    /// Ten times the normal gossip rate from phantom robots next to each real one (old records
    /// of real people: they must never win), and ten times the camera rate.
    pub(super) async fn overload(&mut self) -> anyhow::Result<FaultRow> {
        let keys = KeySpace::new(&self.launcher.recipe.run)?;
        let start = Instant::now();
        let mut sent = 0u64;
        // One wall second of flooding = `speed` simulated seconds x 10 messages each.
        let per_robot = (10.0 * self.spec.speed).ceil() as u64;
        for k in 0..per_robot {
            for cx in -1..=4 {
                for cy in -3..=3 {
                    let mut g = phantom_gossip(k, cx, cy);
                    if self.spec.sabotaged(super::Sabotage::Impersonate) {
                        // In robot 0's name: what robot 0 never said must show as forged.
                        g.sender = RobotId(0);
                    }
                    self.history.note_injected(&g.records);
                    for o in &self.radio_observers {
                        o.put(keys.gossip(Cell { cx, cy }), encode(&g))
                            .await
                            .map_err(|e| anyhow::anyhow!("{e}"))?;
                    }
                    sent += 1;
                }
            }
            for r in 0..self.agents.len() as u32 {
                let f = CameraFrame {
                    robot: RobotId(r),
                    frame_id: 1_000_000 + k,
                    taken_at: SimTime(0),
                    jpeg: vec![],
                    identities: Some(vec![]),
                };
                self.observer
                    .put(keys.camera(RobotId(r)), encode(&f))
                    .await
                    .map_err(|e| anyhow::anyhow!("{e}"))?;
                sent += 1;
            }
            if start.elapsed() > Duration::from_secs(5) {
                break;
            }
        }
        self.finish(Scenario::Overload.name(), sent, self.processes(), vec![])
            .await
    }
}

/// Phantom robot `5000 + k`'s gossip in cell (cx, cy): old records (seen at 0 by robot 5000)
/// of the real people, which must never win over a real sighting.
pub(super) fn phantom_gossip(k: u64, cx: i32, cy: i32) -> Gossip {
    Gossip {
        sender: RobotId(5_000 + k as u32),
        sender_pose: Pose::new(cx as f64 * 2.5 + 1.2, cy as f64 * 2.5 + 1.2, 0.0),
        sent_at: SimTime(0),
        records: ["alice", "bob", "carol", "dave"]
            .iter()
            .map(|p| Record {
                person: (*p).into(),
                location: LocationId(1),
                seen_at: SimTime(0),
                seen_by: RobotId(5_000),
                signature: None,
            })
            .collect(),
    }
}
