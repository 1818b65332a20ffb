//! The secure swarm: one certificate folder per identity (`swarm certs`), and the router's access
//! control per role, generated from the run's roles. See docs/security.md for what it defends.

pub mod acl;
pub mod certs;

pub use acl::router_access_control;
pub use certs::{ensure_certs, identities, make_certs, revoke, DEFAULT_DAYS};
