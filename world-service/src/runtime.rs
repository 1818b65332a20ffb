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
use swarm_zenoh::{put, put_reliable, shutdown_signal, subscribe, subscribe_keyed, InputStats};
use tokio::sync::mpsc;
use tokio::time::Instant;
use world_service::{CameraSchedule, FrameContent, PerceptionModel, World};
use zenoh::Session;

pub struct Pace {
    pub speed: f64,
    /// 0: run until stopped.
    pub duration_ms: u64,
    pub camera_period_ms: u64,
    pub seed: u64,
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
    let input = Arc::new(InputStats::default());
    // Commands arrive on Zenoh's threads; the loop drains them at each tick. Bounded: a flood
    // of commands is shed here, and only the latest per robot matters anyway.
    let (cmd_tx, mut cmd_rx) = mpsc::channel::<Command>(4096);
    // A command obeys the robot its key names: one robot's session may not steer another by
    // naming it in the payload (access control then decides who may use which key).
    let misaddressed = Arc::new(AtomicU64::new(0));
    let (m, k) = (misaddressed.clone(), keys.clone());
    let mut fleet = match &ros2 {
        Some(graph) => {
            Some(Fleet::start(session, world.robot_count(), graph, cmd_tx.clone()).await?)
        }
        None => None,
    };
    let _commands = subscribe_keyed(session, keys.all_cmds(), &input, move |key, c: Command| {
        if k.robot_of(key) == Some(c.robot) {
            let _ = cmd_tx.try_send(c);
        } else {
            m.fetch_add(1, Ordering::Relaxed);
        }
    })
    .await?;

    // Operator control (pause, speed): the latest request wins.
    let (control_tx, control_rx) = tokio::sync::watch::channel(protocol::WorldControl {
        paused: false,
        speed: None,
    });
    let _control = subscribe(
        session,
        keys.control(),
        &input,
        move |c: protocol::WorldControl| {
            let _ = control_tx.send(c);
        },
    )
    .await?;
    let mut speed = pace.speed;

    let robots = world.robot_count();
    let dt_s = world.config().dt_ms as f64 / 1000.0;
    let mut tick = Duration::from_secs_f64(dt_s / speed);
    let mut camera = CameraSchedule::new(robots, pace.camera_period_ms);
    let mut rng = ChaCha8Rng::seed_from_u64(pace.seed ^ 0x5EED_CA3E_u64);
    let mut stats = WorldStats::default();
    let mut next_truth = SimTime::ZERO;
    let started = Instant::now();
    let mut deadline = started;
    let mut last_warning: Option<Instant> = None;
    let shutdown = shutdown_signal();
    tokio::pin!(shutdown);
    tracing::info!(
        robots,
        speed = pace.speed,
        run = keys.prefix(),
        "world running"
    );

    loop {
        let control = *control_rx.borrow();
        if let Some(s) = control.speed {
            if s.is_finite() && (0.01..=10_000.0).contains(&s) && s != speed {
                tracing::info!(from = speed, to = s, "speed changed by the operator");
                speed = s;
                tick = Duration::from_secs_f64(dt_s / speed);
            }
        }
        if control.paused {
            // Simulated time stands still: nothing is stepped or sensed; the clock is still
            // published so everyone sees the pause.
            put(
                session,
                &keys.clock(),
                &Clock {
                    now: world.now(),
                    speed: 0.0,
                },
            )
            .await?;
            tokio::select! {
                _ = tokio::time::sleep(Duration::from_millis(100)) => {}
                _ = &mut shutdown => break,
            }
            deadline = Instant::now();
            continue;
        }
        while let Ok(c) = cmd_rx.try_recv() {
            stats.commands_received += 1;
            if world.set_command(c.robot, c.velocity).is_err() {
                stats.commands_rejected += 1;
            }
        }
        let now = world.now();
        if let Some(f) = fleet.as_mut() {
            // Before the sensors: an agent reads unstamped messages against the latest clock.
            f.clock(session, now).await?;
        }
        for id in world.robot_ids() {
            let reading = world.sensors(id)?;
            match fleet.as_mut() {
                Some(f) => f.sensors(session, &reading).await?,
                None => put(session, &keys.sensors(id), &reading).await?,
            }
            if camera.due(id.0 as usize, now) {
                let truth = world.camera(id)?;
                let (jpeg, identities) = match perception.frame(&truth, &mut rng) {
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
                match fleet.as_mut() {
                    Some(f) => f.camera(session, &frame).await?,
                    None => put(session, &keys.camera(id), &frame).await?,
                }
                stats.frames += 1;
            }
        }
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
        for m in world.step() {
            stats.moves += 1;
            put_reliable(session, &keys.truth_events(), &m).await?;
        }
        stats.ticks += 1;

        deadline += tick;
        let wall = Instant::now();
        if wall > deadline + tick {
            let lag = wall - deadline;
            stats.late_ticks += 1;
            stats.max_lag_ms = stats.max_lag_ms.max(lag.as_secs_f64() * 1000.0);
            if lag > MAX_LAG {
                if last_warning.is_none_or(|t| wall - t > Duration::from_secs(5)) {
                    tracing::warn!(
                        lag_ms = lag.as_millis() as u64,
                        speed,
                        "world is falling behind its speed target; re-basing the schedule"
                    );
                    last_warning = Some(wall);
                }
                deadline = wall;
            }
        }
        tokio::select! {
            _ = tokio::time::sleep_until(deadline) => {}
            _ = &mut shutdown => {
                tracing::info!("stopping on signal");
                break;
            }
        }
    }
    stats.sim_seconds = world.now().as_secs_f64();
    stats.wall_seconds = started.elapsed().as_secs_f64();
    stats.cpu_s = swarm_zenoh::own_cpu_seconds();
    stats.commands_rejected += input.rejected() + misaddressed.load(Ordering::Relaxed);
    if let Some(f) = &fleet {
        stats.commands_rejected += f.rejected.load(Ordering::Relaxed);
        stats.ros2_bytes_sent = Some(f.bytes_sent());
    }
    tracing::info!(?stats, "world stopped");
    Ok(stats)
}
