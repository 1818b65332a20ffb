//! Where a ROS 2 topic lives in Zenoh's key space, for the two ways ROS 2 speaks Zenoh:
//! rmw_zenoh (`<domain>/<topic>/<dds type>/<type hash>`) and zenoh-bridge-ros2dds (the plain
//! topic name, `[namespace/]topic`).

/// The ROS 2 distribution on the other side: it decides the type hashes and `cmd_vel`'s type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Distro {
    Humble,
    Jazzy,
    Kilted,
}

impl Distro {
    pub fn parse(s: &str) -> Result<Distro, String> {
        match s {
            "humble" => Ok(Distro::Humble),
            "jazzy" => Ok(Distro::Jazzy),
            "kilted" => Ok(Distro::Kilted),
            _ => Err(format!(
                "unknown ROS 2 distribution {s:?}: humble, jazzy or kilted"
            )),
        }
    }
    pub fn as_str(self) -> &'static str {
        match self {
            Distro::Humble => "humble",
            Distro::Jazzy => "jazzy",
            Distro::Kilted => "kilted",
        }
    }
    /// TurtleBot3's `cmd_vel` is `TwistStamped` from Jazzy on, `Twist` on Humble.
    pub fn stamped_cmd_vel(self) -> bool {
        self != Distro::Humble
    }
}

/// Which key layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeyStyle {
    Rmw,
    Bridge,
}

impl KeyStyle {
    pub fn parse(s: &str) -> Result<KeyStyle, String> {
        match s {
            "rmw" => Ok(KeyStyle::Rmw),
            "bridge" => Ok(KeyStyle::Bridge),
            _ => Err(format!("unknown ROS key layout {s:?}: rmw or bridge")),
        }
    }
}

/// REP-2016 type hashes (RIHS01), the same on Jazzy and Kilted for these types. Checked against
/// an independent implementation (the PyPI package rosbags) by the interoperability test.
const TYPE_HASHES: [(&str, &str); 8] = [
    (
        "sensor_msgs/msg/LaserScan",
        "64c191398013af96509d518dac71d5164f9382553fce5c1f8cca5be7924bd828",
    ),
    (
        "nav_msgs/msg/Odometry",
        "3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0",
    ),
    (
        "sensor_msgs/msg/Imu",
        "7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b",
    ),
    (
        "sensor_msgs/msg/CompressedImage",
        "15640771531571185e2efc8a100baf923961a4d15d5569652e6cb6691e8e371a",
    ),
    (
        "geometry_msgs/msg/Twist",
        "9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a",
    ),
    (
        "geometry_msgs/msg/TwistStamped",
        "5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64",
    ),
    (
        "rosgraph_msgs/msg/Clock",
        "692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
    ),
    (
        "geometry_msgs/msg/PoseWithCovarianceStamped",
        "26432f9803e43727d3c8f668d1fdb3c630f548af631e2f4e31382371bfea3b6e",
    ),
];

/// The type hash as rmw_zenoh writes it in keys and tokens (Humble has none).
pub fn type_hash(ros_type: &str, distro: Distro) -> Option<String> {
    if distro == Distro::Humble {
        return Some("TypeHashNotSupported".into());
    }
    TYPE_HASHES
        .iter()
        .find(|(t, _)| *t == ros_type)
        .map(|(_, h)| format!("RIHS01_{h}"))
}

/// `sensor_msgs/msg/LaserScan` -> `sensor_msgs::msg::dds_::LaserScan_`.
pub fn dds_type_name(ros_type: &str) -> String {
    let mut parts: Vec<&str> = ros_type.split('/').collect();
    let name = parts.pop().unwrap_or_default();
    format!("{}::dds_::{name}_", parts.join("::"))
}

/// A fully qualified topic name: `name` as is if absolute, else under `namespace`.
pub fn qualify(namespace: &str, name: &str) -> String {
    if name.starts_with('/') {
        return name.to_string();
    }
    let ns = namespace.trim_matches('/');
    if ns.is_empty() {
        format!("/{name}")
    } else {
        format!("/{ns}/{name}")
    }
}

/// zenoh-bridge-ros2dds' key for `topic` on a robot whose bridge runs with `--namespace
/// namespace`: the bridge puts its namespace before every topic, absolute ones (`/clock`,
/// `/amcl_pose`) included. A robot whose own ROS namespace holds its topics, bridged at `/`,
/// is `namespace` "/" with the topics written `robot3/scan`.
pub fn bridge_key(namespace: &str, topic: &str) -> String {
    let (ns, t) = (namespace.trim_matches('/'), topic.trim_start_matches('/'));
    if ns.is_empty() {
        t.to_string()
    } else {
        format!("{ns}/{t}")
    }
}

/// The data key of a fully qualified topic.
pub fn data_key(
    style: KeyStyle,
    domain: u32,
    topic: &str,
    ros_type: &str,
    distro: Distro,
) -> String {
    let t = topic.trim_start_matches('/');
    match style {
        KeyStyle::Bridge => t.to_string(),
        KeyStyle::Rmw => format!(
            "{domain}/{t}/{}/{}",
            dds_type_name(ros_type),
            type_hash(ros_type, distro).unwrap_or_else(|| "TypeHashNotSupported".into())
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_as_rmw_zenoh_and_the_bridge_write_them() {
        assert_eq!(
            data_key(KeyStyle::Rmw, 0, "/robot3/scan", "sensor_msgs/msg/LaserScan", Distro::Jazzy),
            "0/robot3/scan/sensor_msgs::msg::dds_::LaserScan_/RIHS01_64c191398013af96509d518dac71d5164f9382553fce5c1f8cca5be7924bd828"
        );
        assert_eq!(
            data_key(
                KeyStyle::Rmw,
                7,
                "/cmd_vel",
                "geometry_msgs/msg/Twist",
                Distro::Humble
            ),
            "7/cmd_vel/geometry_msgs::msg::dds_::Twist_/TypeHashNotSupported"
        );
        assert_eq!(
            data_key(
                KeyStyle::Bridge,
                0,
                "/bot2/odom",
                "nav_msgs/msg/Odometry",
                Distro::Jazzy
            ),
            "bot2/odom"
        );
        assert_eq!(bridge_key("/robot3", "/clock"), "robot3/clock");
        assert_eq!(bridge_key("robot3", "scan"), "robot3/scan");
        assert_eq!(bridge_key("/", "/clock"), "clock");
        assert_eq!(qualify("robot3", "scan"), "/robot3/scan");
        assert_eq!(qualify("/", "scan"), "/scan");
        assert_eq!(qualify("robot3", "/clock"), "/clock");
        assert!(type_hash("std_msgs/msg/String", Distro::Jazzy).is_none());
    }
}
