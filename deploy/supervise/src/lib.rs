//! The swarm's processes, the docker-compose part of `swarm`: how each is started ([`recipe`],
//! the one place that builds their command lines, as typed values), child processes
//! ([`child`]), a distributed run ([`distributed`]), supervision (`swarm up`, [`up`]), a bare
//! router ([`router`]), the compose file ([`compose`]), certificates and access control
//! ([`secure`]) and the models a run needs ([`provisioning`]).
//!
//! It owns processes and the router's session; it does not parse `swarm`'s command line (the CLI
//! crate does) nor judge results (`swarm-report`).

pub mod child;
pub mod compose;
pub mod distributed;
pub mod provisioning;
pub mod recipe;
pub mod router;
pub mod secure;
pub mod up;
pub mod up_file;

pub use child::Proc;
pub use recipe::{ProcSpec, Recipe};
