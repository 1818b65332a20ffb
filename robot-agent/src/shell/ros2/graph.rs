//! The agent in the ROS graph: a node token and one token per publisher and subscription, as
//! rmw_zenoh declares them (`swarm_ros2::graph`; declared with `swarm_zenoh::ros2`), held for as
//! long as the body lives.

use super::Ros2Body;
use swarm_ros2::graph::{gid, EntityKind, Node, Qos};

/// Every token of the node (the node first), and the `cmd_vel` publisher's GID.
pub fn tokens(body: &Ros2Body, zid: &str) -> (Vec<String>, [u8; 16]) {
    let node = Node {
        domain: body.domain(),
        zid: zid.to_string(),
        id: 0,
        namespace: body.namespace().to_string(),
        name: body.node().to_string(),
    };
    let (subs, pubs) = body.topics();
    let mut v = vec![node.token()];
    let mut next = 1;
    let mut cmd_gid = [0u8; 16];
    for (topic, ros_type) in pubs {
        let t = node.entity_token(
            next,
            EntityKind::Publisher,
            &topic,
            ros_type,
            body.distro(),
            Qos::DEFAULT,
        );
        cmd_gid = gid(&t);
        v.push(t);
        next += 1;
    }
    for (topic, ros_type) in subs {
        // Sensors are best effort (a late reading is worth nothing), the clock reliable.
        let qos = if topic == "/clock" {
            Qos::DEFAULT
        } else {
            Qos::SENSOR_DATA
        };
        v.push(node.entity_token(
            next,
            EntityKind::Subscription,
            &topic,
            ros_type,
            body.distro(),
            qos,
        ));
        next += 1;
    }
    (v, cmd_gid)
}
