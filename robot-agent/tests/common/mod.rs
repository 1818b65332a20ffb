//! What the brain's tests share: a two-location plan and hand-made events.
#![allow(dead_code)]

use protocol::*;
use robot_agent::{Action, Brain, Event};
use std::sync::Arc;

pub fn plan() -> Arc<FloorPlan> {
    let file = FloorPlanFile {
        name: "t".into(),
        locations: vec![
            LocationFile {
                name: "corridor".into(),
                kind: LocationKind::Corridor,
                polygon: vec![[0.0, 0.0], [10.0, 0.0], [10.0, 2.0], [0.0, 2.0]],
            },
            LocationFile {
                name: "room".into(),
                kind: LocationKind::Room,
                polygon: vec![[0.0, 2.0], [10.0, 2.0], [10.0, 6.0], [0.0, 6.0]],
            },
        ],
        doors: vec![DoorFile {
            between: ["corridor".into(), "room".into()],
            segment: [[4.0, 2.0], [5.0, 2.0]],
        }],
        walls: vec![],
    };
    Arc::new(FloorPlan::from_file(file).unwrap())
}

pub fn sensors(x: f64, y: f64, at: u64) -> Event {
    Event::Sensors(SensorReading {
        robot: RobotId(0),
        at: SimTime(at),
        pose: Pose::new(x, y, 0.0),
        lidar: LidarScan {
            angle_min: -std::f32::consts::PI,
            angle_increment: std::f32::consts::TAU / 36.0,
            range_max: 3.5,
            ranges: vec![3.5; 36],
        },
        imu: Imu::default(),
    })
}

pub fn rec(p: &str, loc: u16, at: u64, by: u32) -> Record {
    Record {
        person: p.into(),
        location: LocationId(loc),
        seen_at: SimTime(at),
        seen_by: RobotId(by),
        signature: None,
    }
}

pub fn run(brain: &mut Brain, e: Event, now: u64) -> Vec<Action> {
    let mut out = Vec::new();
    brain.handle(e, SimTime(now), &mut out);
    out
}

pub fn gossip_from(sender: u32, records: Vec<Record>, at: u64) -> Event {
    Event::Gossip(Gossip {
        sender: RobotId(sender),
        sender_pose: Pose::new(2.5, 4.0, 0.0),
        sent_at: SimTime(at),
        records,
    })
}

/// Frame 1 taken at 1 s and named `people` by the face service.
pub fn sight(b: &mut Brain, people: &[&str]) {
    let frame = Event::CameraFrame {
        frame_id: 1,
        taken_at: SimTime(1000),
    };
    run(b, frame, 1000);
    let people = people.iter().map(|p| (*p).into()).collect();
    run(
        b,
        Event::Identified {
            frame_id: 1,
            people,
        },
        1000,
    );
}
