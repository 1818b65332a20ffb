//! The secure swarm: one certificate folder per identity (`swarm certs`), and the router's access
//! control per role, generated from the run's roles. See docs/security.md for what it defends.

pub mod acl;
pub mod certs;

pub use acl::router_access_control;
pub use certs::{bridge_identities, ensure_certs, identities, make_certs, revoke, DEFAULT_DAYS};

/// A fresh nonce for a run (64 bits, hex): the agents' signatures name it, so records signed in
/// another run with the same certificates are refused.
pub fn run_nonce() -> anyhow::Result<String> {
    let mut bytes = [0u8; 8];
    ring::rand::SecureRandom::fill(&ring::rand::SystemRandom::new(), &mut bytes)
        .map_err(|_| anyhow::anyhow!("no system randomness for the run's nonce"))?;
    Ok(protocol::sighting::hex(&bytes))
}
