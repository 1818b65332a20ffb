//! The router's access control for a secure swarm, default deny, generated from the run's roles.
//! Subjects are certificate common names (mutual TLS), so a robot is who its certificate says:
//!
//! | role | may put | may subscribe to | queries |
//! |---|---|---|---|
//! | `robot-<id>` | its own `robot/<id>/{cmd,pose,belief}`, gossip cells | its own `robot/<id>/{sensors,camera}`, gossip, `clock` | asks `face/identify` |
//! | `world` | `robot/*/{sensors,camera}`, `clock`, `truth/**` | `robot/*/cmd`, `control` | |
//! | `face` | | | answers `face/identify` |
//! | `observer` | `control` | everything | asks `face/identify` |
//! | `router` (another host's) | relays everything; its own access control checks its processes | | |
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
            ),
        );
    }
    role(
        "world",
        role_rules(
            "world",
            keys(&["robot/*/sensors", "robot/*/camera", "clock", "truth/**"]),
            keys(&["robot/*/cmd", "control"]),
            vec![],
            vec![],
        ),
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
}
