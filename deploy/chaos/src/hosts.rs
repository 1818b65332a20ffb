//! host-partition: the swarm spread over three hosts (network namespaces on one LAN, see
//! [`super::lan`]), each started as a user with three machines would start it, `swarm up
//! --file host-K.toml` with a `[host]` section: its own router meshed with the others', its own
//! robots, the world on host 0. Host 2 is then cut off the LAN (every packet dropped, 15 s, past
//! Zenoh's 10 s lease), reconnected, and the history checker must find every sighting made up
//! to then in every robot on every host within 20 gossip periods.
//!
//! secure-host-partition is the same over QUIC with mutual TLS and the access control: one CA,
//! `swarm certs --host` with the three addresses, each host handed only its identities'
//! folders ([`super::hosts_certs`]), the robots of all hosts on one run nonce.
//!
//! The world runs on host 0, so host 2's robots have no body while cut off (no sensors reach
//! them): what the partition tests is the routers' mesh losing a host and finding it again, and
//! the records made on the other side reaching it afterwards.

use super::history::History;
use super::lan::Lan;
use super::report::FaultRow;
use super::ChaosSpec;
use super::Scenario;
use protocol::{Belief, Clock, KeySpace, RobotId, SimTime};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use swarm_supervise::child;
use swarm_supervise::recipe::{ProcArgs, ProcSpec};
use swarm_zenoh::ZenohSession;
use swarm_zenoh::{subscribe, InputStats, ZenohArgs};

const HOSTS: usize = 3;
const ROBOTS_PER_HOST: usize = 2;
/// The host cut off, and for how long.
const VICTIM: usize = 2;
const CUT_FOR: Duration = Duration::from_secs(15);
const PORT: u16 = 7447;
const WAIT_LIMIT: Duration = Duration::from_secs(60);

fn robots_of(k: usize) -> Vec<usize> {
    (k * ROBOTS_PER_HOST..(k + 1) * ROBOTS_PER_HOST).collect()
}

/// What every host's file shares.
struct HostRun<'a> {
    lan: &'a Lan,
    run: String,
    speed: f64,
    seed: u64,
    dir: PathBuf,
    no_merge: bool,
    /// Each host's certificate folder (secure-host-partition), and the run's nonce.
    certs: Option<(Vec<PathBuf>, String)>,
}

/// The identities host `k` runs: its router, its robots, the world on host 0.
fn identities_of(k: usize) -> Vec<String> {
    let mut names = vec!["router".to_string()];
    names.extend((k == 0).then(|| "world".to_string()));
    names.extend(robots_of(k).iter().map(|id| format!("robot-{id}")));
    names
}

/// Host `k`'s compose file: what the user of host `k` would write.
fn host_file(k: usize, h: &HostRun) -> anyhow::Result<String> {
    let (lan, run, speed, seed, dir, no_merge) =
        (h.lan, &h.run, h.speed, h.seed, &h.dir, h.no_merge);
    let mut world_flags: world_service::cli::WorldArgs = swarm_args::defaults()?;
    world_flags.sim.perception = world_service::PerceptionKind::Parametric;
    let mut robot_flags: robot_agent::cli::AgentArgs = swarm_args::defaults()?;
    robot_flags.history_dir = Some(dir.join("history"));
    robot_flags.brain.range = 100.0;
    // The sabotage: the cut-off host's robots ignore all gossip, so what the others saw never
    // reaches them after the heal (the checker must say so).
    robot_flags.chaos_drop_gossip = no_merge && k == VICTIM;
    // Secure: one nonce for the robots of every host, or each refuses the others' sightings.
    robot_flags.run_nonce = h.certs.as_ref().map(|(_, nonce)| nonce.clone());
    let trust = match &h.certs {
        Some((folders, _)) => format!("secure = \"{}\"\n", folders[k].display()),
        None => String::new(),
    };
    let insecure = if h.certs.is_some() {
        ""
    } else {
        "# The LAN exists only between this test's namespaces.\ninsecure = true\n"
    };
    let toml_list = |words: Vec<String>| -> String {
        let quoted: Vec<String> = words.iter().map(|w| format!("{w:?}")).collect();
        format!("[{}]", quoted.join(", "))
    };
    // Each host connects to the hosts before it: the links are two-way, so that is a full mesh.
    let peers: Vec<String> = (0..k)
        .map(|j| format!("\"{}:{PORT}\"", lan.hosts[j].1))
        .collect();
    let ids: Vec<String> = robots_of(k).iter().map(usize::to_string).collect();
    Ok(format!(
        "run = \"{run}\"\nenv = \"A\"\nrobots = {robots}\nspeed = {speed}\nseed = {seed}\n\
         router_port = {PORT}\nrestart = \"on-failure\"\nmax_restarts = 3\n\
         state_dir = \"{state}\"\n{trust}\n\
         [world]\nargs = {world_args}\n\n\
         [robot]\nargs = {robot_args}\n\n\
         [host]\naddress = \"{address}\"\npeers = [{peers}]\nrobot_ids = [{ids}]\nworld = {world}\n\
         {insecure}",
        robots = HOSTS * ROBOTS_PER_HOST,
        state = dir.join("state").display(),
        world_args = toml_list(world_flags.to_args()?),
        robot_args = toml_list(robot_flags.to_args()?),
        address = lan.hosts[k].1,
        peers = peers.join(", "),
        ids = ids.join(", "),
        world = k == 0,
    ))
}

/// host-partition (`secure`: secure-host-partition).
pub(super) async fn run(spec: &ChaosSpec, secure: bool) -> anyhow::Result<FaultRow> {
    let bins = child::bin_dir(spec.bin_dir.as_deref())?;
    let swarm = child::binary(&bins, "swarm")?;
    let lan = Lan::create(std::process::id() + 7 + u32::from(secure), HOSTS)?;
    let run = format!("hosts-{}", std::process::id());
    let dir = std::env::temp_dir().join(format!("swarm-{run}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)?;
    let certs = if secure {
        let addresses: Vec<String> = lan.hosts.iter().map(|h| h.1.to_string()).collect();
        let needed: Vec<Vec<String>> = (0..HOSTS).map(identities_of).collect();
        let foreign = spec.sabotaged(super::Sabotage::ForeignCa).then_some(VICTIM);
        Some(super::hosts_certs::hand_out(
            &dir.join("certs"),
            &addresses,
            HOSTS * ROBOTS_PER_HOST,
            &needed,
            foreign,
        )?)
    } else {
        None
    };
    let h = HostRun {
        lan: &lan,
        run: run.clone(),
        speed: spec.speed,
        seed: spec.seed,
        dir: dir.clone(),
        no_merge: spec.sabotaged(super::Sabotage::NoMerge),
        certs: certs.as_ref().map(|c| {
            (
                c.per_host.clone(),
                format!("{:016x}", rand::random::<u64>()),
            )
        }),
    };
    let mut ups = Vec::new();
    for k in 0..HOSTS {
        let file = dir.join(format!("host-{k}.toml"));
        std::fs::write(&file, host_file(k, &h)?)?;
        let up = ProcSpec::new(
            format!("host-{k}"),
            20 + k,
            swarm.clone(),
            ProcArgs::Swarm(vec![
                "up".into(),
                "--file".into(),
                file.display().to_string(),
                "--no-viewer".into(),
                "--bin-dir".into(),
                bins.display().to_string(),
            ]),
        );
        ups.push(up.wrapped(&lan.exec(k)).spawn()?);
    }
    let observer = certs.as_ref().map(|c| c.observer.clone());
    let outcome = partition_and_check(&lan, &run, &dir, observer).await;
    let down: Vec<String> = ups
        .iter_mut()
        .filter_map(|p| p.try_status().map(|s| format!("{}: {s}", p.name)))
        .collect();
    child::stop_all(ups.iter_mut(), Duration::from_secs(10)).await;
    let _ = std::fs::remove_dir_all(&dir);
    let mut row = outcome?;
    if secure {
        row.fault = Scenario::SecureHostPartition.name().into();
    }
    row.survived = ups.len() - down.len();
    row.down = down;
    Ok(row)
}

/// What the observer on the LAN has seen.
#[derive(Default)]
struct Watch {
    clock: SimTime,
    heard: HashMap<RobotId, Instant>,
}

async fn partition_and_check(
    lan: &Lan,
    run: &str,
    dir: &Path,
    certs: Option<PathBuf>,
) -> anyhow::Result<FaultRow> {
    let keys = KeySpace::new(run)?;
    // The observer, on the LAN through host 0's router (as `observer`, when secure).
    let proto = if certs.is_some() {
        swarm_zenoh::secure::SECURE_PROTOCOL
    } else {
        "tcp"
    };
    let observer = ZenohArgs {
        connect: vec![format!("{proto}/{}:{PORT}", lan.hosts[0].1)],
        identity: certs.is_some().then(|| "observer".to_string()),
        secure: certs,
        ..ZenohArgs::default()
    }
    .open()
    .await?;
    let watch = Arc::new(Mutex::new(Watch::default()));
    let input = Arc::new(InputStats::default());
    let w = watch.clone();
    let _clock = subscribe(&observer, keys.clock(), &input, move |c: Clock| {
        w.lock().expect("watch").clock = c.now;
    })
    .await?;
    let w = watch.clone();
    let _beliefs = subscribe(&observer, keys.all_beliefs(), &input, move |b: Belief| {
        w.lock()
            .expect("watch")
            .heard
            .insert(b.robot, Instant::now());
    })
    .await?;
    let all: Vec<RobotId> = (0..HOSTS * ROBOTS_PER_HOST)
        .map(|i| RobotId(i as u32))
        .collect();
    let mut history = History::new(&dir.join("history"));
    // Up when every robot on every host has made its table known to host 0's router.
    let started = Instant::now();
    loop {
        let unheard: Vec<u32> = {
            let w = watch.lock().expect("watch");
            all.iter()
                .filter(|r| !w.heard.contains_key(r))
                .map(|r| r.0)
                .collect()
        };
        if unheard.is_empty() {
            break;
        }
        anyhow::ensure!(
            started.elapsed() < WAIT_LIMIT,
            "robots {unheard:?} were never heard across the hosts (host 0 reaches {} of {})",
            all.len() - unheard.len(),
            all.len()
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    tokio::time::sleep(Duration::from_secs(3)).await;
    lan.cut_off(VICTIM)?;
    let cut_at = Instant::now();
    tokio::time::sleep(CUT_FOR).await;
    let dropped = lan.dropped(VICTIM);
    {
        let w = watch.lock().expect("watch");
        for id in robots_of(VICTIM) {
            let leaked = w
                .heard
                .get(&RobotId(id as u32))
                .is_some_and(|t| *t > cut_at + Duration::from_secs(1));
            anyhow::ensure!(
                !leaked,
                "robot {id} on the cut-off host was heard: the cut leaks"
            );
        }
    }
    lan.reconnect(VICTIM)?;
    let healed = Instant::now();
    let cut = watch.lock().expect("watch").clock;
    let mut reconnect = Vec::new();
    for id in robots_of(VICTIM) {
        while healed.elapsed() < WAIT_LIMIT {
            let back = watch
                .lock()
                .expect("watch")
                .heard
                .get(&RobotId(id as u32))
                .is_some_and(|t| *t > healed);
            if back {
                reconnect.push(healed.elapsed().as_secs_f64() * 1000.0);
                break;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
    // Gossip's deadline counts from when the hosts reach each other again (the mesh's own
    // reconnect, reported above, can take longer than the deadline itself).
    let deadline = super::harness::converge_deadline(watch.lock().expect("watch").clock);
    let (violations, converged_ms) = loop {
        history.refresh()?;
        let lost = history.unconverged(&all, cut);
        if lost.is_empty() {
            break (lost, Some(healed.elapsed().as_secs_f64() * 1000.0));
        }
        let now = watch.lock().expect("watch").clock;
        let judged = now > deadline && history.caught_up(&all, deadline);
        if judged || healed.elapsed() > WAIT_LIMIT {
            break (lost, None);
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    tokio::time::sleep(Duration::from_secs(1)).await;
    history.refresh()?;
    let mut violations = violations;
    violations.extend(history.invented());
    violations.extend(history.gossip_violations());
    tracing::info!(
        dropped,
        ?reconnect,
        converged_ms,
        sightings = history.sightings(),
        "host partition healed"
    );
    let (p50, max) = super::report::p50_max(&reconnect);
    let alive = {
        let w = watch.lock().expect("watch");
        all.iter()
            .filter(|r| w.heard.get(r).is_some_and(|t| *t > healed))
            .count()
    };
    Ok(FaultRow {
        fault: Scenario::HostPartition.name().into(),
        injected: dropped,
        processes: HOSTS,
        survived: 0,
        down: Vec::new(),
        reconnect_ms_p50: p50,
        reconnect_ms_max: max,
        records_lost: violations.iter().filter(|v| v.kind == "lost").count() as u64,
        violations,
        converged_ms,
        counters: BTreeMap::from([
            ("hosts".to_string(), HOSTS as u64),
            ("robots".to_string(), all.len() as u64),
            ("robots_heard_after_the_heal".to_string(), alive as u64),
        ]),
    })
}
