//! Gossip coming in: the 3x3 cell subscriptions around the robot, delivering into the brain's
//! inbox within its byte budget.

use protocol::{Cell, Gossip, KeySpace, PersonId, RobotId};
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use swarm_zenoh::{subscribe, InputStats};
use tokio::sync::mpsc;
use zenoh::pubsub::Subscriber;
use zenoh::Session;

/// The inbox is bounded in bytes too: a gossip message holds at most the table's cap of records,
/// so the count alone would allow tens of megabytes of names.
const INBOX_BYTES: usize = 4 << 20;

pub(crate) enum Inbound {
    /// With when it arrived, to measure how long merges wait under load.
    Gossip(Gossip, std::time::Instant),
    Identified {
        frame_id: u64,
        people: Vec<PersonId>,
    },
}

/// Where a gossip subscription delivers: the brain's inbox, counting what is refused or shed.
#[derive(Clone)]
pub(super) struct GossipSink {
    pub me: RobotId,
    pub input: Arc<InputStats>,
    pub inbox: mpsc::Sender<Inbound>,
    pub shed: Arc<AtomicU64>,
    /// Bytes of gossip waiting in the inbox (see [`INBOX_BYTES`]).
    pub queued_bytes: Arc<AtomicUsize>,
}

/// What a gossip message weighs in the inbox: its records, names included.
pub(super) fn gossip_bytes(g: &Gossip) -> usize {
    64 + g
        .records
        .iter()
        .map(|r| std::mem::size_of::<protocol::Record>() + r.person.0.len())
        .sum::<usize>()
}

/// Keep `subs` on exactly the 3x3 gossip cells around `here`: cells that stay in the
/// neighbourhood keep their subscription (no gap, no churn), the new ones are declared before the
/// ones left behind are dropped (and so undeclared).
pub(super) async fn subscribe_gossip(
    subs: &mut HashMap<Cell, Subscriber<()>>,
    session: &Session,
    keys: &KeySpace,
    here: Cell,
    sink: &GossipSink,
) -> anyhow::Result<()> {
    let wanted = here.neighbourhood();
    for c in wanted {
        if subs.contains_key(&c) {
            continue;
        }
        let GossipSink {
            me,
            input,
            inbox,
            shed,
            queued_bytes,
        } = sink.clone();
        let sub = subscribe(session, keys.gossip(c), &input, move |g: Gossip| {
            if g.sender == me {
                return;
            }
            let bytes = gossip_bytes(&g);
            // Over the byte budget: shed (the sender repeats its whole table next round).
            if queued_bytes.fetch_add(bytes, Ordering::Relaxed) + bytes > INBOX_BYTES
                || inbox
                    .try_send(Inbound::Gossip(g, std::time::Instant::now()))
                    .is_err()
            {
                queued_bytes.fetch_sub(bytes, Ordering::Relaxed);
                shed.fetch_add(1, Ordering::Relaxed);
            }
        })
        .await?;
        subs.insert(c, sub);
    }
    subs.retain(|c, _| wanted.contains(c));
    Ok(())
}
