//! The swarm the `attacks` scenario attacks: the router (in this process, with the access control
//! when secure), the world and N agents, all over mutual TLS with certificates made for the run
//! (or all plain TCP, the baseline that shows what the security buys), and a watch on what the
//! swarm does: the world's clock, the victim's poses, every record any agent ever held, and what
//! reached the keys under attack.

use protocol::*;
use std::collections::{HashMap, HashSet};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use swarm_supervise::child::{self, Proc};
use swarm_supervise::recipe::{Recipe, WorldRun};
use swarm_zenoh::ZenohSession;
use swarm_zenoh::{subscribe, InputStats, ZenohArgs};

/// The robot every attack is aimed at.
pub(super) const VICTIM: RobotId = RobotId(0);

/// What the swarm did, as its privileged observer (the router's own session) saw it.
#[derive(Default)]
pub(super) struct Watch {
    /// The world's latest clock and when it arrived.
    pub(super) clock: Option<(SimTime, Instant)>,
    /// The victim's poses as the world reports them.
    pub(super) victim_poses: Vec<(Instant, Pose)>,
    /// Every record some agent held at some time, with the agents that held it.
    pub(super) held: HashMap<Record, HashSet<RobotId>>,
    /// Commands on the victim's key, and control requests, that reached the router's subscribers.
    pub(super) victim_cmds: Vec<Command>,
    pub(super) controls: u64,
    /// Camera frames on the victim's key that the world did not send (frame ids of the attack).
    pub(super) forged_frames: u64,
    /// The largest sample that reached a subscriber of the attacker's belief key, bytes.
    pub(super) largest_belief: usize,
}

/// Frame ids at and above this are the attacker's (the world numbers its frames from 0).
pub(super) const ATTACK_FRAMES: u64 = 1 << 40;

pub(super) struct AttackSwarm {
    pub(super) secure: bool,
    /// What the agents' signatures name: this run (its name and nonce).
    pub(super) run_binding: String,
    pub(super) robots: usize,
    pub(super) speed: f64,
    pub(super) base: PathBuf,
    /// The swarm's certificates, and another CA's (a stranger's), when secure.
    pub(super) certs: PathBuf,
    pub(super) foreign: PathBuf,
    pub(super) endpoint: String,
    pub(super) keys: KeySpace,
    pub(super) router: zenoh::Session,
    pub(super) world: Proc,
    pub(super) agents: Vec<Proc>,
    pub(super) people: Vec<PersonId>,
    pub(super) watch: Arc<Mutex<Watch>>,
    /// How the agents were started (the rogue-router attack starts robot 0's twin with it).
    pub(super) recipe: Recipe,
    /// The stolen robot's certificate folder, as the thief copied it.
    pub(super) stolen: PathBuf,
    /// The router's limit on its sessions, all together: small, so that a flood of them could
    /// fill it.
    pub(super) max_sessions: usize,
    /// The viewer's requests go unchecked (the `open-viewer` sabotage).
    pub(super) open_viewer: bool,
    _subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
}

impl AttackSwarm {
    pub(super) async fn start(
        robots: usize,
        speed: f64,
        seed: u64,
        secure: bool,
        sabotage: &[super::Sabotage],
        bins: PathBuf,
    ) -> anyhow::Result<AttackSwarm> {
        let run = format!("attacks-{}", std::process::id());
        let base = std::env::temp_dir().join(format!("swarm-{run}"));
        let _ = std::fs::remove_dir_all(&base);
        let (certs, foreign) = (base.join("certs"), base.join("foreign"));
        if secure {
            swarm_supervise::secure::ensure_certs(&certs, robots)?;
            swarm_supervise::secure::ensure_certs(&foreign, robots)?;
        }
        use super::Sabotage;
        let stolen = base.join("stolen");
        if secure {
            // What the thief of the attacker's robot holds: the folder that robot was given.
            let own = swarm_zenoh::secure::CertDir::of(&certs, &format!("robot-{}", robots - 1));
            copy_dir(&own.0, &stolen)?;
            if sabotage.contains(&Sabotage::StolenCaKey) {
                // The one-folder layout: every process held the CA's key.
                std::fs::copy(certs.join("ca/ca.key"), stolen.join("ca.key"))?;
            }
        }
        let max_sessions = robots + 16;
        let limits = child::RouterLimits {
            max_sessions: Some(max_sessions),
            sessions_per_identity: if sabotage.contains(&Sabotage::NoSessionCap) {
                0
            } else {
                swarm_zenoh::session_cap::DEFAULT_SESSIONS_PER_IDENTITY
            },
        };
        let port = child::free_port()?;
        let (router, endpoint) =
            child::open_router_with(port, secure.then_some(certs.as_path()), robots, limits)
                .await?;
        let people = world_service::config::WorldConfig::default().people.names;
        let roster: Vec<String> = people.iter().map(|p| p.0.clone()).collect();
        let mut recipe = Recipe {
            stats_json: true,
            secure: secure.then(|| certs.clone()),
            ..Recipe::new(
                &run,
                &endpoint,
                swarm_files::PlanSource::Builtin("A".into()),
                bins,
                speed,
            )
        };
        recipe.world.sim.perception = world_service::PerceptionKind::Parametric;
        // The agents track the run's people only, unless the roster is sabotaged.
        if !sabotage.contains(&Sabotage::NoRoster) {
            recipe.agent.brain.people = roster;
        }
        recipe.agent.chaos_verify_all = sabotage.contains(&Sabotage::VerifyAll);
        if recipe.agent.chaos_verify_all {
            // On one thread an agent that cannot keep up stops reading its socket, and the
            // router drops the flood for it: a second defence, which the sabotage lifts too
            // (Zenoh's own pools read on while the brain checks).
            recipe.agent.threads = swarm_args::Threads::Pools;
        }
        recipe.world.chaos_no_key_check = sabotage.contains(&Sabotage::NoKeyCheck);
        recipe.bind_run()?;
        let run_binding = protocol::sighting::run_id(&run, recipe.agent.run_nonce.as_deref());
        recipe.check_binaries(false)?;
        let keys = KeySpace::new(&run)?;
        let watch = Arc::new(Mutex::new(Watch::default()));
        let subscribers = watch_swarm(&router, &keys, &watch, robots).await?;
        let mut agents = Vec::new();
        for id in 0..robots {
            let mut a = recipe.agent_args(id, &endpoint);
            if sabotage.contains(&Sabotage::NoFutureCheck) {
                // A tolerance past any stamp: records from the far future are taken.
                a.future_tolerance_ms = u64::MAX;
            }
            agents.push(recipe.agent_proc(a).spawn()?);
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
        let world = recipe
            .world(WorldRun {
                robots,
                seed,
                duration_s: 0.0,
            })
            .spawn()?;
        Ok(AttackSwarm {
            secure,
            run_binding,
            robots,
            speed,
            base,
            certs,
            foreign,
            endpoint,
            keys,
            router,
            world,
            agents,
            people,
            watch,
            recipe,
            stolen,
            max_sessions,
            open_viewer: sabotage.contains(&Sabotage::OpenViewer),
            _subscribers: subscribers,
        })
    }

    /// The id whose certificate the attacker stole: a robot of the swarm, not the victim.
    pub(super) fn attacker(&self) -> RobotId {
        RobotId(self.robots as u32 - 1)
    }

    /// A session as the compromised robot (its certificate when secure), whose own transport
    /// reassembles anything: only the swarm's side can refuse.
    pub(super) async fn attacker_session(&self) -> anyhow::Result<zenoh::Session> {
        let name = format!("robot-{}", self.attacker().0);
        unbounded(ZenohArgs {
            connect: vec![self.endpoint.clone()],
            secure: self
                .secure
                .then(|| swarm_zenoh::secure::CertDir::of(&self.certs, &name).0),
            identity: self.secure.then_some(name),
            ..ZenohArgs::default()
        })
        .await
    }

    /// Wait until the world's clock runs and every agent has published a belief.
    pub(super) async fn wait_ready(&self) -> anyhow::Result<()> {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let ready = {
                let w = self.watch.lock().expect("watch");
                let believers: HashSet<RobotId> = w.held.values().flatten().copied().collect();
                w.clock.is_some() && believers.len() == self.robots
            };
            if ready {
                return Ok(());
            }
            anyhow::ensure!(
                Instant::now() < deadline,
                "the attacked swarm did not start within 60 s (no clock, or an agent never held a record)"
            );
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    }

    /// The world's clock now, extrapolated from its latest tick.
    pub(super) fn now(&self) -> SimTime {
        let w = self.watch.lock().expect("watch");
        w.clock.map_or(SimTime(0), |(t, at)| {
            t.plus_ms((at.elapsed().as_secs_f64() * self.speed * 1000.0) as u64)
        })
    }

    /// Processes that exited, by name.
    pub(super) fn exited(&mut self) -> Vec<String> {
        let mut v = Vec::new();
        for p in std::iter::once(&mut self.world).chain(self.agents.iter_mut()) {
            if p.try_status().is_some() {
                v.push(p.name.clone());
            }
        }
        v
    }

    /// Stop everything; each process's statistics (its last JSON line), by name.
    pub(super) async fn stop(mut self) -> HashMap<String, serde_json::Value> {
        let procs = std::iter::once(&mut self.world).chain(self.agents.iter_mut());
        child::stop_all(procs, Duration::from_secs(5)).await;
        let mut stats = HashMap::new();
        for p in std::iter::once(&self.world).chain(self.agents.iter()) {
            if let Some(v) = p.stats_json() {
                stats.insert(p.name.clone(), v);
            }
        }
        let _ = self.router.close().await;
        let _ = std::fs::remove_dir_all(&self.base);
        stats
    }
}

fn copy_dir(from: &std::path::Path, to: &std::path::Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(to)?;
    for entry in std::fs::read_dir(from)?.flatten() {
        std::fs::copy(entry.path(), to.join(entry.file_name()))?;
    }
    Ok(())
}

async fn watch_swarm(
    router: &zenoh::Session,
    keys: &KeySpace,
    watch: &Arc<Mutex<Watch>>,
    robots: usize,
) -> anyhow::Result<Vec<zenoh::pubsub::Subscriber<()>>> {
    let input = Arc::new(InputStats::default());
    let mut subs = Vec::new();
    let w = watch.clone();
    subs.push(
        subscribe(router, keys.clock(), &input, move |c: Clock| {
            w.lock().expect("watch").clock = Some((c.now, Instant::now()));
        })
        .await?,
    );
    let w = watch.clone();
    subs.push(
        subscribe(router, keys.pose(VICTIM), &input, move |p: PoseReport| {
            w.lock()
                .expect("watch")
                .victim_poses
                .push((Instant::now(), p.pose));
        })
        .await?,
    );
    let w = watch.clone();
    subs.push(
        subscribe(router, keys.all_beliefs(), &input, move |b: Belief| {
            let mut w = w.lock().expect("watch");
            for r in b.records {
                w.held.entry(r).or_default().insert(b.robot);
            }
        })
        .await?,
    );
    let w = watch.clone();
    subs.push(
        subscribe(router, keys.cmd(VICTIM), &input, move |c: Command| {
            w.lock().expect("watch").victim_cmds.push(c);
        })
        .await?,
    );
    let w = watch.clone();
    subs.push(
        subscribe(router, keys.control(), &input, move |_: WorldControl| {
            w.lock().expect("watch").controls += 1;
        })
        .await?,
    );
    let w = watch.clone();
    subs.push(
        subscribe(
            router,
            keys.camera(VICTIM),
            &input,
            move |f: CameraFrame| {
                if f.frame_id >= ATTACK_FRAMES {
                    w.lock().expect("watch").forged_frames += 1;
                }
            },
        )
        .await?,
    );
    // Raw: a message too large to decode must still be seen if it got through.
    let w = watch.clone();
    let attacker = RobotId(robots as u32 - 1);
    subs.push(
        router
            .declare_subscriber(keys.belief(attacker))
            .callback(move |s| {
                let mut w = w.lock().expect("watch");
                w.largest_belief = w.largest_belief.max(s.payload().len());
            })
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))?,
    );
    Ok(subs)
}

/// A plain session to `endpoint` whose own transport carries anything (see [`unbounded`]).
pub(super) async fn unbounded_session(endpoint: &str) -> anyhow::Result<zenoh::Session> {
    unbounded(ZenohArgs {
        connect: vec![endpoint.to_string()],
        ..ZenohArgs::default()
    })
    .await
}

/// A session whose own transport reassembles up to 1 GiB: an attacker's, so that only the
/// swarm's side can refuse.
async fn unbounded(args: ZenohArgs) -> anyhow::Result<zenoh::Session> {
    let mut c = args.config()?;
    c.insert_json5("transport/link/rx/max_message_size", "1073741824")
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    zenoh::open(c).await.map_err(|e| anyhow::anyhow!("{e}"))
}
