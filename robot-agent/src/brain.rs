//! The agent brain: events in, actions out.

use crate::walk::{BallisticWalk, WalkConfig};
use protocol::{
    Belief, FloorPlan, Gossip, LocationId, MergeOutcome, PersonId, Pose, Record, RecordTable,
    RejectReason, RobotId, SensorReading, SimTime, Velocity,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;
use std::sync::Arc;

#[derive(Debug, Clone, PartialEq)]
pub struct BrainConfig {
    pub walk: WalkConfig,
    /// Radio range, m (paper: 2.5 m). Gossip from senders farther than this is dropped.
    pub range: f64,
    /// Gossip period, ms (*: 1 s; the paper's robots send "all [their] data" to robots in range).
    pub gossip_period_ms: u64,
    /// Records stamped more than this after our clock are refused (*: 2 s of clock skew).
    pub future_tolerance_ms: u64,
    /// Frames awaiting identification beyond this are forgotten, oldest first (*: 8).
    pub max_pending_frames: usize,
    /// Bounds against hostile or broken peers: records per gossip message, distinct persons in
    /// the table, bytes of a person's name (*: far above an office's population).
    pub max_records_per_message: usize,
    pub max_persons: usize,
    pub max_person_name: usize,
}

impl Default for BrainConfig {
    fn default() -> Self {
        BrainConfig {
            walk: WalkConfig::default(),
            range: 2.5,
            gossip_period_ms: 1000,
            future_tolerance_ms: 2000,
            max_pending_frames: 8,
            max_records_per_message: 256,
            max_persons: 1024,
            max_person_name: 64,
        }
    }
}

/// What the brain is told.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// Pose, lidar and IMU: runs one control step.
    Sensors(SensorReading),
    /// A camera frame was taken (the shell holds the image).
    CameraFrame { frame_id: u64, taken_at: SimTime },
    /// The face service's answer for a frame: the enrolled people it recognised.
    Identified {
        frame_id: u64,
        people: Vec<PersonId>,
    },
    /// Another robot's records.
    Gossip(Gossip),
    /// Time passes (gossip schedule).
    Timer,
}

/// What the brain asks the shell to do.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Send this velocity to the motors.
    Drive(Velocity),
    /// Broadcast to robots in range.
    Broadcast(Gossip),
    /// Send frame `frame_id` to the face service.
    Identify { frame_id: u64 },
    /// The records table changed (published as `belief`).
    BeliefChanged(Belief),
}

/// Counters for telemetry and tests.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct BrainStats {
    pub frames: u64,
    pub frames_unlocated: u64,
    pub frames_dropped: u64,
    pub identified_unknown_frame: u64,
    pub sightings: u64,
    pub gossip_sent: u64,
    pub gossip_received: u64,
    pub gossip_out_of_range: u64,
    pub gossip_bad_pose: u64,
    pub records_merged: u64,
    pub records_rejected_future: u64,
    pub records_rejected_location: u64,
    /// Records refused by the size bounds (oversized message, name or table).
    pub records_rejected_bounds: u64,
}

#[derive(Debug, Clone, Copy)]
struct PendingFrame {
    frame_id: u64,
    taken_at: SimTime,
    location: LocationId,
}

pub struct Brain {
    id: RobotId,
    cfg: BrainConfig,
    plan: Arc<FloorPlan>,
    walk: BallisticWalk,
    table: RecordTable,
    pose: Option<Pose>,
    pending: VecDeque<PendingFrame>,
    next_gossip: SimTime,
    rng: ChaCha8Rng,
    stats: BrainStats,
}

impl Brain {
    /// A brain for robot `id`; `seed` drives its random turns and gossip phase.
    pub fn new(id: RobotId, plan: Arc<FloorPlan>, cfg: BrainConfig, seed: u64) -> Brain {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // A random phase so robots do not all gossip in the same instant.
        let next_gossip = SimTime(rng.gen_range(0..cfg.gossip_period_ms.max(1)));
        Brain {
            id,
            walk: BallisticWalk::new(cfg.walk.clone()),
            cfg,
            plan,
            table: RecordTable::new(),
            pose: None,
            pending: VecDeque::new(),
            next_gossip,
            rng,
            stats: BrainStats::default(),
        }
    }

    /// Start from records remembered across a restart (they pass the same checks as gossip).
    pub fn restore(&mut self, records: Vec<Record>, now: SimTime) {
        let locations = self.plan.locations.len();
        for r in records {
            let _ = self.table.merge_checked(r, now, u64::MAX / 4, locations);
        }
    }

    pub fn id(&self) -> RobotId {
        self.id
    }
    pub fn table(&self) -> &RecordTable {
        &self.table
    }
    pub fn stats(&self) -> &BrainStats {
        &self.stats
    }
    pub fn pose(&self) -> Option<Pose> {
        self.pose
    }
    pub fn walk(&self) -> &BallisticWalk {
        &self.walk
    }

    /// Where the robot is now, by its own pose and the floor plan.
    pub fn location(&self) -> Option<LocationId> {
        let p = self.pose?.position();
        self.plan.locate_near(&p, 0.2)
    }

    /// Handle one event at time `now`, appending the resulting actions to `out`.
    pub fn handle(&mut self, event: Event, now: SimTime, out: &mut Vec<Action>) {
        match event {
            Event::Sensors(s) => self.on_sensors(s, out),
            Event::CameraFrame { frame_id, taken_at } => self.on_frame(frame_id, taken_at, out),
            Event::Identified { frame_id, people } => {
                self.on_identified(frame_id, people, now, out)
            }
            Event::Gossip(g) => self.on_gossip(g, now, out),
            Event::Timer => self.on_timer(now, out),
        }
    }

    fn on_sensors(&mut self, s: SensorReading, out: &mut Vec<Action>) {
        if !s.pose.is_finite() {
            // A broken reading: stop rather than steer on garbage.
            out.push(Action::Drive(Velocity::STOP));
            return;
        }
        self.pose = Some(s.pose);
        let v = self.walk.control(&s.pose, &s.lidar, &mut self.rng);
        out.push(Action::Drive(v));
    }

    fn on_frame(&mut self, frame_id: u64, taken_at: SimTime, out: &mut Vec<Action>) {
        self.stats.frames += 1;
        let Some(location) = self.location() else {
            self.stats.frames_unlocated += 1;
            return;
        };
        if self.pending.len() >= self.cfg.max_pending_frames.max(1) {
            self.pending.pop_front();
            self.stats.frames_dropped += 1;
        }
        self.pending.push_back(PendingFrame {
            frame_id,
            taken_at,
            location,
        });
        out.push(Action::Identify { frame_id });
    }

    fn on_identified(
        &mut self,
        frame_id: u64,
        people: Vec<PersonId>,
        now: SimTime,
        out: &mut Vec<Action>,
    ) {
        let Some(i) = self.pending.iter().position(|f| f.frame_id == frame_id) else {
            self.stats.identified_unknown_frame += 1;
            return;
        };
        let frame = self.pending.remove(i).expect("index from position");
        let mut changed = false;
        for person in people {
            self.stats.sightings += 1;
            // The record is stamped with when the photo was taken, not when the answer came.
            let outcome = self.table.merge(Record {
                person,
                location: frame.location,
                seen_at: frame.taken_at,
                seen_by: self.id,
            });
            changed |= outcome.changed();
        }
        if changed {
            out.push(self.belief(now));
        }
    }

    fn on_gossip(&mut self, g: Gossip, now: SimTime, out: &mut Vec<Action>) {
        if g.sender == self.id {
            return;
        }
        self.stats.gossip_received += 1;
        if !g.sender_pose.is_finite() {
            self.stats.gossip_bad_pose += 1;
            return;
        }
        // Range filter: cells only approximate the radio, the exact distance decides.
        if let Some(me) = self.pose {
            if me.distance_to(&g.sender_pose) > self.cfg.range {
                self.stats.gossip_out_of_range += 1;
                return;
            }
        }
        let mut changed = false;
        let locations = self.plan.locations.len();
        if g.records.len() > self.cfg.max_records_per_message {
            self.stats.records_rejected_bounds += g.records.len() as u64;
            return;
        }
        for r in g.records {
            let new_person = self.table.get(&r.person).is_none();
            if r.person.0.len() > self.cfg.max_person_name
                || (new_person && self.table.len() >= self.cfg.max_persons)
            {
                self.stats.records_rejected_bounds += 1;
                continue;
            }
            match self
                .table
                .merge_checked(r, now, self.cfg.future_tolerance_ms, locations)
            {
                MergeOutcome::Rejected(RejectReason::FromTheFuture) => {
                    self.stats.records_rejected_future += 1
                }
                MergeOutcome::Rejected(RejectReason::UnknownLocation) => {
                    self.stats.records_rejected_location += 1
                }
                o if o.changed() => {
                    self.stats.records_merged += 1;
                    changed = true;
                }
                _ => {}
            }
        }
        if changed {
            out.push(self.belief(now));
        }
    }

    fn on_timer(&mut self, now: SimTime, out: &mut Vec<Action>) {
        let period = self.cfg.gossip_period_ms.max(1);
        if self.next_gossip.0 > now.0.saturating_add(2 * period) {
            // The clock went backwards (a restarted world): follow it rather than stay silent
            // until it catches up with the old schedule.
            self.next_gossip = now;
        }
        if now < self.next_gossip {
            return;
        }
        // The next slot after `now`: missed slots are skipped, not burst (and a clock that jumps
        // far ahead costs one division, not a loop).
        let missed = (now.0 - self.next_gossip.0) / period + 1;
        self.next_gossip = self.next_gossip.plus_ms(missed.saturating_mul(period));
        let (Some(pose), false) = (self.pose, self.table.is_empty()) else {
            return;
        };
        self.stats.gossip_sent += 1;
        out.push(Action::Broadcast(Gossip {
            sender: self.id,
            sender_pose: pose,
            sent_at: now,
            records: self.table.to_vec(),
        }));
    }

    fn belief(&self, now: SimTime) -> Action {
        Action::BeliefChanged(Belief {
            robot: self.id,
            at: now,
            records: self.table.to_vec(),
        })
    }
}
