//! The agent in the ROS graph: a node token and one token per publisher and subscription, as
//! rmw_zenoh declares them (`swarm_ros2::graph`; declared with `swarm_zenoh::ros2`), held for as
//! long as the body lives; the `cmd_vel` publisher's names the type it sends, so it is declared
//! again when the robot's subscriber makes the agent adopt the other one.

use super::Ros2Body;
use swarm_ros2::graph::{EntityKind, Node, Qos};

/// The `cmd_vel` publisher's place in the graph, so its token can name the type it sends once
/// the robot's subscriber has decided it.
#[derive(Debug, Clone)]
pub struct CmdToken {
    pub node: Node,
    pub entity: u64,
    /// Fully qualified.
    pub topic: String,
}

impl CmdToken {
    /// The publisher's token for `ros_type` with type hash `hash`.
    pub fn token(&self, ros_type: &str, hash: &str) -> String {
        self.node.entity_token_hashed(
            self.entity,
            EntityKind::Publisher,
            &self.topic,
            ros_type,
            hash,
            Qos::DEFAULT,
        )
    }
}

/// Every token of the node (the node first) but the `cmd_vel` publisher's, and where that one
/// goes.
pub fn tokens(body: &Ros2Body, zid: &str) -> (Vec<String>, CmdToken) {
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
    // The one publisher: `cmd_vel`.
    let (topic, _) = pubs.into_iter().next().unwrap_or_default();
    let cmd = CmdToken {
        node: node.clone(),
        entity: next,
        topic,
    };
    next += 1;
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
    (v, cmd)
}
