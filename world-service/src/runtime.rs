//! The world's Zenoh loop: step the model on simulated time at `speed` x real time, publish what
//! the robots sense and the ground truth, apply the robots' latest commands.

use crate::ros2_fleet::Fleet;
use protocol::{Clock, Command, KeySpace, SimTime, TruthPeople};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;
use swarm_zenoh::{
    declare_key, put, put_declared, put_reliable, shutdown_signal, subscribe, InputStats,
};
use tokio::sync::mpsc;
use tokio::time::Instant;
use world_service::{CameraSchedule, FrameContent, PerceptionModel, World};
use zenoh::key_expr::KeyExpr;
use zenoh::Session;

pub struct Pace {
    pub speed: f64,
    /// 0: run until stopped.
    pub duration_ms: u64,
    pub camera_period_ms: u64,
    pub seed: u64,
    /// Obey a command only for the robot its key names (off only as the misaddressed-command
    /// attack's sabotage, `--chaos-no-key-check`).
    pub check_command_keys: bool,
}

/// What the world reports when it stops.
#[derive(Debug, Default, Serialize)]
pub struct WorldStats {
    pub sim_seconds: f64,
    pub wall_seconds: f64,
    /// CPU seconds the world used (user + system).
    pub cpu_s: f64,
    pub ticks: u64,
    /// Ticks that started later than one tick behind schedule.
    pub late_ticks: u64,
    pub max_lag_ms: f64,
    pub commands_received: u64,
    pub commands_rejected: u64,
    pub frames: u64,
    pub moves: u64,
    /// With --ros2: bytes of CDR published to the fleet's topics.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ros2_bytes_sent: Option<u64>,
}

/// Ground truth of who is where, published this often (simulated ms).
const TRUTH_PERIOD_MS: u64 = 1000;
/// Lag beyond which the world gives up catching up and re-bases its schedule (and says so).
const MAX_LAG: Duration = Duration::from_secs(2);

pub async fn run(
    session: &Session,
    mut world: World,
    mut perception: PerceptionModel,
    keys: KeySpace,
    pace: Pace,
    ros2: Option<swarm_ros2::cli::GraphArgs>,
) -> anyhow::Result<WorldStats> {
    let mut inputs = Inputs::subscribe(
        session,
        &keys,
        world.robot_count(),
        ros2.as_ref(),
        pace.check_command_keys,
    )
    .await?;
    let mut out = Outputs {
        session,
        fleet: inputs.fleet.take(),
        robot_keys: RobotKeys::declare(session, &keys, world.robot_count()).await?,
    };
    let mut speed = pace.speed;
    let dt_s = world.config().dt_ms as f64 / 1000.0;
    let mut schedule = Schedule::new(dt_s / speed);
    let mut camera = CameraSchedule::new(world.robot_count(), pace.camera_period_ms);
    let mut rng = ChaCha8Rng::seed_from_u64(pace.seed ^ 0x5EED_CA3E_u64);
    let mut stats = WorldStats::default();
    let mut next_truth = SimTime::ZERO;
    let started = Instant::now();
    let shutdown = shutdown_signal();
    tokio::pin!(shutdown);
    tracing::info!(
        robots = world.robot_count(),
        speed = pace.speed,
        run = keys.prefix(),
        "world running"
    );
    loop {
        let control = *inputs.control.borrow();
        if let Some(s) = changed_speed(&control, speed) {
            tracing::info!(from = speed, to = s, "speed changed by the operator");
            speed = s;
            schedule.tick = Duration::from_secs_f64(dt_s / speed);
        }
        if control.paused {
            if hold_paused(session, &keys, world.now(), &mut shutdown).await? {
                break;
            }
            schedule.deadline = Instant::now();
            continue;
        }
        inputs.apply_commands(&mut world, &mut stats);
        let now = world.now();
        sense(
            &mut world,
            &mut perception,
            &mut camera,
            &mut rng,
            &mut out,
            &mut stats,
        )
        .await?;
        put(session, &keys.clock(), &Clock { now, speed }).await?;
        if now >= next_truth {
            let people = TruthPeople {
                at: now,
                people: world.people().to_vec(),
            };
            put(session, &keys.truth_people(), &people).await?;
            next_truth = now.plus_ms(TRUTH_PERIOD_MS);
        }
        if pace.duration_ms > 0 && now.0 >= pace.duration_ms {
            break;
        }
        step(&mut world, session, &keys, &mut stats).await?;
        schedule.advance(&mut stats, speed);
        tokio::select! {
            _ = tokio::time::sleep_until(schedule.deadline) => {}
            _ = &mut shutdown => {
                tracing::info!("stopping on signal");
                break;
            }
        }
    }
    finish(&mut stats, &world, started, &inputs, out.fleet.as_ref());
    warn_if_late(&stats, pace.speed);
    tracing::info!(?stats, "world stopped");
    Ok(stats)
}

/// The operator's new speed, if it asks for a valid one other than `speed`.
fn changed_speed(control: &protocol::WorldControl, speed: f64) -> Option<f64> {
    control
        .speed
        .filter(|s| s.is_finite() && (0.01..=10_000.0).contains(s) && *s != speed)
}

/// A paused tick: simulated time stands still (nothing is stepped or sensed) but the clock is
/// still published, so everyone sees the pause. True when the process was told to stop.
async fn hold_paused<F: std::future::Future<Output = ()>>(
    session: &Session,
    keys: &KeySpace,
    now: SimTime,
    shutdown: &mut std::pin::Pin<&mut F>,
) -> anyhow::Result<bool> {
    put(session, &keys.clock(), &Clock { now, speed: 0.0 }).await?;
    tokio::select! {
        _ = tokio::time::sleep(Duration::from_millis(100)) => Ok(false),
        _ = shutdown.as_mut() => Ok(true),
    }
}

/// One step of the model; the people's moves are the ground truth, published reliably.
async fn step(
    world: &mut World,
    session: &Session,
    keys: &KeySpace,
    stats: &mut WorldStats,
) -> anyhow::Result<()> {
    for m in world.step() {
        stats.moves += 1;
        put_reliable(session, &keys.truth_events(), &m).await?;
    }
    stats.ticks += 1;
    Ok(())
}

/// A machine that did not keep up says so once, at the end, with how late it ran.
fn warn_if_late(stats: &WorldStats, speed: f64) {
    if stats.late_ticks * 100 > stats.ticks {
        tracing::warn!(
            late_ticks = stats.late_ticks,
            ticks = stats.ticks,
            max_lag_ms = stats.max_lag_ms as u64,
            "more than 1 % of ticks ran late: the machine did not keep up with --speed {}",
            speed
        );
    }
}

/// The run's totals into `stats`.
fn finish(
    stats: &mut WorldStats,
    world: &World,
    started: Instant,
    inputs: &Inputs,
    fleet: Option<&Fleet>,
) {
    stats.sim_seconds = world.now().as_secs_f64();
    stats.wall_seconds = started.elapsed().as_secs_f64();
    stats.cpu_s = swarm_zenoh::own_cpu_seconds();
    stats.commands_rejected += inputs.rejected();
    if let Some(f) = fleet {
        stats.commands_rejected += f.rejected.load(Ordering::Relaxed);
        stats.ros2_bytes_sent = Some(f.bytes_sent());
    }
}

/// What the world listens to: the robots' commands (through the ROS 2 fleet too) and the
/// operator's control.
struct Inputs {
    input: Arc<InputStats>,
    commands: mpsc::Receiver<Command>,
    /// Commands whose payload names another robot than their key (refused).
    misaddressed: Arc<AtomicU64>,
    control: tokio::sync::watch::Receiver<protocol::WorldControl>,
    fleet: Option<Fleet>,
    _subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
}

impl Inputs {
    async fn subscribe(
        session: &Session,
        keys: &KeySpace,
        robots: usize,
        ros2: Option<&swarm_ros2::cli::GraphArgs>,
        check_keys: bool,
    ) -> anyhow::Result<Inputs> {
        let input = Arc::new(InputStats::default());
        // Commands arrive on Zenoh's threads; the loop drains them at each tick. Bounded: a
        // flood of commands is shed here, and only the latest per robot matters anyway.
        let (cmd_tx, commands) = mpsc::channel::<Command>(4096);
        // A command obeys the robot its key names: one robot's session may not steer another
        // by naming it in the payload (access control then decides who may use which key).
        let misaddressed = Arc::new(AtomicU64::new(0));
        let fleet = match ros2 {
            Some(graph) => Some(Fleet::start(session, robots, graph, cmd_tx.clone()).await?),
            None => None,
        };
        // One subscription per robot, not one to `robot/*/cmd`: a router then holds each
        // command's key and keeps its route, where a wildcard alone leaves it matching every
        // command against its whole table of keys (a quarter of a 100-robot router's time).
        // Commands for robots this world does not have are not taken in at all.
        let mut subscribers = Vec::with_capacity(robots + 1);
        for robot in (0..robots as u32).map(protocol::RobotId) {
            let (cmd_tx, m) = (cmd_tx.clone(), misaddressed.clone());
            // The key this subscription names is `robot`'s: no need to parse it per command.
            let cmd = subscribe(session, keys.cmd(robot), &input, move |c: Command| {
                if !check_keys || c.robot == robot {
                    let _ = cmd_tx.try_send(c);
                } else {
                    m.fetch_add(1, Ordering::Relaxed);
                }
            })
            .await?;
            subscribers.push(cmd);
        }
        drop(cmd_tx);
        // Operator control (pause, speed): the latest request wins.
        let (control_tx, control) = tokio::sync::watch::channel(protocol::WorldControl {
            paused: false,
            speed: None,
        });
        let ctl = subscribe(
            session,
            keys.control(),
            &input,
            move |c: protocol::WorldControl| {
                let _ = control_tx.send(c);
            },
        )
        .await?;
        subscribers.push(ctl);
        Ok(Inputs {
            input,
            commands,
            misaddressed,
            control,
            fleet,
            _subscribers: subscribers,
        })
    }

    /// Every command that arrived since the last tick, in order (the latest per robot wins).
    fn apply_commands(&mut self, world: &mut World, stats: &mut WorldStats) {
        while let Ok(c) = self.commands.try_recv() {
            stats.commands_received += 1;
            if world.set_command(c.robot, c.velocity).is_err() {
                stats.commands_rejected += 1;
            }
        }
    }

    /// Inputs refused: undecodable, or misaddressed.
    fn rejected(&self) -> u64 {
        self.input.rejected() + self.misaddressed.load(Ordering::Relaxed)
    }
}

/// Where sensor readings and camera frames go: the swarm's keys, or the ROS 2 fleet's topics.
struct Outputs<'a> {
    session: &'a Session,
    fleet: Option<Fleet>,
    robot_keys: RobotKeys,
}

/// The keys published for every robot on every tick, declared once. The world's session holds
/// a key per robot (its command subscriptions), and a plain key's put would be matched against
/// all of them: at 100 robots that doubled the world's CPU.
struct RobotKeys {
    sensors: Vec<KeyExpr<'static>>,
    camera: Vec<KeyExpr<'static>>,
}

impl RobotKeys {
    async fn declare(session: &Session, keys: &KeySpace, robots: usize) -> anyhow::Result<Self> {
        let (mut sensors, mut camera) = (Vec::new(), Vec::new());
        for id in (0..robots as u32).map(protocol::RobotId) {
            sensors.push(declare_key(session, keys.sensors(id)).await?);
            camera.push(declare_key(session, keys.camera(id)).await?);
        }
        Ok(RobotKeys { sensors, camera })
    }
}

/// Every robot's sensors this tick, and the camera frames that are due.
async fn sense(
    world: &mut World,
    perception: &mut PerceptionModel,
    camera: &mut CameraSchedule,
    rng: &mut ChaCha8Rng,
    out: &mut Outputs<'_>,
    stats: &mut WorldStats,
) -> anyhow::Result<()> {
    let session = out.session;
    let now = world.now();
    if let Some(f) = out.fleet.as_mut() {
        // Before the sensors: an agent reads unstamped messages against the latest clock.
        f.clock(session, now).await?;
    }
    for id in world.robot_ids() {
        let reading = world.sensors(id)?;
        match out.fleet.as_mut() {
            Some(f) => f.sensors(session, &reading).await?,
            None => put_declared(session, &out.robot_keys.sensors[id.0 as usize], &reading).await?,
        }
        if !camera.due(id.0 as usize, now) {
            continue;
        }
        let truth = world.camera(id)?;
        let (jpeg, identities) = match perception.frame(&truth, rng) {
            Ok(FrameContent::Identities(ids)) => (Vec::new(), Some(ids)),
            Ok(FrameContent::Jpeg(jpeg)) => (jpeg.as_ref().clone(), None),
            Ok(FrameContent::Nothing) => continue,
            // One unreadable pool file costs its frame, not the run.
            Err(e) => {
                tracing::warn!(error = %e, "skipping a camera frame");
                continue;
            }
        };
        let frame = protocol::CameraFrame {
            robot: id,
            frame_id: truth.frame_id,
            taken_at: truth.taken_at,
            jpeg,
            identities,
        };
        match out.fleet.as_mut() {
            Some(f) => f.camera(session, &frame).await?,
            None => put_declared(session, &out.robot_keys.camera[id.0 as usize], &frame).await?,
        }
        stats.frames += 1;
    }
    Ok(())
}

/// The wall-clock schedule of ticks: each tick's deadline, and what lateness is counted.
struct Schedule {
    tick: Duration,
    deadline: Instant,
    last_warning: Option<Instant>,
}

impl Schedule {
    fn new(tick_s: f64) -> Schedule {
        Schedule {
            tick: Duration::from_secs_f64(tick_s),
            deadline: Instant::now(),
            last_warning: None,
        }
    }

    /// The next tick's deadline; a tick later than one tick behind is counted, and beyond
    /// [`MAX_LAG`] the schedule is re-based (and the operator told, every 5 s at most).
    fn advance(&mut self, stats: &mut WorldStats, speed: f64) {
        self.deadline += self.tick;
        let wall = Instant::now();
        if wall <= self.deadline + self.tick {
            return;
        }
        let lag = wall - self.deadline;
        stats.late_ticks += 1;
        stats.max_lag_ms = stats.max_lag_ms.max(lag.as_secs_f64() * 1000.0);
        if lag > MAX_LAG {
            if self
                .last_warning
                .is_none_or(|t| wall - t > Duration::from_secs(5))
            {
                tracing::warn!(
                    lag_ms = lag.as_millis() as u64,
                    speed,
                    "world is falling behind its speed target; re-basing the schedule"
                );
                self.last_warning = Some(wall);
            }
            self.deadline = wall;
        }
    }
}
