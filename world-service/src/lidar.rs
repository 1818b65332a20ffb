//! A 360-degree ray-cast LIDAR against walls and other robots' bodies.

use nalgebra::Vector2;
use protocol::geometry::ray_circle_hit;
use protocol::{LidarScan, Pose, Segment, P2};

/// Cast `beams` rays evenly over 360 degrees from `pose`, beam 0 pointing backwards (-pi) so the
/// scan is symmetric around straight ahead. `walls` and `bodies` should already be pruned to those
/// within `range` (the caller has a grid); every hit beyond `range` reads `range`.
pub fn scan(
    pose: &Pose,
    beams: usize,
    range: f64,
    walls: &[Segment],
    bodies: &[(P2, f64)],
) -> LidarScan {
    let origin = pose.position();
    let inc = std::f64::consts::TAU / beams.max(1) as f64;
    let angle_min = -std::f64::consts::PI;
    let ranges = (0..beams)
        .map(|i| {
            let a = pose.theta + angle_min + inc * i as f64;
            let dir = Vector2::new(a.cos(), a.sin());
            let mut best = range;
            for w in walls {
                if let Some(s) = w.ray_hit(&origin, &dir) {
                    best = best.min(s);
                }
            }
            for (c, r) in bodies {
                if let Some(s) = ray_circle_hit(&origin, &dir, c, *r) {
                    best = best.min(s);
                }
            }
            best as f32
        })
        .collect();
    LidarScan {
        angle_min: angle_min as f32,
        angle_increment: inc as f32,
        range_max: range as f32,
        ranges,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sees_the_wall_ahead_and_a_robot_behind() {
        let wall = Segment::new(P2::new(2.0, -5.0), P2::new(2.0, 5.0));
        let body = (P2::new(-1.0, 0.0), 0.1);
        let s = scan(&Pose::new(0.0, 0.0, 0.0), 36, 3.5, &[wall], &[body]);
        let ahead = s.ranges[18]; // -pi + 18 * 10 deg = 0
        assert!((ahead - 2.0).abs() < 1e-5, "{ahead}");
        assert!((s.ranges[0] - 0.9).abs() < 1e-5, "{}", s.ranges[0]);
        assert!((s.ranges[9] - 3.5).abs() < 1e-5); // straight right: nothing
        assert!((s.bearing(18)).abs() < 1e-5);
    }
}
