//! `swarm chaos`: the real processes (a separate router, the world, N agents) with faults
//! injected one scenario after another, and what came of it: processes that survived, how long
//! reconnecting took, records lost (must be 0), bad inputs tried and rejected.
//!
//! "Records lost": after each scenario and a healing pause, for every person, the freshest record
//! any agent ever published must still be held by some live agent (or superseded by a fresher
//! one). Agents run with `--state-dir`, so a robot killed before gossiping its newest sighting
//! still has it when it comes back.

pub mod garbage;
pub mod netns;
pub mod proxy;

use crate::launch::{self, Proc};
use garbage::Noise;
use protocol::*;
use serde::Serialize;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use swarm_files::PlanSource as PlanArg;
use swarm_net::{decode_sample, InputStats, ZenohArgs};

pub const SCENARIOS: [&str; 10] = [
    "agent-crash",
    "world-crash",
    "router-crash",
    "link-cut",
    "random-loss",
    "slow-link",
    "partition",
    "bad-input",
    "overload",
    "face-outage",
];

/// Simulated seconds the face service stays down in the face-outage scenario.
const FACE_OUTAGE_SIM_S: f64 = 30.0;

#[derive(Debug, Clone)]
pub struct ChaosSpec {
    pub robots: usize,
    pub speed: f64,
    pub seed: u64,
    pub only: Vec<String>,
    pub bin_dir: Option<PathBuf>,
}

#[derive(Debug, Clone, Serialize)]
pub struct FaultRow {
    pub fault: String,
    pub injected: u64,
    pub processes: usize,
    pub survived: usize,
    pub reconnect_ms_p50: Option<f64>,
    pub reconnect_ms_max: Option<f64>,
    pub records_lost: u64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ChaosReport {
    pub faults: Vec<FaultRow>,
    pub bad_inputs_tried: u64,
    pub bad_inputs_rejected: u64,
    /// Over the whole chaos run (flood included), the worst agent's inbox wait before a gossip
    /// merge: p99 and max, ms.
    pub gossip_merge_wait_ms_p99: f64,
    pub gossip_merge_wait_ms_max: f64,
    /// With the face-outage scenario: identification queries the agents gave up on over the
    /// whole run (each agent backs off, 200 ms doubling to 5 s, so this stays small).
    pub face_queries_failed: Option<u64>,
    /// Sightings stamped while the face service was down (must be 0: nothing else names people).
    pub sightings_during_face_outage: Option<u64>,
}

/// What the observer session has seen.
#[derive(Default)]
struct Seen {
    /// Last message from each process ("robot-3": pose or belief; "world": clock).
    last: HashMap<String, Instant>,
    clock: SimTime,
    /// The freshest record of each person in any belief ever published.
    best_ever: HashMap<PersonId, Record>,
    /// Each robot's latest belief.
    latest: HashMap<RobotId, Vec<Record>>,
    /// Last gossip heard from each robot on each radio router (index 0: A, 1: B).
    gossip: [HashMap<RobotId, Instant>; 2],
    /// Poses received per robot (the body link), to show cut-off robots keep moving.
    poses: HashMap<RobotId, u64>,
    /// Every sighting time in any belief: new sightings show identification works.
    sightings: std::collections::BTreeSet<(SimTime, RobotId)>,
}

/// The radio network: two routers, A and B, joined through a proxy (cut it: a partition), and
/// each robot's radio link through its own proxy to router A (even ids) or B (odd ids).
struct Radio {
    routers: [Proc; 2],
    endpoints: [String; 2],
    between: proxy::Proxy,
    links: Vec<proxy::Proxy>,
}

fn socket_of(endpoint: &str) -> anyhow::Result<std::net::SocketAddr> {
    Ok(endpoint.trim_start_matches("tcp/").parse()?)
}

/// Radio group of a robot: 0 (router A) or 1 (router B).
fn group(id: usize) -> usize {
    id % 2
}

impl Radio {
    async fn start(bins: &std::path::Path, robots: usize) -> anyhow::Result<Radio> {
        let swarm = bins.join("swarm");
        let a = format!("tcp/127.0.0.1:{}", launch::free_port()?);
        let b = format!("tcp/127.0.0.1:{}", launch::free_port()?);
        let ra = launch::spawn(
            "radio-a",
            8,
            &swarm,
            &["router".into(), "--listen".into(), a.clone()],
        )?;
        let between = proxy::Proxy::start(socket_of(&a)?).await?;
        let rb = launch::spawn(
            "radio-b",
            9,
            &swarm,
            &[
                "router".into(),
                "--listen".into(),
                b.clone(),
                "--connect".into(),
                between.endpoint(),
            ],
        )?;
        let mut links = Vec::new();
        for id in 0..robots {
            let target = if group(id) == 0 { &a } else { &b };
            links.push(proxy::Proxy::start(socket_of(target)?).await?);
        }
        Ok(Radio {
            routers: [ra, rb],
            endpoints: [a, b],
            between,
            links,
        })
    }
}

/// How to start each process of the chaos swarm.
struct Launcher {
    run: String,
    endpoint: String,
    /// Each robot's radio endpoint (its proxy).
    radio: Vec<String>,
    plan: PlanArg,
    bins: PathBuf,
    state_dir: PathBuf,
    spec: ChaosSpec,
    /// Whether frames are real JPEGs for a face service (the face-outage scenario).
    images: bool,
}

impl Launcher {
    fn face(&self) -> anyhow::Result<Proc> {
        let mut args = vec!["serve".to_string()];
        args.extend(launch::common_args(
            &self.run,
            &self.endpoint,
            &self.plan,
            &["--stats-json".into()],
        ));
        launch::spawn("face", 9, &self.bins.join("face-service"), &args)
    }

    fn agent_args(&self, id: usize, body: &str, radio: &str) -> Vec<String> {
        let mut args = launch::common_args(&self.run, body, &self.plan, &["--stats-json".into()]);
        args.extend(launch::agent_speed_args(self.spec.speed));
        args.extend([
            "--id".into(),
            id.to_string(),
            "--state-dir".into(),
            self.state_dir.display().to_string(),
            "--radio-connect".into(),
            radio.to_string(),
        ]);
        args
    }

    fn agent(&self, id: usize) -> anyhow::Result<Proc> {
        let args = self.agent_args(id, &self.endpoint, &self.radio[id]);
        launch::spawn(
            &format!("robot-{id}"),
            id + 1,
            &self.bins.join("robot-agent"),
            &args,
        )
    }

    /// The agent on a host of its own (a network namespace), reaching the swarm at `body` and
    /// `radio` (forwarders on this side of the veth pair).
    fn agent_in(
        &self,
        id: usize,
        host: &netns::LossyHost,
        body: &str,
        radio: &str,
    ) -> anyhow::Result<Proc> {
        let [ip, netns, exec, name] = host.exec();
        let mut args = vec![
            netns,
            exec,
            name,
            self.bins.join("robot-agent").display().to_string(),
        ];
        args.extend(self.agent_args(id, body, radio));
        launch::spawn(
            &format!("robot-{id}"),
            id + 1,
            std::path::Path::new(&ip),
            &args,
        )
    }

    fn world(&self, start_at: f64) -> anyhow::Result<Proc> {
        let mut args = launch::common_args(
            &self.run,
            &self.endpoint,
            &self.plan,
            // Faults are the subject here; perception is real only where a scenario needs the
            // face service.
            &[
                "--stats-json".into(),
                "--perception".into(),
                if self.images { "images" } else { "parametric" }.into(),
            ],
        );
        args.extend(launch::world_args(
            self.spec.robots,
            self.spec.speed,
            self.spec.seed,
            0.0,
        ));
        args.extend(["--start-at".into(), format!("{start_at:.3}")]);
        launch::spawn("world", 0, &self.bins.join("world-service"), &args)
    }

    fn router(&self) -> anyhow::Result<Proc> {
        let args = [
            "router".to_string(),
            "--listen".into(),
            self.endpoint.clone(),
        ];
        launch::spawn("router", 7, &self.bins.join("swarm"), &args)
    }
}

struct Harness {
    spec: ChaosSpec,
    launcher: Launcher,
    radio: Radio,
    /// Sessions on the two radio routers: they watch gossip and inject bad or flooding gossip.
    radio_observers: Vec<zenoh::Session>,
    router: Proc,
    world: Proc,
    agents: Vec<Proc>,
    face: Option<Proc>,
    keys: KeySpace,
    observer: zenoh::Session,
    seen: Arc<Mutex<Seen>>,
}

const SETTLE: Duration = Duration::from_secs(3);
const RECONNECT_LIMIT: Duration = Duration::from_secs(30);

fn p50_max(v: &[f64]) -> (Option<f64>, Option<f64>) {
    if v.is_empty() {
        return (None, None);
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    (Some(s[s.len() / 2]), s.last().copied())
}

impl Harness {
    async fn start(spec: ChaosSpec, images: bool) -> anyhow::Result<Harness> {
        let bins = launch::bin_dir(spec.bin_dir.as_deref())?;
        let swarm = launch::binary(&bins, "swarm")?;
        launch::binary(&bins, "world-service")?;
        launch::binary(&bins, "robot-agent")?;
        let port = launch::free_port()?;
        let endpoint = format!("tcp/127.0.0.1:{port}");
        let run = format!("chaos-{}", std::process::id());
        let state_dir = std::env::temp_dir().join(format!("swarm-{run}-state"));
        let _ = std::fs::remove_dir_all(&state_dir);
        let _ = swarm;
        let router = launch::spawn(
            "router",
            7,
            &bins.join("swarm"),
            &["router".into(), "--listen".into(), endpoint.clone()],
        )?;
        let observer = ZenohArgs {
            connect: vec![endpoint.clone()],
            ..ZenohArgs::default()
        }
        .open()
        .await?;
        let seen = Arc::new(Mutex::new(Seen::default()));
        let input = Arc::new(InputStats::default());
        let keys = KeySpace::new(&run)?;
        let (s1, i1) = (seen.clone(), input.clone());
        observer
            .declare_subscriber(keys.all_beliefs())
            .callback(move |s| {
                if let Some(b) = decode_sample::<Belief>(&s, &i1) {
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
                }
            })
            .background()
            .await
            .map_err(|e| anyhow::anyhow!("observer: {e}"))?;
        let (s2, i2) = (seen.clone(), input.clone());
        observer
            .declare_subscriber(format!("{}/robot/*/pose", keys.prefix()))
            .callback(move |s| {
                if let Some(p) = decode_sample::<PoseReport>(&s, &i2) {
                    let mut seen = s2.lock().expect("seen");
                    *seen.poses.entry(p.robot).or_default() += 1;
                    seen.last
                        .insert(format!("robot-{}", p.robot.0), Instant::now());
                }
            })
            .background()
            .await
            .map_err(|e| anyhow::anyhow!("observer: {e}"))?;
        let (s3, i3) = (seen.clone(), input.clone());
        observer
            .declare_subscriber(keys.clock())
            .callback(move |s| {
                if let Some(c) = decode_sample::<Clock>(&s, &i3) {
                    let mut seen = s3.lock().expect("seen");
                    seen.last.insert("world".into(), Instant::now());
                    seen.clock = c.now;
                }
            })
            .background()
            .await
            .map_err(|e| anyhow::anyhow!("observer: {e}"))?;

        let radio = Radio::start(&bins, spec.robots).await?;
        let mut radio_observers = Vec::new();
        for (g, ep) in radio.endpoints.iter().enumerate() {
            let o = ZenohArgs {
                connect: vec![ep.clone()],
                ..ZenohArgs::default()
            }
            .open()
            .await?;
            let (sg, ig) = (seen.clone(), input.clone());
            o.declare_subscriber(format!("{}/gossip/**", keys.prefix()))
                .callback(move |s| {
                    if let Some(m) = decode_sample::<Gossip>(&s, &ig) {
                        sg.lock().expect("seen").gossip[g].insert(m.sender, Instant::now());
                    }
                })
                .background()
                .await
                .map_err(|e| anyhow::anyhow!("radio observer: {e}"))?;
            radio_observers.push(o);
        }
        let launcher = Launcher {
            radio: radio.links.iter().map(|p| p.endpoint()).collect(),
            run,
            endpoint,
            plan: PlanArg::Builtin("A".into()),
            bins,
            state_dir,
            spec: spec.clone(),
            images,
        };
        let face = if images {
            launch::binary(&launcher.bins, "face-service")?;
            let mut f = launcher.face()?;
            crate::distributed::wait_for_face_service(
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
        Ok(Harness {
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
        })
    }

    fn last_seen(&self, name: &str) -> Option<Instant> {
        self.seen.lock().expect("seen").last.get(name).copied()
    }

    /// Wait until `name` is heard from after `since`; the time it took, in ms.
    async fn heard_after(&self, name: &str, since: Instant) -> Option<f64> {
        while since.elapsed() < RECONNECT_LIMIT {
            if self.last_seen(name).is_some_and(|t| t > since) {
                return Some(since.elapsed().as_secs_f64() * 1000.0);
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        None
    }

    /// Processes of the swarm: the three routers, the world, the agents (and the face service).
    fn processes(&self) -> usize {
        self.agents.len() + 4 + usize::from(self.face.is_some())
    }

    fn alive(&mut self) -> usize {
        let mut n = usize::from(self.world.try_status().is_none())
            + usize::from(self.router.try_status().is_none());
        if let Some(f) = self.face.as_mut() {
            n += usize::from(f.try_status().is_none());
        }
        n += self
            .radio
            .routers
            .iter_mut()
            .map(|r| r.try_status().is_none())
            .filter(|up| *up)
            .count();
        n += self
            .agents
            .iter_mut()
            .map(|a| a.try_status().is_none())
            .filter(|up| *up)
            .count();
        n
    }

    /// Persons whose freshest-ever record no live agent holds (nor anything fresher).
    fn records_lost(&self) -> u64 {
        let seen = self.seen.lock().expect("seen");
        seen.best_ever
            .values()
            .filter(|best| {
                !seen
                    .latest
                    .values()
                    .flatten()
                    .any(|r| r.person == best.person && !r.freshness_cmp(best).is_lt())
            })
            .count() as u64
    }

    async fn kill9(p: &mut Proc) {
        if let Some(pid) = p.pid() {
            // SAFETY: signalling our own child.
            unsafe {
                libc::kill(pid as i32, libc::SIGKILL);
            }
        }
        let _ = p.wait().await;
    }

    async fn agent_crash(&mut self) -> anyhow::Result<FaultRow> {
        let victims: Vec<usize> = (0..self.agents.len()).filter(|i| i % 2 == 1).collect();
        let mut reconnect = Vec::new();
        for &i in &victims {
            Self::kill9(&mut self.agents[i]).await;
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
        for &i in &victims {
            let t = Instant::now();
            self.agents[i] = self.launcher.agent(i)?;
            if let Some(ms) = self.heard_after(&format!("robot-{i}"), t).await {
                reconnect.push(ms);
            }
        }
        self.finish(
            "agent-crash",
            victims.len() as u64,
            self.processes(),
            reconnect,
        )
        .await
    }

    async fn world_crash(&mut self) -> anyhow::Result<FaultRow> {
        Self::kill9(&mut self.world).await;
        tokio::time::sleep(Duration::from_millis(500)).await;
        let resume = self.seen.lock().expect("seen").clock.as_secs_f64();
        let t = Instant::now();
        self.world = self.launcher.world(resume)?;
        let mut reconnect: Vec<f64> = self.heard_after("world", t).await.into_iter().collect();
        // The agents pick up again: each publishes a pose from the new world's sensors.
        for i in 0..self.agents.len() {
            if let Some(ms) = self.heard_after(&format!("robot-{i}"), t).await {
                reconnect.push(ms);
            }
        }
        self.finish("world-crash", 1, self.processes(), reconnect)
            .await
    }

    async fn router_crash(&mut self) -> anyhow::Result<FaultRow> {
        Self::kill9(&mut self.router).await;
        tokio::time::sleep(Duration::from_secs(1)).await;
        let t = Instant::now();
        self.router = self.launcher.router()?;
        let mut reconnect = Vec::new();
        for name in std::iter::once("world".to_string())
            .chain((0..self.agents.len()).map(|i| format!("robot-{i}")))
        {
            if let Some(ms) = self.heard_after(&name, t).await {
                reconnect.push(ms);
            }
        }
        self.finish("router-crash", 1, self.processes(), reconnect)
            .await
    }

    /// When robot `id` is next heard gossiping on radio router `g` after `since`, in ms.
    async fn gossip_after(&self, g: usize, id: usize, since: Instant) -> Option<f64> {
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

    /// Cut the radio links of the odd robots for a while: they keep moving and sensing (their
    /// body link is separate), then gossip again once the links return.
    async fn link_cut(&mut self) -> anyhow::Result<FaultRow> {
        let cut: Vec<usize> = (0..self.agents.len()).filter(|i| i % 2 == 1).collect();
        let poses_before: Vec<u64> = {
            let seen = self.seen.lock().expect("seen");
            cut.iter()
                .map(|i| seen.poses.get(&RobotId(*i as u32)).copied().unwrap_or(0))
                .collect()
        };
        for &i in &cut {
            self.radio.links[i].cut();
        }
        tokio::time::sleep(Duration::from_secs(3)).await;
        {
            let seen = self.seen.lock().expect("seen");
            for (k, &i) in cut.iter().enumerate() {
                let now = seen.poses.get(&RobotId(i as u32)).copied().unwrap_or(0);
                anyhow::ensure!(
                    now > poses_before[k],
                    "robot {i} stopped moving while its radio was cut (poses {} then {now})",
                    poses_before[k]
                );
            }
        }
        let t = Instant::now();
        for &i in &cut {
            self.radio.links[i].restore();
        }
        let mut reconnect = Vec::new();
        for &i in &cut {
            if let Some(ms) = self.gossip_after(group(i), i, t).await {
                reconnect.push(ms);
            }
        }
        self.finish("link-cut", cut.len() as u64, self.processes(), reconnect)
            .await
    }

    /// One agent moved onto a host of its own whose links drop 30 % of packets each way
    /// (iptables in a network namespace) for 10 s: it keeps moving and gossiping through the
    /// loss, and once the loss stops its gossip flows at once. Injected: packets dropped.
    async fn random_loss(&mut self) -> anyhow::Result<FaultRow> {
        let victim = 1.min(self.agents.len() - 1);
        let host = netns::LossyHost::create(std::process::id())?;
        // Forwarders on our end of the veth: to the body router and to the agent's radio link.
        let body =
            proxy::Proxy::start_on(host.host_ip, socket_of(&self.launcher.endpoint)?).await?;
        let radio =
            proxy::Proxy::start_on(host.host_ip, socket_of(&self.launcher.radio[victim])?).await?;
        Self::kill9(&mut self.agents[victim]).await;
        self.agents[victim] =
            self.launcher
                .agent_in(victim, &host, &body.endpoint(), &radio.endpoint())?;
        let t = Instant::now();
        anyhow::ensure!(
            self.heard_after(&format!("robot-{victim}"), t)
                .await
                .is_some(),
            "the agent in its own network namespace was never heard"
        );
        let poses_before = self
            .seen
            .lock()
            .expect("seen")
            .poses
            .get(&RobotId(victim as u32))
            .copied()
            .unwrap_or(0);
        host.set_loss(0.3)?;
        let lossy = Instant::now();
        tokio::time::sleep(Duration::from_secs(10)).await;
        let dropped = host.dropped();
        let (poses_after, gossiped) = {
            let seen = self.seen.lock().expect("seen");
            (
                seen.poses
                    .get(&RobotId(victim as u32))
                    .copied()
                    .unwrap_or(0),
                seen.gossip
                    .iter()
                    .any(|g| g.get(&RobotId(victim as u32)).is_some_and(|at| *at > lossy)),
            )
        };
        host.clear_loss()?;
        let healed = Instant::now();
        let reconnect: Vec<f64> = self
            .gossip_after(group(victim), victim, healed)
            .await
            .into_iter()
            .collect();
        tracing::info!(
            dropped,
            poses = poses_after - poses_before,
            gossiped,
            "random loss over"
        );
        anyhow::ensure!(
            poses_after > poses_before,
            "robot {victim} fell silent under 30 % loss (poses {poses_before} then {poses_after})"
        );
        // Back to its normal host (the records stay in its state dir).
        Self::kill9(&mut self.agents[victim]).await;
        drop((body, radio));
        drop(host);
        self.agents[victim] = self.launcher.agent(victim)?;
        let back = Instant::now();
        self.heard_after(&format!("robot-{victim}"), back).await;
        self.finish("random-loss", dropped, self.processes(), reconnect)
            .await
    }

    /// Slow the radio links of the odd robots (200 ms + up to 100 ms jitter each way) for a while:
    /// gossip still gets through, late.
    async fn slow_link(&mut self) -> anyhow::Result<FaultRow> {
        let slow: Vec<usize> = (0..self.agents.len()).filter(|i| i % 2 == 1).collect();
        for &i in &slow {
            self.radio.links[i].slow(200, 100);
        }
        let t = Instant::now();
        let mut heard = Vec::new();
        for &i in &slow {
            if let Some(ms) = self.gossip_after(group(i), i, t).await {
                heard.push(ms);
            }
        }
        tokio::time::sleep(Duration::from_secs(3)).await;
        for &i in &slow {
            self.radio.links[i].restore();
        }
        // "Reconnect" here: how long until a slowed robot's gossip was heard at all.
        self.finish("slow-link", slow.len() as u64, self.processes(), heard)
            .await
    }

    /// Split the radio network in two (even and odd robots) for a while, then heal it.
    async fn partition(&mut self) -> anyhow::Result<FaultRow> {
        self.radio.between.cut();
        tokio::time::sleep(Duration::from_secs(5)).await;
        let t = Instant::now();
        self.radio.between.restore();
        let mut reconnect = Vec::new();
        // Healed when router A hears an odd robot again and router B an even one.
        if let Some(ms) = self.gossip_after(0, 1, t).await {
            reconnect.push(ms);
        }
        if let Some(ms) = self.gossip_after(1, 0, t).await {
            reconnect.push(ms);
        }
        self.finish("partition", 1, self.processes(), reconnect)
            .await
    }

    /// Garbage on every per-robot key (one subscriber each, so tried = deliveries) and on the
    /// commands; hostile well-formed gossip in every cell of the floor.
    /// Returns the row, the bad inputs tried, and those the face service refused (it answers
    /// each query, so its refusals are counted here rather than from its exit statistics).
    async fn bad_input(&mut self) -> anyhow::Result<(FaultRow, u64, u64)> {
        let keys = KeySpace::new(&self.launcher.run)?;
        let mut noise = Noise::new(self.spec.seed);
        let mut tried = 0u64;
        // Blocking congestion control: every bad input is delivered, so tried = received.
        let put = |k: String, v: Vec<u8>| {
            let s = self.observer.clone();
            async move {
                s.put(k, v)
                    .congestion_control(zenoh::qos::CongestionControl::Block)
                    .await
                    .map_err(|e| anyhow::anyhow!("{e}"))
            }
        };
        for r in 0..self.agents.len() as u32 {
            let id = RobotId(r);
            let reading = SensorReading {
                robot: id,
                at: SimTime(0),
                pose: Pose::default(),
                lidar: LidarScan::default(),
                imu: Imu::default(),
            };
            let frame = CameraFrame {
                robot: id,
                frame_id: 0,
                taken_at: SimTime(0),
                jpeg: vec![],
                identities: None,
            };
            let cmd = protocol::Command {
                robot: id,
                at: SimTime(0),
                velocity: Velocity::STOP,
            };
            for (k, batch) in [
                (keys.sensors(id), garbage::malformed(&reading, &mut noise)),
                (keys.camera(id), garbage::malformed(&frame, &mut noise)),
                (keys.cmd(id), garbage::malformed(&cmd, &mut noise)),
            ] {
                for b in batch {
                    put(k.clone(), b).await?;
                    tried += 1;
                }
            }
        }
        let mut hostile = 0u64;
        for cx in -1..=4 {
            for cy in -3..=3 {
                let at = Pose::new(cx as f64 * 2.5 + 1.2, cy as f64 * 2.5 + 1.2, 0.0);
                for g in garbage::hostile_gossip(at) {
                    // Gossip travels on the radio network: inject it into both halves.
                    for o in &self.radio_observers {
                        o.put(keys.gossip(Cell { cx, cy }), encode(&g))
                            .congestion_control(zenoh::qos::CongestionControl::Block)
                            .await
                            .map_err(|e| anyhow::anyhow!("{e}"))?;
                        hostile += 1;
                    }
                }
            }
        }
        // The face service's queryable: malformed requests, and well-formed ones whose JPEG is
        // broken or empty. Each must get an error reply, never a crash or a made-up face.
        let mut face_refused = 0u64;
        if self.face.is_some() {
            let request = IdentifyRequest {
                robot: RobotId(0),
                frame_id: 0,
                jpeg: vec![0xff, 0xd8, 0xff, 0xe0, 0, 16, b'J', b'F', b'I', b'F'],
            };
            let mut queries = garbage::malformed(&request, &mut noise);
            queries.push(encode(&IdentifyRequest {
                jpeg: Vec::new(),
                ..request.clone()
            }));
            queries.push(encode(&request));
            for q in queries {
                tried += 1;
                let replies = self
                    .observer
                    .get(keys.face_identify())
                    .payload(q)
                    .timeout(Duration::from_secs(5))
                    .await
                    .map_err(|e| anyhow::anyhow!("{e}"))?;
                if let Ok(reply) = replies.recv_async().await {
                    face_refused += u64::from(reply.result().is_err());
                }
            }
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
        let row = self
            .finish("bad-input", tried + hostile, self.processes(), vec![])
            .await?;
        Ok((row, tried, face_refused))
    }

    /// Ten times the normal gossip rate from phantom robots next to each real one (old records
    /// of real people: they must never win), and ten times the camera rate.
    async fn overload(&mut self) -> anyhow::Result<FaultRow> {
        let keys = KeySpace::new(&self.launcher.run)?;
        let people = ["alice", "bob", "carol", "dave"];
        let start = Instant::now();
        let mut sent = 0u64;
        // One wall second of flooding = `speed` simulated seconds x 10 messages each.
        let per_robot = (10.0 * self.spec.speed).ceil() as u64;
        for k in 0..per_robot {
            for cx in -1..=4 {
                for cy in -3..=3 {
                    let g = Gossip {
                        sender: RobotId(5_000 + k as u32),
                        sender_pose: Pose::new(cx as f64 * 2.5 + 1.2, cy as f64 * 2.5 + 1.2, 0.0),
                        sent_at: SimTime(0),
                        records: people
                            .iter()
                            .map(|p| Record {
                                person: (*p).into(),
                                location: LocationId(1),
                                seen_at: SimTime(0),
                                seen_by: RobotId(5_000),
                            })
                            .collect(),
                    };
                    for o in &self.radio_observers {
                        o.put(keys.gossip(Cell { cx, cy }), encode(&g))
                            .await
                            .map_err(|e| anyhow::anyhow!("{e}"))?;
                    }
                    sent += 1;
                }
            }
            for r in 0..self.agents.len() as u32 {
                let f = CameraFrame {
                    robot: RobotId(r),
                    frame_id: 1_000_000 + k,
                    taken_at: SimTime(0),
                    jpeg: vec![],
                    identities: Some(vec![]),
                };
                self.observer
                    .put(keys.camera(RobotId(r)), encode(&f))
                    .await
                    .map_err(|e| anyhow::anyhow!("{e}"))?;
                sent += 1;
            }
            if start.elapsed() > Duration::from_secs(5) {
                break;
            }
        }
        self.finish("overload", sent, self.processes(), vec![])
            .await
    }

    /// The face service down for 30 simulated seconds: agents keep gossiping (their radio is
    /// heard during the outage), no sighting is made, and identification resumes once it is
    /// back. Reconnect: from the restart until the first new sighting.
    async fn face_outage(&mut self) -> anyhow::Result<(FaultRow, u64)> {
        let Some(face) = self.face.as_mut() else {
            anyhow::bail!("face-outage needs the harness started with a face service");
        };
        Self::kill9(face).await;
        let down_at = self.seen.lock().expect("seen").clock;
        let cut = Instant::now();
        tokio::time::sleep(Duration::from_secs_f64(FACE_OUTAGE_SIM_S / self.spec.speed)).await;
        // Every robot was heard on the radio while the service was down.
        let gossiping = (0..self.agents.len())
            .filter(|&id| {
                let seen = self.seen.lock().expect("seen");
                seen.gossip
                    .iter()
                    .any(|g| g.get(&RobotId(id as u32)).is_some_and(|t| *t > cut))
            })
            .count();
        let up_at = self.seen.lock().expect("seen").clock;
        let mut face = self.launcher.face()?;
        crate::distributed::wait_for_face_service(
            &self.observer,
            &self.keys,
            std::slice::from_mut(&mut face),
        )
        .await?;
        self.face = Some(face);
        let restarted = Instant::now();
        let resumed_at = self.seen.lock().expect("seen").clock;
        let mut reconnect = Vec::new();
        while restarted.elapsed() < RECONNECT_LIMIT {
            let fresh = self
                .seen
                .lock()
                .expect("seen")
                .sightings
                .range((resumed_at, RobotId(0))..)
                .next()
                .is_some();
            if fresh {
                reconnect.push(restarted.elapsed().as_secs_f64() * 1000.0);
                break;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        // Stamped strictly inside the outage (a frame identified just before the kill may land
        // at its start).
        let during = self
            .seen
            .lock()
            .expect("seen")
            .sightings
            .iter()
            .filter(|(at, _)| *at > down_at.plus_ms(1000) && *at < up_at)
            .count() as u64;
        tracing::info!(
            gossiping,
            robots = self.agents.len(),
            during,
            "face outage over"
        );
        anyhow::ensure!(
            gossiping == self.agents.len(),
            "only {gossiping} of {} robots gossiped while the face service was down",
            self.agents.len()
        );
        let row = self
            .finish("face-outage", 1, self.processes(), reconnect)
            .await?;
        Ok((row, during))
    }

    async fn finish(
        &mut self,
        fault: &str,
        injected: u64,
        processes: usize,
        reconnect: Vec<f64>,
    ) -> anyhow::Result<FaultRow> {
        tokio::time::sleep(SETTLE).await;
        let (p50, max) = p50_max(&reconnect);
        let survived = self.alive();
        Ok(FaultRow {
            fault: fault.into(),
            injected,
            processes,
            survived,
            reconnect_ms_p50: p50,
            reconnect_ms_max: max,
            records_lost: self.records_lost(),
        })
    }

    /// Stop everything; the rejection counters of the processes that stopped gracefully, and the
    /// worst agent's gossip merge wait (p99, max) in ms.
    async fn stop(mut self) -> (u64, f64, f64, u64) {
        let mut procs: Vec<&mut Proc> = self.agents.iter_mut().collect();
        procs.push(&mut self.world);
        if let Some(f) = self.face.as_mut() {
            procs.push(f);
        }
        launch::stop_all(procs, Duration::from_secs(5)).await;
        let _ = self.router.stop(Duration::from_secs(2)).await;
        for r in self.radio.routers.iter_mut() {
            let _ = r.stop(Duration::from_secs(2)).await;
        }
        let (mut rejected, mut p99, mut max, mut face_failed) = (0u64, 0u64, 0u64, 0u64);
        for p in self.agents.iter().chain(std::iter::once(&self.world)) {
            if let Some(v) = p
                .stdout_lines()
                .iter()
                .rev()
                .find_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
            {
                rejected += v["messages_rejected"].as_u64().unwrap_or(0)
                    + v["commands_rejected"].as_u64().unwrap_or(0);
                p99 = p99.max(v["gossip_wait_us_p99"].as_u64().unwrap_or(0));
                max = max.max(v["gossip_wait_us_max"].as_u64().unwrap_or(0));
                face_failed += v["identify_failures"].as_u64().unwrap_or(0);
            }
        }
        let _ = std::fs::remove_dir_all(&self.launcher.state_dir);
        (
            rejected,
            p99 as f64 / 1000.0,
            max as f64 / 1000.0,
            face_failed,
        )
    }
}

pub async fn run(spec: ChaosSpec) -> anyhow::Result<ChaosReport> {
    for s in &spec.only {
        anyhow::ensure!(
            SCENARIOS.contains(&s.as_str()),
            "unknown scenario {s:?}; known: {}",
            SCENARIOS.join(", ")
        );
    }
    let wanted = |s: &str| spec.only.is_empty() || spec.only.iter().any(|o| o == s);
    let images = wanted("face-outage");
    if images {
        crate::provisioning::ensure_default_pool()?;
    }
    let mut h = Harness::start(spec.clone(), images).await?;
    let mut during_outage = None;
    let mut face_refused = 0;
    let mut faults = Vec::new();
    let mut tried = 0;
    let outcome: anyhow::Result<()> = async {
        if wanted("agent-crash") {
            faults.push(h.agent_crash().await?);
        }
        if wanted("world-crash") {
            faults.push(h.world_crash().await?);
        }
        if wanted("router-crash") {
            faults.push(h.router_crash().await?);
        }
        if wanted("link-cut") {
            faults.push(h.link_cut().await?);
        }
        if wanted("random-loss") {
            match netns::unavailable() {
                None => faults.push(h.random_loss().await?),
                Some(why) if spec.only.is_empty() => {
                    tracing::warn!("skipping random-loss: {why}");
                }
                Some(why) => anyhow::bail!("random-loss: {why}"),
            }
        }
        if wanted("slow-link") {
            faults.push(h.slow_link().await?);
        }
        if wanted("partition") {
            faults.push(h.partition().await?);
        }
        if wanted("bad-input") {
            let (row, t, refused) = h.bad_input().await?;
            tried = t;
            face_refused = refused;
            faults.push(row);
        }
        if wanted("overload") {
            faults.push(h.overload().await?);
        }
        if wanted("face-outage") {
            let (row, during) = h.face_outage().await?;
            during_outage = Some(during);
            faults.push(row);
        }
        Ok(())
    }
    .await;
    let (rejected, wait_p99, wait_max, face_failed) = h.stop().await;
    outcome?;
    Ok(ChaosReport {
        faults,
        bad_inputs_tried: tried,
        bad_inputs_rejected: rejected + face_refused,
        gossip_merge_wait_ms_p99: wait_p99,
        gossip_merge_wait_ms_max: wait_max,
        face_queries_failed: images.then_some(face_failed),
        sightings_during_face_outage: during_outage,
    })
}

pub fn table(r: &ChaosReport) -> String {
    let ms = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:.0}"));
    let mut s = String::from("| fault | injected | processes | survived | reconnect ms p50 | reconnect ms max | records lost |\n|---|---:|---:|---:|---:|---:|---:|\n");
    for f in &r.faults {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            f.fault,
            f.injected,
            f.processes,
            f.survived,
            ms(f.reconnect_ms_p50),
            ms(f.reconnect_ms_max),
            f.records_lost
        );
    }
    s += &format!(
        "\nbad inputs: {} tried, {} rejected\n",
        r.bad_inputs_tried, r.bad_inputs_rejected
    );
    if let (Some(failed), Some(during)) = (r.face_queries_failed, r.sightings_during_face_outage) {
        s += &format!(
            "face outage: {failed} identification queries given up on (backoff), {during} sightings while the service was down\n"
        );
    }
    s += &format!(
        "gossip merge wait in the agents' inbox (worst agent, whole run): p99 {:.2} ms, max {:.2} ms\n",
        r.gossip_merge_wait_ms_p99, r.gossip_merge_wait_ms_max
    );
    s
}
