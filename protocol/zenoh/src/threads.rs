//! Which threads a process's Zenoh and its own tasks run on.
//!
//! Zenoh starts five thread pools of its own (rx with two workers, tx, acceptor, net, app), and
//! `#[tokio::main]` a runtime beside them. A message that reaches a light process such as a robot
//! agent then crosses several threads before its answer leaves: the socket's readiness on one,
//! the decode on an rx worker (which wakes its sibling to steal), the process's task on another,
//! the publish back on tx. Each crossing is a futex wake and a context switch, and with a
//! hundred agents on two cores the switches, not the work, are what the CPU does (see
//! docs/distributed.md). [`Threads::One`] hands every Zenoh pool over to the app pool with one
//! worker and runs the process's own future there too: a message then costs one wakeup.

use std::future::Future;
pub use swarm_args::Threads;

/// The variable Zenoh reads its pools' layout from, when it starts its first pool.
const ZENOH_RUNTIME: &str = "ZENOH_RUNTIME";

/// `ZENOH_RUNTIME` for [`Threads::One`]: every Zenoh pool handed over to app, one worker.
pub const ONE_THREAD_RUNTIME: &str = "(app: (worker_threads: 1), rx: (handover: app), tx: (handover: app), acc: (handover: app), net: (handover: app))";

/// Run `main` to completion on the threads `threads` names. With [`Threads::One`], a
/// `ZENOH_RUNTIME` the user set is kept (it is theirs to tune); the process's future is spawned
/// onto Zenoh's app pool either way, so it shares that pool's thread.
pub fn block_on<F>(threads: Threads, main: F) -> anyhow::Result<()>
where
    F: Future<Output = anyhow::Result<()>> + Send + 'static,
{
    match threads {
        Threads::One => {
            if std::env::var_os(ZENOH_RUNTIME).is_none() {
                // Set while the process has one thread, before the spawn below starts Zenoh's
                // first pool (which is when Zenoh reads it).
                std::env::set_var(ZENOH_RUNTIME, ONE_THREAD_RUNTIME);
            }
            use zenoh::internal::runtime::ZRuntime;
            let task = ZRuntime::Application.spawn(main);
            match ZRuntime::Application.block_on(task) {
                Ok(result) => result,
                Err(e) => anyhow::bail!("the process's main task failed: {e}"),
            }
        }
        Threads::Pools => tokio::runtime::Builder::new_multi_thread()
            .enable_all()
            .build()
            .map_err(|e| anyhow::anyhow!("cannot start the Tokio runtime: {e}"))?
            .block_on(main),
    }
}
