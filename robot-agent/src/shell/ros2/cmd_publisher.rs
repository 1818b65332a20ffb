//! `cmd_vel` out: the brain's commands as Twist or TwistStamped, on the key (and, with rmw_zenoh,
//! under the graph token) of the type the robot's subscriber takes.

use super::{cmd_type, graph, Counters};
use protocol::Command;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use swarm_ros2::msgs::{self, Message};
use swarm_ros2::names::type_hash;
use swarm_ros2::{dds_type_name, Distro, KeyStyle};
use swarm_zenoh::ros2::RosPublisher;
use zenoh::Session;

/// Where `cmd_vel` goes, for either type.
pub(super) struct CmdLayout {
    pub(super) style: KeyStyle,
    pub(super) domain: u32,
    pub(super) distro: Distro,
    /// Fully qualified.
    pub(super) topic: String,
    /// The bridge's key (the same for both types).
    pub(super) key: String,
    pub(super) gid: [u8; 16],
    /// rmw_zenoh: the publisher's token, which names the type sent (and gives the GID).
    pub(super) token: Option<graph::CmdToken>,
}

impl CmdLayout {
    /// The ROS type `choice` sends, and its type hash for keys and tokens.
    fn typed(&self, choice: &cmd_type::Choice) -> (&'static str, String) {
        let ros_type = if choice.stamped() {
            msgs::TwistStamped::TYPE
        } else {
            msgs::Twist::TYPE
        };
        let hash = match choice {
            cmd_type::Choice::Announced {
                hash: Some(hash), ..
            } => hash.clone(),
            _ => type_hash(ros_type, self.distro).unwrap_or_else(|| "TypeHashNotSupported".into()),
        };
        (ros_type, hash)
    }

    /// rmw_zenoh's key names the type and its hash (the announced one if a subscriber gave it).
    pub(super) fn publisher(&self, choice: &cmd_type::Choice) -> RosPublisher {
        let (ros_type, hash) = self.typed(choice);
        let key = match self.style {
            KeyStyle::Bridge => self.key.clone(),
            KeyStyle::Rmw => format!(
                "{}/{}/{}/{hash}",
                self.domain,
                self.topic.trim_start_matches('/'),
                dds_type_name(ros_type)
            ),
        };
        RosPublisher::new(key, self.gid, self.style == KeyStyle::Rmw)
    }
}

/// Turns the brain's commands into `cmd_vel` samples, of the type the robot's subscriber takes.
pub struct CmdPublisher {
    pub(super) publisher: RosPublisher,
    /// What `publisher` sends.
    pub(super) sending: cmd_type::Choice,
    /// rmw_zenoh: the publisher's token in the graph, and the choice it names.
    pub(super) announced: Option<(cmd_type::Choice, zenoh::liveliness::LivelinessToken)>,
    /// What the subscribers announced last.
    pub(super) choice: Arc<Mutex<cmd_type::Choice>>,
    pub(super) layout: CmdLayout,
    pub(super) frame: String,
    pub(super) counters: Arc<Counters>,
}

impl CmdPublisher {
    /// With rmw_zenoh's keys, (re)declare the publisher's token for the type now sent, so the
    /// graph (`ros2 topic info`) shows what goes out; its GID follows the token, as rmw_zenoh's.
    async fn announce(&mut self, session: &Session) -> anyhow::Result<()> {
        let Some(place) = &self.layout.token else {
            return Ok(());
        };
        if self
            .announced
            .as_ref()
            .is_some_and(|(named, _)| *named == self.sending)
        {
            return Ok(());
        }
        let (ros_type, hash) = self.layout.typed(&self.sending);
        let token = place.token(ros_type, &hash);
        // The old token goes first: one publisher, one token.
        if let Some((_, old)) = self.announced.take() {
            let _ = old.undeclare().await;
        }
        let held = session
            .liveliness()
            .declare_token(&token)
            .await
            .map_err(|e| anyhow::anyhow!("declaring the ROS graph token {token}: {e}"))?;
        self.layout.gid = swarm_ros2::graph::gid(&token);
        self.publisher = self.layout.publisher(&self.sending);
        self.announced = Some((self.sending.clone(), held));
        Ok(())
    }

    pub async fn publish(&mut self, session: &Session, c: &Command) -> anyhow::Result<()> {
        let now = self.choice.lock().expect("choice").clone();
        if now != self.sending {
            self.publisher = self.layout.publisher(&now);
            tracing::info!(key = %self.publisher.key, choice = ?now, "cmd_vel follows its subscriber");
            self.sending = now;
        }
        self.announce(session).await?;
        let twist = msgs::Twist {
            linear: msgs::Vector3 {
                x: c.velocity.linear,
                ..Default::default()
            },
            angular: msgs::Vector3 {
                z: c.velocity.angular,
                ..Default::default()
            },
        };
        let payload = if self.sending.stamped() {
            msgs::TwistStamped {
                header: msgs::Header {
                    stamp: msgs::Time::from_nanos(c.at.0 as i64 * 1_000_000),
                    frame_id: self.frame.clone(),
                },
                twist,
            }
            .to_cdr()
        } else {
            twist.to_cdr()
        };
        let counter = match self.sending {
            cmd_type::Choice::Announced { .. } => &self.counters.commands,
            cmd_type::Choice::Unannounced { .. } => &self.counters.unannounced,
        };
        counter.fetch_add(1, Ordering::Relaxed);
        self.counters
            .bytes_out
            .fetch_add(payload.len() as u64, Ordering::Relaxed);
        self.publisher.put(session, payload).await
    }
}
