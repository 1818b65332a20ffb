//! The ROS 2 wire without ROS: what a robot-agent needs to be a ROS 2 node over Zenoh, as
//! rmw_zenoh (Humble, Jazzy, Kilted) or zenoh-bridge-ros2dds expect it. Pure: bytes and strings
//! in, bytes and strings out; the agent's shell does the Zenoh I/O.

pub mod announce;
pub mod attachment;
pub mod cdr;
#[cfg(feature = "cli")]
pub mod cli;
pub mod graph;
pub mod msgs;
pub mod names;

pub use attachment::{Attachment, ATTACHMENT_LEN};
pub use cdr::CdrError;
pub use msgs::Message;
pub use names::{bridge_key, data_key, dds_type_name, qualify, type_hash, Distro, KeyStyle};
