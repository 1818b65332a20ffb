//! The docker-compose part of `swarm`: child processes ([`child`]), how each process of a swarm is
//! started ([`recipe`], the one place that writes their command lines), a distributed run
//! ([`distributed`]), supervision (`swarm up`, [`up`]) and a bare router ([`router`]).

pub mod child;
pub mod compose;
pub mod distributed;
pub mod provisioning;
pub mod recipe;
pub mod router;
pub mod secure;
pub mod up;

pub use child::Proc;
pub use recipe::{ProcSpec, Recipe};
