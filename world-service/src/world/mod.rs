//! The world model: robots, people, physics and truth, stepped on simulated time. What the
//! robots sense (lidar, IMU, camera) is in [`sensing`].

mod placement;
mod sensing;

use placement::{check_density, place_robots};

use crate::config::WorldConfig;
use crate::grid::{Grid, WallIndex};
use crate::kinematics::{clamp_velocity, integrate};
use crate::lidar::{Heading, Lidar};
use crate::near_walls::NearWalls;
use crate::people::People;
use protocol::{FloorPlan, MoveEvent, PersonState, Pose, RobotId, SimTime, Velocity, P2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use thiserror::Error;

#[derive(Debug, Error, PartialEq)]
pub enum WorldError {
    #[error("could not place {wanted} robots of radius {radius} m on floor plan {plan:?}: only {placed} fit")]
    NoRoom {
        wanted: usize,
        placed: usize,
        radius: f64,
        plan: String,
    },
    #[error("{wanted} robots would cover {percent:.0} % of floor plan {plan:?}; random placement needs under 50 %")]
    TooDense {
        wanted: usize,
        percent: f64,
        plan: String,
    },
    #[error("a robot may move {step:.3} m in one step; keep it under min(0.1 m, radius) so collisions are seen")]
    StepTooLong { step: f64 },
    #[error("robot {0} does not exist")]
    UnknownRobot(RobotId),
    #[error("the planned moves are not one per robot, in order, from this step and its commands")]
    StalePlans,
    #[error("robot {0}'s frame is not the one its camera takes now")]
    StaleFrame(RobotId),
}

#[derive(Debug, Clone)]
struct Body {
    pose: Pose,
    /// The lidar's turn for the pose's heading, kept while the heading stays.
    heading: Heading,
    cmd: Velocity,
    cmd_at: Option<SimTime>,
    /// What the wheels actually did in the last step (zero linear if blocked).
    applied: Velocity,
    accel: f64,
    frames: u64,
    bumps: u64,
}

pub struct World {
    plan: Arc<FloorPlan>,
    cfg: WorldConfig,
    bodies: Vec<Body>,
    people: People,
    now: SimTime,
    rng: ChaCha8Rng,
    grid: Grid,
    /// Walls that may touch a robot (or a robot being placed), for collisions.
    touch_walls: WallIndex,
    /// Walls within lidar range.
    lidar_walls: WallIndex,
    /// Walls within `close_reach`: those a robot may touch in its next step, and those a scan
    /// asked to a shorter range (a cruising robot's) may see; each robot keeps its own.
    close_walls: WallIndex,
    close_reach: f64,
    /// By robot: the walls of `close_walls` near it (beside the bodies, which stay small for
    /// the physics' look at the neighbours).
    near: Vec<NearWalls>,
    lidar: Lidar,
    truth: Vec<MoveEvent>,
    /// Sense with the reference lidar and location lookup (`swarm bench sim --baseline`).
    baseline: bool,
    /// Commands taken so far (plans made before the last are stale).
    commands: u64,
}

/// A robot moves less than this in one step (m): [`World::new`] refuses longer steps.
const ROBOT_REACH: f64 = 0.1;

/// A robot's move in the next step, worked out from the world as it is before the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedMove {
    robot: usize,
    at: SimTime,
    /// Commands the world had taken when this was planned: a later one makes it stale.
    commands: u64,
    /// The command as the motors carry it out.
    v: Velocity,
    /// Where it goes unless blocked (its heading changes even then).
    next: Pose,
    heading: Heading,
    /// A wall is in the way.
    wall: bool,
    /// Another robot was near enough at the start of the step to be in the way.
    crowded: bool,
}

/// Clearance kept from walls and other robots when placing robots.
const PLACEMENT_MARGIN: f64 = 0.05;

/// Scans asked to within this range (m), or more if a robot's radius and step need it, read
/// the walls each robot keeps near it.
const CLOSE_REACH: f64 = 0.5;

impl World {
    /// A world with `robots` robots at random free positions and the people in their start rooms.
    pub fn new(
        plan: Arc<FloorPlan>,
        cfg: WorldConfig,
        robots: usize,
        seed: u64,
    ) -> Result<World, WorldError> {
        let step = cfg.robot.max_linear * cfg.dt_ms as f64 / 1000.0;
        // Written so that a NaN step is refused too.
        if !(step >= 0.0 && step < ROBOT_REACH.min(cfg.robot.radius)) {
            // Collisions are checked at the end of each step; longer steps could jump a wall.
            return Err(WorldError::StepTooLong { step });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let people = People::new(&plan, &cfg.people, &mut rng);
        let (lo, hi) = plan.bounds();
        let r = cfg.robot.radius;
        // Cells as large as the lidar range: a 3x3 query covers everything a beam can hit.
        let mut grid = Grid::new(lo, hi, cfg.robot.lidar_range.max(4.0 * r));
        check_density(&plan, robots, r)?;
        let touch_walls = WallIndex::new(lo, hi, 0.5, &plan.walls, r + PLACEMENT_MARGIN);
        // Walls a robot may touch after its next step are within its radius and a step of where
        // it is now (a step is under ROBOT_REACH, checked above).
        let close_reach = CLOSE_REACH.max(r + ROBOT_REACH);
        let close_walls = WallIndex::new(lo, hi, 0.5, &plan.walls, close_reach);
        let (bodies, positions) =
            place_robots(&plan, robots, r, &touch_walls, &mut grid, &mut rng)?;
        grid.rebuild(positions.iter().copied());
        let range = cfg.robot.lidar_range;
        let lidar_walls = WallIndex::new(lo, hi, 1.0, &plan.walls, range);
        Ok(World {
            touch_walls,
            lidar_walls,
            near: positions
                .iter()
                .map(|p| NearWalls::at(&close_walls, &plan.walls, p))
                .collect(),
            close_walls,
            close_reach,
            lidar: Lidar::new(cfg.robot.lidar_beams, range),
            baseline: false,
            commands: 0,
            plan,
            cfg,
            bodies,
            people,
            now: SimTime::ZERO,
            rng,
            grid,
            truth: Vec::new(),
        })
    }

    /// Sense as the world did before its lidar culled beams and its lookups were indexed: every
    /// beam against every wall and body near the robot with its own sine and cosine, locations
    /// tried one by one (the robot grid and wall index are the new ones). Readings may differ
    /// from the fast cast's in the last f32 bit (beam directions by rotation there); kept as the
    /// baseline `swarm bench sim` compares with.
    pub fn with_baseline_sensing(mut self) -> World {
        self.baseline = true;
        self
    }

    /// Start the clock at `t` instead of 0: a restarted world-service resumes the run's time, so
    /// records made before the restart do not look newer than those made after it.
    pub fn starting_at(mut self, t: SimTime) -> World {
        self.now = t;
        self.people.restart_steps_after(t, self.cfg.people.step_ms);
        self
    }

    pub fn plan(&self) -> &Arc<FloorPlan> {
        &self.plan
    }
    pub fn config(&self) -> &WorldConfig {
        &self.cfg
    }
    pub fn now(&self) -> SimTime {
        self.now
    }
    pub fn robot_count(&self) -> usize {
        self.bodies.len()
    }
    pub fn robot_ids(&self) -> impl Iterator<Item = RobotId> {
        (0..self.bodies.len() as u32).map(RobotId)
    }
    pub fn pose(&self, id: RobotId) -> Option<Pose> {
        self.bodies.get(id.0 as usize).map(|b| b.pose)
    }
    pub fn people(&self) -> &[PersonState] {
        &self.people.states
    }
    /// Every move of every person so far, in time order.
    pub fn truth(&self) -> &[MoveEvent] {
        &self.truth
    }
    /// Times any robot's motion was blocked by a wall or another robot.
    pub fn bumps(&self, id: RobotId) -> u64 {
        self.bodies.get(id.0 as usize).map_or(0, |b| b.bumps)
    }

    /// Robots whose centre is within `radius` of `p` now, ascending by id.
    pub fn robots_within(&self, p: &P2, radius: f64, out: &mut Vec<RobotId>) {
        out.clear();
        self.grid.for_each_near(p, radius, |j, q| {
            if (q - p).norm() <= radius {
                out.push(RobotId(j as u32));
            }
        });
        out.sort_unstable();
    }

    /// Latest command of a robot; it holds until replaced or until it is older than the timeout.
    pub fn set_command(&mut self, id: RobotId, v: Velocity) -> Result<(), WorldError> {
        let now = self.now;
        self.commands += 1;
        let b = self
            .bodies
            .get_mut(id.0 as usize)
            .ok_or(WorldError::UnknownRobot(id))?;
        b.cmd = v;
        b.cmd_at = Some(now);
        Ok(())
    }

    /// Advance physics and people by one step of `dt_ms`; returns the people's moves in it.
    pub fn step(&mut self) -> Vec<MoveEvent> {
        let plans: Vec<PlannedMove> = (0..self.bodies.len()).map(|i| self.plan_of(i)).collect();
        self.commit(&plans)
    }

    /// What robot `id` will do in the next step as far as it depends on nothing but the world
    /// now: its next pose, whether a wall stops it, whether another robot might. Independent
    /// for each robot, so a simulator may work them out on several threads, then hand them all
    /// to [`World::step_planned`].
    pub fn plan_move(&self, id: RobotId) -> Result<PlannedMove, WorldError> {
        let i = id.0 as usize;
        if i >= self.bodies.len() {
            return Err(WorldError::UnknownRobot(id));
        }
        Ok(self.plan_of(i))
    }

    /// [`World::step`] with each robot's [`World::plan_move`] from now, in robot order: the
    /// same step.
    pub fn step_planned(&mut self, plans: &[PlannedMove]) -> Result<Vec<MoveEvent>, WorldError> {
        let fits = plans.len() == self.bodies.len()
            && plans
                .iter()
                .enumerate()
                .all(|(i, m)| m.robot == i && m.at == self.now && m.commands == self.commands);
        if !fits {
            return Err(WorldError::StalePlans);
        }
        Ok(self.commit(plans))
    }

    /// What the wheels do with the robot's latest command: it as far as the motors go while it
    /// is fresh, else stop.
    fn wheels(&self, b: &Body) -> Velocity {
        let rc = &self.cfg.robot;
        let fresh = b
            .cmd_at
            .is_some_and(|t| self.now.saturating_sub(t).0 <= rc.command_timeout_ms);
        if fresh {
            clamp_velocity(b.cmd, rc.max_linear, rc.max_angular)
        } else {
            Velocity::STOP
        }
    }

    fn plan_of(&self, i: usize) -> PlannedMove {
        let dt = self.cfg.dt_ms as f64 / 1000.0;
        let rc = &self.cfg.robot;
        let r = rc.radius;
        let b = &self.bodies[i];
        let v = self.wheels(b);
        let next = integrate(&b.pose, v, dt);
        let p = next.position();
        let walls = &self.plan.walls;
        // The walls the robot keeps near where it is hold every wall it may touch at `p`.
        let wall = match self.near[i].walls() {
            Some(near) => near.iter().any(|w| w.distance_to(&p) < r),
            None => self
                .touch_walls
                .near(&p)
                .iter()
                .any(|&w| walls[w as usize].distance_to(&p) < r),
        };
        let mut crowded = false;
        if !wall {
            self.others_within_reach(i, &p, |_| crowded = true);
        }
        PlannedMove {
            robot: i,
            at: self.now,
            commands: self.commands,
            v,
            next,
            heading: b.heading.at(next.theta),
            wall,
            crowded,
        }
    }

    /// Calls `f` with every robot but `i` that may be within 2 r of `p` now: grid positions
    /// are from the start of the step and robots move less than ROBOT_REACH per step, so a
    /// robot whose grid position is farther than 2 r + ROBOT_REACH cannot be.
    fn others_within_reach(&self, i: usize, p: &P2, mut f: impl FnMut(usize)) {
        let reach = ROBOT_REACH + 2.0 * self.cfg.robot.radius;
        let reach2 = (reach + 1e-9).powi(2);
        self.grid.for_each_near(p, reach, |j, q| {
            if j != i && (q - p).norm_squared() <= reach2 {
                f(j);
            }
        });
    }

    fn commit(&mut self, plans: &[PlannedMove]) -> Vec<MoveEvent> {
        let dt = self.cfg.dt_ms as f64 / 1000.0;
        let r = self.cfg.robot.radius;
        // Robots move one after another in id order: deterministic, and each sees the others'
        // latest positions so two robots cannot step into the same spot.
        for (i, m) in plans.iter().enumerate() {
            let p = m.next.position();
            let mut blocked = m.wall;
            if !blocked && m.crowded {
                let bodies = &self.bodies;
                self.others_within_reach(i, &p, |j| {
                    blocked |= (bodies[j].pose.position() - p).norm() < 2.0 * r;
                });
            }
            let b = &mut self.bodies[i];
            let prev_linear = b.applied.linear;
            if blocked {
                b.pose.theta = m.next.theta;
                b.applied = Velocity {
                    linear: 0.0,
                    angular: m.v.angular,
                };
                b.bumps += u64::from(m.v.linear != 0.0);
            } else {
                b.pose = m.next;
                b.applied = m.v;
            }
            b.heading = m.heading;
            self.near[i].follow(&self.close_walls, &self.plan.walls, &b.pose.position());
            b.accel = (b.applied.linear - prev_linear) / dt;
        }
        self.finish_step()
    }

    /// The step after the robots moved: the grid, the clock, the people.
    fn finish_step(&mut self) -> Vec<MoveEvent> {
        // Between steps the grid holds where the robots are.
        self.grid
            .rebuild(self.bodies.iter().map(|b| b.pose.position()));
        self.now = self.now.plus_ms(self.cfg.dt_ms);
        let moves = self
            .people
            .advance(&self.plan, &self.cfg.people, self.now, &mut self.rng);
        self.truth.extend(moves.iter().cloned());
        moves
    }

    /// The step as it was before it was planned on threads: each robot's walls from the touch
    /// index, each other robot's body read; kept to test the two phases against.
    #[cfg(test)]
    fn step_reference(&mut self) -> Vec<MoveEvent> {
        let dt = self.cfg.dt_ms as f64 / 1000.0;
        let rc = &self.cfg.robot;
        let r = rc.radius;
        for i in 0..self.bodies.len() {
            let b = &self.bodies[i];
            let v = self.wheels(b);
            let next = integrate(&b.pose, v, dt);
            let p = next.position();
            let mut blocked = self
                .touch_walls
                .near(&p)
                .iter()
                .any(|&w| self.plan.walls[w as usize].distance_to(&p) < r);
            if !blocked {
                let bodies = &self.bodies;
                self.grid.for_each_near(&p, 2.0 * r + 0.1, |j, _| {
                    blocked |= j != i && (bodies[j].pose.position() - p).norm() < 2.0 * r;
                });
            }
            let b = &mut self.bodies[i];
            let prev_linear = b.applied.linear;
            if blocked {
                b.pose.theta = next.theta;
                b.applied = Velocity {
                    linear: 0.0,
                    angular: v.angular,
                };
                b.bumps += u64::from(v.linear != 0.0);
            } else {
                b.pose = next;
                b.applied = v;
            }
            b.accel = (b.applied.linear - prev_linear) / dt;
            // Kept for the sensing, which this step does not test.
            b.heading = b.heading.at(b.pose.theta);
            self.near[i].follow(&self.close_walls, &self.plan.walls, &b.pose.position());
        }
        self.finish_step()
    }
}

#[cfg(test)]
mod tests;
