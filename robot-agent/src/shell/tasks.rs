//! The agent's output tasks: commands and poses (the outbox), gossip (the radio outbox, behind
//! the beliefs it carries), beliefs (saved, logged, then published).

use super::history_file::{Entry, HistoryFile};
use super::{records_file, ros2};
use protocol::{Belief, Cell, Command, Gossip, KeySpace, PoseReport};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;
use swarm_zenoh::{put, put_reliable};
use tokio::sync::{mpsc, watch};
use zenoh::Session;

/// How often a state file save that failed is tried again.
const SAVE_RETRY: Duration = Duration::from_secs(1);
/// Beliefs saved and waiting for the network (a backlog beyond holds the beliefs task up).
const BELIEF_PUTS: usize = 256;
/// How long gossip waits for the beliefs before it to be saved and logged (a save takes
/// milliseconds; a disk that hangs longer gets gossip sent unlogged, counted).
const LOG_BEFORE_GOSSIP: Duration = Duration::from_secs(2);

/// Lossy body traffic: the next command or pose supersedes a dropped one.
pub(super) enum Outbound {
    Cmd(Command),
    Pose(PoseReport),
}

/// A gossip round's place behind the beliefs: it leaves once the beliefs queued before it are
/// saved and logged.
pub(super) struct Logged {
    pub beliefs_before: u64,
    pub queued: tokio::time::Instant,
}

/// The history file, shared by the beliefs task (tables, gossip heard) and the radio outbox
/// (gossip said).
pub(super) type SharedHistory = Arc<std::sync::Mutex<HistoryFile>>;

/// Where the beliefs task writes: the state file, the history, and whether a failed save is
/// retried (always, but for disk-full's sabotage).
pub(super) struct BeliefFiles {
    pub state: Option<records_file::StateFile>,
    pub history: Option<SharedHistory>,
    pub retry_failed_saves: bool,
}

/// Publishes every belief change, in order, each only once the records file holds it (or a newer
/// table): a robot killed right after publishing still has what it published when it restarts.
/// Beliefs that queued up meanwhile cost one write, of the newest table, not one each. When the
/// disk refuses (full, read-only), the belief is published anyway (the swarm's copies are then
/// the only ones) and the save retried every [`SAVE_RETRY`] until it succeeds. `logged_count`
/// counts the beliefs saved (or refused by the disk) and logged: the robot's gossip waits for
/// it, so what it tells others is in its own files first (a robot killed between the two would
/// otherwise have told the swarm sightings its state file and history never held).
pub(super) async fn publish_beliefs(
    session: Session,
    keys: KeySpace,
    mut rx: mpsc::Receiver<Entry>,
    files: BeliefFiles,
    save_failures: Arc<AtomicU64>,
    logged_count: watch::Sender<u64>,
) {
    let retry_failed_saves = files.retry_failed_saves;
    let mut file = files.state.map(Arc::new);
    let history = files.history;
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
        let newest = batch.iter().rev().find_map(|e| match e {
            Entry::Table(b, _) => Some(b),
            Entry::Heard(..) => None,
        });
        if let (Some(_), Some(last)) = (&file, newest) {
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
                if !retry_failed_saves {
                    tracing::warn!("sabotage: giving up on the records file");
                    file = None;
                    unsaved = None;
                }
            }
        }
        let n = batch.len() as u64;
        if let Some(h) = &history {
            let h = h.clone();
            let logged = std::mem::take(&mut batch);
            batch = tokio::task::spawn_blocking(move || {
                h.lock().expect("history").append(&logged);
                logged
            })
            .await
            .unwrap_or_default();
        }
        logged_count.send_modify(|c| *c += n);
        // Publishing goes on in its own task: a slow link must not hold up the files (and so
        // the gossip that waits for them). Only a backlog of a whole queue waits here.
        for e in batch.drain(..) {
            if let Entry::Table(b, _) = e {
                if puts.send(b).await.is_err() {
                    break;
                }
            }
        }
    }
    drop(puts);
    let _ = publisher.await;
}

/// Publishes what the brain decided. Network errors are logged and the message dropped: the
/// next command, pose or gossip round supersedes it.
pub(super) async fn radio_outbox(
    radio: Session,
    keys: KeySpace,
    mut rx: mpsc::Receiver<(Cell, Gossip, Logged)>,
    mut logged: watch::Receiver<u64>,
    unlogged: Arc<AtomicU64>,
    history: Option<SharedHistory>,
) {
    while let Some((cell, g, after)) = rx.recv().await {
        // A disk that hangs must not silence the robot: each round waits at most
        // LOG_BEFORE_GOSSIP from when it was made, then goes anyway.
        let wait = logged.wait_for(|n| *n >= after.beliefs_before);
        let deadline = after.queued + LOG_BEFORE_GOSSIP;
        let logged_first = matches!(tokio::time::timeout_at(deadline, wait).await, Ok(Ok(_)));
        if !logged_first {
            unlogged.fetch_add(1, Ordering::Relaxed);
        }
        // Written down before it goes out: whoever hears it, this robot's history has it.
        if let Some(h) = &history {
            h.lock().expect("history").said(&g, !logged_first);
        }
        if let Err(e) = put(&radio, &keys.gossip(cell), &g).await {
            tracing::debug!(error = %e, "gossip publish failed");
        }
    }
}

/// Where commands go: the swarm's `cmd` key, or the ROS 2 robot's `cmd_vel`.
pub(super) enum CmdOut {
    Native,
    Ros2(Box<ros2::CmdPublisher>),
}

pub(super) async fn outbox(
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
