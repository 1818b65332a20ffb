//! Deterministic whole-swarm simulations: physical sanity, determinism, convergence.

use deploy::report::files::events_csv;
use protocol::{RecordTable, Segment};
use robot_agent::BrainConfig;
use std::sync::Arc;
use swarm_sim::driver::{self as sim, Sensing, SimConfig};
use swarm_sim::experiment::{self, ExperimentSpec};
use swarm_sim::metrics::DEFAULT_EXCLUDED_TAIL_MS;
use world_service::ParametricPerception;
use world_service::{builtin_environment, WorldConfig, BUILTIN_ENVIRONMENTS};

fn perception() -> ParametricPerception {
    ParametricPerception {
        p_detect: 0.5,
        p_wrong: 0.02,
        roster: WorldConfig::default().people.names,
    }
}

fn config(env: &str, robots: usize, seconds: u64, seed: u64) -> SimConfig {
    SimConfig {
        plan: Arc::new(builtin_environment(env).unwrap()),
        robots,
        duration_ms: seconds * 1000,
        seed,
        world: WorldConfig::default(),
        brain: BrainConfig::default(),
        camera_period_ms: 1000,
        sensing: Sensing::AsRead,
    }
}

fn crosses(a: &protocol::P2, b: &protocol::P2, w: &Segment) -> bool {
    let d = b - a;
    if d.norm() == 0.0 {
        return false;
    }
    w.ray_hit(a, &(d / d.norm())).is_some_and(|s| s <= d.norm())
}

#[test]
fn robots_never_leave_the_floor_or_cross_walls() {
    for env in BUILTIN_ENVIRONMENTS {
        let cfg = config(env, 12, 300, 11);
        let plan = cfg.plan.clone();
        let r = cfg.world.robot.radius;
        let mut last: Option<Vec<protocol::P2>> = None;
        let mut steps = 0;
        let mut moved = 0.0;
        sim::run_observed(&cfg, &mut perception(), &mut |world| {
            let now: Vec<_> = world
                .robot_ids()
                .map(|id| world.pose(id).unwrap().position())
                .collect();
            for (i, p) in now.iter().enumerate() {
                assert!(
                    plan.locate_near(p, 1e-9).is_some(),
                    "{env}: robot {i} left the floor at {p}"
                );
                for w in &plan.walls {
                    assert!(
                        w.distance_to(p) >= r - 1e-9,
                        "{env}: robot {i} inside a wall at {p}"
                    );
                    if let Some(prev) = &last {
                        assert!(!crosses(&prev[i], p, w), "{env}: robot {i} crossed a wall");
                    }
                }
                for q in &now[i + 1..] {
                    assert!((p - q).norm() >= 2.0 * r - 1e-9, "{env}: robots overlap");
                }
                if let Some(prev) = &last {
                    moved += (p - prev[i]).norm();
                }
            }
            last = Some(now);
            steps += 1;
        })
        .unwrap();
        assert_eq!(steps, 3000);
        // They do move: 12 robots x 300 s at up to 0.2 m/s is at most 720 m.
        assert!(moved > 200.0, "{env}: robots barely moved ({moved:.0} m)");
    }
}

fn small_experiment(seed: u64) -> ExperimentSpec {
    let world = WorldConfig::default();
    ExperimentSpec {
        environments: vec![
            Arc::new(builtin_environment("A").unwrap()),
            Arc::new(builtin_environment("C").unwrap()),
        ],
        sizes: vec![4, 8],
        runs: 2,
        duration_ms: 400_000,
        base_seed: seed,
        perception: world_service::PerceptionModel::Parametric(perception()),
        brain: BrainConfig::default(),
        camera_period_ms: 1000,
        world,
        excluded_tail_ms: DEFAULT_EXCLUDED_TAIL_MS,
        geometry: Default::default(),
        cutoff: Default::default(),
    }
}

#[test]
fn same_seed_gives_identical_events_and_different_seeds_differ() {
    let a = events_csv(&experiment::run(&small_experiment(5), || {}).unwrap());
    let b = events_csv(&experiment::run(&small_experiment(5), || {}).unwrap());
    let c = events_csv(&experiment::run(&small_experiment(6), || {}).unwrap());
    assert!(a.lines().count() > 10, "{a}");
    assert_eq!(a, b);
    assert_ne!(a, c);
}

/// Robots that keep meeting end up with the same table: gossip plus the merge rule converge.
#[test]
fn a_small_swarm_converges_to_one_table() {
    // Environment A with people who never move, so the truth is fixed.
    let mut cfg = config("A", 12, 1500, 3);
    cfg.world.people.p_leave_room = 0.0;
    cfg.brain.range = 30.0; // everyone hears everyone: the test is about the merge, not mixing
    let mut exact = perception();
    exact.p_wrong = 0.0;
    let mut truth = Vec::new();
    let (trace, _) =
        sim::run_observed(&cfg, &mut exact, &mut |w| truth = w.people().to_vec()).unwrap();
    let mut last: std::collections::BTreeMap<_, RecordTable> = Default::default();
    for b in &trace.beliefs {
        last.insert(b.robot, b.records.iter().cloned().collect());
    }
    assert_eq!(last.len(), 12, "every robot learned something");
    // Tables differ in seen_at as robots keep re-sighting, but with people still every robot
    // must believe every person's true location.
    assert!(
        trace.moves.is_empty(),
        "nobody leaves a room with p_leave_room = 0"
    );
    for (robot, table) in &last {
        for person in &truth {
            let held = table.get(&person.person).map(|h| h.location);
            assert_eq!(
                held,
                Some(person.location),
                "{robot} is wrong about {}",
                person.person
            );
        }
    }
}

/// 300 robots on 25 copies of environment A for 60 s.
fn big_swarm() -> SimConfig {
    let file = world_service::parse_plan_file(world_service::builtin_source("A").unwrap()).unwrap();
    let plan = protocol::FloorPlan::from_file(world_service::tiled(&file, 25).unwrap()).unwrap();
    SimConfig {
        plan: Arc::new(plan),
        ..config("A", 300, 60, 5)
    }
}

fn run_on(threads: usize, cfg: &SimConfig) -> (swarm_sim::Trace, swarm_sim::SimStats) {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| sim::run(cfg, &mut perception()).unwrap())
}

#[test]
fn any_thread_count_gives_the_same_run() {
    let cfg = big_swarm();
    let (one, stats) = run_on(1, &cfg);
    assert!(
        stats.gossip_delivered > 0 && !one.beliefs.is_empty() && stats.location_changes > 0,
        "a run with something in it: {stats:?}"
    );
    for threads in [2, 3, 8] {
        let (trace, s) = run_on(threads, &cfg);
        assert_eq!(s, stats, "{threads} threads");
        assert!(trace == one, "{threads} threads gave another trace");
    }
}

#[test]
fn the_fast_sensing_gives_the_baseline_run() {
    // Culled beams, rotated beam directions, indexed lookups and scans cast only as far as the
    // brains read them, against casting every beam with its own sine and cosine and trying
    // every location: the same run, to the bit. (Rotated directions may move a reading by one
    // f32 step, which could flip a turn; that happens neither in this run nor in the paper
    // experiment, whose events.csv is the same as before. Should a change elsewhere make it
    // happen, the lidar's own test says whether the cast is still within its tolerance.)
    let cfg = big_swarm();
    let (fast, stats) = run_on(2, &cfg);
    assert!(
        stats.turns > 0 && stats.stalls > 0,
        "turns and stalls: {stats:?}"
    );
    for sensing in [Sensing::Full, Sensing::Baseline] {
        let (other, s) = run_on(
            1,
            &SimConfig {
                sensing,
                ..cfg.clone()
            },
        );
        assert_eq!(s, stats, "{sensing:?}");
        assert!(other == fast, "{sensing:?} sensing gave another trace");
    }
}
