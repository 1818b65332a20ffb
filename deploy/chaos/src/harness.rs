//! The chaos swarm: a separate router, a radio network of two routers with a proxy per robot
//! link, the world, N agents (and a face service), and an observer that records what they publish.
//! The scenarios (`crash`, `link`, `input`) inject faults into it; [`Harness::finish`] scores each.

use super::launcher::chaos_recipe;
pub(super) use super::launcher::{group, socket_of, AgentFault, Launcher, Radio};
use super::report::{p50_max, FaultRow};
use super::ChaosSpec;
use protocol::*;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use swarm_supervise::child::{self, Proc};
use swarm_supervise::recipe::WorldRun;
use swarm_zenoh::{subscribe, InputStats, ZenohArgs, ZenohSession};

pub(super) const SETTLE: Duration = Duration::from_secs(3);
pub(super) const RECONNECT_LIMIT: Duration = Duration::from_secs(30);
/// Gossip periods after a fault has healed within which every live agent must hold every
/// earlier sighting (K of the checker; measured K is at most 2 in every scenario). An agent that
/// does not merge can only catch up by seeing everyone itself, which takes far longer.
pub(super) const CONVERGE_PERIODS: u64 = 20;
/// KiB an agent holds on to per sensor reading under the leak sabotage: ~19 MiB a simulated
/// minute (~190 MiB a wall minute at 10x), far more than a soak's memory check lets pass.
const LEAK_KIB: usize = 32;
/// The chaos agents' gossip period (their default), simulated ms.
const GOSSIP_PERIOD_MS: u64 = 1000;

/// The simulated time by which every live agent must hold every sighting made up to `healed`.
pub(super) fn converge_deadline(healed: SimTime) -> SimTime {
    healed.plus_ms(CONVERGE_PERIODS * GOSSIP_PERIOD_MS)
}
/// A wall-clock bound on the wait, should the world's clock stall.
pub(super) const CONVERGE_LIMIT: Duration = Duration::from_secs(20);

/// What the observer session has seen.
#[derive(Default)]
pub(super) struct Seen {
    /// Last message from each process ("robot-3": pose or belief; "world": clock).
    pub(super) last: HashMap<String, Instant>,
    pub(super) clock: SimTime,
    /// The freshest record of each person in any belief ever published.
    pub(super) best_ever: HashMap<PersonId, Record>,
    /// Each robot's latest belief.
    pub(super) latest: HashMap<RobotId, Vec<Record>>,
    /// Last gossip heard from each robot on each radio router (index 0: A, 1: B).
    pub(super) gossip: [HashMap<RobotId, Instant>; 2],
    /// Poses received per robot (the body link), to show cut-off robots keep moving.
    pub(super) poses: HashMap<RobotId, u64>,
    /// Every sighting time in any belief: new sightings show identification works.
    pub(super) sightings: std::collections::BTreeSet<(SimTime, RobotId)>,
}

pub(super) struct Harness {
    pub(super) spec: ChaosSpec,
    pub(super) launcher: Launcher,
    pub(super) radio: Radio,
    /// Sessions on the two radio routers: they watch gossip and inject bad or flooding gossip.
    pub(super) radio_observers: Vec<zenoh::Session>,
    pub(super) router: Proc,
    pub(super) world: Proc,
    pub(super) agents: Vec<Proc>,
    pub(super) face: Option<Proc>,
    pub(super) keys: KeySpace,
    pub(super) observer: zenoh::Session,
    pub(super) seen: Arc<Mutex<Seen>>,
    /// The agents' histories, read as they grow.
    pub(super) history: super::history::History,
    /// Invented records already reported (each is reported once).
    invented_reported: usize,
    /// The random schedule's victims moved onto a network namespace of their own, by robot.
    pub(super) away: std::collections::HashMap<usize, super::link::OwnHost>,
    /// The random schedule's victims whose state is on a full tmpfs (and its filler), by robot.
    pub(super) full_disks: HashMap<usize, (super::tmpfs::Tmpfs, std::path::PathBuf)>,
    _subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
}

/// What the agents said when the harness stopped them, over the whole run.
pub(super) struct Stopped {
    pub rejected: u64,
    /// The worst agent's gossip merge wait, ms.
    pub wait_ms_p99: f64,
    pub wait_ms_max: f64,
    /// Frames the agents handed to the face client, and queries that failed (refused, timed out).
    pub face_queries: u64,
    pub face_failed: u64,
    pub processes: Vec<super::report::ProcessRss>,
}

impl Harness {
    pub(super) async fn start(spec: ChaosSpec, images: bool) -> anyhow::Result<Harness> {
        let port = child::free_port()?;
        let endpoint = format!("tcp/127.0.0.1:{port}");
        let run = format!("chaos-{}", std::process::id());
        let state_dir = std::env::temp_dir().join(format!("swarm-{run}-state"));
        let _ = std::fs::remove_dir_all(&state_dir);
        let recipe = chaos_recipe(&spec, &run, &endpoint, &state_dir, images)?;
        let mut router = recipe.router("router", 7, &endpoint, &[]).spawn()?;
        let observer = reach(&endpoint, std::slice::from_mut(&mut router)).await?;
        let seen = Arc::new(Mutex::new(Seen::default()));
        let input = Arc::new(InputStats::default());
        let keys = KeySpace::new(&run)?;
        let mut subscribers = watch_swarm(&observer, &keys, &seen, &input).await?;
        let mut radio = Radio::start(&recipe, spec.robots).await?;
        let mut radio_observers = Vec::new();
        for g in 0..2 {
            let ep = radio.endpoints[g].clone();
            let o = reach(&ep, std::slice::from_mut(&mut radio.routers[g])).await?;
            let sg = seen.clone();
            subscribers.push(
                subscribe(&o, keys.all_gossip(), &input, move |m: Gossip| {
                    sg.lock().expect("seen").gossip[g].insert(m.sender, Instant::now());
                })
                .await?,
            );
            radio_observers.push(o);
        }
        let launcher = Launcher {
            radio: radio.links.iter().map(|p| p.endpoint()).collect(),
            recipe,
            state_dir,
            world: WorldRun {
                robots: spec.robots,
                seed: spec.seed,
                duration_s: 0.0,
            },
            sabotaged: spec
                .sabotaged(super::Sabotage::NoMerge)
                .then_some(1 % spec.robots),
            no_relay: spec
                .sabotaged(super::Sabotage::NoRelay)
                .then_some(1 % spec.robots),
            physical_clock: spec.sabotaged(super::Sabotage::PhysicalClock),
            no_save_retry: spec.sabotaged(super::Sabotage::NoSaveRetry),
            leak_kib: if spec.sabotaged(super::Sabotage::Leak) {
                LEAK_KIB
            } else {
                0
            },
            state_dir_of: HashMap::new(),
            extra_of: HashMap::new(),
        };
        let history = super::history::History::new(&launcher.history_dir());
        let face = if images {
            let mut f = launcher.face()?;
            swarm_supervise::distributed::wait_for_face_service(
                &observer,
                &keys,
                std::slice::from_mut(&mut f),
            )
            .await?;
            Some(f)
        } else {
            None
        };
        let mut agents = Vec::new();
        for id in 0..spec.robots {
            agents.push(launcher.agent(id)?);
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
        let world = launcher.world(0.0)?;
        tokio::time::sleep(SETTLE).await;
        let mut h = Harness {
            spec,
            launcher,
            radio,
            radio_observers,
            router,
            world,
            agents,
            face,
            keys,
            observer,
            seen,
            history,
            invented_reported: 0,
            away: Default::default(),
            full_disks: HashMap::new(),
            _subscribers: subscribers,
        };
        // A process that did not come up is the harness's failure, said as such, not a fault
        // the scenario would then be blamed for.
        let down = h.down();
        anyhow::ensure!(
            down.is_empty(),
            "the chaos swarm did not start: {}",
            down.join(", ")
        );
        Ok(h)
    }

    pub(super) fn last_seen(&self, name: &str) -> Option<Instant> {
        self.seen.lock().expect("seen").last.get(name).copied()
    }

    /// Wait until `name` is heard from after `since`; the time it took, in ms.
    pub(super) async fn heard_after(&self, name: &str, since: Instant) -> Option<f64> {
        while since.elapsed() < RECONNECT_LIMIT {
            if self.last_seen(name).is_some_and(|t| t > since) {
                return Some(since.elapsed().as_secs_f64() * 1000.0);
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        None
    }

    /// When robot `id` is next heard gossiping on radio router `g` after `since`, in ms.
    pub(super) async fn gossip_after(&self, g: usize, id: usize, since: Instant) -> Option<f64> {
        while since.elapsed() < RECONNECT_LIMIT {
            let t = self.seen.lock().expect("seen").gossip[g]
                .get(&RobotId(id as u32))
                .copied();
            if t.is_some_and(|t| t > since) {
                return Some(since.elapsed().as_secs_f64() * 1000.0);
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        None
    }

    /// Processes of the swarm: the three routers, the world, the agents (and the face service).
    pub(super) fn processes(&self) -> usize {
        self.agents.len() + 4 + usize::from(self.face.is_some())
    }

    /// The processes that have exited, each named with how it ended.
    pub(super) fn down(&mut self) -> Vec<String> {
        let mut procs: Vec<&mut Proc> = vec![&mut self.world, &mut self.router];
        procs.extend(self.face.as_mut());
        procs.extend(self.radio.routers.iter_mut());
        procs.extend(self.agents.iter_mut());
        procs
            .into_iter()
            .filter_map(|p| p.try_status().map(|s| format!("{}: {s}", p.name)))
            .collect()
    }

    /// Ids of the agents whose process is running.
    pub(super) fn live_agents(&mut self) -> Vec<RobotId> {
        let mut live = Vec::new();
        for (i, a) in self.agents.iter_mut().enumerate() {
            if a.try_status().is_none() {
                live.push(RobotId(i as u32));
            }
        }
        live
    }

    /// The history check from the moment a fault has healed: wait until every live agent holds
    /// every sighting made up to then (or something fresher), at most [`CONVERGE_PERIODS`]
    /// gossip periods of simulated time (judged once the histories hold what was said by then).
    /// What is still missing, and the wall ms it took (None: it never converged).
    pub(super) async fn converge(
        &mut self,
    ) -> anyhow::Result<(Vec<super::history::Violation>, Option<f64>)> {
        let healed = Instant::now();
        let cut = self.seen.lock().expect("seen").clock;
        loop {
            self.history.refresh()?;
            let live = self.live_agents();
            // Held by all, and told by all: each live agent's latest gossip carries it too.
            let lost = self.history.unconverged(&live, cut);
            if lost.is_empty() {
                return Ok((lost, Some(healed.elapsed().as_secs_f64() * 1000.0)));
            }
            let now = self.seen.lock().expect("seen").clock;
            let deadline = converge_deadline(cut);
            let judged = now > deadline && self.history.caught_up(&live, deadline);
            if judged || healed.elapsed() > CONVERGE_LIMIT {
                return Ok((lost, None));
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    /// Records held that their robot never sighted, not reported before (run once the logs have
    /// caught up).
    pub(super) fn new_invented(&mut self) -> anyhow::Result<Vec<super::history::Violation>> {
        self.history.refresh()?;
        let invented = self.history.invented();
        let fresh = invented.len().saturating_sub(self.invented_reported);
        self.invented_reported = invented.len();
        Ok(invented.into_iter().rev().take(fresh).collect())
    }

    /// Start robot `id`'s agent again; the wall ms until it was heard (none: not within the limit).
    pub(super) async fn respawn_agent(&mut self, id: usize) -> anyhow::Result<Vec<f64>> {
        let t = Instant::now();
        self.agents[id] = self.launcher.agent(id)?;
        Ok(self
            .heard_after(&format!("robot-{id}"), t)
            .await
            .into_iter()
            .collect())
    }

    pub(super) async fn kill9(p: &mut Proc) {
        if let Some(pid) = p.pid() {
            // SAFETY: signalling our own child.
            unsafe {
                libc::kill(pid as i32, libc::SIGKILL);
            }
        }
        let _ = p.wait().await;
    }

    pub(super) async fn finish(
        &mut self,
        fault: &str,
        injected: u64,
        processes: usize,
        reconnect: Vec<f64>,
    ) -> anyhow::Result<FaultRow> {
        let started = Instant::now();
        let (mut violations, converged_ms) = self.converge().await?;
        tokio::time::sleep(SETTLE.saturating_sub(started.elapsed())).await;
        violations.extend(self.new_invented()?);
        violations.extend(self.history.gossip_violations());
        tracing::info!(
            fault,
            sightings = self.history.sightings(),
            violations = violations.len(),
            converged_ms,
            "history checked"
        );
        let (p50, max) = p50_max(&reconnect);
        let down = self.down();
        Ok(FaultRow {
            fault: fault.into(),
            injected,
            processes,
            survived: processes.saturating_sub(down.len()),
            down,
            reconnect_ms_p50: p50,
            reconnect_ms_max: max,
            records_lost: violations.iter().filter(|v| v.kind == "lost").count() as u64,
            violations,
            converged_ms,
            counters: Default::default(),
        })
    }

    /// Stop everything, the agents first (a face query cut off by the face service stopping
    /// would count as the agent's failure); what the agents that stopped gracefully counted.
    pub(super) async fn stop(mut self) -> Stopped {
        let rss = self.peak_rss();
        child::stop_all(self.agents.iter_mut(), Duration::from_secs(5)).await;
        let mut procs: Vec<&mut Proc> = vec![&mut self.world];
        if let Some(f) = self.face.as_mut() {
            procs.push(f);
        }
        child::stop_all(procs, Duration::from_secs(5)).await;
        let _ = self.router.stop(Duration::from_secs(2)).await;
        for r in self.radio.routers.iter_mut() {
            let _ = r.stop(Duration::from_secs(2)).await;
        }
        let (mut rejected, mut p99, mut max) = (0u64, 0u64, 0u64);
        let (mut face_queries, mut face_failed) = (0u64, 0u64);
        for p in self.agents.iter().chain(std::iter::once(&self.world)) {
            if let Some(v) = p.stats_json() {
                rejected += v["messages_rejected"].as_u64().unwrap_or(0)
                    + v["commands_rejected"].as_u64().unwrap_or(0);
                p99 = p99.max(v["gossip_wait_us_p99"].as_u64().unwrap_or(0));
                max = max.max(v["gossip_wait_us_max"].as_u64().unwrap_or(0));
                face_queries += v["identify_requests"].as_u64().unwrap_or(0);
                face_failed += v["identify_failures"].as_u64().unwrap_or(0);
            }
        }
        let _ = std::fs::remove_dir_all(&self.launcher.state_dir);
        Stopped {
            rejected,
            wait_ms_p99: p99 as f64 / 1000.0,
            wait_ms_max: max as f64 / 1000.0,
            face_queries,
            face_failed,
            processes: rss,
        }
    }

    /// Every process's peak resident memory (`VmHWM`), MB.
    /// Every running process's memory now.
    /// Each process's memory now (its resident set, and the most it ever held).
    pub(super) fn memory(&self) -> Vec<super::report::ProcessMemory> {
        let mut procs: Vec<&Proc> = vec![&self.router, &self.world];
        procs.extend(self.radio.routers.iter());
        procs.extend(self.face.iter());
        procs.extend(self.agents.iter());
        procs
            .into_iter()
            .filter_map(|p| {
                let u = p.usage()?;
                Some(super::report::ProcessMemory {
                    name: p.name.clone(),
                    rss_mb: u.rss_mb,
                    peak_rss_mb: u.peak_rss_mb,
                })
            })
            .collect()
    }

    pub(super) fn peak_rss(&self) -> Vec<super::report::ProcessRss> {
        self.memory()
            .into_iter()
            .map(|m| super::report::ProcessRss {
                name: m.name,
                peak_rss_mb: m.peak_rss_mb,
            })
            .collect()
    }
}

/// A session on the router at `endpoint`, within [`RECONNECT_LIMIT`]: a router that died at
/// its start is named, not waited for forever (a session waits for its router indefinitely).
async fn reach(endpoint: &str, router: &mut [Proc]) -> anyhow::Result<zenoh::Session> {
    let args = ZenohArgs::client(&[endpoint.to_string()]);
    match tokio::time::timeout(RECONNECT_LIMIT, args.open()).await {
        Ok(session) => session,
        Err(_) => {
            let how = router
                .iter_mut()
                .map(|p| match p.try_status() {
                    Some(s) => format!("{} exited ({s})", p.name),
                    None => format!("{} runs but does not answer", p.name),
                })
                .collect::<Vec<_>>()
                .join(", ");
            anyhow::bail!("the chaos swarm did not start: no router at {endpoint}: {how}")
        }
    }
}

/// The observer's view of the swarm: every belief (the best record ever seen per person, every
/// sighting), every pose, the clock, and when each process was last heard.
async fn watch_swarm(
    observer: &zenoh::Session,
    keys: &KeySpace,
    seen: &Arc<Mutex<Seen>>,
    input: &Arc<InputStats>,
) -> anyhow::Result<Vec<zenoh::pubsub::Subscriber<()>>> {
    let s1 = seen.clone();
    let beliefs = subscribe(observer, keys.all_beliefs(), input, move |b: Belief| {
        let mut seen = s1.lock().expect("seen");
        seen.last
            .insert(format!("robot-{}", b.robot.0), Instant::now());
        for r in &b.records {
            let fresher = seen
                .best_ever
                .get(&r.person)
                .is_none_or(|held| r.freshness_cmp(held).is_gt());
            if fresher {
                seen.best_ever.insert(r.person.clone(), r.clone());
            }
        }
        for r in &b.records {
            seen.sightings.insert((r.seen_at, r.seen_by));
        }
        seen.latest.insert(b.robot, b.records);
    })
    .await?;
    let s2 = seen.clone();
    let poses = subscribe(observer, keys.all_poses(), input, move |p: PoseReport| {
        let mut seen = s2.lock().expect("seen");
        *seen.poses.entry(p.robot).or_default() += 1;
        seen.last
            .insert(format!("robot-{}", p.robot.0), Instant::now());
    })
    .await?;
    let s3 = seen.clone();
    let clock = subscribe(observer, keys.clock(), input, move |c: Clock| {
        let mut seen = s3.lock().expect("seen");
        seen.last.insert("world".into(), Instant::now());
        seen.clock = c.now;
    })
    .await?;
    Ok(vec![beliefs, poses, clock])
}
