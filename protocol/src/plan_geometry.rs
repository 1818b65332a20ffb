//! What the paper leaves out of its floor plans, as parameters: the floor's scale (every
//! coordinate about the origin) and the doors' width (each door about its centre, along its
//! wall). Both keep the topology: the same locations, joined by the same doors.

use crate::floorplan::FloorPlanFile;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanGeometry {
    /// Every coordinate is multiplied by this.
    pub scale: f64,
    /// Every door this wide (m), after scaling; `None`: as drawn (and scaled).
    pub door_width: Option<f64>,
}

impl Default for PlanGeometry {
    fn default() -> Self {
        PlanGeometry {
            scale: 1.0,
            door_width: None,
        }
    }
}

impl PlanGeometry {
    pub fn is_identity(&self) -> bool {
        *self == PlanGeometry::default()
    }

    pub fn validate(&self) -> Result<(), String> {
        if !(self.scale.is_finite() && (0.1..=20.0).contains(&self.scale)) {
            return Err(format!(
                "--floor-scale must be within [0.1, 20], got {}",
                self.scale
            ));
        }
        if let Some(w) = self.door_width {
            if !(w.is_finite() && w > 0.0) {
                return Err(format!("--door-width must be a positive width, got {w}"));
            }
        }
        Ok(())
    }

    /// The plan with this geometry (validated again when it becomes a `FloorPlan`: a door wider
    /// than its wall is an error there).
    pub fn apply(&self, mut file: FloorPlanFile) -> Result<FloorPlanFile, String> {
        self.validate()?;
        let s = self.scale;
        let scale = |p: &mut [f64; 2]| {
            p[0] *= s;
            p[1] *= s;
        };
        for l in &mut file.locations {
            l.polygon.iter_mut().for_each(scale);
        }
        for w in &mut file.walls {
            w.iter_mut().for_each(scale);
        }
        for d in &mut file.doors {
            d.segment.iter_mut().for_each(scale);
            if let Some(width) = self.door_width {
                let [a, b] = d.segment;
                let (cx, cy) = ((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0);
                let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
                if len == 0.0 {
                    return Err(format!("door between {:?} has no length", d.between));
                }
                let (ux, uy) = ((b[0] - a[0]) / len, (b[1] - a[1]) / len);
                let h = width / 2.0;
                d.segment = [[cx - ux * h, cy - uy * h], [cx + ux * h, cy + uy * h]];
            }
        }
        Ok(file)
    }

    /// For reports: `x2.0 floor, 1.5 m doors`.
    pub fn describe(&self) -> String {
        let doors = self
            .door_width
            .map_or("doors as drawn".to_string(), |w| format!("{w} m doors"));
        format!("floor x{}, {doors}", self.scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::floorplan::FloorPlan;
    use crate::plans::{builtin_source, parse_plan_file};

    #[test]
    fn scaling_and_widening_keep_every_plans_topology() {
        for name in ["A", "B", "C", "D"] {
            let file = parse_plan_file(builtin_source(name).unwrap()).unwrap();
            let plain = FloorPlan::from_file(file.clone()).unwrap();
            for g in [
                PlanGeometry {
                    scale: 2.0,
                    door_width: None,
                },
                PlanGeometry {
                    scale: 1.5,
                    door_width: Some(1.4),
                },
                PlanGeometry {
                    scale: 1.0,
                    door_width: Some(0.6),
                },
            ] {
                let p = FloorPlan::from_file(g.apply(file.clone()).unwrap())
                    .unwrap_or_else(|e| panic!("{name} {g:?}: {e}"));
                assert_eq!(p.adjacency, plain.adjacency, "{name} {g:?}");
                assert_eq!(p.doors.len(), plain.doors.len());
                for (d, d0) in p.doors.iter().zip(&plain.doors) {
                    assert_eq!(d.between, d0.between);
                    let len = (d.segment.b - d.segment.a).norm();
                    let want = g
                        .door_width
                        .unwrap_or((d0.segment.b - d0.segment.a).norm() * g.scale);
                    assert!(
                        (len - want).abs() < 1e-9,
                        "{name}: door {len} m, wanted {want}"
                    );
                }
                let (lo, hi) = p.bounds();
                let (lo0, hi0) = plain.bounds();
                assert!(((hi - lo).norm() - (hi0 - lo0).norm() * g.scale).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn a_door_wider_than_its_wall_is_an_error() {
        let file = parse_plan_file(builtin_source("A").unwrap()).unwrap();
        let wide = PlanGeometry {
            scale: 1.0,
            door_width: Some(50.0),
        };
        assert!(FloorPlan::from_file(wide.apply(file).unwrap()).is_err());
        assert!(PlanGeometry {
            scale: 0.0,
            door_width: None
        }
        .validate()
        .is_err());
    }
}
