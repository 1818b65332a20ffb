//! `swarm-ros2-bridge`'s flags: the swarm's Zenoh flags, and the ROS side of the plugin's
//! configuration. Here, not in the bridge's crate, so that a recipe can write a bridge's command
//! line (the compose file's `bridge-<id>` services) without building the plugin.

use crate::ZenohArgs;
use clap::{Parser, ValueEnum};
use serde::Serialize;

/// Bridge a robot's ROS 2 topics (DDS) to the swarm's Zenoh network.
#[derive(Parser, Debug, Clone, PartialEq, Serialize)]
#[command(name = "swarm-ros2-bridge", version, about, long_about = None)]
pub struct BridgeArgs {
    /// The ROS namespace the robot's topics get on Zenoh (`cmd_vel` becomes `robot3/cmd_vel`).
    /// Absolute topics (`/clock`) get it too.
    #[arg(long, default_value = "/")]
    pub namespace: String,
    /// The DDS domain (default: $ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    pub domain: Option<u32>,
    /// The robot's ROS 2 distribution: Humble speaks its types without hashes, Jazzy and later with.
    #[arg(long, value_enum, default_value_t = Distro::Jazzy, env = "ROS_DISTRO")]
    pub ros_distro: Distro,
    /// How far DDS discovery reaches (default: $ROS_AUTOMATIC_DISCOVERY_RANGE, else SUBNET).
    #[arg(long, value_enum)]
    pub discovery_range: Option<DiscoveryRange>,
    /// Only bridge topics whose ROS name matches one of these regular expressions (publishers and
    /// subscribers alike; default: all).
    #[arg(long, value_delimiter = ',')]
    pub allow: Vec<String>,
    #[command(flatten)]
    #[serde(flatten)]
    pub zenoh: ZenohArgs,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
pub enum Distro {
    Humble,
    Iron,
    Jazzy,
    Kilted,
    Rolling,
}

impl Distro {
    pub fn as_str(self) -> &'static str {
        match self {
            Distro::Humble => "humble",
            Distro::Iron => "iron",
            Distro::Jazzy => "jazzy",
            Distro::Kilted => "kilted",
            Distro::Rolling => "rolling",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[value(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum DiscoveryRange {
    Off,
    Localhost,
    Subnet,
    SystemDefault,
}

impl BridgeArgs {
    /// The namespace as the plugin wants it (`/robot3`), or why it is not one.
    pub fn ros_namespace(&self) -> anyhow::Result<String> {
        let ns = format!("/{}", self.namespace.trim_matches('/'));
        anyhow::ensure!(
            ns.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/')
                && !ns.contains("//"),
            "--namespace {:?}: a ROS namespace holds only letters, digits, '_' and '/'",
            self.namespace
        );
        Ok(ns)
    }

    /// Who this bridge is in a secure swarm: `bridge-<id>` for namespace `robot<id>` (its
    /// certificate's name, which the router's access control keeps to that namespace's topics).
    pub fn identity(&self) -> anyhow::Result<String> {
        let ns = self.ros_namespace()?;
        let id = ns
            .strip_prefix("/robot")
            .and_then(|n| n.parse::<u32>().ok())
            .filter(|id| ns == format!("/robot{id}"))
            .ok_or_else(|| {
                anyhow::anyhow!(
                    "--namespace {}: with --secure a bridge serves one robot, namespace robot<id> \
                     (its certificate is bridge-<id>: `swarm certs --bridges`)",
                    self.namespace
                )
            })?;
        Ok(format!("bridge-{id}"))
    }

    /// The plugin's settings (`plugins/ros2dds/<key>` = JSON5 value) these flags give.
    pub fn plugin_settings(&self) -> anyhow::Result<Vec<(&'static str, String)>> {
        let mut out = vec![("namespace", format!("{:?}", self.ros_namespace()?))];
        if let Some(d) = self.domain {
            out.push(("domain", d.to_string()));
        }
        if let Some(r) = self.discovery_range {
            let name = r.to_possible_value().expect("no variant is skipped");
            out.push((
                "ros_automatic_discovery_range",
                format!("{:?}", name.get_name()),
            ));
        }
        if !self.allow.is_empty() {
            let list = serde_json::to_string(&self.allow).expect("strings serialise");
            out.push((
                "allow",
                format!("{{publishers: {list}, subscribers: {list}}}"),
            ));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod help_tests {
    /// A recipe's bridge command line parses back to the flags it was written from.
    #[test]
    fn bridge_flags_round_trip() {
        crate::round_trip::check::<super::BridgeArgs>(300, 19).unwrap();
    }

    #[test]
    fn a_secure_bridge_is_its_robots() {
        use clap::Parser;
        let parse = |ns: &str| {
            super::BridgeArgs::try_parse_from([
                "swarm-ros2-bridge",
                "--namespace",
                ns,
                "--connect",
                "tcp/127.0.0.1:7447",
            ])
            .unwrap()
            .identity()
        };
        assert_eq!(parse("robot3").unwrap(), "bridge-3");
        assert_eq!(parse("/robot12/").unwrap(), "bridge-12");
        for bad in ["/", "robot", "robotx", "robot03", "robot3/arm", "fleet"] {
            let e = parse(bad).unwrap_err().to_string();
            assert!(e.contains("robot<id>"), "{bad}: {e}");
        }
    }

    /// `--help` leaves no flag of any subcommand blank.
    #[test]
    fn every_flag_says_what_it_does() {
        use clap::CommandFactory;
        let blank = crate::help_check::undocumented(&super::BridgeArgs::command());
        assert!(blank.is_empty(), "flags without help: {blank:?}");
    }
}
