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

mod agent_loop;
mod body;
mod counters;
mod disk;
mod face_client;
mod gossip_in;
mod history_file;
mod records_file;
pub mod ros2;
mod tasks;

use agent_loop::AgentLoop;
use body::{ShellBody, ShellCounts};
use counters::Counters;
use gossip_in::GossipSink;
pub(crate) use gossip_in::Inbound;
use protocol::{CameraFrame, FloorPlan, KeySpace, RobotId, SensorReading, SimTime};
use robot_agent::{BrainConfig, BrainStats};
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;
use swarm_zenoh::subscribe;
use tasks::{CmdOut, Outbound};
use tokio::sync::{mpsc, watch};
use tokio::task::JoinHandle;
use zenoh::pubsub::Subscriber;
use zenoh::Session;

/// Gossip and identification results waiting for the brain. Gossip is full-state and repeated
/// every period, so what is shed under a flood is healed by the next round.
const INBOX: usize = 1024;
const OUTBOX: usize = 1024;
/// Frames waiting for the face service; more are dropped (the brain forgets them too).
const FACE_QUEUE: usize = 2;
/// Publish the pose every this many sensor readings.
const POSE_EVERY: u64 = 5;
/// Gossip waiting for the radio; its own queue and task, so a radio that stalls (a cut link)
/// never delays the robot's commands.
const RADIO_QUEUE: usize = 64;
/// Beliefs are published only on change, so one lost is never re-sent: they get their own queue
/// (deeper, and not behind commands), published with congestion control Block.
const BELIEF_QUEUE: usize = 4096;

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
    /// Sabotage for disk-full's failure test: the records writer gives up after a failed save.
    pub no_save_retry: bool,
    /// Sabotage for the soak's memory check: KiB held on to with every sensor reading.
    pub leak_kib: usize,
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
    /// Camera frames that came before the first sensor reading (the agent has no time or place
    /// yet to give a sighting): dropped at start-up, not held against the camera's clock.
    pub frames_before_first_reading: u64,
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

/// `session` carries the robot's body (sensors, camera, commands), its telemetry (pose, belief)
/// and the face service; `radio` carries gossip. They are the same session unless the robot's
/// peer network is separate from its body link (as on a real robot, or in a chaos test).
pub async fn run(
    session: &Session,
    radio: &Session,
    setup: AgentSetup,
) -> anyhow::Result<AgentStats> {
    let (id, keys) = (setup.id, setup.keys.clone());
    let counters = Counters::default();
    let (sensors_tx, sensors_rx) = watch::channel::<Option<SensorReading>>(None);
    let (camera_tx, camera_rx) = watch::channel::<Option<CameraFrame>>(None);
    let (in_tx, in_rx) = mpsc::channel::<Inbound>(INBOX);
    let (out_tx, out_rx) = mpsc::channel::<Outbound>(OUTBOX);
    let (belief_tx, belief_rx) = mpsc::channel::<history_file::Entry>(BELIEF_QUEUE);
    let (face_tx, face_rx) = mpsc::channel::<CameraFrame>(FACE_QUEUE);
    let (radio_tx, radio_rx) = mpsc::channel(RADIO_QUEUE);
    // How many beliefs the beliefs task has saved and logged: gossip waits for the beliefs
    // queued before it, so no record leaves the robot before its own files hold it.
    let (logged_tx, logged_rx) = watch::channel(0u64);
    let link = attach_body(session, &setup, &counters, sensors_tx, camera_tx).await?;
    let (state, remembered, history) = open_files(&setup)?;
    let tasks = Tasks::spawn(
        session,
        radio,
        &setup,
        &counters,
        TaskInputs {
            cmd_out: link.cmd_out,
            out_rx,
            radio_rx,
            logged_rx,
            belief_rx,
            logged_tx,
            face_rx,
            inbox: in_tx.clone(),
            state,
            history,
        },
    );
    let body = ShellBody {
        id,
        now: SimTime::ZERO,
        cell_size: setup.cell_size,
        frame: None,
        commands: out_tx.clone(),
        radio: radio_tx,
        beliefs: belief_tx,
        beliefs_queued: 0,
        face: face_tx,
        counts: ShellCounts::default(),
        heard: None,
        table_unqueued: false,
    };
    let sink = GossipSink {
        me: id,
        input: counters.gossip_in.clone(),
        inbox: in_tx,
        shed: counters.inbox_shed.clone(),
        queued_bytes: Arc::new(AtomicUsize::new(0)),
    };
    let mut agent = AgentLoop::new(&setup, body, out_tx, sink, remembered);
    tracing::info!(robot = %id, run = keys.prefix(), "agent running");
    // The receivers outlive the loop: a callback that fires while the agent stops finds its
    // slot or inbox still there (nothing is counted as shed that was not).
    let (mut sensors_rx, mut camera_rx, mut in_rx) = (sensors_rx, camera_rx, in_rx);
    let failed = link.ros2.as_ref().and_then(ros2::Ros2Body::failed);
    tokio::select! {
        ran = agent.run(radio, &mut sensors_rx, &mut camera_rx, &mut in_rx) => ran?,
        why = body_failed(failed) => anyhow::bail!("the ROS 2 robot cannot take commands: {why}"),
    }
    let mut stats = agent.stop(tasks).await;
    stats.ros2 = link.ros2.as_ref().map(ros2::Ros2Body::stats);
    counters.snapshot(&mut stats);
    drop(link.subscribers);
    tracing::info!(?stats, "agent stopped");
    Ok(stats)
}

/// Why the body can no longer work (a ROS 2 robot whose cmd_vel takes another type); pending
/// forever for a body that cannot fail so.
async fn body_failed(failed: Option<watch::Receiver<Option<String>>>) -> String {
    let Some(mut rx) = failed else {
        return std::future::pending().await;
    };
    let why = match rx.wait_for(Option::is_some).await {
        Ok(why) => why.clone(),
        Err(_) => None,
    };
    match why {
        Some(why) => why,
        None => std::future::pending().await,
    }
}

/// The agent's tasks, stopped in order when it stops.
struct Tasks {
    outbox: JoinHandle<()>,
    radio: JoinHandle<()>,
    beliefs: JoinHandle<()>,
    face: JoinHandle<()>,
}

/// What the tasks take over: their queues' receiving ends, and the files.
struct TaskInputs {
    cmd_out: CmdOut,
    out_rx: mpsc::Receiver<Outbound>,
    radio_rx: mpsc::Receiver<(protocol::Cell, protocol::Gossip, tasks::Logged)>,
    logged_rx: watch::Receiver<u64>,
    belief_rx: mpsc::Receiver<history_file::Entry>,
    logged_tx: watch::Sender<u64>,
    face_rx: mpsc::Receiver<CameraFrame>,
    inbox: mpsc::Sender<Inbound>,
    state: Option<records_file::StateFile>,
    history: Option<history_file::HistoryFile>,
}

impl Tasks {
    /// The outbox (body), the radio outbox (gossip), the beliefs (files, then network) and
    /// the face client.
    fn spawn(
        session: &Session,
        radio: &Session,
        setup: &AgentSetup,
        counters: &Counters,
        t: TaskInputs,
    ) -> Tasks {
        let keys = &setup.keys;
        let history = t
            .history
            .map(|h| std::sync::Arc::new(std::sync::Mutex::new(h)));
        let face = face_client::Client::new(
            session.clone(),
            keys.clone(),
            setup.face_timeout,
            counters.face_failures.clone(),
        );
        Tasks {
            outbox: tokio::spawn(tasks::outbox(
                session.clone(),
                keys.clone(),
                t.out_rx,
                t.cmd_out,
                counters.body_sent.clone(),
            )),
            radio: tokio::spawn(tasks::radio_outbox(
                radio.clone(),
                keys.clone(),
                t.radio_rx,
                t.logged_rx,
                counters.gossip_unlogged.clone(),
                history.clone(),
            )),
            beliefs: tokio::spawn(tasks::publish_beliefs(
                session.clone(),
                keys.clone(),
                t.belief_rx,
                tasks::BeliefFiles {
                    state: t.state,
                    history,
                    retry_failed_saves: !setup.no_save_retry,
                },
                counters.save_failures.clone(),
                t.logged_tx,
            )),
            face: tokio::spawn(face.run(t.face_rx, t.inbox)),
        }
    }
}

/// How the agent is attached to its body: what it subscribed to, and where commands go.
struct BodyAttachment {
    cmd_out: CmdOut,
    subscribers: Vec<Subscriber<()>>,
    ros2: Option<ros2::Ros2Body>,
}

/// Subscribe to the body's sensors and camera (the swarm's keys, or the ROS 2 robot's topics)
/// into the latest-value slots.
async fn attach_body(
    session: &Session,
    setup: &AgentSetup,
    counters: &Counters,
    sensors_tx: watch::Sender<Option<SensorReading>>,
    camera_tx: watch::Sender<Option<CameraFrame>>,
) -> anyhow::Result<BodyAttachment> {
    let (id, keys) = (setup.id, &setup.keys);
    match &setup.body {
        BodyLink::Native => {
            // A reading or frame for another robot, even on our key, is not ours to act on.
            let m = counters.misaddressed.clone();
            let sensors = subscribe(
                session,
                keys.sensors(id),
                &counters.body_in,
                move |r: SensorReading| {
                    if r.robot == id {
                        sensors_tx.send_replace(Some(r));
                    } else {
                        m.fetch_add(1, Ordering::Relaxed);
                    }
                },
            )
            .await?;
            let m = counters.misaddressed.clone();
            let camera = subscribe(
                session,
                keys.camera(id),
                &counters.body_in,
                move |f: CameraFrame| {
                    if f.robot == id {
                        camera_tx.send_replace(Some(f));
                    } else {
                        m.fetch_add(1, Ordering::Relaxed);
                    }
                },
            )
            .await?;
            Ok(BodyAttachment {
                cmd_out: CmdOut::Native,
                subscribers: vec![sensors, camera],
                ros2: None,
            })
        }
        BodyLink::Ros2(args) => {
            let b = ros2::Ros2Body::attach(session, id, args, sensors_tx, camera_tx).await?;
            Ok(BodyAttachment {
                cmd_out: CmdOut::Ros2(Box::new(b.cmd_publisher())),
                subscribers: Vec::new(),
                ros2: Some(b),
            })
        }
    }
}

/// The state file (and the records it remembers from the last run) and the history file.
fn open_files(
    setup: &AgentSetup,
) -> anyhow::Result<(
    Option<records_file::StateFile>,
    Vec<protocol::Record>,
    Option<history_file::HistoryFile>,
)> {
    let (id, run) = (setup.id, setup.keys.run());
    let state = match &setup.state_dir {
        Some(dir) => Some(match setup.power_cut {
            Some(ops) => records_file::StateFile::power_cut(dir, run, id.0, ops)?,
            None => records_file::StateFile::new(dir, run, id.0)?,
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
    Ok((state, remembered, history))
}
