//! The Zenoh side of `swarm-ros2`, shared by the agent's ROS 2 body and the world's fleet:
//! publishing as rmw_zenoh does (each sample numbered, with the 33-byte attachment its
//! subscribers require) and declaring the graph's liveliness tokens.

use swarm_ros2::Attachment;
use zenoh::Session;

/// Nanoseconds since the epoch (the attachment's source timestamp).
pub fn system_time_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

/// One ROS 2 publisher: its data key, and (rmw_zenoh) its sequence and GID.
#[derive(Debug)]
pub struct RosPublisher {
    pub key: String,
    sequence: i64,
    gid: [u8; 16],
    /// rmw_zenoh's attachment on every sample (zenoh-bridge-ros2dds sends none).
    attach: bool,
    pub bytes_sent: u64,
}

impl RosPublisher {
    pub fn new(key: String, gid: [u8; 16], attach: bool) -> RosPublisher {
        RosPublisher {
            key,
            sequence: 0,
            gid,
            attach,
            bytes_sent: 0,
        }
    }

    /// Publish one CDR payload (sequence numbers from 1, one per sample).
    pub async fn put(&mut self, session: &Session, payload: Vec<u8>) -> anyhow::Result<()> {
        self.sequence += 1;
        self.bytes_sent += payload.len() as u64;
        let put = session.put(&self.key, payload);
        let put = if self.attach {
            let a = Attachment {
                sequence: self.sequence,
                timestamp_ns: system_time_ns(),
                gid: self.gid,
            };
            put.attachment(a.to_bytes().to_vec())
        } else {
            put
        };
        put.await
            .map_err(|e| anyhow::anyhow!("put {}: {e}", self.key))
    }
}

/// Declare `tokens`; they last as long as the returned handles.
pub async fn declare_tokens(
    session: &Session,
    tokens: &[String],
) -> anyhow::Result<Vec<zenoh::liveliness::LivelinessToken>> {
    let mut held = Vec::new();
    for t in tokens {
        held.push(
            session
                .liveliness()
                .declare_token(t)
                .await
                .map_err(|e| anyhow::anyhow!("declaring the ROS graph token {t}: {e}"))?,
        );
    }
    Ok(held)
}
