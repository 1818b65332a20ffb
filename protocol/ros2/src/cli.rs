//! The ROS 2 flags the agent and the world share: which graph, which distribution, which layout.

use crate::names::{Distro, KeyStyle};
use clap::{Args, ValueEnum};
use serde::Serialize;

/// What an agent drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
pub enum BodyKind {
    /// The swarm's own keys (`swarm/<run>/robot/<id>/{sensors,camera,cmd}`): the world-service.
    Native,
    /// A ROS 2 robot over Zenoh (rmw_zenoh or zenoh-bridge-ros2dds).
    Ros2,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
pub enum DistroArg {
    Humble,
    Jazzy,
    Kilted,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
pub enum KeysArg {
    /// rmw_zenoh's keys, attachments and liveliness tokens (`RMW_IMPLEMENTATION=rmw_zenoh_cpp`).
    Rmw,
    /// zenoh-bridge-ros2dds's plain keys (`[namespace/]topic`, no attachment).
    Bridge,
}

#[derive(Debug, Clone, PartialEq, Args, Serialize)]
pub struct GraphArgs {
    /// The ROS_DOMAIN_ID of the robots' graph.
    #[arg(long = "ros-domain", default_value_t = 0)]
    pub domain: u32,
    /// The robots' ROS 2 distribution: type hashes, and Twist (humble) or TwistStamped cmd_vel.
    /// Default: jazzy, with cmd_vel in whichever of the two the robot's subscriber announces;
    /// given, an agent whose robot subscribes the other type stops with an error naming both.
    #[arg(long = "ros-distro", value_enum)]
    pub distro: Option<DistroArg>,
    /// How ROS 2 meets Zenoh on the robots.
    #[arg(long = "ros-keys", value_enum, default_value = "rmw")]
    pub keys: KeysArg,
}

impl GraphArgs {
    /// The distribution: as given, else Jazzy.
    pub fn distro(&self) -> Distro {
        self.distro_given().unwrap_or(Distro::Jazzy)
    }
    /// The distribution if `--ros-distro` was given.
    pub fn distro_given(&self) -> Option<Distro> {
        self.distro.map(|d| match d {
            DistroArg::Humble => Distro::Humble,
            DistroArg::Jazzy => Distro::Jazzy,
            DistroArg::Kilted => Distro::Kilted,
        })
    }
    pub fn key_style(&self) -> KeyStyle {
        match self.keys {
            KeysArg::Rmw => KeyStyle::Rmw,
            KeysArg::Bridge => KeyStyle::Bridge,
        }
    }
}

impl Default for GraphArgs {
    fn default() -> Self {
        GraphArgs {
            domain: 0,
            distro: None,
            keys: KeysArg::Rmw,
        }
    }
}
