//! Which message type the robot's `cmd_vel` subscriber takes, as the ROS side announces it
//! (rmw_zenoh's subscription tokens, or the bridge's route tokens: `swarm_ros2::announce`).
//! A Humble robot takes `Twist`, Jazzy's TurtleBot `TwistStamped`; bytes of the other type are
//! dropped by DDS without a word, so the agent adopts the announced type, or, when
//! `--ros-distro` fixed the other one, stops with an error naming both.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use swarm_ros2::msgs::{self, Message};
use swarm_ros2::{announce, Distro};
use tokio::sync::watch;
use zenoh::sample::SampleKind;
use zenoh::Session;

/// How the agent sends `cmd_vel` now.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Choice {
    /// No subscriber has announced itself: send the distribution's type, and count the command
    /// as unannounced, not sent.
    Unannounced { stamped: bool },
    /// Send this type (`TwistStamped` if `stamped`); `hash` is the type hash an rmw_zenoh
    /// subscriber announced (its data key carries it).
    Announced { stamped: bool, hash: Option<String> },
}

impl Choice {
    pub fn stamped(&self) -> bool {
        match self {
            Choice::Unannounced { stamped } | Choice::Announced { stamped, .. } => *stamped,
        }
    }
}

/// One announced subscriber: its ROS type and (rmw_zenoh) type hash.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Announced {
    pub ros_type: String,
    pub hash: Option<String>,
}

/// What to send, given the subscribers announced so far and the `--ros-distro` given (if any).
/// An error says why no command can be taken.
pub fn decide(announced: &[Announced], given: Option<Distro>) -> Result<Choice, String> {
    let default_stamped = given.unwrap_or(Distro::Jazzy).stamped_cmd_vel();
    let type_of = |stamped: bool| {
        if stamped {
            msgs::TwistStamped::TYPE
        } else {
            msgs::Twist::TYPE
        }
    };
    let Some(first) = announced.first() else {
        return Ok(Choice::Unannounced {
            stamped: default_stamped,
        });
    };
    // Several subscribers (a second node on the same topic): prefer the type we would send.
    let pick = announced
        .iter()
        .find(|a| a.ros_type == type_of(default_stamped))
        .unwrap_or(first);
    let stamped = match pick.ros_type.as_str() {
        t if t == msgs::TwistStamped::TYPE => true,
        t if t == msgs::Twist::TYPE => false,
        other => {
            return Err(format!(
                "the robot's cmd_vel subscriber takes {other}: the agent sends {} or {}",
                msgs::Twist::TYPE,
                msgs::TwistStamped::TYPE
            ))
        }
    };
    if let Some(d) = given.filter(|d| d.stamped_cmd_vel() != stamped) {
        return Err(format!(
            "--ros-distro {} sends cmd_vel as {}, but the robot's subscriber takes {}: pass the \
             robot's distribution, or leave --ros-distro out to adopt its type",
            d.as_str(),
            type_of(d.stamped_cmd_vel()),
            pick.ros_type
        ));
    }
    Ok(Choice::Announced {
        stamped,
        hash: pick.hash.clone(),
    })
}

/// The announced subscribers of one `cmd_vel`, kept current by a liveliness subscriber.
pub struct Watch {
    pub choice: Arc<Mutex<Choice>>,
    /// Set, once, to why no command can be taken; the agent stops on it.
    pub fatal: watch::Receiver<Option<String>>,
    _subscriber: zenoh::pubsub::Subscriber<()>,
}

impl Watch {
    /// Watch the tokens matching `pattern` (`announce::bridge_subscribers` or
    /// `announce::rmw_subscribers`), past ones included.
    pub async fn start(
        session: &Session,
        pattern: String,
        given: Option<Distro>,
    ) -> anyhow::Result<Watch> {
        let choice = Arc::new(Mutex::new(decide(&[], given).expect("none announced")));
        let (fatal_tx, fatal) = watch::channel(None);
        let seen: Mutex<HashMap<String, Announced>> = Mutex::default();
        let c = choice.clone();
        let subscriber = session
            .liveliness()
            .declare_subscriber(pattern.clone())
            .history(true)
            .callback(move |sample| {
                let token = sample.key_expr().as_str().to_string();
                let mut seen = seen.lock().expect("seen");
                match sample.kind() {
                    SampleKind::Put => {
                        let Some(ros_type) = announce::subscribed_type(&token) else {
                            return;
                        };
                        let hash = announce::subscribed_hash(&token);
                        tracing::info!(%token, %ros_type, "cmd_vel subscriber announced");
                        seen.insert(token, Announced { ros_type, hash });
                    }
                    SampleKind::Delete => {
                        seen.remove(&token);
                    }
                }
                let mut all: Vec<Announced> = seen.values().cloned().collect();
                all.sort_by(|a, b| a.ros_type.cmp(&b.ros_type));
                match decide(&all, given) {
                    Ok(now) => *c.lock().expect("choice") = now,
                    Err(why) => {
                        fatal_tx.send_if_modified(|f| {
                            let first = f.is_none();
                            f.get_or_insert(why);
                            first
                        });
                    }
                }
            })
            .await
            .map_err(|e| anyhow::anyhow!("watching {pattern}: {e}"))?;
        Ok(Watch {
            choice,
            fatal,
            _subscriber: subscriber,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn a(t: &str) -> Announced {
        Announced {
            ros_type: t.into(),
            hash: None,
        }
    }

    #[test]
    fn adopts_the_announced_type_unless_the_distribution_was_given() {
        let twist = a(msgs::Twist::TYPE);
        let stamped = a(msgs::TwistStamped::TYPE);
        assert_eq!(decide(&[], None), Ok(Choice::Unannounced { stamped: true }));
        assert_eq!(
            decide(&[], Some(Distro::Humble)),
            Ok(Choice::Unannounced { stamped: false })
        );
        assert!(!decide(std::slice::from_ref(&twist), None)
            .unwrap()
            .stamped());
        assert!(decide(std::slice::from_ref(&stamped), Some(Distro::Kilted))
            .unwrap()
            .stamped());
        let e = decide(std::slice::from_ref(&twist), Some(Distro::Jazzy)).unwrap_err();
        assert!(
            e.contains("sends cmd_vel as geometry_msgs/msg/TwistStamped")
                && e.contains("takes geometry_msgs/msg/Twist:"),
            "{e}"
        );
        assert!(decide(std::slice::from_ref(&stamped), Some(Distro::Humble)).is_err());
        // Two subscribers: the one of the type we would send.
        assert!(decide(&[twist.clone(), stamped.clone()], None)
            .unwrap()
            .stamped());
        assert!(!decide(&[twist, stamped], Some(Distro::Humble))
            .unwrap()
            .stamped());
        assert!(decide(&[a("std_msgs/msg/String")], None).is_err());
    }
}
