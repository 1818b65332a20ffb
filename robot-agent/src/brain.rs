//! The agent brain: events in, actions out.

use crate::verify_budget::VerifyBudget;
use crate::walk::BallisticWalk;
use protocol::{
    Belief, FloorPlan, Gossip, LocationId, MergeOutcome, PersonId, Pose, Record, RecordTable,
    RejectReason, RobotId, ScanNeed, SensorReading, SimTime, Velocity,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;
use std::sync::Arc;

pub use crate::brain_config::{BrainConfig, ClockRule};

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
    /// A gossip message was taken in (with `note_gossip`): said before the belief it led to.
    Heard(protocol::GossipNote),
}

impl BrainStats {
    /// Records refused so far, for any reason (older records kept out are not refused).
    pub fn records_refused(&self) -> u64 {
        self.records_rejected_future
            + self.records_rejected_location
            + self.records_rejected_bounds
            + self.records_rejected_person
            + self.records_rejected_signature
            + self.records_refused_verify_budget
            + self.records_rejected_duplicate
    }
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
    /// Records of people the run does not track (not in the roster).
    pub records_rejected_person: u64,
    /// Records forgotten to make room for others (names outside the roster, oldest first).
    pub records_evicted: u64,
    /// Camera frames stamped later than the future tolerance allows.
    pub frames_rejected_future: u64,
    /// Records whose signature does not verify against their `seen_by` (forged or edited).
    pub records_rejected_signature: u64,
    /// Records left unchecked and unmerged because their sender's verification budget for the
    /// second was spent (an honest sender's come again with its next gossip).
    pub records_refused_verify_budget: u64,
    /// Records a message carried for a person it had already named (only the first is looked at).
    pub records_rejected_duplicate: u64,
    /// Own sightings stamped later than their photo by the hybrid clock (a record held was
    /// stamped later: this robot's clock is behind, or that robot's ahead).
    pub sightings_restamped: u64,
    /// Own sightings that lost, on arrival, to a record of the same person this robot already
    /// held when it took the photo: newest-wins keeping stale news (0 under the hybrid clock).
    pub own_sightings_outranked: u64,
}

#[derive(Debug, Clone, Copy)]
struct PendingFrame {
    frame_id: u64,
    /// The sightings' stamp (see [`ClockRule`]).
    taken_at: SimTime,
    location: LocationId,
    /// The freshest stamp the robot held when the photo was taken.
    knew: SimTime,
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
    /// The freshest stamp of any record ever admitted (the hybrid clock's logical part).
    freshest: SimTime,
    budget: VerifyBudget,
}

impl Brain {
    /// A brain for robot `id`; `seed` drives its random turns and gossip phase.
    pub fn new(id: RobotId, plan: Arc<FloorPlan>, cfg: BrainConfig, seed: u64) -> Brain {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // A random phase so robots do not all gossip in the same instant.
        let next_gossip = SimTime(rng.gen_range(0..cfg.gossip_period_ms.max(1)));
        let cfg_budget = cfg.verify_budget;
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
            freshest: SimTime::ZERO,
            budget: VerifyBudget::new(cfg_budget),
        }
    }

    /// Start from records remembered across a restart, at `now` (the first sensor reading's
    /// time): they pass the same checks as gossip, so a damaged or planted file cannot freeze a
    /// person with a stamp from the future.
    pub fn restore(&mut self, records: Vec<Record>, now: SimTime) {
        for r in records {
            let _ = self.admit(r, now, None);
        }
    }

    /// The one door into the table for records from outside the brain's own camera and from it
    /// alike: name bounds, the roster, the future tolerance, the floor plan, and the table's cap.
    /// The signature is checked last, and only for a record that would change the table (one
    /// that loses to the record held cannot do harm), within `sender`'s budget (gossip; None:
    /// the robot's own camera or state file).
    fn admit(&mut self, r: Record, now: SimTime, sender: Option<RobotId>) -> MergeOutcome {
        if r.person.0.len() > self.cfg.max_person_name {
            self.stats.records_rejected_bounds += 1;
            return MergeOutcome::Kept;
        }
        if self
            .cfg
            .roster
            .as_ref()
            .is_some_and(|people| !people.contains(&r.person))
        {
            self.stats.records_rejected_person += 1;
            return MergeOutcome::Kept;
        }
        if r.seen_at > now.plus_ms(self.cfg.future_tolerance_ms) {
            self.stats.records_rejected_future += 1;
            return MergeOutcome::Rejected(RejectReason::FromTheFuture);
        }
        if usize::from(r.location.0) >= self.plan.locations.len() {
            self.stats.records_rejected_location += 1;
            return MergeOutcome::Rejected(RejectReason::UnknownLocation);
        }
        if let Some(keys) = self.cfg.sighting_keys.clone() {
            let loses = self
                .table
                .get(&r.person)
                .is_some_and(|held| r.freshness_cmp(held) != std::cmp::Ordering::Greater);
            if loses {
                return MergeOutcome::Kept;
            }
            if let Some(s) = sender.filter(|_| !self.cfg.verify_all) {
                if !self.budget.take(s, keys.get(s).is_some(), now) {
                    self.stats.records_refused_verify_budget += 1;
                    return MergeOutcome::Kept;
                }
            }
            if !keys.verify(&r) {
                self.stats.records_rejected_signature += 1;
                return MergeOutcome::Kept;
            }
        }
        if self.table.get(&r.person).is_none()
            && self.table.len() >= self.cfg.max_persons
            && !self.make_room()
        {
            self.stats.records_rejected_bounds += 1;
            return MergeOutcome::Kept;
        }
        let person = r.person.clone();
        let outcome = self.table.merge(r);
        if outcome.changed() {
            let stamp = self.table.get(&person).map_or(SimTime::ZERO, |r| r.seen_at);
            self.freshest = self.freshest.max(stamp);
        }
        outcome
    }

    /// Forget the oldest record of a name outside the roster (any name, without a roster), so a
    /// full table still takes news. The roster's people are never evicted.
    fn make_room(&mut self) -> bool {
        let roster = self.cfg.roster.clone();
        let victim = self
            .table
            .iter()
            .filter(|r| roster.as_ref().is_none_or(|p| !p.contains(&r.person)))
            .min_by(|a, b| a.freshness_cmp(b))
            .map(|r| r.person.clone());
        match victim {
            Some(person) => {
                self.table.remove(&person);
                self.stats.records_evicted += 1;
                true
            }
            None => false,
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
            Event::CameraFrame { frame_id, taken_at } => {
                self.on_frame(frame_id, taken_at, now, out)
            }
            Event::Identified { frame_id, people } => {
                self.on_identified(frame_id, people, now, out)
            }
            Event::Gossip(g) => self.on_gossip(g, now, out),
            Event::Timer => self.on_timer(now, out),
        }
    }

    /// What handling a sensor reading taken at `pose` will read of its lidar scan (a simulator
    /// may cast only that; see [`ScanNeed`]).
    pub fn scan_need(&self, pose: &Pose) -> ScanNeed {
        if !pose.is_finite() {
            return ScanNeed::Nothing;
        }
        self.walk.scan_need(pose)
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

    fn on_frame(&mut self, frame_id: u64, taken_at: SimTime, now: SimTime, out: &mut Vec<Action>) {
        self.stats.frames += 1;
        // Its sightings would carry this stamp: the camera gets the same tolerance as gossip.
        if taken_at > now.plus_ms(self.cfg.future_tolerance_ms) {
            self.stats.frames_rejected_future += 1;
            return;
        }
        let Some(location) = self.location() else {
            self.stats.frames_unlocated += 1;
            return;
        };
        if self.pending.len() >= self.cfg.max_pending_frames.max(1) {
            self.pending.pop_front();
            self.stats.frames_dropped += 1;
        }
        let stamp = match self.cfg.clock_rule {
            ClockRule::Hybrid if self.freshest >= taken_at => {
                self.stats.sightings_restamped += 1;
                self.freshest.plus_ms(1)
            }
            _ => taken_at,
        };
        self.pending.push_back(PendingFrame {
            frame_id,
            taken_at: stamp,
            location,
            knew: self.freshest,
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
        // A frame names a few people; a longer answer is broken or hostile.
        if people.len() > self.cfg.max_persons {
            self.stats.records_rejected_bounds += people.len() as u64;
            return;
        }
        for person in people {
            self.stats.sightings += 1;
            // The record is stamped with when the photo was taken, not when the answer came.
            let mut record = Record {
                person,
                location: frame.location,
                seen_at: frame.taken_at,
                seen_by: self.id,
                signature: None,
            };
            if let Some(signer) = &self.cfg.signer {
                signer.sign(&mut record);
            }
            let person = record.person.clone();
            let outcome = self.admit(record, now, None);
            if outcome == MergeOutcome::Kept
                && self
                    .table
                    .get(&person)
                    .is_some_and(|held| held.seen_by != self.id && held.seen_at <= frame.knew)
            {
                self.stats.own_sightings_outranked += 1;
            }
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
        let mut note = self.cfg.note_gossip.then(|| protocol::GossipNote {
            way: protocol::GossipWay::Heard,
            sender: g.sender,
            digest: protocol::records_digest(&g.records),
            records: g.records.len() as u32,
            refused: 0,
            unlogged: false,
        });
        let refused_before = self.stats.records_refused();
        if g.records.len() > self.cfg.max_persons {
            self.stats.records_rejected_bounds += g.records.len() as u64;
            if let Some(mut n) = note {
                n.refused = n.records;
                out.push(Action::Heard(n));
            }
            return;
        }
        // With signatures, one record per person per message: a second would be a second
        // signature check for nothing (an honest table holds one per person).
        let mut named = std::collections::HashSet::new();
        let records = if self.cfg.merge_gossip {
            g.records
        } else {
            Vec::new()
        };
        for r in records {
            if self.cfg.sighting_keys.is_some()
                && !self.cfg.verify_all
                && !named.insert(r.person.clone())
            {
                self.stats.records_rejected_duplicate += 1;
                continue;
            }
            if self.admit(r, now, Some(g.sender)).changed() {
                self.stats.records_merged += 1;
                changed = true;
            }
        }
        if let Some(n) = note.as_mut() {
            n.refused = (self.stats.records_refused() - refused_before) as u32;
            out.push(Action::Heard(*n));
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
        let mut records = self.table.to_vec();
        if !self.cfg.relay_gossip {
            records.retain(|r| r.seen_by == self.id);
        }
        self.stats.gossip_sent += 1;
        out.push(Action::Broadcast(Gossip {
            sender: self.id,
            sender_pose: pose,
            sent_at: now,
            records,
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
