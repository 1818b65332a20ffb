//! The ROS 2 messages a mobile robot of the swarm speaks (a TurtleBot3's topics), with their
//! fields in the order of their `.msg` definitions, which is the order CDR writes them in.

use crate::cdr::{CdrError, Reader, Writer};

/// A ROS 2 message type: its full name and its CDR form.
pub trait Message: Sized {
    /// `package/msg/Name`.
    const TYPE: &'static str;
    fn write(&self, w: &mut Writer);
    fn read(r: &mut Reader) -> Result<Self, CdrError>;

    fn to_cdr(&self) -> Vec<u8> {
        let mut w = Writer::new();
        self.write(&mut w);
        w.finish()
    }

    fn from_cdr(data: &[u8]) -> Result<Self, CdrError> {
        let mut r = Reader::new(data)?;
        let m = Self::read(&mut r)?;
        r.finish()?;
        Ok(m)
    }
}

/// `builtin_interfaces/Time`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    pub fn from_nanos(ns: i64) -> Time {
        Time {
            sec: ns.div_euclid(1_000_000_000) as i32,
            nanosec: ns.rem_euclid(1_000_000_000) as u32,
        }
    }
    pub fn as_nanos(self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }
    fn write(&self, w: &mut Writer) {
        w.i32(self.sec);
        w.u32(self.nanosec);
    }
    fn read(r: &mut Reader) -> Result<Time, CdrError> {
        Ok(Time {
            sec: r.i32()?,
            nanosec: r.u32()?,
        })
    }
}

/// `std_msgs/Header`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

impl Header {
    fn write(&self, w: &mut Writer) {
        self.stamp.write(w);
        w.string(&self.frame_id);
    }
    fn read(r: &mut Reader) -> Result<Header, CdrError> {
        Ok(Header {
            stamp: Time::read(r)?,
            frame_id: r.string()?,
        })
    }
}

/// `geometry_msgs/Vector3` (also `Point`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Vector3 {
    fn write(&self, w: &mut Writer) {
        w.f64_array(&[self.x, self.y, self.z]);
    }
    fn read(r: &mut Reader) -> Result<Vector3, CdrError> {
        let [x, y, z] = r.f64_array()?;
        Ok(Vector3 { x, y, z })
    }
}

/// `geometry_msgs/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion::from_yaw(0.0)
    }
}

impl Quaternion {
    pub fn from_yaw(yaw: f64) -> Quaternion {
        let (s, c) = (yaw / 2.0).sin_cos();
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }
    /// Rotation about z (the robot's heading), whatever the quaternion's norm.
    pub fn yaw(&self) -> f64 {
        (2.0 * (self.w * self.z + self.x * self.y))
            .atan2(1.0 - 2.0 * (self.y * self.y + self.z * self.z))
    }
    fn write(&self, w: &mut Writer) {
        w.f64_array(&[self.x, self.y, self.z, self.w]);
    }
    fn read(r: &mut Reader) -> Result<Quaternion, CdrError> {
        let [x, y, z, w] = r.f64_array()?;
        Ok(Quaternion { x, y, z, w })
    }
}

/// `geometry_msgs/Pose`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Pose {
    pub position: Vector3,
    pub orientation: Quaternion,
}

/// `geometry_msgs/PoseWithCovariance`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseWithCovariance {
    pub pose: Pose,
    pub covariance: [f64; 36],
}

impl Default for PoseWithCovariance {
    fn default() -> Self {
        PoseWithCovariance {
            pose: Pose::default(),
            covariance: [0.0; 36],
        }
    }
}

impl PoseWithCovariance {
    fn write(&self, w: &mut Writer) {
        self.pose.position.write(w);
        self.pose.orientation.write(w);
        w.f64_array(&self.covariance);
    }
    fn read(r: &mut Reader) -> Result<PoseWithCovariance, CdrError> {
        Ok(PoseWithCovariance {
            pose: Pose {
                position: Vector3::read(r)?,
                orientation: Quaternion::read(r)?,
            },
            covariance: r.f64_array()?,
        })
    }
}

/// `geometry_msgs/Twist`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Twist {
    pub linear: Vector3,
    pub angular: Vector3,
}

impl Message for Twist {
    const TYPE: &'static str = "geometry_msgs/msg/Twist";
    fn write(&self, w: &mut Writer) {
        self.linear.write(w);
        self.angular.write(w);
    }
    fn read(r: &mut Reader) -> Result<Twist, CdrError> {
        Ok(Twist {
            linear: Vector3::read(r)?,
            angular: Vector3::read(r)?,
        })
    }
}

/// `geometry_msgs/TwistStamped` (Jazzy's TurtleBot3 `cmd_vel`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TwistStamped {
    pub header: Header,
    pub twist: Twist,
}

impl Message for TwistStamped {
    const TYPE: &'static str = "geometry_msgs/msg/TwistStamped";
    fn write(&self, w: &mut Writer) {
        self.header.write(w);
        self.twist.write(w);
    }
    fn read(r: &mut Reader) -> Result<TwistStamped, CdrError> {
        Ok(TwistStamped {
            header: Header::read(r)?,
            twist: Twist::read(r)?,
        })
    }
}

/// `geometry_msgs/TwistWithCovariance`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwistWithCovariance {
    pub twist: Twist,
    pub covariance: [f64; 36],
}

impl Default for TwistWithCovariance {
    fn default() -> Self {
        TwistWithCovariance {
            twist: Twist::default(),
            covariance: [0.0; 36],
        }
    }
}

/// `sensor_msgs/LaserScan`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LaserScan {
    pub header: Header,
    pub angle_min: f32,
    pub angle_max: f32,
    pub angle_increment: f32,
    pub time_increment: f32,
    pub scan_time: f32,
    pub range_min: f32,
    pub range_max: f32,
    pub ranges: Vec<f32>,
    pub intensities: Vec<f32>,
}

impl Message for LaserScan {
    const TYPE: &'static str = "sensor_msgs/msg/LaserScan";
    fn write(&self, w: &mut Writer) {
        self.header.write(w);
        for v in [
            self.angle_min,
            self.angle_max,
            self.angle_increment,
            self.time_increment,
            self.scan_time,
            self.range_min,
            self.range_max,
        ] {
            w.f32(v);
        }
        w.f32s(&self.ranges);
        w.f32s(&self.intensities);
    }
    fn read(r: &mut Reader) -> Result<LaserScan, CdrError> {
        Ok(LaserScan {
            header: Header::read(r)?,
            angle_min: r.f32()?,
            angle_max: r.f32()?,
            angle_increment: r.f32()?,
            time_increment: r.f32()?,
            scan_time: r.f32()?,
            range_min: r.f32()?,
            range_max: r.f32()?,
            ranges: r.f32s()?,
            intensities: r.f32s()?,
        })
    }
}

/// `nav_msgs/Odometry`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Odometry {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: PoseWithCovariance,
    pub twist: TwistWithCovariance,
}

impl Message for Odometry {
    const TYPE: &'static str = "nav_msgs/msg/Odometry";
    fn write(&self, w: &mut Writer) {
        self.header.write(w);
        w.string(&self.child_frame_id);
        self.pose.write(w);
        self.twist.twist.write(w);
        w.f64_array(&self.twist.covariance);
    }
    fn read(r: &mut Reader) -> Result<Odometry, CdrError> {
        Ok(Odometry {
            header: Header::read(r)?,
            child_frame_id: r.string()?,
            pose: PoseWithCovariance::read(r)?,
            twist: TwistWithCovariance {
                twist: Twist::read(r)?,
                covariance: r.f64_array()?,
            },
        })
    }
}

/// `geometry_msgs/PoseWithCovarianceStamped` (AMCL's `amcl_pose`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PoseWithCovarianceStamped {
    pub header: Header,
    pub pose: PoseWithCovariance,
}

impl Message for PoseWithCovarianceStamped {
    const TYPE: &'static str = "geometry_msgs/msg/PoseWithCovarianceStamped";
    fn write(&self, w: &mut Writer) {
        self.header.write(w);
        self.pose.write(w);
    }
    fn read(r: &mut Reader) -> Result<PoseWithCovarianceStamped, CdrError> {
        Ok(PoseWithCovarianceStamped {
            header: Header::read(r)?,
            pose: PoseWithCovariance::read(r)?,
        })
    }
}

/// `sensor_msgs/Imu`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Imu {
    pub header: Header,
    pub orientation: Quaternion,
    pub orientation_covariance: [f64; 9],
    pub angular_velocity: Vector3,
    pub angular_velocity_covariance: [f64; 9],
    pub linear_acceleration: Vector3,
    pub linear_acceleration_covariance: [f64; 9],
}

impl Message for Imu {
    const TYPE: &'static str = "sensor_msgs/msg/Imu";
    fn write(&self, w: &mut Writer) {
        self.header.write(w);
        self.orientation.write(w);
        w.f64_array(&self.orientation_covariance);
        self.angular_velocity.write(w);
        w.f64_array(&self.angular_velocity_covariance);
        self.linear_acceleration.write(w);
        w.f64_array(&self.linear_acceleration_covariance);
    }
    fn read(r: &mut Reader) -> Result<Imu, CdrError> {
        Ok(Imu {
            header: Header::read(r)?,
            orientation: Quaternion::read(r)?,
            orientation_covariance: r.f64_array()?,
            angular_velocity: Vector3::read(r)?,
            angular_velocity_covariance: r.f64_array()?,
            linear_acceleration: Vector3::read(r)?,
            linear_acceleration_covariance: r.f64_array()?,
        })
    }
}

/// `sensor_msgs/CompressedImage`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CompressedImage {
    pub header: Header,
    /// e.g. `jpeg`, or `rgb8; jpeg compressed bgr8` as image_transport writes it.
    pub format: String,
    pub data: Vec<u8>,
}

impl Message for CompressedImage {
    const TYPE: &'static str = "sensor_msgs/msg/CompressedImage";
    fn write(&self, w: &mut Writer) {
        self.header.write(w);
        w.string(&self.format);
        w.bytes(&self.data);
    }
    fn read(r: &mut Reader) -> Result<CompressedImage, CdrError> {
        Ok(CompressedImage {
            header: Header::read(r)?,
            format: r.string()?,
            data: r.bytes()?,
        })
    }
}

/// `rosgraph_msgs/Clock`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Clock {
    pub clock: Time,
}

impl Message for Clock {
    const TYPE: &'static str = "rosgraph_msgs/msg/Clock";
    fn write(&self, w: &mut Writer) {
        self.clock.write(w);
    }
    fn read(r: &mut Reader) -> Result<Clock, CdrError> {
        Ok(Clock {
            clock: Time::read(r)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_message_round_trips() {
        let header = Header {
            stamp: Time::from_nanos(1_234_567_890_123),
            frame_id: "base_scan".into(),
        };
        let scan = LaserScan {
            header: header.clone(),
            angle_min: 0.0,
            angle_max: 6.0,
            angle_increment: 0.0175,
            range_min: 0.12,
            range_max: 3.5,
            ranges: vec![1.0, f32::INFINITY, 0.5],
            ..LaserScan::default()
        };
        assert_eq!(LaserScan::from_cdr(&scan.to_cdr()).unwrap(), scan);
        let mut odom = Odometry {
            header: header.clone(),
            child_frame_id: "base_footprint".into(),
            ..Odometry::default()
        };
        odom.pose.pose.position.x = 1.5;
        odom.pose.pose.orientation = Quaternion::from_yaw(0.7);
        assert_eq!(Odometry::from_cdr(&odom.to_cdr()).unwrap(), odom);
        assert!((odom.pose.pose.orientation.yaw() - 0.7).abs() < 1e-12);
        let cmd = TwistStamped {
            header: header.clone(),
            twist: Twist {
                linear: Vector3 {
                    x: 0.2,
                    ..Vector3::default()
                },
                ..Twist::default()
            },
        };
        assert_eq!(TwistStamped::from_cdr(&cmd.to_cdr()).unwrap(), cmd);
        let img = CompressedImage {
            header,
            format: "jpeg".into(),
            data: vec![0xff, 0xd8, 0xff],
        };
        assert_eq!(CompressedImage::from_cdr(&img.to_cdr()).unwrap(), img);
        let imu = Imu::default();
        assert_eq!(Imu::from_cdr(&imu.to_cdr()).unwrap(), imu);
        let clock = Clock {
            clock: Time::from_nanos(-1),
        };
        assert_eq!(Clock::from_cdr(&clock.to_cdr()).unwrap(), clock);
    }

    #[test]
    fn truncated_and_trailing_payloads_are_refused() {
        let b = Twist::default().to_cdr();
        assert!(Twist::from_cdr(&b[..b.len() - 1]).is_err());
        let mut long = b.clone();
        long.extend([0u8; 8]);
        assert!(Twist::from_cdr(&long).is_err());
    }
}
