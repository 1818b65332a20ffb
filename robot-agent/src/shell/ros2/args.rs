//! `robot-agent --body ros2` flags: which ROS 2 graph, and which topics the robot speaks on.

use clap::{Args, ValueEnum};
use swarm_ros2::{Distro, KeyStyle};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BodyKind {
    /// The swarm's own keys (`swarm/<run>/robot/<id>/{sensors,camera,cmd}`): the world-service.
    Native,
    /// A ROS 2 robot over Zenoh (rmw_zenoh or zenoh-bridge-ros2dds).
    Ros2,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DistroArg {
    Humble,
    Jazzy,
    Kilted,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum KeysArg {
    /// rmw_zenoh's keys, attachments and liveliness tokens (`RMW_IMPLEMENTATION=rmw_zenoh_cpp`).
    Rmw,
    /// zenoh-bridge-ros2dds's plain keys (`[namespace/]topic`, no attachment).
    Bridge,
}

#[derive(Debug, Clone, Args)]
pub struct Ros2Args {
    /// With --body ros2: the ROS_DOMAIN_ID of the robot's graph.
    #[arg(long = "ros-domain", default_value_t = 0)]
    pub domain: u32,
    /// The robot's namespace (default: robot<id>); relative topic names live under it.
    #[arg(long = "ros-namespace")]
    pub namespace: Option<String>,
    /// The robot's ROS 2 distribution: type hashes, and Twist (humble) or TwistStamped cmd_vel.
    #[arg(long = "ros-distro", value_enum, default_value = "jazzy")]
    pub distro: DistroArg,
    /// How ROS 2 meets Zenoh on the robot.
    #[arg(long = "ros-keys", value_enum, default_value = "rmw")]
    pub keys: KeysArg,
    /// The agent's node name.
    #[arg(long = "ros-node", default_value = "swarm_agent")]
    pub node: String,
    #[arg(long = "ros-scan-topic", default_value = "scan")]
    pub scan: String,
    #[arg(long = "ros-odom-topic", default_value = "odom")]
    pub odom: String,
    #[arg(long = "ros-imu-topic", default_value = "imu")]
    pub imu: String,
    #[arg(
        long = "ros-camera-topic",
        default_value = "camera/image_raw/compressed"
    )]
    pub camera: String,
    #[arg(long = "ros-cmd-vel-topic", default_value = "cmd_vel")]
    pub cmd_vel: String,
    /// Simulated time, when the robot runs on it (stamps of 0 are replaced by its latest value).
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
        default_values_t = [0.0, 0.0, 0.0]
    )]
    pub start_pose: Vec<f64>,
}

impl Ros2Args {
    pub fn distro(&self) -> Distro {
        match self.distro {
            DistroArg::Humble => Distro::Humble,
            DistroArg::Jazzy => Distro::Jazzy,
            DistroArg::Kilted => Distro::Kilted,
        }
    }
    pub fn key_style(&self) -> KeyStyle {
        match self.keys {
            KeysArg::Rmw => KeyStyle::Rmw,
            KeysArg::Bridge => KeyStyle::Bridge,
        }
    }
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
