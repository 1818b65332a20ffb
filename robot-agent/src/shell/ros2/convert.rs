//! ROS 2 messages into what the brain reads: stamps into the robot's clock, odometry (or AMCL)
//! into a pose in the floor plan's frame, a LaserScan into the brain's scan. Pure, and strict:
//! what cannot be trusted is refused with a reason the shell counts.

use protocol::{LidarScan, Pose, SimTime};
use robot_agent::walk::wrap;
use swarm_ros2::msgs::{self, Time};

/// A scan longer than this is not a robot's lidar.
pub const MAX_BEAMS: usize = 10_000;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refused {
    /// A stamp before the epoch.
    NegativeStamp,
    /// NaN or infinite numbers where a pose needs real ones.
    NotFinite,
    /// A scan with no usable geometry (increment 0, NaN limits, too many or no beams, or
    /// every beam NaN).
    BadScan,
    /// A compressed image whose bytes are not a JPEG.
    NotJpeg,
}

/// ROS time (ns since the epoch, or since the simulation started) as the robot's clock, ms.
pub fn stamp(t: Time) -> Result<SimTime, Refused> {
    let ns = t.as_nanos();
    if ns < 0 || t.nanosec >= 1_000_000_000 {
        return Err(Refused::NegativeStamp);
    }
    Ok(SimTime((ns / 1_000_000) as u64))
}

/// A pose message as (x, y, heading).
pub fn pose_of(p: &msgs::Pose) -> Result<Pose, Refused> {
    let q = p.orientation;
    let pose = Pose::new(p.position.x, p.position.y, q.yaw());
    if !pose.is_finite() || ![q.x, q.y, q.z, q.w].iter().all(|v| v.is_finite()) {
        return Err(Refused::NotFinite);
    }
    Ok(pose)
}

/// Odometry's pose in the floor plan's frame, odometry starting at `start`.
pub fn compose(start: &Pose, odom: &Pose) -> Pose {
    let (s, c) = start.theta.sin_cos();
    Pose::new(
        start.x + c * odom.x - s * odom.y,
        start.y + s * odom.x + c * odom.y,
        wrap(start.theta + odom.theta),
    )
}

/// The brain's scan, after REP 117: +inf (no return) and readings outside [range_min,
/// range_max] (drivers write 0 for "no return") carry no obstacle; -inf (too close) is an
/// obstacle at range_min; NaN beams are dropped and counted (the second value).
pub fn scan(s: &msgs::LaserScan) -> Result<(LidarScan, u64), Refused> {
    let geometry = [s.angle_min, s.angle_increment, s.range_min, s.range_max];
    if !geometry.iter().all(|v| v.is_finite())
        || s.angle_increment == 0.0
        || s.range_max <= 0.0
        || s.ranges.is_empty()
        || s.ranges.len() > MAX_BEAMS
    {
        return Err(Refused::BadScan);
    }
    let mut nan = 0;
    let ranges: Vec<f32> = s
        .ranges
        .iter()
        .map(|&r| {
            if r.is_nan() {
                nan += 1;
                f32::INFINITY
            } else if r == f32::NEG_INFINITY {
                s.range_min
            } else if r < s.range_min || r > s.range_max {
                f32::INFINITY
            } else {
                r
            }
        })
        .collect();
    if nan == s.ranges.len() as u64 {
        return Err(Refused::BadScan);
    }
    Ok((
        LidarScan {
            angle_min: s.angle_min,
            angle_increment: s.angle_increment,
            range_max: s.range_max,
            ranges,
        },
        nan,
    ))
}

/// JPEG bytes start with the SOI marker and a segment marker.
pub fn check_jpeg(img: &msgs::CompressedImage) -> Result<(), Refused> {
    if img.data.len() < 4 || img.data[..3] != [0xff, 0xd8, 0xff] {
        return Err(Refused::NotJpeg);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odometry_is_placed_at_the_start_pose() {
        let start = Pose::new(2.0, 1.0, std::f64::consts::FRAC_PI_2);
        let p = compose(&start, &Pose::new(1.0, 0.0, 0.0));
        assert!(
            (p.x - 2.0).abs() < 1e-9 && (p.y - 2.0).abs() < 1e-9,
            "{p:?}"
        );
        assert!((p.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }

    #[test]
    fn scans_follow_rep_117_and_refuse_nonsense() {
        let mut s = msgs::LaserScan {
            angle_increment: 0.1,
            range_min: 0.12,
            range_max: 3.5,
            ranges: vec![1.0, f32::NAN, 0.0, f32::NEG_INFINITY, f32::INFINITY, 9.0],
            ..Default::default()
        };
        let (l, nan) = scan(&s).unwrap();
        assert_eq!(nan, 1);
        assert_eq!(l.ranges[0], 1.0);
        assert_eq!(l.ranges[3], 0.12);
        assert!(
            l.ranges[1].is_infinite() && l.ranges[2].is_infinite() && l.ranges[5].is_infinite()
        );
        s.ranges = vec![f32::NAN; 3];
        assert_eq!(scan(&s), Err(Refused::BadScan));
        s.ranges = vec![1.0];
        s.angle_increment = f32::NAN;
        assert_eq!(scan(&s), Err(Refused::BadScan));
    }

    #[test]
    fn stamps_before_the_epoch_are_refused() {
        assert_eq!(
            stamp(Time {
                sec: 1,
                nanosec: 500_000_000
            }),
            Ok(SimTime(1500))
        );
        assert_eq!(
            stamp(Time {
                sec: -1,
                nanosec: 0
            }),
            Err(Refused::NegativeStamp)
        );
    }
}
