//! rmw_zenoh's graph: liveliness tokens that make a node, its publishers and its subscriptions
//! visible to `ros2 node list` / `ros2 topic list`, as `rmw_zenoh_cpp/src/detail/liveliness_utils.cpp`
//! writes them (Humble, Jazzy and Kilted alike):
//!
//! `@ros2_lv/<domain>/<zid>/<node id>/<entity id>/<NN|MP|MS>/<enclave>/<namespace>/<node>`
//! then, for publishers and subscriptions, `/<topic>/<dds type>/<type hash>/<qos>`, with `/`
//! inside a name written `%`. Ids are one counter per session; a node's id is written twice.

use crate::names::{dds_type_name, type_hash, Distro};

pub const ADMIN_SPACE: &str = "@ros2_lv";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EntityKind {
    Publisher,
    Subscription,
}

impl EntityKind {
    fn code(self) -> &'static str {
        match self {
            EntityKind::Publisher => "MP",
            EntityKind::Subscription => "MS",
        }
    }
}

/// The part of a QoS profile the agent varies; the rest is rmw_zenoh's default (volatile,
/// keep last, infinite deadline, lifespan and lease, automatic liveliness).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    pub best_effort: bool,
    pub depth: u32,
}

impl Qos {
    /// rclcpp's default: reliable, keep last 10.
    pub const DEFAULT: Qos = Qos {
        best_effort: false,
        depth: 10,
    };
    /// rclcpp's sensor-data profile: best effort, keep last 5.
    pub const SENSOR_DATA: Qos = Qos {
        best_effort: true,
        depth: 5,
    };

    /// `<rel>:<dur>:<hist>,<depth>:<deadline>:<lifespan>:<liveliness>`, each field empty where it
    /// is rmw_zenoh's default (reliable, volatile, keep last 42, infinite, automatic).
    pub fn to_key(self) -> String {
        let rel = if self.best_effort { "2" } else { "" };
        let depth = if self.depth == 42 || self.depth == 0 {
            String::new()
        } else {
            self.depth.to_string()
        };
        format!("{rel}::,{depth}:,:,:,,")
    }
}

/// `/` inside a name, written `%` (the root namespace and the default enclave become `%`).
pub fn mangle(name: &str) -> String {
    name.replace('/', "%")
}

/// Who the tokens are about.
#[derive(Debug, Clone)]
pub struct Node {
    pub domain: u32,
    /// The Zenoh session id as Zenoh prints it (`session.zid().to_string()`).
    pub zid: String,
    pub id: u64,
    /// Fully qualified, e.g. `/robot3`.
    pub namespace: String,
    pub name: String,
}

impl Node {
    fn prefix(&self, entity: u64, kind: &str) -> String {
        format!(
            "{ADMIN_SPACE}/{}/{}/{}/{entity}/{kind}/%/{}/{}",
            self.domain,
            self.zid,
            self.id,
            mangle(&self.namespace),
            mangle(&self.name)
        )
    }

    pub fn token(&self) -> String {
        self.prefix(self.id, "NN")
    }

    /// A publisher's or subscription's token on fully qualified `topic`.
    pub fn entity_token(
        &self,
        entity: u64,
        kind: EntityKind,
        topic: &str,
        ros_type: &str,
        distro: Distro,
        qos: Qos,
    ) -> String {
        let hash = type_hash(ros_type, distro).unwrap_or_else(|| "TypeHashNotSupported".into());
        self.entity_token_hashed(entity, kind, topic, ros_type, &hash, qos)
    }

    /// The same with the type hash given (the one a subscriber announced, say).
    pub fn entity_token_hashed(
        &self,
        entity: u64,
        kind: EntityKind,
        topic: &str,
        ros_type: &str,
        hash: &str,
        qos: Qos,
    ) -> String {
        format!(
            "{}/{}/{}/{hash}/{}",
            self.prefix(entity, kind.code()),
            mangle(topic),
            dds_type_name(ros_type),
            qos.to_key()
        )
    }
}

/// An entity's GID, as rmw_zenoh derives it: XXH3-128 of its token, low half first.
pub fn gid(token: &str) -> [u8; 16] {
    xxhash_rust::xxh3::xxh3_128(token.as_bytes()).to_le_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_as_rmw_zenoh_writes_them() {
        let n = Node {
            domain: 0,
            zid: "aac3178e146ba6f1fc6e6a4085e77f21".into(),
            id: 0,
            namespace: "/robot3".into(),
            name: "robot3_agent".into(),
        };
        assert_eq!(
            n.token(),
            "@ros2_lv/0/aac3178e146ba6f1fc6e6a4085e77f21/0/0/NN/%/%robot3/robot3_agent"
        );
        assert_eq!(
            n.entity_token(1, EntityKind::Publisher, "/robot3/cmd_vel", "geometry_msgs/msg/TwistStamped", Distro::Jazzy, Qos::DEFAULT),
            "@ros2_lv/0/aac3178e146ba6f1fc6e6a4085e77f21/0/1/MP/%/%robot3/robot3_agent/%robot3%cmd_vel/geometry_msgs::msg::dds_::TwistStamped_/RIHS01_5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64/::,10:,:,:,,"
        );
        assert_eq!(
            n.entity_token(2, EntityKind::Subscription, "/robot3/scan", "sensor_msgs/msg/LaserScan", Distro::Humble, Qos::SENSOR_DATA),
            "@ros2_lv/0/aac3178e146ba6f1fc6e6a4085e77f21/0/2/MS/%/%robot3/robot3_agent/%robot3%scan/sensor_msgs::msg::dds_::LaserScan_/TypeHashNotSupported/2::,5:,:,:,,"
        );
        let root = Node {
            namespace: "/".into(),
            ..n
        };
        assert!(root.token().ends_with("/NN/%/%/robot3_agent"));
    }

    #[test]
    fn gids_are_xxh3_of_the_token() {
        // XXH3-128 from the reference implementation (Python's xxhash, xxh3_128_intdigest).
        for (input, want) in [
            ("a", 0xa96faf705af16834e6c632b61e964e1fu128),
            (
                "@ros2_lv/0/aac3178e146ba6f1fc6e6a4085e77f21/0/0/NN/%/%robot3/robot3_agent",
                0x3de95c7f59cf986d5bd609bfe8ca94ca,
            ),
        ] {
            assert_eq!(u128::from_le_bytes(gid(input)), want, "{input}");
        }
    }
}
