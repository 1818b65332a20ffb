//! `swarm run`: one run of the real system — a Zenoh router inside `swarm`, the world-service and
//! one robot-agent process per robot — scored by the same metrics as the in-process experiment,
//! from what the agents published (`belief`) and the world's truth (`truth/events`).

use super::child::{self, Proc};
use super::recipe::{Recipe, WorldRun};
use protocol::{Belief, FloorPlan, KeySpace, MoveEvent, SimTime};
use robot_agent::cli::AgentArgs;
use std::path::PathBuf;
use std::sync::{mpsc, Arc};
use std::time::Duration;
use swarm_sim::experiment::RunResult;
use swarm_sim::metrics;
use swarm_sim::trace::{BeliefUpdate, Trace};
use swarm_zenoh::{subscribe, InputStats};
use world_service::cli::WorldArgs;

/// Everything one distributed run needs.
#[derive(Debug, Clone)]
pub struct RunSpec {
    pub plan: Arc<FloorPlan>,
    /// Built-in environment name, or a floor-plan file, passed on to the processes.
    pub plan_arg: swarm_files::PlanSource,
    pub robots: usize,
    pub duration_s: f64,
    pub speed: f64,
    pub seed: u64,
    pub run_name: String,
    pub router_port: u16,
    pub bin_dir: Option<PathBuf>,
    /// The world-service's and every robot-agent's flags (model, body); the recipe sets the
    /// run's own (name, router, plan, ids, clock) on them.
    pub world: WorldArgs,
    pub agent: AgentArgs,
    /// Scale and door width every process applies to the plan.
    pub geometry: protocol::PlanGeometry,
    /// face-service processes to start (0: the frames carry identities already).
    pub face_services: usize,
    /// Serve the live viewer here, drawing radio ranges of `range` m.
    pub viewer: Option<std::net::SocketAddr>,
    pub range: f64,
    /// Mutual TLS and access control with the certificates in this directory (made if empty).
    pub secure: Option<PathBuf>,
    /// Show the run's simulated time as a progress bar (on a terminal).
    pub progress: bool,
}

/// What a distributed run leaves behind besides the metrics.
pub struct RunOutput {
    pub result: RunResult,
    pub trace: Trace,
    /// The JSON statistics each process printed when it stopped, by process name.
    pub process_stats: Vec<(String, serde_json::Value)>,
    pub wall_seconds: f64,
}

pub async fn run(spec: &RunSpec) -> anyhow::Result<RunOutput> {
    let started = std::time::Instant::now();
    let keys = KeySpace::new(&spec.run_name)?;
    let (router, recipe) = open_swarm(spec).await?;
    let _viewer = match spec.viewer {
        Some(addr) => {
            let (plan, robots) = (spec.plan.clone(), spec.robots);
            let session = crate::viewer_session(&router, &recipe).await?;
            let secure = recipe.secure.is_some();
            let v = swarm_viewer::start(
                addr,
                swarm_viewer::access::Policy::of(secure),
                session,
                keys.clone(),
                plan,
                robots,
                spec.range,
            )
            .await?;
            eprintln!("viewer: {}", v.url);
            Some(v)
        }
        None => None,
    };
    // The collector: truth and beliefs, never dropped (unbounded; a run is finite).
    let input = Arc::new(InputStats::default());
    let (move_tx, move_rx) = mpsc::channel::<MoveEvent>();
    let (belief_tx, belief_rx) = mpsc::channel::<Belief>();
    let _truth = subscribe(&router, keys.truth_events(), &input, move |m: MoveEvent| {
        let _ = move_tx.send(m);
    })
    .await?;
    let _beliefs = subscribe(&router, keys.all_beliefs(), &input, move |b: Belief| {
        let _ = belief_tx.send(b);
    })
    .await?;
    let bar = spec.progress.then(|| run_bar(spec.duration_s));
    let b = bar.clone();
    let _clock = subscribe(&router, keys.clock(), &input, move |c: protocol::Clock| {
        if let Some(b) = &b {
            b.set_position(c.now.as_secs_f64() as u64);
        }
    })
    .await?;
    let mut procs = start_processes(spec, &recipe, &router, &keys).await?;
    let status = procs.wait_for_world(spec).await;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let status = status?;
    // Let the last beliefs arrive, then stop the agents; what each used, read while it runs.
    tokio::time::sleep(Duration::from_millis(300)).await;
    let usage = procs.usage();
    procs.stop().await;
    anyhow::ensure!(status.success(), "world-service failed ({status})");
    let process_stats = procs.stats(&usage, spec.duration_s)?;
    // Give the router a moment to pass on the agents' last messages.
    tokio::time::sleep(Duration::from_millis(200)).await;
    drop(router);
    let mut moves: Vec<MoveEvent> = move_rx.try_iter().collect();
    moves.sort_by_key(|m| m.at);
    let trace = Trace {
        robots: spec.robots,
        duration: SimTime::from_secs_f64(spec.duration_s),
        moves,
        beliefs: belief_rx.try_iter().map(BeliefUpdate::from).collect(),
    };
    let result = result_of(spec, &trace);
    tracing::info!(
        events = result.outcomes.len(),
        beliefs = trace.beliefs.len(),
        bad_messages = input.rejected(),
        "distributed run finished"
    );
    Ok(RunOutput {
        result,
        trace,
        process_stats,
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}

/// Simulated seconds of the run, as the world's clock says (drawn only on a terminal).
fn run_bar(duration_s: f64) -> indicatif::ProgressBar {
    indicatif::ProgressBar::new(duration_s.max(1.0) as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} simulated s ({eta} left)",
        )
        .expect("valid template")
        .progress_chars("=> "),
    )
}

/// The run's router (secure if asked, with certificates made if the folder is empty) and the
/// recipe of its processes.
async fn open_swarm(spec: &RunSpec) -> anyhow::Result<(zenoh::Session, Recipe)> {
    let port = if spec.router_port == 0 {
        child::free_port()?
    } else {
        child::check_port_free(spec.router_port)?;
        spec.router_port
    };
    let secure = match &spec.secure {
        Some(dir) => {
            crate::secure::ensure_certs(dir, spec.robots)?;
            // Children run elsewhere than `swarm`'s folder: an absolute path.
            Some(std::fs::canonicalize(dir)?)
        }
        None => None,
    };
    let (router, endpoint) = child::open_router(port, secure.as_deref(), spec.robots).await?;
    let mut recipe = Recipe {
        stats_json: true,
        secure,
        world: spec.world.clone(),
        agent: spec.agent.clone(),
        geometry: spec.geometry,
        ..Recipe::new(
            &spec.run_name,
            &endpoint,
            spec.plan_arg.clone(),
            child::bin_dir(spec.bin_dir.as_deref())?,
            spec.speed,
        )
    };
    recipe.bind_run()?;
    recipe.check_binaries(spec.face_services > 0)?;
    Ok((router, recipe))
}

/// The processes of one run.
struct RunProcs {
    world: Proc,
    agents: Vec<Proc>,
    faces: Vec<Proc>,
}

/// Face services first (once one answers), then the agents, then the world, whose clock starts
/// the run.
async fn start_processes(
    spec: &RunSpec,
    recipe: &Recipe,
    router: &zenoh::Session,
    keys: &KeySpace,
) -> anyhow::Result<RunProcs> {
    let mut faces: Vec<Proc> = Vec::new();
    if spec.face_services > 0 {
        for i in 0..spec.face_services {
            faces.push(recipe.face(i).spawn()?);
        }
        if let Err(e) = wait_for_face_service(router, keys, &mut faces).await {
            child::stop_all(faces.iter_mut(), Duration::from_secs(5)).await;
            return Err(e);
        }
    }
    let mut agents: Vec<Proc> = Vec::new();
    for id in 0..spec.robots {
        agents.push(recipe.agent(id).spawn()?);
    }
    // Let the agents subscribe before the world's clock starts.
    tokio::time::sleep(Duration::from_millis(500)).await;
    let world = recipe
        .world(WorldRun {
            robots: spec.robots,
            seed: spec.seed,
            duration_s: spec.duration_s,
        })
        .spawn()?;
    Ok(RunProcs {
        world,
        agents,
        faces,
    })
}

impl RunProcs {
    /// The world ends the run: wait for it, with generous slack over its nominal wall time.
    async fn wait_for_world(&mut self, spec: &RunSpec) -> anyhow::Result<std::process::ExitStatus> {
        let limit = Duration::from_secs_f64(spec.duration_s / spec.speed * 3.0 + 60.0);
        let outcome = tokio::select! {
            s = self.world.wait() => s.map(Some),
            _ = tokio::time::sleep(limit) => Ok(None),
            _ = swarm_zenoh::shutdown_signal() => Err(anyhow::anyhow!("interrupted")),
        };
        match outcome {
            Ok(Some(s)) => Ok(s),
            Ok(None) => {
                self.stop().await;
                anyhow::bail!("the world did not finish within {limit:?}");
            }
            Err(e) => {
                self.stop().await;
                Err(e)
            }
        }
    }

    fn usage(&self) -> Vec<(String, child::Usage)> {
        self.agents
            .iter()
            .chain(self.faces.iter())
            .filter_map(|p| Some((p.name.clone(), p.usage()?)))
            .collect()
    }

    async fn stop(&mut self) {
        stop_all(&mut self.world, &mut self.agents, &mut self.faces).await;
    }

    /// What each process printed when it stopped, with its memory and CPU; fails if the world
    /// stopped short of the run's length.
    fn stats(
        &self,
        usage: &[(String, child::Usage)],
        duration_s: f64,
    ) -> anyhow::Result<Vec<(String, serde_json::Value)>> {
        let mut process_stats = Vec::new();
        for p in std::iter::once(&self.world)
            .chain(self.agents.iter())
            .chain(self.faces.iter())
        {
            if let Some(v) = p.stats_json() {
                process_stats.push((p.name.clone(), v));
            }
        }
        for (name, stats) in process_stats.iter_mut() {
            if let (Some((_, u)), Some(obj)) =
                (usage.iter().find(|(n, _)| n == name), stats.as_object_mut())
            {
                obj.insert("peak_rss_mb".into(), u.peak_rss_mb.into());
                obj.insert("cpu_s".into(), u.cpu_s.into());
                obj.insert(
                    "cpu_ms_per_sim_s".into(),
                    (1000.0 * u.cpu_s / duration_s.max(1e-9)).into(),
                );
            }
        }
        let world_sim = process_stats
            .iter()
            .find(|(n, _)| n == "world")
            .and_then(|(_, v)| v["sim_seconds"].as_f64())
            .unwrap_or(0.0);
        anyhow::ensure!(
            world_sim + 1e-6 >= duration_s,
            "the world stopped at {world_sim} s of {duration_s} s: the run is incomplete"
        );
        Ok(process_stats)
    }
}

/// The run's events under both readings of the metric.
fn result_of(spec: &RunSpec, trace: &Trace) -> RunResult {
    let plan = &spec.plan;
    let evaluate = |cutoff| {
        metrics::evaluate_with(
            trace,
            |l| plan.is_room(l),
            metrics::DEFAULT_EXCLUDED_TAIL_MS,
            cutoff,
        )
    };
    RunResult {
        environment: plan.name.clone(),
        robots: spec.robots,
        run: 0,
        seed: spec.seed,
        location_names: plan.locations.iter().map(|l| l.name.clone()).collect(),
        outcomes: evaluate(metrics::Cutoff::NextMove),
        other_reading: evaluate(metrics::Cutoff::None),
        stats: Default::default(),
    }
}

/// The face services are up once one answers a query (an empty request gets an error reply:
/// that is enough). They enrol their gallery first, which takes a few seconds.
pub async fn wait_for_face_service(
    router: &zenoh::Session,
    keys: &KeySpace,
    faces: &mut [Proc],
) -> anyhow::Result<()> {
    let deadline = std::time::Instant::now() + Duration::from_secs(120);
    loop {
        for f in faces.iter_mut() {
            if let Some(status) = f.try_status() {
                anyhow::bail!(
                    "{} exited ({status}) before serving (its log is above)",
                    f.name
                );
            }
        }
        let replies = router
            .get(keys.face_identify())
            .payload(Vec::<u8>::new())
            .timeout(Duration::from_millis(500))
            .await
            .map_err(|e| anyhow::anyhow!("querying the face service: {e}"))?;
        if replies.recv_async().await.is_ok() {
            return Ok(());
        }
        anyhow::ensure!(
            std::time::Instant::now() < deadline,
            "no face service answered within 120 s"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

/// Stop everything together (SIGTERM, SIGKILL after a shared grace period).
async fn stop_all(world: &mut Proc, agents: &mut [Proc], faces: &mut [Proc]) {
    child::stop_all(
        std::iter::once(world)
            .chain(agents.iter_mut())
            .chain(faces.iter_mut()),
        Duration::from_secs(5),
    )
    .await;
}

/// `beliefs.csv`: every belief change the collector saw, one row per record.
pub fn beliefs_csv(trace: &Trace, plan: &FloorPlan) -> String {
    let mut s = String::from("at,robot,person,location,seen_at,seen_by\n");
    for b in &trace.beliefs {
        for r in &b.records {
            let loc = plan
                .location(r.location)
                .map_or_else(|| r.location.0.to_string(), |l| l.name.clone());
            s += &format!(
                "{:.3},{},{},{},{:.3},{}\n",
                b.at.as_secs_f64(),
                b.robot.0,
                r.person,
                loc,
                r.seen_at.as_secs_f64(),
                r.seen_by.0
            );
        }
    }
    s
}
