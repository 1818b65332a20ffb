//! What the ROS side announces about a topic's subscribers, read from Zenoh's liveliness tokens:
//! which message type the robot's `cmd_vel` subscriber takes. Two sources, one per layout:
//!
//! - rmw_zenoh: `@ros2_lv/<domain>/<zid>/<nid>/<eid>/MS/<enclave>/<namespace>/<node>/<topic>/<dds
//!   type>/<hash>/<qos>` (`/` inside a name written `%`; see [`crate::graph`]);
//! - zenoh-bridge-ros2dds: `@/<bridge zid>/@ros2_lv/MS/<zenoh key>/<ros type>/<qos>`, one per
//!   route to a DDS reader (`/` inside the key and the type written `§`;
//!   `zenoh-plugin-ros2dds/src/liveliness_mgt.rs`).

use crate::graph::{mangle, ADMIN_SPACE};

/// The bridge's escape for `/` inside one chunk.
const BRIDGE_SLASH: char = '§';

/// The liveliness key expression that matches every bridge route to a DDS reader of `key`.
pub fn bridge_subscribers(key: &str) -> String {
    format!("@/*/{ADMIN_SPACE}/MS/{}/**", key.replace('/', "§"))
}

/// The token a bridge declares for its route to a DDS reader of `ros_type` on `key` (default
/// QoS), for a fleet that stands in for bridged robots.
pub fn bridge_subscriber_token(zid: &str, key: &str, ros_type: &str) -> String {
    format!(
        "@/{zid}/{ADMIN_SPACE}/MS/{}/{}/:::",
        key.replace('/', "§"),
        ros_type.replace('/', "§")
    )
}

/// The liveliness key expression that matches every rmw_zenoh subscription to fully qualified
/// `topic` in `domain`.
pub fn rmw_subscribers(domain: u32, topic: &str) -> String {
    format!("{ADMIN_SPACE}/{domain}/*/*/*/MS/*/*/*/{}/**", mangle(topic))
}

/// The ROS type (`geometry_msgs/msg/TwistStamped`) a subscription token announces, from either
/// layout; None for anything else (a publisher, a node, a malformed token).
pub fn subscribed_type(token: &str) -> Option<String> {
    let chunks: Vec<&str> = token.split('/').collect();
    match chunks.as_slice() {
        ["@", _zid, lv, "MS", _key, ros_type, ..] if *lv == ADMIN_SPACE => {
            let t = ros_type.replace(BRIDGE_SLASH, "/");
            (t.split('/').count() == 3).then_some(t)
        }
        [lv, _domain, _zid, _nid, _eid, "MS", _enclave, _ns, _node, _topic, dds_type, ..]
            if *lv == ADMIN_SPACE =>
        {
            ros_type_of_dds(dds_type)
        }
        _ => None,
    }
}

/// The type hash an rmw_zenoh subscription token announces (`RIHS01_...`, or
/// `TypeHashNotSupported` on Humble); None for a bridge's token, which has none.
pub fn subscribed_hash(token: &str) -> Option<String> {
    let chunks: Vec<&str> = token.split('/').collect();
    match chunks.as_slice() {
        [lv, _, _, _, _, "MS", _, _, _, _, _, hash, ..] if *lv == ADMIN_SPACE => {
            Some(hash.to_string())
        }
        _ => None,
    }
}

/// `geometry_msgs::msg::dds_::TwistStamped_` -> `geometry_msgs/msg/TwistStamped`.
fn ros_type_of_dds(dds: &str) -> Option<String> {
    let (pkg_kind, name) = dds.split_once("::dds_::")?;
    let (pkg, kind) = pkg_kind.split_once("::")?;
    let name = name.strip_suffix('_')?;
    (!pkg.is_empty() && !kind.is_empty() && !name.is_empty())
        .then(|| format!("{pkg}/{kind}/{name}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::{EntityKind, Node, Qos};
    use crate::names::Distro;

    #[test]
    fn the_bridge_s_route_token() {
        // As zenoh-plugin-ros2dds 1.10 declares it for a TurtleBot's cmd_vel under namespace robot3.
        let t = "@/9f1c2d3e4a5b6c7d8e9f0a1b2c3d4e5f/@ros2_lv/MS/robot3§cmd_vel/geometry_msgs§msg§TwistStamped/:1:,10:,:,:,,";
        assert_eq!(
            subscribed_type(t).as_deref(),
            Some("geometry_msgs/msg/TwistStamped")
        );
        assert_eq!(
            bridge_subscribers("robot3/cmd_vel"),
            "@/*/@ros2_lv/MS/robot3§cmd_vel/**"
        );
        let ours = bridge_subscriber_token("aa", "robot0/cmd_vel", "geometry_msgs/msg/Twist");
        assert_eq!(
            subscribed_type(&ours).as_deref(),
            Some("geometry_msgs/msg/Twist")
        );
        // A publisher's route says nothing about subscribers.
        assert_eq!(
            subscribed_type("@/9f1c/@ros2_lv/MP/robot3§scan/sensor_msgs§msg§LaserScan/x"),
            None
        );
    }

    #[test]
    fn rmw_zenoh_s_subscription_token() {
        let node = Node {
            domain: 0,
            zid: "aa".into(),
            id: 0,
            namespace: "/robot3".into(),
            name: "turtlebot3".into(),
        };
        for (distro, ty) in [
            (Distro::Humble, "geometry_msgs/msg/Twist"),
            (Distro::Jazzy, "geometry_msgs/msg/TwistStamped"),
        ] {
            let t = node.entity_token(
                4,
                EntityKind::Subscription,
                "/robot3/cmd_vel",
                ty,
                distro,
                Qos::DEFAULT,
            );
            assert_eq!(subscribed_type(&t).as_deref(), Some(ty), "{t}");
            assert_eq!(subscribed_hash(&t), crate::names::type_hash(ty, distro));
        }
        let publisher = node.entity_token(
            5,
            EntityKind::Publisher,
            "/robot3/cmd_vel",
            "geometry_msgs/msg/Twist",
            Distro::Humble,
            Qos::DEFAULT,
        );
        assert_eq!(subscribed_type(&publisher), None);
        assert_eq!(subscribed_type(&node.token()), None);
        assert_eq!(
            rmw_subscribers(0, "/robot3/cmd_vel"),
            "@ros2_lv/0/*/*/*/MS/*/*/*/%robot3%cmd_vel/**"
        );
        assert_eq!(
            subscribed_type("@ros2_lv/0/a/b/c/MS/%/%/n/%t/notatype/h/q"),
            None
        );
    }
}
