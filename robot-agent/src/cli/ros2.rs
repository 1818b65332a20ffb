//! `robot-agent --body ros2` flags: which ROS 2 graph, and which topics the robot speaks on.

use clap::Args;
use serde::Serialize;
use swarm_ros2::cli::GraphArgs;

#[derive(Debug, Clone, PartialEq, Args, Serialize)]
pub struct Ros2Args {
    #[command(flatten)]
    #[serde(flatten)]
    pub graph: GraphArgs,
    /// The robot's namespace (default: robot<id>); relative topic names live under it.
    #[arg(long = "ros-namespace")]
    pub namespace: Option<String>,
    /// The agent's node name.
    #[arg(long = "ros-node", default_value = "swarm_agent")]
    pub node: String,
    /// sensor_msgs/LaserScan topic (relative: under the namespace).
    #[arg(long = "ros-scan-topic", default_value = "scan")]
    pub scan: String,
    /// nav_msgs/Odometry topic, the pose unless --ros-pose-topic.
    #[arg(long = "ros-odom-topic", default_value = "odom")]
    pub odom: String,
    /// sensor_msgs/Imu topic.
    #[arg(long = "ros-imu-topic", default_value = "imu")]
    pub imu: String,
    /// sensor_msgs/CompressedImage topic (JPEG frames for the face service).
    #[arg(
        long = "ros-camera-topic",
        default_value = "camera/image_raw/compressed"
    )]
    pub camera: String,
    /// Velocity command topic: Twist or TwistStamped, as the robot's subscriber announces.
    #[arg(long = "ros-cmd-vel-topic", default_value = "cmd_vel")]
    pub cmd_vel: String,
    /// The frame_id of TwistStamped commands (REP-105's robot frame).
    #[arg(long = "ros-cmd-frame", default_value = "base_link")]
    pub cmd_frame: String,
    /// Simulated time, when the robot runs on it (stamps of 0 are replaced by its latest value).
    /// With --ros-keys bridge, absolute topics get the bridge's namespace too (robot3/clock).
    #[arg(long = "ros-clock-topic", default_value = "/clock")]
    pub clock: String,
    /// Take the pose from this geometry_msgs/PoseWithCovarianceStamped topic (AMCL's
    /// `amcl_pose`, in the floor plan's frame) instead of odometry.
    #[arg(long = "ros-pose-topic")]
    pub pose: Option<String>,
    /// Where odometry's origin lies in the floor plan's frame: x,y,theta (m, m, rad).
    #[arg(
        long = "ros-start-pose",
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0,0,0"
    )]
    pub start_pose: Vec<f64>,
}

impl Ros2Args {
    pub fn namespace(&self, id: protocol::RobotId) -> String {
        let ns = self
            .namespace
            .clone()
            .unwrap_or_else(|| format!("robot{}", id.0));
        format!("/{}", ns.trim_matches('/'))
    }
    pub fn start_pose(&self) -> anyhow::Result<protocol::Pose> {
        let [x, y, theta] = self.start_pose[..] else {
            anyhow::bail!("--ros-start-pose takes x,y,theta");
        };
        let p = protocol::Pose::new(x, y, theta);
        anyhow::ensure!(p.is_finite(), "--ros-start-pose must be finite");
        Ok(p)
    }
}
