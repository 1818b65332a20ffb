//! The brain task: it owns the [`Brain`], feeds it what arrives (sensor readings, camera frames,
//! gossip, identities) and carries out its actions through the shell's body; it re-declares the
//! 3x3 gossip subscriptions when the robot crosses into another cell.

use super::body::ShellBody;
use super::counters::Waits;
use super::gossip_in::{gossip_bytes, subscribe_gossip, GossipSink, Inbound};
use super::tasks::Outbound;
use super::{AgentSetup, AgentStats, Tasks, POSE_EVERY};
use protocol::{Belief, CameraFrame, Cell, KeySpace, PoseReport, RobotId, SensorReading};
use robot_agent::{Brain, Driver, Event};
use std::collections::HashMap;
use std::sync::atomic::Ordering;
use swarm_zenoh::shutdown_signal;
use tokio::sync::{mpsc, watch};
use zenoh::pubsub::Subscriber;
use zenoh::Session;

pub(super) struct AgentLoop {
    id: RobotId,
    keys: KeySpace,
    brain: Brain,
    driver: Driver,
    body: ShellBody,
    /// Poses go out on the body's queue too.
    out: mpsc::Sender<Outbound>,
    sink: GossipSink,
    gossip_subs: HashMap<Cell, Subscriber<()>>,
    cell: Option<Cell>,
    first_cell: Option<Cell>,
    /// Records of the last run, restored with the first sensor reading (the clock: they pass
    /// the future check against it) and announced as a belief then.
    remembered: Option<Vec<protocol::Record>>,
    stats: AgentStats,
    waits: Waits,
    clock_offset_ms: i64,
    cell_size: f64,
    /// The leak sabotage (`--chaos-leak-kib`): what it holds, and how much more per reading.
    leaked: Vec<Vec<u8>>,
    leak_kib: usize,
}

impl AgentLoop {
    pub fn new(
        setup: &AgentSetup,
        body: ShellBody,
        out: mpsc::Sender<Outbound>,
        sink: GossipSink,
        remembered: Vec<protocol::Record>,
    ) -> AgentLoop {
        let id = setup.id;
        AgentLoop {
            id,
            keys: setup.keys.clone(),
            brain: Brain::new(id, setup.plan.clone(), setup.brain.clone(), setup.seed),
            driver: Driver::new(),
            body,
            out,
            sink,
            gossip_subs: HashMap::new(),
            cell: None,
            first_cell: None,
            remembered: Some(remembered).filter(|r| !r.is_empty()),
            stats: AgentStats {
                robot: id.0,
                ..AgentStats::default()
            },
            waits: Waits::default(),
            clock_offset_ms: setup.clock_offset_ms,
            cell_size: setup.cell_size,
            leaked: Vec::new(),
            leak_kib: setup.leak_kib,
        }
    }

    /// Until Ctrl-C or SIGTERM, or the body's slots close.
    pub async fn run(
        &mut self,
        radio: &Session,
        sensors: &mut watch::Receiver<Option<SensorReading>>,
        camera: &mut watch::Receiver<Option<CameraFrame>>,
        inbox: &mut mpsc::Receiver<Inbound>,
    ) -> anyhow::Result<()> {
        let shutdown = shutdown_signal();
        tokio::pin!(shutdown);
        loop {
            tokio::select! {
                _ = &mut shutdown => return Ok(()),
                changed = sensors.changed() => {
                    if changed.is_err() { return Ok(()); }
                    let Some(reading) = sensors.borrow_and_update().clone() else { continue };
                    self.on_sensors(reading, radio).await?;
                }
                changed = camera.changed() => {
                    if changed.is_err() { return Ok(()); }
                    let Some(frame) = camera.borrow_and_update().clone() else { continue };
                    self.on_camera(frame);
                }
                Some(msg) = inbox.recv() => self.on_inbound(msg),
            }
        }
    }

    async fn on_sensors(
        &mut self,
        mut reading: SensorReading,
        radio: &Session,
    ) -> anyhow::Result<()> {
        reading.at = reading.at.shifted_ms(self.clock_offset_ms);
        if reading.at.0.saturating_add(5_000) < self.body.now.0 {
            // The world restarted its clock: follow it (records keep their old stamps).
            self.stats.clock_resets += 1;
            tracing::warn!(from = %self.body.now, to = %reading.at, "world clock went backwards");
        }
        self.body.now = reading.at;
        let (now, id) = (self.body.now, self.id);
        self.stats.sensor_readings += 1;
        if self.leak_kib > 0 {
            // Written, so the pages are resident.
            self.leaked.push(vec![1; self.leak_kib * 1024]);
        }
        if let Some(records) = self.remembered.take() {
            let n = records.len();
            self.brain.restore(records, now);
            tracing::info!(
                records = n,
                kept = self.brain.table().len(),
                "restored records from the last run"
            );
            let records = self.brain.table().to_vec();
            robot_agent::Body::belief(
                &mut self.body,
                Belief {
                    robot: id,
                    at: now,
                    records,
                },
            );
        }
        let pose = reading.pose;
        self.driver.handle(
            &mut self.brain,
            Event::Sensors(reading),
            now,
            &mut self.body,
        );
        self.driver
            .handle(&mut self.brain, Event::Timer, now, &mut self.body);
        if self.stats.sensor_readings.is_multiple_of(POSE_EVERY) {
            let _ = self.out.try_send(Outbound::Pose(PoseReport {
                robot: id,
                at: now,
                pose,
            }));
        }
        if pose.is_finite() {
            let here = Cell::of(pose.x, pose.y, self.cell_size);
            if self.cell != Some(here) {
                subscribe_gossip(&mut self.gossip_subs, radio, &self.keys, here, &self.sink)
                    .await?;
                self.stats.cell_changes += u64::from(self.cell.is_some());
                self.first_cell.get_or_insert(here);
                self.cell = Some(here);
            }
        }
        Ok(())
    }

    fn on_camera(&mut self, mut frame: CameraFrame) {
        if self.stats.sensor_readings == 0 {
            self.stats.frames_before_first_reading += 1;
            return;
        }
        frame.taken_at = frame.taken_at.shifted_ms(self.clock_offset_ms);
        let event = Event::CameraFrame {
            frame_id: frame.frame_id,
            taken_at: frame.taken_at,
        };
        self.body.frame = Some(frame);
        self.driver
            .handle(&mut self.brain, event, self.body.now, &mut self.body);
        self.body.frame = None;
    }

    fn on_inbound(&mut self, msg: Inbound) {
        let now = self.body.now;
        match msg {
            Inbound::Gossip(g, arrived) => {
                self.sink
                    .queued_bytes
                    .fetch_sub(gossip_bytes(&g), Ordering::Relaxed);
                self.waits.record(arrived.elapsed());
                if self.cell.is_some() && self.cell != self.first_cell {
                    self.stats.gossip_after_cell_change += 1;
                }
                self.driver
                    .handle(&mut self.brain, Event::Gossip(g), now, &mut self.body);
                self.body.flush_heard();
            }
            Inbound::Identified { frame_id, people } => {
                let event = Event::Identified { frame_id, people };
                self.driver
                    .handle(&mut self.brain, event, now, &mut self.body);
            }
        }
    }

    /// Stop the tasks in order (each queue's senders gone before its task is awaited) and say
    /// what the brain and the body counted.
    pub async fn stop(mut self, tasks: Tasks) -> AgentStats {
        // A query in flight when the swarm stops (the face service may be going down too) is
        // not a failure of the service: the client stops first.
        tasks.face.abort();
        drop(self.gossip_subs);
        // The body holds senders of the queues below: they must be gone for those tasks to end.
        let counts = std::mem::take(&mut self.body.counts);
        drop(self.body);
        drop(self.out);
        let _ = tasks.outbox.await;
        tasks.radio.abort();
        let _ = tasks.beliefs.await;
        let mut stats = self.stats;
        (stats.gossip_wait_us_p99, stats.gossip_wait_us_max) = self.waits.p99_max();
        stats.brain = self.brain.stats().clone();
        stats.outbox_shed = counts.outbox_shed;
        stats.gossip_shed = counts.gossip_shed;
        stats.beliefs_shed = counts.beliefs_shed;
        stats.identify_requests = counts.identify_requests;
        stats
    }
}
