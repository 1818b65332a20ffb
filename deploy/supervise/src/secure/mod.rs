//! The secure swarm: certificates per identity (`swarm certs`), and the router's access control
//! per role, generated from the run's roles. See the README's "Secure swarm" for what it defends.

pub mod acl;
pub mod certs;

pub use acl::router_access_control;
pub use certs::{ensure_certs, identities, make_certs};
