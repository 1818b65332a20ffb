//! What a robot senses of the world: its pose, lidar scan and IMU, and its camera's frame.

use super::{World, WorldError};
use crate::camera::FrameTruth;
use crate::lidar;
use protocol::{Imu, RobotId, ScanNeed, Segment, SensorReading};

impl World {
    /// The robot's sensors now: exact pose, lidar and IMU.
    pub fn sensors(&self, id: RobotId) -> Result<SensorReading, WorldError> {
        self.sensors_for(id, &ScanNeed::All)
    }

    /// [`World::sensors`] with only what `need` asks for of the lidar cast (see
    /// [`crate::lidar::Lidar::start_part`]); the baseline casts every beam.
    pub fn sensors_for(&self, id: RobotId, need: &ScanNeed) -> Result<SensorReading, WorldError> {
        let i = id.0 as usize;
        let b = self.bodies.get(i).ok_or(WorldError::UnknownRobot(id))?;
        let rc = &self.cfg.robot;
        let p = b.pose.position();
        let lidar = if self.baseline {
            self.scan_baseline(i)
        } else {
            let mut scan = self.lidar.start_turned(&b.pose, &b.heading, need);
            let range = scan.range();
            if !matches!(need, ScanNeed::Nothing) {
                match self.near[i].walls() {
                    Some(near) if range <= self.close_reach => {
                        near.iter().for_each(|w| scan.wall(w))
                    }
                    _ => {
                        let index = if range <= self.close_reach {
                            &self.close_walls
                        } else {
                            &self.lidar_walls
                        };
                        for &w in index.near(&p) {
                            scan.wall(&self.plan.walls[w as usize]);
                        }
                    }
                }
                self.grid.for_each_near(&p, range + rc.radius, |j, q| {
                    if j != i {
                        scan.body(q, rc.radius);
                    }
                });
            }
            scan.finish()
        };
        Ok(SensorReading {
            robot: id,
            at: self.now,
            pose: b.pose,
            lidar,
            imu: Imu {
                yaw_rate: b.applied.angular,
                linear_acceleration: b.accel,
            },
        })
    }

    fn scan_baseline(&self, i: usize) -> protocol::LidarScan {
        let rc = &self.cfg.robot;
        let pose = self.bodies[i].pose;
        let p = pose.position();
        let walls: Vec<Segment> = self
            .lidar_walls
            .near(&p)
            .iter()
            .map(|&w| self.plan.walls[w as usize])
            .filter(|w| w.distance_to(&p) <= rc.lidar_range)
            .collect();
        let mut bodies = Vec::new();
        self.grid
            .for_each_near(&p, rc.lidar_range + rc.radius, |j, q| {
                if j != i {
                    bodies.push((*q, rc.radius));
                }
            });
        lidar::scan_reference(&pose, rc.lidar_beams, rc.lidar_range, &walls, &bodies)
    }

    /// A camera frame of robot `id` now: its location and who is there.
    pub fn camera(&mut self, id: RobotId) -> Result<FrameTruth, WorldError> {
        let frame = self.look(id)?;
        self.take_frame(frame)
    }

    /// The frame robot `id`'s camera would take now, without taking it: independent for each
    /// robot, so a simulator may work them out on several threads, then
    /// [`World::take_frame`] each.
    pub fn look(&self, id: RobotId) -> Result<FrameTruth, WorldError> {
        let r = self.cfg.robot.radius;
        let b = self
            .bodies
            .get(id.0 as usize)
            .ok_or(WorldError::UnknownRobot(id))?;
        let location = if self.baseline {
            self.plan.locate_near_linear(&b.pose.position(), r)
        } else {
            self.plan.locate_near(&b.pose.position(), r)
        };
        let present = self
            .people
            .states
            .iter()
            .filter(|s| Some(s.location) == location)
            .map(|s| s.person.clone())
            .collect();
        Ok(FrameTruth {
            robot: id,
            frame_id: b.frames + 1,
            taken_at: self.now,
            location,
            present,
        })
    }

    /// Take the frame [`World::look`] gave for its robot now (its camera counts it).
    pub fn take_frame(&mut self, frame: FrameTruth) -> Result<FrameTruth, WorldError> {
        let now = self.now;
        let b = self
            .bodies
            .get_mut(frame.robot.0 as usize)
            .ok_or(WorldError::UnknownRobot(frame.robot))?;
        if frame.frame_id != b.frames + 1 || frame.taken_at != now {
            return Err(WorldError::StaleFrame(frame.robot));
        }
        b.frames += 1;
        Ok(frame)
    }
}
