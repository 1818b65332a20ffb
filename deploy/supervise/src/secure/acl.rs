//! The router's access control for a secure swarm, default deny, generated from the run's roles.
//! Subjects are certificate common names (mutual TLS), so a robot is who its certificate says:
//!
//! | role | may put | may subscribe to | queries |
//! |---|---|---|---|
//! | `robot-<id>` | its own `robot/<id>/{cmd,pose,belief}`, gossip cells | its own `robot/<id>/{sensors,camera}`, gossip, `clock` | asks `face/identify` |
//! | `world` | `robot/*/{sensors,camera}`, `clock`, `truth/**` | `robot/*/cmd`, `control` | |
//! | `face` | | | answers `face/identify` |
//! | `observer` | `control` | everything | asks `face/identify` |
//! | `bridge-<id>` (`swarm certs --bridges`) | its robot's ROS topics, bridge layout (`robot<id>/**`) | the same | |
//! | `router` (another host's) | relays everything; its own access control checks its processes | | |
//!
//! A robot on ROS 2 (`--body ros2`, namespace `robot<id>`) also speaks its own ROS topics, in
//! both key layouts (zenoh-bridge-ros2dds `robot3/scan`, rmw_zenoh `<domain>/robot3/scan/<type>/
//! <hash>`): it may put `cmd_vel`, subscribe to the rest of its own namespace and `/clock`,
//! declare liveliness tokens of its own namespace, and watch the tokens of its own `cmd_vel`'s
//! subscribers. The world, posing as the fleet, may put every robot's sensor topics and `/clock`,
//! subscribe to every `cmd_vel`, and declare any ROS token. The ROS keys are outside `swarm/`,
//! so a robot of another namespace is refused exactly as for the swarm's keys.
//!
//! Each rule is stated for both directions at the router: what a role may send in (`ingress`)
//! and what the router may hand it (`egress`), including the declarations Zenoh exchanges to
//! route those messages. Keys are under `swarm/*/`, whatever the run's name.

use serde_json::{json, Value};

const ALL: &str = "swarm/*";

fn keys(suffixes: &[&str]) -> Vec<String> {
    suffixes.iter().map(|s| format!("{ALL}/{s}")).collect()
}

/// One rule: `messages` on `key_exprs` in direction `flow`.
fn rule(id: &str, flow: &str, messages: &[&str], key_exprs: Vec<String>) -> Value {
    json!({
        "id": id,
        "messages": messages,
        "flows": [flow],
        "permission": "allow",
        "key_exprs": key_exprs,
    })
}

/// The rules of one role: what it writes and reads, as the router sees both.
fn role_rules(
    role: &str,
    writes: Vec<String>,
    reads: Vec<String>,
    asks: Vec<String>,
    answers: Vec<String>,
) -> Vec<Value> {
    let mut v = Vec::new();
    if !writes.is_empty() {
        v.push(rule(
            &format!("{role}-writes"),
            "ingress",
            &["put", "delete"],
            writes.clone(),
        ));
        v.push(rule(
            &format!("{role}-writes-route"),
            "egress",
            &["declare_subscriber"],
            writes,
        ));
    }
    if !reads.is_empty() {
        v.push(rule(
            &format!("{role}-reads"),
            "ingress",
            &["declare_subscriber"],
            reads.clone(),
        ));
        v.push(rule(
            &format!("{role}-reads-data"),
            "egress",
            &["put", "delete"],
            reads,
        ));
    }
    if !asks.is_empty() {
        v.push(rule(
            &format!("{role}-asks"),
            "ingress",
            &["query"],
            asks.clone(),
        ));
        v.push(rule(
            &format!("{role}-asks-route"),
            "egress",
            &["declare_queryable", "reply"],
            asks,
        ));
    }
    if !answers.is_empty() {
        v.push(rule(
            &format!("{role}-answers"),
            "ingress",
            &["declare_queryable", "reply"],
            answers.clone(),
        ));
        v.push(rule(
            &format!("{role}-answers-queries"),
            "egress",
            &["query"],
            answers,
        ));
    }
    v
}

/// The liveliness rules of one role: the tokens it `declares`, and the ones it `watches`
/// (subscribes to or queries), with the router's side of each.
fn liveliness_rules(role: &str, declares: Vec<String>, watches: Vec<String>) -> Vec<Value> {
    let mut v = Vec::new();
    if !declares.is_empty() {
        v.push(rule(
            &format!("{role}-declares"),
            "ingress",
            &["liveliness_token"],
            declares.clone(),
        ));
        v.push(rule(
            &format!("{role}-declares-interest"),
            "egress",
            &["declare_liveliness_subscriber", "liveliness_query"],
            declares,
        ));
    }
    if !watches.is_empty() {
        v.push(rule(
            &format!("{role}-watches"),
            "ingress",
            &["declare_liveliness_subscriber", "liveliness_query"],
            watches.clone(),
        ));
        v.push(rule(
            &format!("{role}-watches-tokens"),
            "egress",
            &["liveliness_token", "reply"],
            watches,
        ));
    }
    v
}

/// The sensor topics a ROS 2 robot publishes, by type: rmw_zenoh keys are matched by their type
/// chunk (`sensor_msgs::msg::dds_::LaserScan_`), so no pattern can reach a swarm key whatever
/// the run's name.
const ROS2_SENSOR_TYPES: [&str; 5] = [
    "sensor_msgs/msg/LaserScan",
    "nav_msgs/msg/Odometry",
    "sensor_msgs/msg/Imu",
    "sensor_msgs/msg/CompressedImage",
    "geometry_msgs/msg/PoseWithCovarianceStamped",
];
const ROS2_CMD_TYPES: [&str; 2] = ["geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped"];

/// rmw_zenoh's data keys of `types` on any topic under namespace pattern `ns`, any domain and
/// hash: `*/<ns>/**/<dds type>/*`.
fn rmw_keys(ns: &str, types: &[&str]) -> Vec<String> {
    types
        .iter()
        .map(|t| format!("*/{ns}/**/{}/*", swarm_ros2::names::dds_type_name(t)))
        .collect()
}

/// `/clock` in both layouts: the bridge's `<ns>/clock`, rmw_zenoh's `<domain>/clock/<type>/<hash>`.
fn clock_keys(ns: &str) -> Vec<String> {
    vec![
        format!("{ns}/clock"),
        format!(
            "*/clock/{}/*",
            swarm_ros2::names::dds_type_name("rosgraph_msgs/msg/Clock")
        ),
    ]
}

/// The ROS 2 keys of robot `id` on its namespace `robot<id>` (see the module's table).
fn ros2_robot_rules(name: &str, id: usize) -> Vec<Value> {
    let ns = format!("robot{id}");
    let mut writes = vec![format!("{ns}/cmd_vel")];
    writes.extend(rmw_keys(&ns, &ROS2_CMD_TYPES));
    // Its own namespace (the bridge's keys start with it, never with `swarm`), its sensors in
    // rmw_zenoh's layout, and the clock.
    let mut reads = vec![format!("{ns}/**")];
    reads.extend(rmw_keys(&ns, &ROS2_SENSOR_TYPES));
    reads.extend(clock_keys(&ns));
    let mut v = role_rules(&format!("{name}-ros2"), writes, reads, vec![], vec![]);
    v.extend(liveliness_rules(
        &format!("{name}-ros2"),
        // rmw_zenoh's node and entity tokens: `@ros2_lv/<domain>/<zid>/<nid>/<eid>/<kind>/
        // <enclave>/<namespace>/...`, the namespace mangled to `%robot3`.
        vec![format!("@ros2_lv/*/*/*/*/*/*/%{ns}/**")],
        vec![
            format!("@ros2_lv/*/*/*/*/MS/*/*/*/%{ns}%cmd_vel/**"),
            format!("@/*/@ros2_lv/MS/{ns}§cmd_vel/**"),
        ],
    ));
    v
}

/// The keys of robot `id`'s `swarm-ros2-bridge` (`bridge-<id>`, namespace `robot<id>`): it
/// stands for the robot's own ROS 2 stack, so it may put and subscribe to anything in that
/// namespace (the bridge layout's keys only, never rmw_zenoh's or the swarm's) and declare and
/// watch the route tokens of that namespace's topics (`@/<zid>/@ros2_lv/<kind>/robot3§scan/..`).
fn ros2_bridge_rules(name: &str, id: usize) -> Vec<Value> {
    let ns = format!("robot{id}");
    let own = vec![format!("{ns}/**")];
    let mut v = role_rules(name, own.clone(), own, vec![], vec![]);
    let routes = vec![format!("@/*/@ros2_lv/*/{ns}§$*/**")];
    v.extend(liveliness_rules(name, routes.clone(), routes));
    v
}

/// The world's ROS 2 keys when it poses as the fleet: every robot's (`robot$*`) sensors and the
/// clock out, every `cmd_vel` in, any ROS token.
fn ros2_world_rules() -> Vec<Value> {
    let fleet = "robot$*";
    let mut writes: Vec<String> = ["scan", "odom", "imu", "camera/**", "clock"]
        .iter()
        .map(|t| format!("{fleet}/{t}"))
        .collect();
    writes.extend(rmw_keys(fleet, &ROS2_SENSOR_TYPES));
    writes.extend(clock_keys(fleet));
    let mut reads = vec![format!("{fleet}/cmd_vel")];
    reads.extend(rmw_keys(fleet, &ROS2_CMD_TYPES));
    let mut v = role_rules("world-ros2", writes, reads, vec![], vec![]);
    v.extend(liveliness_rules(
        "world-ros2",
        vec!["@ros2_lv/**".into(), "@/*/@ros2_lv/**".into()],
        vec![],
    ));
    v
}

/// The `access_control` section of the router's Zenoh configuration for robots `0..robots`; the
/// `revoked` identities get no rule (default deny: nothing they send or ask for passes).
pub fn router_access_control(robots: usize, revoked: &[String]) -> Value {
    let mut rules = Vec::new();
    let mut subjects = Vec::new();
    let mut policies = Vec::new();
    let mut role = |name: &str, rs: Vec<Value>| {
        if revoked.iter().any(|r| r == name) {
            return;
        }
        let ids: Vec<Value> = rs.iter().map(|r| r["id"].clone()).collect();
        rules.extend(rs);
        subjects.push(json!({ "id": name, "cert_common_names": [name] }));
        policies.push(json!({ "rules": ids, "subjects": [name] }));
    };
    for id in 0..robots {
        let name = format!("robot-{id}");
        let own = |what: &str| format!("{ALL}/robot/{id}/{what}");
        role(
            &name,
            role_rules(
                &name,
                vec![
                    own("cmd"),
                    own("pose"),
                    own("belief"),
                    format!("{ALL}/gossip/**"),
                ],
                vec![
                    own("sensors"),
                    own("camera"),
                    format!("{ALL}/gossip/**"),
                    format!("{ALL}/clock"),
                ],
                keys(&["face/identify"]),
                vec![],
            )
            .into_iter()
            .chain(ros2_robot_rules(&name, id))
            .collect(),
        );
        let bridge = format!("bridge-{id}");
        role(&bridge, ros2_bridge_rules(&bridge, id));
    }
    role(
        "world",
        role_rules(
            "world",
            keys(&["robot/*/sensors", "robot/*/camera", "clock", "truth/**"]),
            keys(&["robot/*/cmd", "control"]),
            vec![],
            vec![],
        )
        .into_iter()
        .chain(ros2_world_rules())
        .collect(),
    );
    role(
        "face",
        role_rules("face", vec![], vec![], vec![], keys(&["face/identify"])),
    );
    role(
        "observer",
        role_rules(
            "observer",
            keys(&["control"]),
            keys(&["**"]),
            keys(&["face/identify"]),
            vec![],
        ),
    );
    // Other hosts' routers relay for their own processes, which their own access control checks.
    role(
        "router",
        ["ingress", "egress"]
            .iter()
            .map(|flow| {
                rule(
                    &format!("router-relays-{flow}"),
                    flow,
                    &[
                        "put",
                        "delete",
                        "declare_subscriber",
                        "query",
                        "reply",
                        "declare_queryable",
                        "liveliness_token",
                        "liveliness_query",
                        "declare_liveliness_subscriber",
                    ],
                    keys(&["**"]),
                )
            })
            .collect(),
    );
    json!({
        "enabled": true,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_robot_may_write_only_its_own_keys() {
        let acl = router_access_control(4, &["robot-2".into()]);
        let rules = acl["rules"].as_array().unwrap();
        let writes = rules.iter().find(|r| r["id"] == "robot-3-writes").unwrap();
        let keys: Vec<&str> = writes["key_exprs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|k| k.as_str().unwrap())
            .collect();
        assert!(keys.contains(&"swarm/*/robot/3/cmd"));
        assert!(!keys.iter().any(|k| k.contains("robot/1/")));
        assert!(!keys.iter().any(|k| k.contains("control")));
        assert_eq!(acl["default_permission"], "deny");
        // A revoked identity has no rule at all.
        assert!(!rules
            .iter()
            .any(|r| r["id"].as_str().unwrap().starts_with("robot-2-")));
        assert!(!acl["subjects"].to_string().contains("robot-2"));
        // Every policy names rules and subjects that exist.
        let ids: Vec<&Value> = rules.iter().map(|r| &r["id"]).collect();
        for p in acl["policies"].as_array().unwrap() {
            for r in p["rules"].as_array().unwrap() {
                assert!(ids.contains(&r), "{r}");
            }
        }
    }

    /// A bridge speaks for its own robot's namespace only, never a swarm key or rmw_zenoh's.
    #[test]
    fn a_bridge_speaks_only_for_its_own_robot() {
        let acl = router_access_control(4, &[]);
        let rules = acl["rules"].as_array().unwrap();
        let ke = |k: &str| zenoh::key_expr::KeyExpr::try_from(k.to_string()).unwrap();
        let bridge3: Vec<_> = rules
            .iter()
            .filter(|r| r["id"].as_str().unwrap().starts_with("bridge-3-"))
            .flat_map(|r| r["key_exprs"].as_array().unwrap().clone())
            .map(|k| ke(k.as_str().unwrap()))
            .collect();
        assert!(!bridge3.is_empty());
        let reaches = |key: &str| bridge3.iter().any(|k| k.intersects(&ke(key)));
        for yes in [
            "robot3/scan",
            "robot3/cmd_vel",
            "robot3/camera/image_raw/compressed",
            "@/9f1c/@ros2_lv/MS/robot3§cmd_vel/geometry_msgs§msg§Twist/q",
        ] {
            assert!(reaches(yes), "{yes}");
        }
        for no in [
            "robot30/scan",
            "robot2/cmd_vel",
            "swarm/robot3/robot/3/cmd",
            "0/robot3/cmd_vel/geometry_msgs::msg::dds_::Twist_/h",
            "@/9f1c/@ros2_lv/MS/robot30§cmd_vel/t/q",
            "@ros2_lv/0/a/b/c/MS/%/%robot3/n/%robot3%cmd_vel/t/h/q",
        ] {
            assert!(!reaches(no), "{no}");
        }
        assert!(acl["subjects"].to_string().contains("\"bridge-3\""));
    }

    #[test]
    fn a_ros2_robot_speaks_only_in_its_own_namespace() {
        let acl = router_access_control(4, &[]);
        let rules = acl["rules"].as_array().unwrap();
        let keys = |id: &str| -> Vec<String> {
            rules
                .iter()
                .find(|r| r["id"] == id)
                .unwrap_or_else(|| panic!("no rule {id}"))["key_exprs"]
                .as_array()
                .unwrap()
                .iter()
                .map(|k| k.as_str().unwrap().to_string())
                .collect()
        };
        let writes = keys("robot-3-ros2-writes");
        assert_eq!(
            writes,
            [
                "robot3/cmd_vel",
                "*/robot3/**/geometry_msgs::msg::dds_::Twist_/*",
                "*/robot3/**/geometry_msgs::msg::dds_::TwistStamped_/*"
            ]
        );
        assert!(keys("robot-3-ros2-reads")
            .iter()
            .all(|k| k.contains("robot3") || k.contains("Clock_")));
        // Whatever the run is called, no ROS pattern of a robot reaches a swarm key.
        for run in ["robot3", "clock", "camera"] {
            for key in [
                "truth/people",
                "robot/1/camera",
                "control",
                "robot/3/sensors",
            ] {
                let swarm_key = format!("swarm/{run}/{key}");
                let ke = zenoh::key_expr::KeyExpr::try_from(swarm_key.as_str()).unwrap();
                for r in rules
                    .iter()
                    .filter(|r| r["id"].as_str().unwrap().contains("-ros2-"))
                {
                    for k in r["key_exprs"].as_array().unwrap() {
                        let k = zenoh::key_expr::KeyExpr::try_from(k.as_str().unwrap()).unwrap();
                        assert!(!k.intersects(&ke), "{} reaches {swarm_key}", r["id"]);
                    }
                }
            }
        }
        assert_eq!(
            keys("robot-3-ros2-declares"),
            ["@ros2_lv/*/*/*/*/*/*/%robot3/**"]
        );
        assert!(keys("robot-3-ros2-watches")
            .iter()
            .all(|k| k.contains("robot3")));
        // Every key expression is one zenoh accepts.
        for r in rules {
            for k in r["key_exprs"].as_array().unwrap() {
                let k = k.as_str().unwrap();
                assert!(zenoh::key_expr::KeyExpr::try_from(k).is_ok(), "{k}");
            }
        }
    }
}
