//! The brain's body over Zenoh: every action becomes a message on a bounded queue, never a wait.

use super::history_file::Entry;
use super::tasks::{Logged, Outbound};
use protocol::{Belief, CameraFrame, Cell, Command, Gossip, PersonId, RobotId, SimTime};
use robot_agent::Body;
use tokio::sync::mpsc;

/// What the shell counts while carrying out the brain's actions.
#[derive(Debug, Default)]
pub(super) struct ShellCounts {
    pub outbox_shed: u64,
    pub gossip_shed: u64,
    pub beliefs_shed: u64,
    pub identify_requests: u64,
}

/// The agent's body over Zenoh: every action becomes a message on a bounded queue, never a wait.
/// Beliefs go to the beliefs task, which also writes the records file: the brain never waits on
/// the disk.
pub(super) struct ShellBody {
    pub id: RobotId,
    /// The robot's clock: the time of its last sensor reading.
    pub now: SimTime,
    pub cell_size: f64,
    /// The camera frame being handled (its JPEG goes to the face service on `identify`).
    pub frame: Option<CameraFrame>,
    pub commands: mpsc::Sender<Outbound>,
    pub radio: mpsc::Sender<(Cell, Gossip, Logged)>,
    /// Beliefs and the gossip heard, in the brain's order, for the beliefs task.
    pub beliefs: mpsc::Sender<Entry>,
    pub beliefs_queued: u64,
    pub face: mpsc::Sender<CameraFrame>,
    pub counts: ShellCounts,
    /// A gossip message just taken in, written with the table it leads to (if it changes it):
    /// the two reach the history, or a crash, together.
    pub heard: Option<protocol::GossipNote>,
    /// A table was shed (the queue full): the next gossip round writes its table first, so
    /// nothing leaves the robot that its files do not hold.
    pub table_unqueued: bool,
}

impl ShellBody {
    /// After the brain took a message in: one that changed nothing is written alone, with room
    /// to spare only (a note must never crowd a table out of the queue).
    pub fn flush_heard(&mut self) {
        if let Some(note) = self.heard.take() {
            if self.beliefs.capacity() > self.beliefs.max_capacity() / 2 {
                self.queue(Entry::Heard(note, self.now));
            }
        }
    }

    fn queue(&mut self, e: Entry) -> bool {
        let queued = self.beliefs.try_send(e).is_ok();
        if queued {
            self.beliefs_queued += 1;
        }
        queued
    }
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
        if self.table_unqueued {
            let table = Belief {
                robot: self.id,
                at: self.now,
                records: g.records.clone(),
            };
            if !self.queue(Entry::Table(table, None)) {
                self.counts.gossip_shed += 1;
                return;
            }
            self.table_unqueued = false;
        }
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
        let heard = self.heard.take();
        if !self.queue(Entry::Table(b, heard)) {
            self.counts.beliefs_shed += 1;
            self.table_unqueued = true;
        }
    }

    fn heard(&mut self, note: protocol::GossipNote) {
        // A note shed with a full queue costs the checker one check, nothing else.
        self.flush_heard();
        self.heard = Some(note);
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
