//! The Zenoh shell around the brain: a few actors with bounded mailboxes.
//!
//! - Zenoh callbacks decode what arrives. Sensors and camera go into latest-value slots (an old
//!   reading or frame is worth nothing once a newer one exists: the oldest is what gets dropped);
//!   gossip and identification results go into the brain's bounded inbox.
//! - The brain task owns the [`Brain`], feeds it events and turns its actions into messages; it
//!   also re-declares the 3x3 gossip subscriptions when the robot crosses into another cell.
//! - The outbox task publishes; the perception task talks to the face service.
//!
//! Nothing here blocks on a peer: if the world, a peer or the face service disappears, the tasks
//! idle and pick up again when messages return.

mod disk;
mod face_client;
mod history_file;
mod records_file;
pub mod ros2;

use protocol::{
    Belief, CameraFrame, Cell, Command, FloorPlan, Gossip, KeySpace, PersonId, PoseReport, RobotId,
    SensorReading, SimTime,
};
use robot_agent::{Body, Brain, BrainConfig, BrainStats, Driver, Event};
use serde::Serialize;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;
use swarm_zenoh::{put, put_reliable, shutdown_signal, subscribe, InputStats};
use tokio::sync::{mpsc, watch};
use zenoh::pubsub::Subscriber;
use zenoh::Session;

/// Gossip and identification results waiting for the brain. Gossip is full-state and repeated
/// every period, so what is shed under a flood is healed by the next round.
const INBOX: usize = 1024;
/// ... and bounded in bytes too: a gossip message holds at most the table's cap of records, so
/// the count alone would allow tens of megabytes of names.
const INBOX_BYTES: usize = 4 << 20;
const OUTBOX: usize = 1024;
/// Frames waiting for the face service; more are dropped (the brain forgets them too).
const FACE_QUEUE: usize = 2;
/// How often a state file save that failed is tried again.
const SAVE_RETRY: Duration = Duration::from_secs(1);
/// Publish the pose every this many sensor readings.
const POSE_EVERY: u64 = 5;

pub use records_file::bench as bench_state_file;

pub struct AgentSetup {
    pub id: RobotId,
    pub plan: Arc<FloorPlan>,
    pub brain: BrainConfig,
    pub keys: KeySpace,
    pub cell_size: f64,
    pub face_timeout: Duration,
    pub seed: u64,
    /// Where to remember records across restarts (None: memory only).
    pub state_dir: Option<std::path::PathBuf>,
    /// Where to append every change of the records table (the chaos checker's input).
    pub history_dir: Option<std::path::PathBuf>,
    /// Sabotage for the checker's own failure test: ignore all incoming gossip.
    pub drop_gossip: bool,
    /// Simulated power loss: the state file's disk dies at this operation (see `disk::PowerCut`).
    pub power_cut: Option<u64>,
    /// This robot's clock offset from the one it reads, ms (`--clock-offset-ms`).
    pub clock_offset_ms: i64,
    /// The body the brain drives: the swarm's own keys, or a ROS 2 robot.
    pub body: BodyLink,
}

/// How sensors come in and commands go out.
#[derive(Debug, Clone)]
pub enum BodyLink {
    Native,
    Ros2(Box<ros2::Ros2Args>),
}

/// Counters reported when the agent stops.
#[derive(Debug, Default, Serialize)]
pub struct AgentStats {
    pub robot: u32,
    pub brain: BrainStats,
    pub sensor_readings: u64,
    pub messages_received: u64,
    pub messages_rejected: u64,
    pub inbox_shed: u64,
    pub outbox_shed: u64,
    pub beliefs_shed: u64,
    /// Own gossip rounds dropped because the radio was not keeping up (the next round has it all).
    pub gossip_shed: u64,
    /// Own gossip rounds sent before the beliefs queued ahead of them were saved and logged
    /// (the disk took longer than 2 s).
    pub gossip_unlogged: u64,
    pub cell_changes: u64,
    /// Sensor readings or frames whose payload names another robot than the key (refused).
    pub misaddressed: u64,
    /// Gossip merged while in a cell other than the first: proof that re-subscription works.
    pub gossip_after_cell_change: u64,
    pub identify_requests: u64,
    pub identify_failures: u64,
    /// Saves of the state file that failed (a full or broken disk); retried until one succeeds.
    pub state_save_failures: u64,
    pub clock_resets: u64,
    /// How long gossip waited in the inbox before the brain merged it (microseconds).
    pub gossip_wait_us_p99: u64,
    pub gossip_wait_us_max: u64,
    /// Payload bytes of the body link: sensor readings and camera frames in, commands out (the
    /// swarm's own messages, or ROS 2's CDR with `--body ros2`).
    pub body_bytes_received: u64,
    pub body_bytes_sent: u64,
    /// With `--body ros2`: what the ROS 2 body received, refused and sent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ros2: Option<ros2::Ros2Stats>,
}

/// The last few thousand inbox waits, for a percentile at the end.
#[derive(Default)]
struct Waits {
    samples: Vec<u64>,
    next: usize,
    max: u64,
}

impl Waits {
    const KEEP: usize = 20_000;

    fn record(&mut self, d: Duration) {
        let us = d.as_micros().min(u128::from(u64::MAX)) as u64;
        self.max = self.max.max(us);
        if self.samples.len() < Self::KEEP {
            self.samples.push(us);
        } else {
            self.samples[self.next] = us;
            self.next = (self.next + 1) % Self::KEEP;
        }
    }

    fn p99_max(&self) -> (u64, u64) {
        let mut s = self.samples.clone();
        s.sort_unstable();
        let p99 = s
            .get(s.len().saturating_sub(1) * 99 / 100)
            .copied()
            .unwrap_or(0);
        (p99, self.max)
    }
}

pub(crate) enum Inbound {
    /// With when it arrived, to measure how long merges wait under load.
    Gossip(Gossip, std::time::Instant),
    Identified {
        frame_id: u64,
        people: Vec<PersonId>,
    },
}

/// Lossy body traffic: the next command or pose supersedes a dropped one.
enum Outbound {
    Cmd(Command),
    Pose(PoseReport),
}

/// Gossip waiting for the radio; its own queue and task, so a radio that stalls (a cut link)
/// never delays the robot's commands.
const RADIO_QUEUE: usize = 64;

/// Beliefs are published only on change, so one lost is never re-sent: they get their own queue
/// (deeper, and not behind commands), published with congestion control Block.
const BELIEF_QUEUE: usize = 4096;
/// Beliefs saved and waiting for the network (a backlog beyond holds the beliefs task up).
const BELIEF_PUTS: usize = 256;
/// How long gossip waits for the beliefs before it to be saved and logged (a save takes
/// milliseconds; a disk that hangs longer gets gossip sent unlogged, counted).
const LOG_BEFORE_GOSSIP: Duration = Duration::from_secs(2);

/// `session` carries the robot's body (sensors, camera, commands), its telemetry (pose, belief)
/// and the face service; `radio` carries gossip. They are the same session unless the robot's
/// peer network is separate from its body link (as on a real robot, or in a chaos test).
pub async fn run(
    session: &Session,
    radio: &Session,
    setup: AgentSetup,
) -> anyhow::Result<AgentStats> {
    let id = setup.id;
    let keys = setup.keys.clone();
    let input = Arc::new(InputStats::default());
    let inbox_shed = Arc::new(AtomicU64::new(0));
    let queued_bytes = Arc::new(AtomicUsize::new(0));

    let (sensors_tx, mut sensors_rx) = watch::channel::<Option<SensorReading>>(None);
    let (camera_tx, mut camera_rx) = watch::channel::<Option<CameraFrame>>(None);
    let (in_tx, mut in_rx) = mpsc::channel::<Inbound>(INBOX);
    let (out_tx, out_rx) = mpsc::channel::<Outbound>(OUTBOX);
    let (belief_tx, belief_rx) = mpsc::channel::<Belief>(BELIEF_QUEUE);
    let (face_tx, face_rx) = mpsc::channel::<CameraFrame>(FACE_QUEUE);

    // A reading or frame for another robot, even on our key, is not ours to act on.
    let misaddressed = Arc::new(AtomicU64::new(0));
    let mut native_subs = Vec::new();
    let body_input = Arc::new(InputStats::default());
    let body_sent = Arc::new(AtomicU64::new(0));
    let mut ros2_body = None;
    let cmd_out = match &setup.body {
        BodyLink::Native => {
            let m = misaddressed.clone();
            native_subs.push(
                subscribe(
                    session,
                    keys.sensors(id),
                    &body_input,
                    move |r: SensorReading| {
                        if r.robot == id {
                            sensors_tx.send_replace(Some(r));
                        } else {
                            m.fetch_add(1, Ordering::Relaxed);
                        }
                    },
                )
                .await?,
            );
            let m = misaddressed.clone();
            native_subs.push(
                subscribe(
                    session,
                    keys.camera(id),
                    &body_input,
                    move |f: CameraFrame| {
                        if f.robot == id {
                            camera_tx.send_replace(Some(f));
                        } else {
                            m.fetch_add(1, Ordering::Relaxed);
                        }
                    },
                )
                .await?,
            );
            CmdOut::Native
        }
        BodyLink::Ros2(args) => {
            let b = ros2::Ros2Body::attach(session, id, args, sensors_tx, camera_tx).await?;
            let p = b.cmd_publisher();
            ros2_body = Some(b);
            CmdOut::Ros2(p)
        }
    };

    let (radio_tx, radio_rx) = mpsc::channel::<(Cell, Gossip, Logged)>(RADIO_QUEUE);
    // How many beliefs the beliefs task has saved and logged: gossip waits for the beliefs
    // queued before it, so no record leaves the robot before its own files hold it.
    let (logged_tx, logged_rx) = watch::channel(0u64);
    let gossip_unlogged = Arc::new(AtomicU64::new(0));
    let outbox = tokio::spawn(outbox(
        session.clone(),
        keys.clone(),
        out_rx,
        cmd_out,
        body_sent.clone(),
    ));
    let radio_out = tokio::spawn(radio_outbox(
        radio.clone(),
        keys.clone(),
        radio_rx,
        logged_rx,
        gossip_unlogged.clone(),
    ));
    let state = match &setup.state_dir {
        Some(dir) => Some(match setup.power_cut {
            Some(ops) => records_file::StateFile::power_cut(dir, keys.run(), id.0, ops)?,
            None => records_file::StateFile::new(dir, keys.run(), id.0)?,
        }),
        None => None,
    };
    let remembered = state
        .as_ref()
        .map(records_file::StateFile::load)
        .unwrap_or_default();
    let history = match &setup.history_dir {
        Some(dir) => Some(history_file::HistoryFile::open(dir, id)?),
        None => None,
    };
    let save_failures = Arc::new(AtomicU64::new(0));
    let beliefs = tokio::spawn(publish_beliefs(
        session.clone(),
        keys.clone(),
        belief_rx,
        state,
        history,
        save_failures.clone(),
        logged_tx,
    ));
    let face_failures = Arc::new(AtomicU64::new(0));
    let face = face_client::Client::new(
        session.clone(),
        keys.clone(),
        setup.face_timeout,
        face_failures.clone(),
    );
    let face_task = tokio::spawn(face.run(face_rx, in_tx.clone()));

    let mut brain = Brain::new(id, setup.plan.clone(), setup.brain.clone(), setup.seed);
    // Restored records enter the table with the first sensor reading (the clock: they pass
    // the future check against it) and are announced as a belief then.
    let mut remembered = Some(remembered).filter(|r| !r.is_empty());
    let mut stats = AgentStats {
        robot: id.0,
        ..AgentStats::default()
    };
    let mut cell: Option<Cell> = None;
    let mut first_cell: Option<Cell> = None;
    let mut gossip_subs: HashMap<Cell, Subscriber<()>> = HashMap::new();
    let sink = GossipSink {
        me: id,
        input: input.clone(),
        inbox: in_tx.clone(),
        shed: inbox_shed.clone(),
        queued_bytes: queued_bytes.clone(),
    };
    let mut body = ShellBody {
        id,
        now: SimTime::ZERO,
        cell_size: setup.cell_size,
        frame: None,
        commands: out_tx.clone(),
        radio: radio_tx,
        beliefs: belief_tx.clone(),
        beliefs_queued: 0,
        face: face_tx,
        counts: ShellCounts::default(),
    };
    let mut driver = Driver::new();
    let mut waits = Waits::default();
    let shutdown = shutdown_signal();
    tokio::pin!(shutdown);
    tracing::info!(robot = %id, run = keys.prefix(), "agent running");

    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            changed = sensors_rx.changed() => {
                if changed.is_err() { break; }
                let Some(mut reading) = sensors_rx.borrow_and_update().clone() else { continue };
                reading.at = reading.at.shifted_ms(setup.clock_offset_ms);
                if reading.at.0.saturating_add(5_000) < body.now.0 {
                    // The world restarted its clock: follow it (records keep their old stamps).
                    stats.clock_resets += 1;
                    tracing::warn!(from = %body.now, to = %reading.at, "world clock went backwards");
                }
                body.now = reading.at;
                let now = body.now;
                stats.sensor_readings += 1;
                if let Some(records) = remembered.take() {
                    let n = records.len();
                    brain.restore(records, now);
                    tracing::info!(records = n, kept = brain.table().len(), "restored records from the last run");
                    body.belief(Belief { robot: id, at: now, records: brain.table().to_vec() });
                }
                let pose = reading.pose;
                driver.handle(&mut brain, Event::Sensors(reading), now, &mut body);
                driver.handle(&mut brain, Event::Timer, now, &mut body);
                if stats.sensor_readings.is_multiple_of(POSE_EVERY) {
                    let _ = out_tx.try_send(Outbound::Pose(PoseReport { robot: id, at: now, pose }));
                }
                if pose.is_finite() {
                    let here = Cell::of(pose.x, pose.y, setup.cell_size);
                    if cell != Some(here) {
                        subscribe_gossip(&mut gossip_subs, radio, &keys, here, &sink).await?;
                        stats.cell_changes += u64::from(cell.is_some());
                        first_cell.get_or_insert(here);
                        cell = Some(here);
                    }
                }
            }
            changed = camera_rx.changed() => {
                if changed.is_err() { break; }
                let Some(mut frame) = camera_rx.borrow_and_update().clone() else { continue };
                frame.taken_at = frame.taken_at.shifted_ms(setup.clock_offset_ms);
                let event = Event::CameraFrame { frame_id: frame.frame_id, taken_at: frame.taken_at };
                body.frame = Some(frame);
                driver.handle(&mut brain, event, body.now, &mut body);
                body.frame = None;
            }
            Some(msg) = in_rx.recv() => match msg {
                Inbound::Gossip(g, arrived) => {
                    queued_bytes.fetch_sub(gossip_bytes(&g), Ordering::Relaxed);
                    waits.record(arrived.elapsed());
                    if cell.is_some() && cell != first_cell {
                        stats.gossip_after_cell_change += 1;
                    }
                    if !setup.drop_gossip {
                        driver.handle(&mut brain, Event::Gossip(g), body.now, &mut body);
                    }
                }
                Inbound::Identified { frame_id, people } => {
                    driver.handle(&mut brain, Event::Identified { frame_id, people }, body.now, &mut body);
                }
            },
        }
    }
    // A query in flight when the swarm stops (the face service may be going down too) is not a
    // failure of the service: the client stops first.
    face_task.abort();
    drop(gossip_subs);
    // The body holds senders of the queues below: they must be gone for those tasks to end.
    let counts = std::mem::take(&mut body.counts);
    drop(body);
    drop(out_tx);
    drop(belief_tx);
    let _ = outbox.await;
    radio_out.abort();
    let _ = beliefs.await;
    stats.identify_failures = face_failures.load(Ordering::Relaxed);
    stats.gossip_unlogged = gossip_unlogged.load(Ordering::Relaxed);
    stats.state_save_failures = save_failures.load(Ordering::Relaxed);
    (stats.gossip_wait_us_p99, stats.gossip_wait_us_max) = waits.p99_max();
    stats.brain = brain.stats().clone();
    stats.messages_received = input.received();
    stats.messages_rejected = input.rejected();
    stats.inbox_shed = inbox_shed.load(Ordering::Relaxed);
    stats.misaddressed = misaddressed.load(Ordering::Relaxed);
    stats.outbox_shed = counts.outbox_shed;
    stats.gossip_shed = counts.gossip_shed;
    stats.beliefs_shed = counts.beliefs_shed;
    stats.identify_requests = counts.identify_requests;
    stats.ros2 = ros2_body.as_ref().map(ros2::Ros2Body::stats);
    match &stats.ros2 {
        Some(r) => {
            stats.body_bytes_received = r.bytes_received;
            stats.body_bytes_sent = r.bytes_sent;
        }
        None => {
            stats.body_bytes_received = body_input.bytes();
            stats.body_bytes_sent = body_sent.load(Ordering::Relaxed);
        }
    }
    stats.messages_received += body_input.received();
    stats.messages_rejected += body_input.rejected();
    drop(native_subs);
    tracing::info!(?stats, "agent stopped");
    Ok(stats)
}

/// A gossip round's place behind the beliefs: it leaves once the beliefs queued before it are
/// saved and logged.
struct Logged {
    beliefs_before: u64,
    queued: tokio::time::Instant,
}

/// What the shell counts while carrying out the brain's actions.
#[derive(Debug, Default)]
struct ShellCounts {
    outbox_shed: u64,
    gossip_shed: u64,
    beliefs_shed: u64,
    identify_requests: u64,
}

/// The agent's body over Zenoh: every action becomes a message on a bounded queue, never a wait.
/// Beliefs go to the beliefs task, which also writes the records file: the brain never waits on
/// the disk.
struct ShellBody {
    id: RobotId,
    /// The robot's clock: the time of its last sensor reading.
    now: SimTime,
    cell_size: f64,
    /// The camera frame being handled (its JPEG goes to the face service on `identify`).
    frame: Option<CameraFrame>,
    commands: mpsc::Sender<Outbound>,
    radio: mpsc::Sender<(Cell, Gossip, Logged)>,
    beliefs: mpsc::Sender<Belief>,
    beliefs_queued: u64,
    face: mpsc::Sender<CameraFrame>,
    counts: ShellCounts,
}

impl Body for ShellBody {
    fn drive(&mut self, velocity: protocol::Velocity) {
        let cmd = Command {
            robot: self.id,
            at: self.now,
            velocity,
        };
        if self.commands.try_send(Outbound::Cmd(cmd)).is_err() {
            self.counts.outbox_shed += 1;
        }
    }

    fn broadcast(&mut self, g: Gossip) {
        let c = Cell::of(g.sender_pose.x, g.sender_pose.y, self.cell_size);
        let logged = Logged {
            beliefs_before: self.beliefs_queued,
            queued: tokio::time::Instant::now(),
        };
        if self.radio.try_send((c, g, logged)).is_err() {
            self.counts.gossip_shed += 1;
        }
    }

    fn belief(&mut self, b: Belief) {
        if self.beliefs.try_send(b).is_err() {
            self.counts.beliefs_shed += 1;
        } else {
            self.beliefs_queued += 1;
        }
    }

    fn identify(&mut self, frame_id: u64) -> Option<Vec<PersonId>> {
        let frame = self.frame.take().filter(|f| f.frame_id == frame_id)?;
        self.counts.identify_requests += 1;
        // A full queue means the face service is slow: this frame is skipped. The answer, if
        // any, comes back through the inbox.
        let _ = self.face.try_send(frame);
        None
    }
}

/// Where a gossip subscription delivers: the brain's inbox, counting what is refused or shed.
#[derive(Clone)]
struct GossipSink {
    me: RobotId,
    input: Arc<InputStats>,
    inbox: mpsc::Sender<Inbound>,
    shed: Arc<AtomicU64>,
    /// Bytes of gossip waiting in the inbox (see [`INBOX_BYTES`]).
    queued_bytes: Arc<AtomicUsize>,
}

/// What a gossip message weighs in the inbox: its records, names included.
fn gossip_bytes(g: &Gossip) -> usize {
    64 + g
        .records
        .iter()
        .map(|r| std::mem::size_of::<protocol::Record>() + r.person.0.len())
        .sum::<usize>()
}

/// Keep `subs` on exactly the 3x3 gossip cells around `here`: cells that stay in the
/// neighbourhood keep their subscription (no gap, no churn), the new ones are declared before the
/// ones left behind are dropped (and so undeclared).
async fn subscribe_gossip(
    subs: &mut HashMap<Cell, Subscriber<()>>,
    session: &Session,
    keys: &KeySpace,
    here: Cell,
    sink: &GossipSink,
) -> anyhow::Result<()> {
    let wanted = here.neighbourhood();
    for c in wanted {
        if subs.contains_key(&c) {
            continue;
        }
        let GossipSink {
            me,
            input,
            inbox,
            shed,
            queued_bytes,
        } = sink.clone();
        let sub = subscribe(session, keys.gossip(c), &input, move |g: Gossip| {
            if g.sender == me {
                return;
            }
            let bytes = gossip_bytes(&g);
            // Over the byte budget: shed (the sender repeats its whole table next round).
            if queued_bytes.fetch_add(bytes, Ordering::Relaxed) + bytes > INBOX_BYTES
                || inbox
                    .try_send(Inbound::Gossip(g, std::time::Instant::now()))
                    .is_err()
            {
                queued_bytes.fetch_sub(bytes, Ordering::Relaxed);
                shed.fetch_add(1, Ordering::Relaxed);
            }
        })
        .await?;
        subs.insert(c, sub);
    }
    subs.retain(|c, _| wanted.contains(c));
    Ok(())
}

/// Publishes every belief change, in order, each only once the records file holds it (or a newer
/// table): a robot killed right after publishing still has what it published when it restarts.
/// Beliefs that queued up meanwhile cost one write, of the newest table, not one each. When the
/// disk refuses (full, read-only), the belief is published anyway (the swarm's copies are then
/// the only ones) and the save retried every [`SAVE_RETRY`] until it succeeds. `logged_count`
/// counts the beliefs saved (or refused by the disk) and logged: the robot's gossip waits for
/// it, so what it tells others is in its own files first (a robot killed between the two would
/// otherwise have told the swarm sightings its state file and history never held).
async fn publish_beliefs(
    session: Session,
    keys: KeySpace,
    mut rx: mpsc::Receiver<Belief>,
    file: Option<records_file::StateFile>,
    history: Option<history_file::HistoryFile>,
    save_failures: Arc<AtomicU64>,
    logged_count: watch::Sender<u64>,
) {
    let file = file.map(Arc::new);
    let history = history.map(|h| Arc::new(std::sync::Mutex::new(h)));
    let (puts, mut to_put) = mpsc::channel::<Belief>(BELIEF_PUTS);
    let publisher = tokio::spawn(async move {
        while let Some(b) = to_put.recv().await {
            if let Err(e) = put_reliable(&session, &keys.belief(b.robot), &b).await {
                tracing::debug!(error = %e, "publishing a belief failed");
            }
        }
    });
    let mut batch = Vec::new();
    // The newest table the file does not hold yet.
    let mut unsaved: Option<Vec<protocol::Record>> = None;
    let mut retry = tokio::time::interval(SAVE_RETRY);
    retry.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        tokio::select! {
            first = rx.recv() => {
                let Some(first) = first else { break };
                batch.push(first);
            }
            _ = retry.tick(), if unsaved.is_some() => {}
        }
        while let Ok(b) = rx.try_recv() {
            batch.push(b);
        }
        if let (Some(_), Some(last)) = (&file, batch.last()) {
            unsaved = Some(last.records.clone());
        }
        if let (Some(f), Some(records)) = (&file, unsaved.take()) {
            let f = f.clone();
            let saved = tokio::task::spawn_blocking(move || {
                let r = f.save(&records);
                (r, records, f)
            })
            .await;
            if let Ok((Err(e), records, f)) = saved {
                if save_failures
                    .fetch_add(1, Ordering::Relaxed)
                    .is_multiple_of(100)
                {
                    tracing::warn!(path = %f.path().display(), error = %e, "cannot save records; retrying");
                }
                unsaved = Some(records);
            }
        }
        if let Some(h) = &history {
            let (h, logged) = (h.clone(), batch.clone());
            let _ = tokio::task::spawn_blocking(move || {
                h.lock().expect("history").append(&logged);
            })
            .await;
        }
        logged_count.send_modify(|n| *n += batch.len() as u64);
        // Publishing goes on in its own task: a slow link must not hold up the files (and so
        // the gossip that waits for them). Only a backlog of a whole queue waits here.
        for b in batch.drain(..) {
            if puts.send(b).await.is_err() {
                break;
            }
        }
    }
    drop(puts);
    let _ = publisher.await;
}

/// Publishes what the brain decided. Network errors are logged and the message dropped: the
/// next command, pose or gossip round supersedes it.
async fn radio_outbox(
    radio: Session,
    keys: KeySpace,
    mut rx: mpsc::Receiver<(Cell, Gossip, Logged)>,
    mut logged: watch::Receiver<u64>,
    unlogged: Arc<AtomicU64>,
) {
    while let Some((cell, g, after)) = rx.recv().await {
        // A disk that hangs must not silence the robot: each round waits at most
        // LOG_BEFORE_GOSSIP from when it was made, then goes anyway.
        let wait = logged.wait_for(|n| *n >= after.beliefs_before);
        let deadline = after.queued + LOG_BEFORE_GOSSIP;
        if !matches!(tokio::time::timeout_at(deadline, wait).await, Ok(Ok(_))) {
            unlogged.fetch_add(1, Ordering::Relaxed);
        }
        if let Err(e) = put(&radio, &keys.gossip(cell), &g).await {
            tracing::debug!(error = %e, "gossip publish failed");
        }
    }
}

/// Where commands go: the swarm's `cmd` key, or the ROS 2 robot's `cmd_vel`.
enum CmdOut {
    Native,
    Ros2(ros2::CmdPublisher),
}

async fn outbox(
    session: Session,
    keys: KeySpace,
    mut rx: mpsc::Receiver<Outbound>,
    mut cmd_out: CmdOut,
    body_sent: Arc<AtomicU64>,
) {
    while let Some(msg) = rx.recv().await {
        let result = match (&msg, &mut cmd_out) {
            (Outbound::Cmd(c), CmdOut::Native) => {
                body_sent.fetch_add(protocol::encode(c).len() as u64, Ordering::Relaxed);
                put(&session, &keys.cmd(c.robot), c).await
            }
            (Outbound::Cmd(c), CmdOut::Ros2(p)) => p.publish(&session, c).await,
            (Outbound::Pose(p), _) => put(&session, &keys.pose(p.robot), p).await,
        };
        if let Err(e) = result {
            tracing::debug!(error = %e, "publish failed");
        }
    }
}
