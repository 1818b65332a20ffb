//! Zenoh key expressions. Everything lives under `swarm/<run>/` so two runs can share a network.
//!
//! Gossip is range-filtered by cells: the floor is cut into squares at least as large as the radio
//! range; a robot publishes to its own cell and subscribes to the 3x3 cells around it (Zenoh key
//! expressions have no ranges or sets, so that is nine exact subscriptions).

use crate::ids::RobotId;
use serde::{Deserialize, Serialize};
use thiserror::Error;

#[derive(Debug, Error, PartialEq, Eq)]
pub enum KeyError {
    #[error("run name {0:?} must be a non-empty chunk of [A-Za-z0-9_.-]")]
    BadRunName(String),
}

/// Builders for one run's keys.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeySpace {
    prefix: String,
}

impl KeySpace {
    pub fn new(run: &str) -> Result<Self, KeyError> {
        let ok = !run.is_empty()
            && run
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
        if !ok {
            return Err(KeyError::BadRunName(run.to_string()));
        }
        Ok(KeySpace {
            prefix: format!("swarm/{run}"),
        })
    }

    pub fn prefix(&self) -> &str {
        &self.prefix
    }
    /// The run's name (`swarm/<run>`).
    pub fn run(&self) -> &str {
        self.prefix.trim_start_matches("swarm/")
    }
    pub fn clock(&self) -> String {
        format!("{}/clock", self.prefix)
    }
    pub fn sensors(&self, robot: RobotId) -> String {
        format!("{}/robot/{}/sensors", self.prefix, robot.0)
    }
    pub fn camera(&self, robot: RobotId) -> String {
        format!("{}/robot/{}/camera", self.prefix, robot.0)
    }
    pub fn cmd(&self, robot: RobotId) -> String {
        format!("{}/robot/{}/cmd", self.prefix, robot.0)
    }
    /// The robot a per-robot key of this run names (`.../robot/<id>/...`), if it is one.
    pub fn robot_of(&self, key: &str) -> Option<RobotId> {
        let rest = key.strip_prefix(&self.prefix)?.strip_prefix("/robot/")?;
        let (id, _) = rest.split_once('/')?;
        id.parse().ok().map(RobotId)
    }
    pub fn pose(&self, robot: RobotId) -> String {
        format!("{}/robot/{}/pose", self.prefix, robot.0)
    }
    pub fn belief(&self, robot: RobotId) -> String {
        format!("{}/robot/{}/belief", self.prefix, robot.0)
    }
    pub fn all_beliefs(&self) -> String {
        format!("{}/robot/*/belief", self.prefix)
    }
    pub fn gossip(&self, cell: Cell) -> String {
        format!("{}/gossip/{}/{}", self.prefix, cell.cx, cell.cy)
    }
    pub fn control(&self) -> String {
        format!("{}/control", self.prefix)
    }
    pub fn all_poses(&self) -> String {
        format!("{}/robot/*/pose", self.prefix)
    }
    pub fn all_gossip(&self) -> String {
        format!("{}/gossip/**", self.prefix)
    }
    pub fn face_identify(&self) -> String {
        format!("{}/face/identify", self.prefix)
    }
    pub fn truth_people(&self) -> String {
        format!("{}/truth/people", self.prefix)
    }
    pub fn truth_events(&self) -> String {
        format!("{}/truth/events", self.prefix)
    }
}

/// A gossip cell: integer coordinates of a square of side `cell_size` metres.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Cell {
    pub cx: i32,
    pub cy: i32,
}

impl Cell {
    /// The cell containing `(x, y)`. Non-finite coordinates land in cell (0, 0) rather than
    /// producing a nonsense key; callers reject non-finite poses before this anyway.
    pub fn of(x: f64, y: f64, cell_size: f64) -> Cell {
        let f = |v: f64| {
            let c = (v / cell_size).floor();
            if c.is_finite() {
                c.clamp(i32::MIN as f64, i32::MAX as f64) as i32
            } else {
                0
            }
        };
        Cell { cx: f(x), cy: f(y) }
    }

    /// This cell and its eight neighbours: everything within one cell side of any point inside.
    pub fn neighbourhood(self) -> [Cell; 9] {
        let mut out = [self; 9];
        let mut i = 0;
        for dy in -1..=1 {
            for dx in -1..=1 {
                out[i] = Cell {
                    cx: self.cx.saturating_add(dx),
                    cy: self.cy.saturating_add(dy),
                };
                i += 1;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn the_robot_a_key_names() {
        let k = KeySpace::new("r").unwrap();
        assert_eq!(k.robot_of(&k.cmd(RobotId(3))), Some(RobotId(3)));
        assert_eq!(k.robot_of("swarm/r/robot/x/cmd"), None);
        assert_eq!(k.robot_of("swarm/other/robot/3/cmd"), None);
        assert_eq!(k.robot_of(&k.clock()), None);
    }
    use super::*;

    #[test]
    fn keys_have_the_design_shape() {
        let k = KeySpace::new("run-1").unwrap();
        assert_eq!(k.sensors(RobotId(7)), "swarm/run-1/robot/7/sensors");
        assert_eq!(k.gossip(Cell { cx: -1, cy: 2 }), "swarm/run-1/gossip/-1/2");
        assert_eq!(k.face_identify(), "swarm/run-1/face/identify");
        assert!(KeySpace::new("a/b").is_err());
        assert!(KeySpace::new("*").is_err());
        assert!(KeySpace::new("").is_err());
    }

    #[test]
    fn neighbourhood_covers_every_point_within_one_cell_side() {
        let size = 2.5;
        for &(x, y, ox, oy) in &[
            (0.1, 0.1, 2.4, -2.4),
            (-3.0, 7.2, -2.49, 2.49),
            (5.0, 5.0, 0.0, 0.0),
        ] {
            let here = Cell::of(x, y, size);
            let there = Cell::of(x + ox, y + oy, size);
            assert!(here.neighbourhood().contains(&there));
        }
        assert_eq!(Cell::of(f64::NAN, 1.0, 2.5).cx, 0);
    }
}
