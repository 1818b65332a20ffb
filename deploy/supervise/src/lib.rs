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

/// The session the live viewer reads and controls the swarm through: in a secure swarm a client
/// of the router as `observer`, so its `control` passes the access control like anyone's; else
/// the router's own.
pub async fn viewer_session(
    router: &zenoh::Session,
    recipe: &Recipe,
) -> anyhow::Result<zenoh::Session> {
    use swarm_zenoh::ZenohSession as _;
    match &recipe.secure {
        Some(dir) => {
            swarm_zenoh::ZenohArgs {
                connect: vec![recipe.endpoint.clone()],
                secure: Some(swarm_zenoh::secure::CertDir::of(dir, "observer").0),
                identity: Some("observer".into()),
                ..swarm_zenoh::ZenohArgs::default()
            }
            .open()
            .await
        }
        None => Ok(router.clone()),
    }
}
