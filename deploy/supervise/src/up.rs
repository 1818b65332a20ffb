//! `swarm up`: start the router, the world-service and N robot-agents from a compose-like file
//! (`deploy/swarm.toml`) or flags, supervise them (restart per policy, with backoff), show status,
//! and stop everything cleanly on Ctrl-C or SIGTERM.

use super::child::{self, Proc};
use super::recipe::{ProcSpec, Recipe, WorldRun};
pub use super::up_file::{ComposeFile, Extra, Face, Host, Restart, UpArgs};
use anyhow::Context;
use protocol::{Clock, KeySpace};
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use swarm_zenoh::{subscribe, InputStats, ZenohSession};
/// One supervised process: how to start it, and its restart bookkeeping.
struct Service {
    name: String,
    spec: ProcSpec,
    proc: Option<Proc>,
    restarts: u32,
    retry_at: Option<Instant>,
    backoff: Duration,
    gave_up: bool,
}

impl Service {
    fn start(&mut self) -> anyhow::Result<()> {
        self.proc = Some(self.spec.spawn()?);
        Ok(())
    }

    /// One look at the process: note an exit and schedule its restart as the policy says, or
    /// restart it when its backoff is over. True when the world finished its run.
    fn tend(&mut self, c: &ComposeFile, sim_now: &Mutex<Option<Clock>>) -> bool {
        if let Some(status) = self.proc.as_mut().and_then(|p| p.try_status()) {
            self.proc = None;
            if self.name == "world" && status.success() && c.duration > 0.0 {
                return true;
            }
            let again = match c.restart {
                Restart::Never => false,
                Restart::OnFailure => !status.success(),
                Restart::Always => true,
            };
            if again && self.restarts < c.max_restarts {
                tracing::warn!(process = %self.name, %status, "exited; restarting in {:?}", self.backoff);
                self.retry_at = Some(Instant::now() + self.backoff);
            } else {
                tracing::warn!(process = %self.name, %status, "exited; not restarting");
                self.gave_up = true;
            }
        }
        if self.proc.is_none() && self.retry_at.is_some_and(|t| Instant::now() >= t) {
            self.retry_at = None;
            if self.name == "world" {
                // Resume the run's clock where the dead world left it.
                let t = sim_now
                    .lock()
                    .expect("clock slot")
                    .map_or(0.0, |c| c.now.as_secs_f64());
                self.spec.resume_at(t);
            }
            self.restarts += 1;
            self.backoff = (self.backoff * 2).min(Duration::from_secs(30));
            if let Err(e) = self.start() {
                tracing::error!(process = %self.name, error = %e, "restart failed");
                self.gave_up = true;
            }
        }
        false
    }
}

pub async fn up(args: &UpArgs) -> anyhow::Result<()> {
    let c = args.compose()?;
    anyhow::ensure!(
        c.router_port != 0,
        "router_port must be a fixed port (other hosts connect to it)"
    );
    let recipe = recipe_of(&c, args)?;
    recipe.check_binaries(c.face.instances > 0)?;
    child::check_port_free(c.router_port)?;
    let router = open_host_router(&c, &recipe).await?;
    let keys = KeySpace::new(&c.run)?;
    let sim_now = Arc::new(Mutex::new(None::<Clock>));
    let (now2, input) = (sim_now.clone(), Arc::new(InputStats::default()));
    let _clock = subscribe(&router, keys.clock(), &input, move |clock: Clock| {
        *now2.lock().expect("clock slot") = Some(clock);
    })
    .await?;
    let _viewer = match args.viewer.addr() {
        Some(addr) => {
            let floor = recipe.plan.load()?;
            let range = recipe.agent.brain.range;
            let session = crate::viewer_session(&router, &recipe).await?;
            let secure = recipe.secure.is_some();
            let policy = swarm_viewer::access::Policy::of(secure);
            let v =
                swarm_viewer::start(addr, policy, session, keys.clone(), floor, c.robots, range)
                    .await?;
            eprintln!("viewer: {}", v.url);
            Some(v)
        }
        None => None,
    };
    let mut services = services_of(&c, &recipe)?;
    for s in &mut services {
        s.start()?;
    }
    tracing::info!(robots = c.robots, router = %recipe.endpoint, run = %c.run, "swarm up; Ctrl-C stops it");
    let outcome = supervise(&c, &mut services, &sim_now, args.status_every).await;
    tracing::info!("stopping");
    child::stop_all(
        services.iter_mut().filter_map(|s| s.proc.as_mut()),
        Duration::from_secs(5),
    )
    .await;
    let restarts: u32 = services.iter().map(|s| s.restarts).sum();
    let clock = *sim_now.lock().expect("clock slot");
    eprintln!(
        "stopped {} processes after {restarts} restarts, at sim time {}",
        services.len(),
        clock.map_or("-".into(), |c| c.now.to_string())
    );
    drop(router);
    outcome
}

/// The process recipe of this host: the compose file's sections as typed flags, its state
/// folder, certificates and router endpoint.
fn recipe_of(c: &ComposeFile, args: &UpArgs) -> anyhow::Result<Recipe> {
    let plan = swarm_files::PlanSource::from_name_or_path(&c.env)?;
    // A plan the processes cannot load fails here, not in a restart loop.
    plan.load()?;
    let secure = match &c.secure {
        Some(dir) => {
            crate::secure::certs::ensure_for(dir, c.robots, &host_identities(c))?;
            Some(std::fs::canonicalize(dir)?)
        }
        None => None,
    };
    let proto = if secure.is_some() {
        swarm_zenoh::secure::SECURE_PROTOCOL
    } else {
        "tcp"
    };
    let endpoint = format!("{proto}/{}:{}", c.host.address, c.router_port);
    let (world, mut agent, face) = c.templates()?;
    if let Some(dir) = &c.state_dir {
        fresh_state(dir, &c.run)?;
        agent.state_dir = Some(dir.clone());
    }
    let mut recipe = Recipe {
        secure,
        world,
        agent,
        face,
        ..Recipe::new(
            &c.run,
            &endpoint,
            plan,
            child::bin_dir(args.bin_dir.as_deref())?,
            c.speed,
        )
    };
    if c.host.peers.is_empty() {
        recipe.bind_run()?;
    } else if recipe.secure.is_some() && recipe.agent.run_nonce.is_none() {
        // Each host would make its own nonce and refuse the others' sightings.
        tracing::warn!(
            "several hosts: put the same --run-nonce in every host's [robot] args to bind \
             sightings to this run; until then their signatures name the run ({}) only",
            c.run
        );
    }
    Ok(recipe)
}

/// The robots this host runs.
fn host_robots(c: &ComposeFile) -> Vec<usize> {
    c.host
        .robot_ids
        .clone()
        .unwrap_or_else(|| (0..c.robots).collect())
}

/// The identities whose folders this host needs: its router, its robots, the world and the face
/// service if it runs them (another host's folders need not be here).
fn host_identities(c: &ComposeFile) -> Vec<String> {
    let mut names = vec!["router".to_string()];
    names.extend(c.host.world.then(|| "world".to_string()));
    names.extend((c.face.instances > 0).then(|| "face".to_string()));
    names.extend(host_robots(c).iter().map(|id| format!("robot-{id}")));
    names
}

/// This host's router, meshed with the other hosts' (`[host] peers`).
async fn open_host_router(c: &ComposeFile, recipe: &Recipe) -> anyhow::Result<zenoh::Session> {
    let proto = recipe.endpoint.split('/').next().unwrap_or("tcp");
    let peers: Vec<String> = c
        .host
        .peers
        .iter()
        .map(|p| format!("{proto}/{p}"))
        .collect();
    swarm_zenoh::ZenohArgs {
        insecure: c.host.insecure,
        ..crate::router::router_zenoh(
            vec![recipe.endpoint.clone()],
            peers,
            recipe
                .secure
                .as_ref()
                .map(|d| swarm_zenoh::secure::CertDir::of(d, "router").0),
            c.robots,
        )?
    }
    .open()
    .await
}

/// The face services, this host's agents and (on one host) the world, not yet started.
fn services_of(c: &ComposeFile, recipe: &Recipe) -> anyhow::Result<Vec<Service>> {
    let images = recipe.world.sim.perception == world_service::PerceptionKind::Images;
    anyhow::ensure!(
        !images || c.face.instances > 0,
        "[world] args send images (--perception images) but [face] instances is 0: nobody would identify them"
    );
    // Real images come from the pool; a face service needs its gallery and models. The recorded
    // perception's outcomes of the default pool are embedded.
    if images || c.face.instances > 0 {
        crate::provisioning::ensure_default_pool()?;
    }
    let mut services: Vec<Service> = (0..c.face.instances)
        .map(|i| new_service(recipe.face(i)))
        .collect();
    services.extend(
        host_robots(c)
            .into_iter()
            .map(|id| new_service(recipe.agent(id))),
    );
    if c.host.world {
        services.push(new_service(recipe.world(WorldRun {
            robots: c.robots,
            seed: c.seed,
            duration_s: c.duration,
        })));
    }
    Ok(services)
}

/// Watch the services until Ctrl-C, the world's end of the run, or a world that will not come
/// back; restart what exits as the policy says.
async fn supervise(
    c: &ComposeFile,
    services: &mut [Service],
    sim_now: &Mutex<Option<Clock>>,
    status_every_s: f64,
) -> anyhow::Result<()> {
    let shutdown = swarm_zenoh::shutdown_signal();
    tokio::pin!(shutdown);
    let mut tick = tokio::time::interval(Duration::from_millis(200));
    let status_every = Duration::from_secs_f64(status_every_s.clamp(0.5, 86_400.0));
    let mut last_status = Instant::now();
    loop {
        tokio::select! {
            _ = &mut shutdown => return Ok(()),
            _ = tick.tick() => {}
        }
        let mut finished = false;
        for s in services.iter_mut() {
            finished |= s.tend(c, sim_now);
        }
        if finished {
            tracing::info!("the world finished its run");
            return Ok(());
        }
        if services.iter().any(|s| s.name == "world" && s.gave_up) {
            anyhow::bail!(
                "the world-service exited and will not be restarted (restart policy {:?})",
                c.restart
            );
        }
        if last_status.elapsed() >= status_every {
            last_status = Instant::now();
            eprintln!("status: {}", status_line(services, sim_now));
        }
    }
}

/// `3/6 processes up, 1 restarts, sim time 12.3 s`.
fn status_line(services: &[Service], sim_now: &Mutex<Option<Clock>>) -> String {
    let up = services.iter().filter(|s| s.proc.is_some()).count();
    let restarts: u32 = services.iter().map(|s| s.restarts).sum();
    let clock = *sim_now.lock().expect("clock slot");
    format!(
        "{up}/{} processes up, {restarts} restarts, sim time {}",
        services.len(),
        clock.map_or("-".into(), |c| c.now.to_string())
    )
}

/// A fresh `swarm up` is a fresh run: the world's clock starts again at 0, so records an earlier
/// run left would come back with stamps from another timeline. They are moved to
/// `<run>.previous` (replacing the one before); restarts within this `swarm up` keep theirs.
fn fresh_state(dir: &Path, run: &str) -> anyhow::Result<()> {
    let here = dir.join(run);
    if here.exists() {
        let previous = dir.join(format!("{run}.previous"));
        let _ = std::fs::remove_dir_all(&previous);
        std::fs::rename(&here, &previous).with_context(|| {
            format!("cannot move the last run's state {} aside", here.display())
        })?;
        tracing::info!(moved_to = %previous.display(), "the last run's state is set aside");
    }
    Ok(())
}

/// The perception the world will run with: its `--perception` flag (either form), else
/// `SWARM_PERCEPTION` (which it inherits), else the default.
fn new_service(spec: ProcSpec) -> Service {
    Service {
        name: spec.name.clone(),
        spec,
        proc: None,
        restarts: 0,
        retry_at: None,
        backoff: Duration::from_millis(500),
        gave_up: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::up_file::DEFAULT_FILE;

    #[test]
    fn the_sections_args_are_the_processes_flags_checked_before_anything_starts() {
        let mut c: ComposeFile = toml::from_str(DEFAULT_FILE).unwrap();
        c.world.args = vec!["--perception".into(), "images".into()];
        c.robot.args = vec!["--range=3".into()];
        let (world, agent, _) = c.templates().unwrap();
        assert_eq!(world.sim.perception, world_service::PerceptionKind::Images);
        assert_eq!(agent.brain.range, 3.0);
        c.robot.args = vec!["--rnage".into(), "3".into()];
        let e = c.templates().unwrap_err().to_string();
        assert!(e.contains("[robot] args") && e.contains("--rnage"), "{e}");
    }

    #[test]
    fn the_checked_in_compose_file_parses_and_flags_override_it() {
        let args = UpArgs {
            file: None,
            run: None,
            env: Some("B".into()),
            robots: Some(3),
            speed: None,
            seed: None,
            router_port: None,
            duration: None,
            restart: Some(Restart::Never),
            max_restarts: None,
            status_every: 10.0,
            bin_dir: None,
            secure: None,
            state_dir: None,
            viewer: swarm_viewer::ViewerArgs {
                viewer: Some("127.0.0.1:0".parse().unwrap()),
                no_viewer: true,
            },
        };
        let c = args.compose().unwrap();
        assert_eq!(
            (c.env.as_str(), c.robots, c.restart),
            ("B", 3, Restart::Never)
        );
        assert_eq!(c.router_port, 7447);
        assert_eq!(
            c.state_dir.as_deref(),
            Some(Path::new("swarm-state")),
            "state kept by default"
        );
        assert_eq!((c.host.address.as_str(), c.host.world), ("127.0.0.1", true));
        let bad: Result<ComposeFile, _> = toml::from_str("robots = 1\nbogus = 2");
        assert!(bad.is_err());
        let host: Host = toml::from_str(
            "address = \"10.0.0.2\"\npeers = [\"10.0.0.1:7447\"]\nrobot_ids = [4, 5]\nworld = false",
        )
        .unwrap();
        assert_eq!(host.robot_ids, Some(vec![4, 5]));
        assert!(!host.world && !host.insecure);
    }
}
