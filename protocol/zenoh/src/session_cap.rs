//! A cap on sessions per certificate at the router, so one identity (a stolen robot key, say)
//! cannot open hundreds of sessions and crowd every other identity out of Zenoh's global
//! `transport/unicast/max_sessions`.
//!
//! Zenoh 1.10 has no admission hook by certificate, so the cap listens to the router's transport
//! events: every new unicast transport is counted under the common name of the certificate it
//! authenticated with, and one beyond the cap is closed at once (it never stays to route a
//! message). Sessions without a certificate (plain TCP on loopback) are not counted.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use zenoh_link_commons::LinkAuthId;
use zenoh_transport::multicast::TransportMulticast;
use zenoh_transport::unicast::TransportUnicast;
use zenoh_transport::{
    TransportEventHandler, TransportMulticastEventHandler, TransportPeer, TransportPeerEventHandler,
};

/// Sessions each identity may hold at once by default: one for the process, one for its
/// restart while the old session's lease runs out, and room for an operator's tool.
pub const DEFAULT_SESSIONS_PER_IDENTITY: usize = 4;

/// What the cap has seen: sessions held per identity now, and sessions refused in all.
#[derive(Debug, Default)]
pub struct CapState {
    held: Mutex<BTreeMap<String, usize>>,
    refused: AtomicU64,
}

impl CapState {
    /// Sessions `identity` holds now.
    pub fn held(&self, identity: &str) -> usize {
        self.lock().get(identity).copied().unwrap_or(0)
    }

    /// Sessions closed because their identity was at its cap, since the router started.
    pub fn refused(&self) -> u64 {
        self.refused.load(Ordering::Relaxed)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, BTreeMap<String, usize>> {
        // A panic elsewhere while counting must not disable the cap.
        self.held.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Count a new session of `identity`; false when that is one too many.
    fn admit(&self, identity: &str, cap: usize) -> bool {
        let mut held = self.lock();
        let n = held.entry(identity.to_string()).or_default();
        if *n >= cap {
            self.refused.fetch_add(1, Ordering::Relaxed);
            return false;
        }
        *n += 1;
        true
    }

    fn release(&self, identity: &str) {
        let mut held = self.lock();
        if let Some(n) = held.get_mut(identity) {
            *n = n.saturating_sub(1);
            if *n == 0 {
                held.remove(identity);
            }
        }
    }
}

/// The transport-event handler a router installs (`Runtime::new_handler`).
pub struct SessionCap {
    pub cap: usize,
    pub state: Arc<CapState>,
}

/// The certificate common name a transport authenticated with, if any.
fn identity(transport: &TransportUnicast) -> Option<String> {
    let ids = transport.get_auth_ids().ok()?;
    ids.link_auth_ids().iter().find_map(|id| match id {
        LinkAuthId::Quic(Some(name)) | LinkAuthId::Tls(Some(name)) => Some(name.clone()),
        _ => None,
    })
}

impl TransportEventHandler for SessionCap {
    fn new_unicast(
        &self,
        _peer: TransportPeer,
        transport: TransportUnicast,
    ) -> zenoh_result::ZResult<Arc<dyn TransportPeerEventHandler>> {
        let Some(name) = identity(&transport) else {
            return Ok(Arc::new(Uncounted));
        };
        if !self.state.admit(&name, self.cap) {
            tracing::warn!(
                identity = %name,
                cap = self.cap,
                refused = self.state.refused(),
                "closing a session: this identity already holds its cap of sessions"
            );
            // The event comes from inside the transport's establishment: close it from a task.
            zenoh::internal::runtime::ZRuntime::Net.spawn(async move {
                let _ = transport.close().await;
            });
            return Ok(Arc::new(Uncounted));
        }
        Ok(Arc::new(Counted {
            name,
            state: self.state.clone(),
        }))
    }

    fn new_multicast(
        &self,
        _transport: TransportMulticast,
    ) -> zenoh_result::ZResult<Arc<dyn TransportMulticastEventHandler>> {
        Ok(Arc::new(
            zenoh_transport::DummyTransportMulticastEventHandler,
        ))
    }
}

/// A counted session: its close gives the slot back.
struct Counted {
    name: String,
    state: Arc<CapState>,
}

impl TransportPeerEventHandler for Counted {
    fn handle_message(
        &self,
        _msg: zenoh_protocol::network::NetworkMessageMut,
    ) -> zenoh_result::ZResult<()> {
        Ok(())
    }
    fn new_link(&self, _link: zenoh_link_commons::Link) {}
    fn del_link(&self, _link: zenoh_link_commons::Link) {}
    fn closed(&self) {
        self.state.release(&self.name);
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// A session the cap does not count (no certificate), or one it is closing.
struct Uncounted;

impl TransportPeerEventHandler for Uncounted {
    fn handle_message(
        &self,
        _msg: zenoh_protocol::network::NetworkMessageMut,
    ) -> zenoh_result::ZResult<()> {
        Ok(())
    }
    fn new_link(&self, _link: zenoh_link_commons::Link) {}
    fn del_link(&self, _link: zenoh_link_commons::Link) {}
    fn closed(&self) {}
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// Open a router session from `config` with the cap installed before it listens.
pub async fn open_capped(
    config: zenoh::Config,
    cap: usize,
) -> anyhow::Result<(zenoh::Session, Arc<CapState>)> {
    use zenoh::internal::runtime::{DynamicRuntime, RuntimeBuilder};
    let zerr = |what: &'static str| move |e: zenoh::Error| anyhow::anyhow!("{what}: {e}");
    let mut runtime = RuntimeBuilder::new(config)
        .build()
        .await
        .map_err(zerr("building the router"))?;
    let state = Arc::new(CapState::default());
    let handle: DynamicRuntime = runtime.clone().into();
    handle.new_handler(Arc::new(SessionCap {
        cap,
        state: state.clone(),
    }));
    runtime.start().await.map_err(zerr("starting the router"))?;
    let session = zenoh::session::init(handle)
        .await
        .map_err(zerr("opening the router's session"))?;
    Ok((session, state))
}

#[cfg(test)]
mod tests {
    use super::CapState;

    #[test]
    fn an_identity_at_its_cap_is_refused_and_a_close_frees_a_slot() {
        let s = CapState::default();
        assert!(s.admit("robot-3", 2) && s.admit("robot-3", 2));
        assert!(!s.admit("robot-3", 2), "a third session is one too many");
        assert!(s.admit("robot-0", 2), "another identity is not crowded out");
        assert_eq!((s.held("robot-3"), s.refused()), (2, 1));
        s.release("robot-3");
        assert!(s.admit("robot-3", 2));
    }
}
