//! The in-process simulation: N brains + the world model + a perception model + an in-memory
//! radio, stepped on simulated time. Deterministic: the same seed gives the same trace.

use crate::seeds;
use crate::trace::{BeliefUpdate, Trace};
use protocol::{Belief, FloorPlan, Gossip, PersonId, RobotId, SimTime, Velocity};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use robot_agent::{Action, Body, Brain, BrainConfig, Driver, Event};
use std::sync::Arc;
use world_service::{
    CameraSchedule, FrameTruth, Perception, PlannedMove, World, WorldConfig, WorldError,
};

#[derive(Debug, Clone)]
pub struct SimConfig {
    pub plan: Arc<FloorPlan>,
    pub robots: usize,
    pub duration_ms: u64,
    pub seed: u64,
    pub world: WorldConfig,
    pub brain: BrainConfig,
    /// Camera period, ms (*: 1 frame/s per robot).
    pub camera_period_ms: u64,
    pub sensing: Sensing,
}

/// How the world senses. The physics is the same for all three, and so is the run, as far as
/// tested (the 300-robot comparison and the paper experiment's `events.csv`): the baseline's
/// readings may differ from the others' in the last f32 bit, which could flip a turn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Sensing {
    /// Only what each brain will read of its scan (nothing while it turns, the front arc's
    /// near hits while it cruises; see `Brain::scan_need`) (*).
    #[default]
    AsRead,
    /// Every beam of every scan, to the lidar's range (`swarm bench sim --full-scans`).
    Full,
    /// As the simulation ran before it was made fast: the reference lidar and location
    /// lookups, one robot after another (`swarm bench sim --baseline`).
    Baseline,
}

/// Counters summed over a run's robots.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SimStats {
    pub frames: u64,
    pub sightings: u64,
    pub gossip_sent: u64,
    pub gossip_delivered: u64,
    pub records_merged: u64,
    pub bumps: u64,
    pub turns: u64,
    /// Times a robot found itself stuck (no progress while cruising) and turned.
    pub stalls: u64,
    /// Times a robot's location (room or corridor) changed: how well the swarm mixes.
    pub location_changes: u64,
    /// Per location (by id): simulated seconds in which at least one robot was in it (sampled
    /// once a second from the robots' last camera frame).
    pub occupied_s: Vec<u64>,
    /// Seconds sampled for `occupied_s`.
    pub sampled_s: u64,
}

impl SimStats {
    /// Fraction of the run each location held at least one robot, by location id.
    pub fn occupancy(&self) -> Vec<f64> {
        self.occupied_s
            .iter()
            .map(|&o| o as f64 / self.sampled_s.max(1) as f64)
            .collect()
    }
}

/// Run one simulation to the end; returns what the metrics need.
pub fn run(
    cfg: &SimConfig,
    perception: &mut dyn Perception,
) -> Result<(Trace, SimStats), WorldError> {
    run_observed(cfg, perception, &mut |_| {})
}

/// [`run`], calling `observe` with the world after every physics step (for tests and viewers).
pub fn run_observed(
    cfg: &SimConfig,
    perception: &mut dyn Perception,
    observe: &mut dyn FnMut(&World),
) -> Result<(Trace, SimStats), WorldError> {
    let mut world = World::new(cfg.plan.clone(), cfg.world.clone(), cfg.robots, cfg.seed)?;
    let baseline = cfg.sensing == Sensing::Baseline;
    if baseline {
        world = world.with_baseline_sensing();
    }
    let mut brains: Vec<Brain> = world
        .robot_ids()
        .map(|id| {
            let seed = seeds::derive(cfg.seed, &[1, u64::from(id.0)]);
            Brain::new(id, cfg.plan.clone(), cfg.brain.clone(), seed)
        })
        .collect();
    let mut run = Run::new(cfg, brains.len(), perception);
    let mut occupied = vec![false; cfg.plan.locations.len()];
    let mut steering: Vec<Steering> = brains.iter().map(|_| Steering::default()).collect();
    // Sized here, planned again before every step.
    let mut plans: Vec<PlannedMove> = world
        .robot_ids()
        .map(|id| world.plan_move(id))
        .collect::<Result<_, _>>()?;

    // Sense -> think -> act, then physics.
    loop {
        let now = world.now();
        if baseline {
            for (i, (brain, steer)) in brains.iter_mut().zip(&mut steering).enumerate() {
                brain.handle(
                    Event::Sensors(world.sensors(RobotId(i as u32))?),
                    now,
                    &mut steer.actions,
                );
            }
        } else {
            let as_read = cfg.sensing == Sensing::AsRead;
            sense_and_steer(
                &world,
                &run.camera,
                &mut brains,
                &mut steering,
                now,
                as_read,
            )?;
        }
        run.act(&mut world, &mut brains, &mut steering, now)?;
        run.radio(&mut world, &mut brains, cfg.brain.range, now)?;
        if now.0 % 1000 == 0 {
            sample_occupancy(&run.last_location, &mut occupied, &mut run.stats);
        }
        if now.0 >= cfg.duration_ms {
            break;
        }
        if baseline {
            run.trace.moves.extend(world.step());
        } else {
            plan_moves(&world, &mut plans)?;
            run.trace.moves.extend(world.step_planned(&plans)?);
        }
        observe(&world);
    }
    let stats = run.totals(&brains, &world);
    Ok((run.trace, stats))
}

/// What one simulated run carries from step to step, beside the world and the brains.
struct Run<'p> {
    camera: CameraSchedule,
    driver: Driver,
    /// This step's broadcasts, delivered at its end.
    outbox: Vec<Gossip>,
    trace: Trace,
    stats: SimStats,
    /// Each robot's location at its last frame (how often robots change location).
    last_location: Vec<Option<protocol::LocationId>>,
    hearers: Vec<RobotId>,
    perception: &'p mut dyn Perception,
    rng: ChaCha8Rng,
}

impl<'p> Run<'p> {
    fn new(cfg: &SimConfig, robots: usize, perception: &'p mut dyn Perception) -> Run<'p> {
        Run {
            camera: CameraSchedule::new(robots, cfg.camera_period_ms),
            driver: Driver::new(),
            outbox: Vec::new(),
            trace: Trace {
                robots: cfg.robots,
                duration: SimTime(cfg.duration_ms),
                moves: Vec::new(),
                beliefs: Vec::new(),
            },
            stats: SimStats {
                occupied_s: vec![0; cfg.plan.locations.len()],
                ..SimStats::default()
            },
            last_location: vec![None; robots],
            hearers: Vec::new(),
            perception,
            rng: ChaCha8Rng::seed_from_u64(seeds::derive(cfg.seed, &[2])),
        }
    }

    /// The run's counters, with what the brains, their walks and the world counted.
    fn totals(&self, brains: &[Brain], world: &World) -> SimStats {
        let mut stats = self.stats.clone();
        for (i, b) in brains.iter().enumerate() {
            let s = b.stats();
            stats.frames += s.frames;
            stats.sightings += s.sightings;
            stats.records_merged += s.records_merged;
            stats.turns += b.walk().turns();
            stats.stalls += b.walk().stalls();
            stats.bumps += world.bumps(RobotId(i as u32));
        }
        stats
    }

    /// Every robot, in turn, carries out what it decided on its sensors, takes its frame if
    /// one is due, and handles its timer.
    fn act(
        &mut self,
        world: &mut World,
        brains: &mut [Brain],
        steering: &mut [Steering],
        now: SimTime,
    ) -> Result<(), WorldError> {
        for (i, brain) in brains.iter_mut().enumerate() {
            let id = RobotId(i as u32);
            let steer = &mut steering[i];
            let looked = steer.frame.take();
            let frame = if self.camera.due(i, now) {
                let frame = match looked {
                    Some(look) => world.take_frame(look)?,
                    None => world.camera(id)?,
                };
                // Mixing, sampled at the camera rate: how often robots change location.
                if frame.location.is_some() && frame.location != self.last_location[i] {
                    self.stats.location_changes += u64::from(self.last_location[i].is_some());
                    self.last_location[i] = frame.location;
                }
                Some(frame)
            } else {
                None
            };
            let mut body = SimBody {
                id,
                world: &mut *world,
                outbox: &mut self.outbox,
                beliefs: &mut self.trace.beliefs,
                frame: frame.as_ref(),
                perception: &mut *self.perception,
                rng: &mut self.rng,
                error: None,
            };
            self.driver
                .carry_out(brain, now, &mut steer.actions, &mut body);
            if let Some(f) = &frame {
                let event = Event::CameraFrame {
                    frame_id: f.frame_id,
                    taken_at: f.taken_at,
                };
                self.driver.handle(brain, event, now, &mut body);
            }
            if !std::mem::take(&mut steer.timer_done) {
                self.driver.handle(brain, Event::Timer, now, &mut body);
            }
            if let Some(e) = body.error {
                return Err(e);
            }
        }
        Ok(())
    }

    /// The radio: every broadcast of this step reaches every robot within range now.
    fn radio(
        &mut self,
        world: &mut World,
        brains: &mut [Brain],
        range: f64,
        now: SimTime,
    ) -> Result<(), WorldError> {
        for g in std::mem::take(&mut self.outbox) {
            self.stats.gossip_sent += 1;
            world.robots_within(&g.sender_pose.position(), range, &mut self.hearers);
            for &j in &self.hearers {
                if j == g.sender {
                    continue;
                }
                self.stats.gossip_delivered += 1;
                let mut body = SimBody {
                    id: j,
                    world: &mut *world,
                    outbox: &mut self.outbox,
                    beliefs: &mut self.trace.beliefs,
                    frame: None,
                    perception: &mut *self.perception,
                    rng: &mut self.rng,
                    error: None,
                };
                self.driver.handle(
                    &mut brains[j.0 as usize],
                    Event::Gossip(g.clone()),
                    now,
                    &mut body,
                );
                if let Some(e) = body.error {
                    return Err(e);
                }
            }
        }
        Ok(())
    }
}

/// Robots per task when sensing on several threads: a scan costs a few microseconds, so
/// smaller tasks would cost more to hand out than to do.
const ROBOTS_PER_TASK: usize = 32;

/// What a robot decided on rayon's threads, for the step's one-robot-after-another part.
#[derive(Debug, Default)]
struct Steering {
    /// Its brain's reaction to the sensor reading (and to the timer, if `timer_done`).
    actions: Vec<Action>,
    /// The frame its camera takes this step, looked at but not yet taken.
    frame: Option<FrameTruth>,
    /// Its brain has already had this step's timer event.
    timer_done: bool,
}

/// Every robot's sensor reading and its brain's reaction to it, on all of rayon's threads.
/// The same as doing them one robot after another: a reading depends only on the poses, which
/// nothing changes before the physics step, and a brain's reaction only on its own state; the
/// actions are carried out afterwards in robot order. With `as_read`, each scan casts only
/// what the brain will read of it. A robot whose camera takes a frame gets the frame looked at
/// here; one whose camera does not gets its timer event here too (nothing but its own brain
/// comes between the two when done one robot after another).
fn sense_and_steer(
    world: &World,
    camera: &CameraSchedule,
    brains: &mut [Brain],
    steering: &mut [Steering],
    now: SimTime,
    as_read: bool,
) -> Result<(), WorldError> {
    brains
        .par_iter_mut()
        .zip(steering.par_iter_mut())
        .enumerate()
        .with_min_len(ROBOTS_PER_TASK)
        .try_for_each(|(i, (brain, steer))| {
            let id = RobotId(i as u32);
            let reading = match world.pose(id) {
                Some(pose) if as_read => world.sensors_for(id, &brain.scan_need(&pose))?,
                _ => world.sensors(id)?,
            };
            brain.handle(Event::Sensors(reading), now, &mut steer.actions);
            if camera.is_due(i, now) {
                steer.frame = Some(world.look(id)?);
            } else {
                brain.handle(Event::Timer, now, &mut steer.actions);
                steer.timer_done = true;
            }
            Ok(())
        })
}

/// Every robot's move in the coming step as far as it depends on the world before it, on all
/// of rayon's threads; the world then carries them out one robot after another.
fn plan_moves(world: &World, plans: &mut [PlannedMove]) -> Result<(), WorldError> {
    plans
        .par_iter_mut()
        .enumerate()
        .with_min_len(ROBOTS_PER_TASK)
        .try_for_each(|(i, m)| {
            *m = world.plan_move(RobotId(i as u32))?;
            Ok(())
        })
}

/// One second's sample of which locations hold a robot.
fn sample_occupancy(
    last_location: &[Option<protocol::LocationId>],
    occupied: &mut [bool],
    stats: &mut SimStats,
) {
    occupied.fill(false);
    for l in last_location.iter().flatten() {
        if let Some(o) = occupied.get_mut(l.0 as usize) {
            *o = true;
        }
    }
    for (total, o) in stats.occupied_s.iter_mut().zip(occupied.iter()) {
        *total += u64::from(*o);
    }
    stats.sampled_s += 1;
}

/// A simulated robot's body: motors into the world model, broadcasts into the in-memory radio,
/// beliefs into the trace, and identification answered at once by the perception model.
struct SimBody<'a> {
    id: RobotId,
    world: &'a mut World,
    outbox: &'a mut Vec<Gossip>,
    beliefs: &'a mut Vec<BeliefUpdate>,
    /// The frame the camera took this step, if it took one.
    frame: Option<&'a FrameTruth>,
    perception: &'a mut dyn Perception,
    rng: &'a mut ChaCha8Rng,
    /// The first command the world refused (reported after the step).
    error: Option<WorldError>,
}

impl Body for SimBody<'_> {
    fn drive(&mut self, velocity: Velocity) {
        if let Err(e) = self.world.set_command(self.id, velocity) {
            self.error.get_or_insert(e);
        }
    }

    fn broadcast(&mut self, gossip: Gossip) {
        self.outbox.push(gossip);
    }

    fn belief(&mut self, belief: Belief) {
        self.beliefs.push(BeliefUpdate::from(belief));
    }

    fn identify(&mut self, frame_id: u64) -> Option<Vec<PersonId>> {
        let frame = self.frame.filter(|f| f.frame_id == frame_id)?;
        Some(self.perception.identify(frame, &mut *self.rng))
    }
}
