//! `swarm bench net` and `swarm bench keepup`: Zenoh costs on loopback, and how fast the
//! distributed swarm can run before the world falls behind.

use crate::procs::child as launch;
use crate::procs::distributed::{self, RunSpec};
use anyhow::Context;
use protocol::{Gossip, LocationId, Pose, Record, RobotId, SimTime};
use serde::Serialize;
use std::time::{Duration, Instant};
use swarm_zenoh::ZenohSession;
use swarm_zenoh::{Mode, ZenohArgs};

#[derive(Debug, Serialize)]
pub struct NetBench {
    pub gossip_bytes: usize,
    /// Bytes a record costs in a gossip message (names, stamps, and its signature if signed).
    pub bytes_per_record: f64,
    pub round_trips: usize,
    pub one_way_us_p50: f64,
    pub one_way_us_p99: f64,
    /// Per robot, at one gossip message per period: what a robot sends.
    pub gossip_sent_msgs_per_s: f64,
    pub gossip_sent_bytes_per_s: f64,
}

/// A gossip message as robots send it: all records of `people` persons.
pub fn sample_gossip(people: usize) -> Gossip {
    Gossip {
        sender: RobotId(7),
        sender_pose: Pose::new(3.2, 1.1, 0.4),
        sent_at: SimTime(123_456),
        records: (0..people)
            .map(|i| Record {
                person: format!("person-{i}").as_str().into(),
                location: LocationId(i as u16),
                seen_at: SimTime(120_000 + i as u64),
                seen_by: RobotId(i as u32),
                signature: None,
            })
            .collect(),
    }
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    sorted[((q * (sorted.len() - 1) as f64).round() as usize).min(sorted.len() - 1)]
}

/// Ping-pong of gossip-sized messages between two client sessions through a router on loopback.
pub async fn net(
    round_trips: usize,
    people: usize,
    gossip_period_s: f64,
) -> anyhow::Result<NetBench> {
    let port = launch::free_port()?;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let _router = ZenohArgs {
        mode: Some(Mode::Router),
        listen: vec![endpoint.clone()],
        ..ZenohArgs::default()
    }
    .open()
    .await?;
    let client = || ZenohArgs {
        connect: vec![endpoint.clone()],
        ..ZenohArgs::default()
    };
    let (a, b) = (client().open().await?, client().open().await?);
    let gossip = sample_gossip(people);
    ping_pong(&a, &b, &gossip, round_trips, gossip_period_s).await
}

/// The plain and the secure swarm's gossip, measured in one run.
#[derive(Debug, Serialize)]
pub struct SecureNetBench {
    pub plain: NetBench,
    /// Mutual TLS 1.3 over QUIC through a router with the swarm's access control, every record
    /// signed (ed25519).
    pub secure: NetBench,
    pub one_way_p50_ratio: f64,
    pub one_way_p99_ratio: f64,
    pub bytes_per_record_ratio: f64,
    /// What signing one sighting and verifying one record cost, microseconds (mean).
    pub sign_us: f64,
    pub verify_us: f64,
}

/// [`net`] again over the secure swarm, beside `plain` (measured just before, same machine).
pub async fn secure_vs_plain(
    plain: NetBench,
    round_trips: usize,
    people: usize,
    gossip_period_s: f64,
) -> anyhow::Result<SecureNetBench> {
    let dir = std::env::temp_dir().join(format!("swarm-bench-certs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    crate::secure::make_certs(
        &dir,
        &crate::secure::identities(2),
        &[],
        crate::secure::DEFAULT_DAYS,
    )?;
    let result = async {
        let port = launch::free_port()?;
        let (_router, endpoint) = launch::open_router(port, Some(&dir), 2).await?;
        let client = |name: &str| ZenohArgs {
            connect: vec![endpoint.clone()],
            secure: Some(swarm_zenoh::secure::CertDir::of(&dir, name).0),
            identity: Some(name.into()),
            ..ZenohArgs::default()
        };
        let (a, b) = (
            client("robot-0").open().await?,
            client("robot-1").open().await?,
        );
        let certs = swarm_zenoh::secure::CertDir::of(&dir, "robot-0");
        let (signer, keys) = certs.sighting(RobotId(0))?;
        let mut gossip = sample_gossip(people);
        let t = Instant::now();
        for r in gossip.records.iter_mut() {
            r.seen_by = RobotId(0);
            signer.sign(r);
        }
        let sign_us = t.elapsed().as_secs_f64() * 1e6 / people.max(1) as f64;
        let t = Instant::now();
        let valid = gossip.records.iter().filter(|r| keys.verify(r)).count();
        let verify_us = t.elapsed().as_secs_f64() * 1e6 / people.max(1) as f64;
        anyhow::ensure!(valid == people, "a freshly signed record did not verify");
        let secure = ping_pong(&a, &b, &gossip, round_trips, gossip_period_s).await?;
        Ok(SecureNetBench {
            one_way_p50_ratio: secure.one_way_us_p50 / plain.one_way_us_p50,
            one_way_p99_ratio: secure.one_way_us_p99 / plain.one_way_us_p99,
            bytes_per_record_ratio: secure.bytes_per_record / plain.bytes_per_record,
            plain,
            secure,
            sign_us,
            verify_us,
        })
    }
    .await;
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// Robot 0 pings robot 1 on a gossip cell, robot 1 echoes on another (keys any robot of a secure
/// swarm may use); one-way time is half the round trip.
async fn ping_pong(
    a: &zenoh::Session,
    b: &zenoh::Session,
    gossip: &Gossip,
    round_trips: usize,
    gossip_period_s: f64,
) -> anyhow::Result<NetBench> {
    let keys = protocol::KeySpace::new("bench")?;
    let (ping, pong) = (
        keys.gossip(protocol::Cell { cx: 0, cy: 0 }),
        keys.gossip(protocol::Cell { cx: 1, cy: 0 }),
    );
    let payload = protocol::encode(gossip);
    let people = gossip.records.len();
    let zerr = |e: zenoh::Error| anyhow::anyhow!("{e}");
    // B echoes pings back as pongs.
    let (b2, pong2) = (b.clone(), pong.clone());
    let _echo = b
        .declare_subscriber(&ping)
        .callback(move |s| {
            let _ = zenoh::Wait::wait(b2.put(&pong2, s.payload().clone()));
        })
        .await
        .map_err(zerr)?;
    let pongs = a.declare_subscriber(&pong).await.map_err(zerr)?;
    // Warm up until the routes exist.
    let warm_until = Instant::now() + Duration::from_secs(5);
    loop {
        a.put(&ping, payload.clone()).await.map_err(zerr)?;
        if tokio::time::timeout(Duration::from_millis(100), pongs.recv_async())
            .await
            .is_ok()
        {
            break;
        }
        anyhow::ensure!(Instant::now() < warm_until, "no echo through the router");
    }
    // Late warm-up pongs must not be taken for answers to the measured pings.
    tokio::time::sleep(Duration::from_millis(300)).await;
    while pongs.try_recv().ok().flatten().is_some() {}
    let mut one_way = Vec::with_capacity(round_trips);
    for _ in 0..round_trips {
        let t = Instant::now();
        a.put(&ping, payload.clone()).await.map_err(zerr)?;
        tokio::time::timeout(Duration::from_secs(2), pongs.recv_async())
            .await
            .map_err(|_| anyhow::anyhow!("a pong was lost"))?
            .map_err(zerr)?;
        one_way.push(t.elapsed().as_secs_f64() * 1e6 / 2.0);
    }
    one_way.sort_by(f64::total_cmp);
    Ok(NetBench {
        gossip_bytes: payload.len(),
        bytes_per_record: payload.len() as f64 / people.max(1) as f64,
        round_trips,
        one_way_us_p50: percentile(&one_way, 0.5),
        one_way_us_p99: percentile(&one_way, 0.99),
        gossip_sent_msgs_per_s: 1.0 / gossip_period_s,
        gossip_sent_bytes_per_s: payload.len() as f64 / gossip_period_s,
    })
}

#[derive(Debug, Serialize)]
pub struct KeepUp {
    pub robots: usize,
    /// Copies of environment A the swarm ran on.
    pub floor_copies: usize,
    pub target_speed: f64,
    pub achieved_speed: f64,
    pub late_ticks: u64,
    pub max_lag_ms: f64,
    /// Commands the world received per robot per tick: below 1, agents answer late or not at all
    /// (a robot whose command is older than the timeout stops).
    pub command_ratio: f64,
    /// Gossip messages an agent received per simulated second (its 3x3 cells; the fan-out a
    /// dense swarm pays for), mean over the agents.
    pub gossip_heard_per_sim_s: f64,
    /// Per agent, mean over the agents: peak RSS, and CPU ms per simulated second.
    pub agent_rss_mb: f64,
    pub agent_cpu_ms_per_sim_s: f64,
    /// CPU cores all agents together kept busy over the run's wall time.
    pub agents_cores: f64,
    /// ... the `swarm` process, which hosts the router (and the run's collector), and the world.
    pub router_cores: f64,
    pub world_cores: f64,
    pub keeps_up: bool,
    /// What stopped it, when it did not keep up.
    pub limit: Option<String>,
}

/// A folder for the tiled plans the child processes read, removed when dropped.
struct PlanDir(std::path::PathBuf);

impl Drop for PlanDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn tempdir_for_plans() -> anyhow::Result<PlanDir> {
    let dir = std::env::temp_dir().join(format!("swarm-keepup-plans-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    // Absolute, so children started in other folders find it whatever TMPDIR says.
    let dir =
        std::fs::canonicalize(&dir).with_context(|| format!("cannot resolve {}", dir.display()))?;
    Ok(PlanDir(dir))
}

/// Environment A, or `copies` of it side by side written where every process can read it.
fn tiled_plan(dir: &std::path::Path, copies: usize) -> anyhow::Result<swarm_files::PlanSource> {
    let a = swarm_files::PlanSource::Builtin("A".into());
    if copies <= 1 {
        return Ok(a);
    }
    let tiled = protocol::tiled(&a.read()?, copies).map_err(anyhow::Error::msg)?;
    let path = dir.join(format!("A-x{copies}.toml"));
    let text = toml::to_string(&tiled).context("writing the tiled plan")?;
    std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(swarm_files::PlanSource::File(path))
}

/// Distributed runs of `wall_seconds` each at increasing speeds, per swarm size, until the world
/// no longer reaches 95 % of its target or the agents no longer answer 80 % of the ticks (with
/// the 1 s command timeout, no robot then ever stops for want of a command).
pub async fn keepup(
    sizes: &[usize],
    speeds: &[f64],
    wall_seconds: f64,
    robots_per_copy: usize,
    bin_dir: Option<std::path::PathBuf>,
) -> anyhow::Result<Vec<KeepUp>> {
    anyhow::ensure!(robots_per_copy > 0, "--robots-per-copy must be at least 1");
    let plans = tempdir_for_plans()?;
    let mut parametric_world: world_service::cli::WorldArgs = swarm_args::defaults()?;
    parametric_world.sim.perception = world_service::PerceptionKind::Parametric;
    let mut rows = Vec::new();
    for &robots in sizes {
        let copies = robots.div_ceil(robots_per_copy).max(1);
        let plan_arg = tiled_plan(&plans.0, copies)?;
        let plan = plan_arg.load()?;
        for &speed in speeds {
            let spec = RunSpec {
                plan: plan.clone(),
                plan_arg: plan_arg.clone(),
                robots,
                duration_s: (speed * wall_seconds).round().max(1.0),
                speed,
                seed: 1,
                run_name: format!("keepup-{}-{robots}-{}", std::process::id(), speed as u64),
                router_port: 0,
                bin_dir: bin_dir.clone(),
                // The network is measured, not perception: no model files needed.
                world: parametric_world.clone(),
                agent: swarm_args::defaults()?,
                geometry: protocol::PlanGeometry::default(),
                face_services: 0,
                viewer: None,
                range: 2.5,
                secure: None,
                progress: false,
            };
            let cpu_before = swarm_zenoh::own_cpu_seconds();
            let out = distributed::run(&spec).await?;
            let router_cpu_s = swarm_zenoh::own_cpu_seconds() - cpu_before;
            let row = keepup_row(&out, robots, copies, speed, router_cpu_s)?;
            tracing::info!(?row, "keep-up point");
            let stop = !row.keeps_up;
            rows.push(row);
            if stop {
                break;
            }
        }
    }
    Ok(rows)
}

/// One size and speed's row: what the world achieved, the agents' commands per tick, and where
/// the time went.
fn keepup_row(
    out: &distributed::RunOutput,
    robots: usize,
    copies: usize,
    speed: f64,
    router_cpu_s: f64,
) -> anyhow::Result<KeepUp> {
    let world = out
        .process_stats
        .iter()
        .find(|(n, _)| n == "world")
        .map(|(_, v)| v.clone())
        .ok_or_else(|| anyhow::anyhow!("the world reported no statistics"))?;
    let sim = world["sim_seconds"].as_f64().unwrap_or(0.0);
    let wall = world["wall_seconds"].as_f64().unwrap_or(f64::INFINITY);
    let achieved = sim / wall;
    let ticks = world["ticks"].as_f64().unwrap_or(0.0).max(1.0);
    let command_ratio =
        world["commands_received"].as_f64().unwrap_or(0.0) / (ticks * robots as f64);
    let agents: Vec<&serde_json::Value> = out
        .process_stats
        .iter()
        .filter(|(n, _)| n.starts_with("robot-"))
        .map(|(_, v)| v)
        .collect();
    let mean = |k: &str| {
        agents.iter().filter_map(|v| v[k].as_f64()).sum::<f64>() / agents.len().max(1) as f64
    };
    let agents_cpu_s: f64 = agents.iter().filter_map(|v| v["cpu_s"].as_f64()).sum();
    // Over the world's run (the part that must keep up), not the starting and stopping.
    let agents_cores = agents_cpu_s / wall.max(1e-9);
    let router_cores = router_cpu_s / wall.max(1e-9);
    let world_cores = world["cpu_s"].as_f64().unwrap_or(0.0) / wall.max(1e-9);
    let keeps_up = achieved >= 0.95 * speed && command_ratio >= 0.8;
    let limit =
        (!keeps_up).then(|| limit_of(agents_cores, router_cores, world_cores, command_ratio));
    let gossip_heard = agents
        .iter()
        .filter_map(|v| v["brain"]["gossip_received"].as_f64())
        .sum::<f64>()
        / agents.len().max(1) as f64
        / sim.max(1e-9);
    Ok(KeepUp {
        robots,
        floor_copies: copies,
        gossip_heard_per_sim_s: gossip_heard,
        target_speed: speed,
        achieved_speed: achieved,
        late_ticks: world["late_ticks"].as_u64().unwrap_or(0),
        max_lag_ms: world["max_lag_ms"].as_f64().unwrap_or(0.0),
        command_ratio,
        agent_rss_mb: mean("peak_rss_mb"),
        agent_cpu_ms_per_sim_s: mean("cpu_ms_per_sim_s"),
        agents_cores,
        router_cores,
        world_cores,
        keeps_up,
        limit,
    })
}

/// Why a point did not keep up: the CPU, the agents' scheduling, or the world's own tick.
fn limit_of(agents_cores: f64, router_cores: f64, world_cores: f64, command_ratio: f64) -> String {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    if agents_cores + router_cores + world_cores >= 0.75 * cores {
        format!(
            "CPU: agents {agents_cores:.2} + router {router_cores:.2} + world {world_cores:.2} of {cores} cores"
        )
    } else if command_ratio < 0.8 {
        "the agents' commands came late with CPU to spare (scheduling)".into()
    } else {
        "the world's tick (its publish fan-out) fell behind".into()
    }
}

/// `swarm bench keepup`'s rows as a Markdown table.
pub fn keepup_table(rows: &[KeepUp]) -> String {
    let mut s = String::from(
        "| robots | floor copies | target speed | achieved | late ticks | max lag ms | commands / tick / robot | gossip heard / agent / sim s | agent RSS MB | agent CPU ms / sim s | agents' cores | router cores | world cores | keeps up |\n\
         |---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for r in rows {
        s += &format!(
            "| {} | {} | {} | {:.1} | {} | {:.0} | {:.2} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} | {} |\n",
            r.robots,
            r.floor_copies,
            r.target_speed,
            r.achieved_speed,
            r.late_ticks,
            r.max_lag_ms,
            r.command_ratio,
            r.gossip_heard_per_sim_s,
            r.agent_rss_mb,
            r.agent_cpu_ms_per_sim_s,
            r.agents_cores,
            r.router_cores,
            r.world_cores,
            r.limit.as_deref().map_or("yes".to_string(), |l| format!("no: {l}"))
        );
    }
    s
}
