//! The process recipe: the one place that knows how each process of a swarm is started: its
//! program, its name and log colour, and its flags as a typed value (run name, router, floor
//! plan, model flags, ids, clock) of the binary's own flags struct. `swarm run`, `swarm up`,
//! `swarm chaos`, compose generation and the benches start processes only through it; no flag
//! of another binary is written here as a string.

use super::child::{self, Proc};
use super::router::RouterArgs;
use face_service::cli::ServeArgs;
use robot_agent::cli::AgentArgs;
use std::path::{Path, PathBuf};
use swarm_args::SwarmArgs;
use swarm_files::PlanSource;
use world_service::cli::WorldArgs;

/// A process's command line as a typed value: the flags struct its binary parses.
#[derive(Debug, Clone, PartialEq)]
pub enum ProcArgs {
    World(Box<WorldArgs>),
    Agent(Box<AgentArgs>),
    Face(Box<ServeArgs>),
    Router(Box<RouterArgs>),
    /// `swarm-ros2-bridge`: a robot's DDS topics onto Zenoh.
    Bridge(Box<swarm_args::bridge_flags::BridgeArgs>),
    /// A command of `swarm` itself (e.g. `up --file F`), as its words.
    Swarm(Vec<String>),
}

impl ProcArgs {
    /// The words after the program's name.
    pub fn words(&self) -> anyhow::Result<Vec<String>> {
        match self {
            ProcArgs::World(w) => w.to_args(),
            ProcArgs::Agent(a) => a.to_args(),
            ProcArgs::Face(f) => f.to_args(),
            ProcArgs::Router(r) => r.to_args(),
            ProcArgs::Bridge(b) => swarm_args::to_args(b.as_ref()),
            ProcArgs::Swarm(words) => Ok(words.clone()),
        }
    }

    /// The environment variables the binary would read for flags the command line leaves at
    /// their defaults: removed from the child's environment, so its command line decides.
    fn env_names(&self) -> Vec<String> {
        match self {
            ProcArgs::World(_) => swarm_args::env_names::<WorldArgs>(),
            ProcArgs::Agent(_) => swarm_args::env_names::<AgentArgs>(),
            ProcArgs::Face(_) => swarm_args::env_names::<ServeArgs>(),
            ProcArgs::Router(_) => swarm_args::env_names::<RouterArgs>(),
            ProcArgs::Bridge(_) => swarm_args::env_names::<swarm_args::bridge_flags::BridgeArgs>(),
            ProcArgs::Swarm(_) => swarm_args::env_names::<swarm_args::ZenohArgs>(),
        }
    }
}

/// One process to start: what `docker-compose` calls a service's command.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcSpec {
    pub name: String,
    /// Picks its log colour.
    pub colour: usize,
    pub program: PathBuf,
    pub args: ProcArgs,
    /// Started through this (e.g. `ip netns exec NAME`), if not empty.
    pub launcher: Vec<String>,
}

impl ProcSpec {
    pub fn new(name: impl Into<String>, colour: usize, program: PathBuf, args: ProcArgs) -> Self {
        ProcSpec {
            name: name.into(),
            colour,
            program,
            args,
            launcher: Vec::new(),
        }
    }

    /// What is executed: the launcher's program (or ours), and every word after it.
    pub fn argv(&self) -> anyhow::Result<(PathBuf, Vec<String>)> {
        let mut words = self.args.words()?;
        let Some((launcher, first)) = self.launcher.split_first() else {
            return Ok((self.program.clone(), words));
        };
        let mut all = first.to_vec();
        all.push(self.program.display().to_string());
        all.append(&mut words);
        Ok((PathBuf::from(launcher), all))
    }

    pub fn spawn(&self) -> anyhow::Result<Proc> {
        let (program, args) = self.argv()?;
        child::spawn(
            &self.name,
            self.colour,
            &program,
            &args,
            &self.args.env_names(),
        )
    }

    /// The same process, started through `launcher` (e.g. `ip netns exec NAME`).
    pub fn wrapped(self, launcher: &[String]) -> ProcSpec {
        ProcSpec {
            launcher: launcher.to_vec(),
            ..self
        }
    }

    /// Start the world's clock at `t` simulated seconds (a restarted world resumes the run).
    pub fn resume_at(&mut self, t: f64) {
        if let ProcArgs::World(w) = &mut self.args {
            w.start_at = (t * 1000.0).round() / 1000.0;
        }
    }
}

/// How to start every process of one swarm.
#[derive(Debug, Clone)]
pub struct Recipe {
    /// Run name: every key lives under `swarm/<run>/`.
    pub run: String,
    /// The router the processes' main sessions connect to.
    pub endpoint: String,
    pub plan: PlanSource,
    /// Scale and door width every process applies to the plan.
    pub geometry: protocol::PlanGeometry,
    /// Where `swarm`, `world-service`, `robot-agent` and `face-service` are.
    pub bins: PathBuf,
    /// Simulated seconds per real second.
    pub speed: f64,
    /// Each process prints its statistics as one JSON line on stdout when it stops.
    pub stats_json: bool,
    /// Every world, agent and face service starts from these (model parameters, a compose
    /// file's `args`); the recipe sets run, router, plan, ids and clock on them.
    pub world: WorldArgs,
    pub agent: AgentArgs,
    pub face: ServeArgs,
    /// Every router the recipe starts starts from these; it sets where it listens and connects.
    pub router: RouterArgs,
    /// Mutual TLS with the swarm's certificate folder: each process gets its own identity's
    /// folder in it (`robot-<id>`, `world`, `face`).
    pub secure: Option<PathBuf>,
}

/// What the world is told about the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldRun {
    pub robots: usize,
    pub seed: u64,
    /// Simulated seconds to run (0: until stopped).
    pub duration_s: f64,
}

impl Recipe {
    /// A recipe whose processes run with their default flags.
    pub fn new(run: &str, endpoint: &str, plan: PlanSource, bins: PathBuf, speed: f64) -> Recipe {
        Recipe {
            run: run.to_string(),
            endpoint: endpoint.to_string(),
            plan,
            geometry: protocol::PlanGeometry::default(),
            bins,
            speed,
            stats_json: false,
            world: swarm_args::defaults().expect("every world flag has a default"),
            agent: swarm_args::defaults().expect("every agent flag has a default"),
            face: swarm_args::defaults().expect("every face flag has a default"),
            router: RouterArgs::default(),
            secure: None,
        }
    }

    /// In a secure swarm, bind the agents' signatures to this run: a fresh nonce unless the
    /// agents' flags already carry one (several hosts share theirs: `run_nonce` in their files).
    pub fn bind_run(&mut self) -> anyhow::Result<()> {
        if self.secure.is_some() && self.agent.run_nonce.is_none() {
            self.agent.run_nonce = Some(crate::secure::run_nonce()?);
        }
        Ok(())
    }

    /// Fail early, naming the build command, if a binary the swarm needs is missing.
    pub fn check_binaries(&self, with_face: bool) -> anyhow::Result<()> {
        for name in ["world-service", "robot-agent"]
            .into_iter()
            .chain(with_face.then_some("face-service"))
        {
            child::binary(&self.bins, name)?;
        }
        Ok(())
    }

    fn program(&self, name: &str) -> PathBuf {
        self.bins.join(name)
    }

    /// Run, plan and geometry: what every process of the swarm must agree on.
    fn swarm(&self) -> SwarmArgs {
        SwarmArgs {
            run: self.run.clone(),
            floor_scale: self.geometry.scale,
            door_width: self.geometry.door_width,
            ..SwarmArgs::default()
        }
        .with_plan(&self.plan)
    }

    /// The session flags of `identity`'s process reaching its router at `endpoint`: in a secure
    /// swarm it gets its own certificate folder, never the whole one.
    fn zenoh(
        &self,
        template: &swarm_args::ZenohArgs,
        endpoint: &str,
        identity: &str,
    ) -> swarm_args::ZenohArgs {
        let own = |d: &PathBuf| swarm_zenoh::secure::CertDir::of(d, identity).0;
        swarm_args::ZenohArgs {
            connect: vec![endpoint.to_string()],
            secure: self
                .secure
                .as_ref()
                .map(own)
                .or_else(|| template.secure.clone()),
            ..template.clone()
        }
    }

    /// The world-service of a run.
    pub fn world(&self, run: WorldRun) -> ProcSpec {
        let mut w = self.world.clone();
        w.swarm = self.swarm();
        w.zenoh = self.zenoh(&w.zenoh, &self.endpoint, "world");
        w.stats_json |= self.stats_json;
        w.robots = run.robots;
        w.speed = self.speed;
        w.seed = run.seed;
        w.duration = run.duration_s;
        ProcSpec::new(
            "world",
            0,
            self.program("world-service"),
            ProcArgs::World(Box::new(w)),
        )
    }

    /// Robot `id`'s agent.
    pub fn agent(&self, id: usize) -> ProcSpec {
        self.agent_proc(self.agent_args(id, &self.endpoint))
    }

    /// Robot `id`'s flags, reaching its router at `endpoint` (a proxy, another host): change
    /// what a scenario needs, then start it with [`Recipe::agent_proc`].
    pub fn agent_args(&self, id: usize, endpoint: &str) -> AgentArgs {
        let mut a = self.agent.clone();
        a.id = Some(id as u32);
        a.swarm = self.swarm();
        a.zenoh = self.zenoh(&a.zenoh, endpoint, &format!("robot-{id}"));
        a.stats_json |= self.stats_json;
        // At `speed` x real time the robots' clocks (their last sensor readings) differ by
        // their lag times the speed: the future-record tolerance allows half a wall second.
        a.future_tolerance_ms = (500.0 * self.speed).max(2000.0).round() as u64;
        a
    }

    /// The agent these flags describe.
    pub fn agent_proc(&self, a: AgentArgs) -> ProcSpec {
        let id = a.id.unwrap_or(0) as usize;
        ProcSpec::new(
            format!("robot-{id}"),
            id + 1,
            self.program("robot-agent"),
            ProcArgs::Agent(Box::new(a)),
        )
    }

    /// Face service number `i`.
    pub fn face(&self, i: usize) -> ProcSpec {
        let mut f = self.face.clone();
        f.run = self.swarm();
        f.zenoh = self.zenoh(&f.zenoh, &self.endpoint, "face");
        f.stats_json |= self.stats_json;
        ProcSpec::new(
            format!("face-{i}"),
            100 + i,
            self.program("face-service"),
            ProcArgs::Face(Box::new(f)),
        )
    }

    /// A bare Zenoh router (`swarm router`) listening on `listen`, joined to `connect`.
    pub fn router(&self, name: &str, colour: usize, listen: &str, connect: &[String]) -> ProcSpec {
        let r = RouterArgs {
            listen: vec![listen.to_string()],
            connect: connect.to_vec(),
            ..self.router.clone()
        };
        ProcSpec::new(
            name,
            colour,
            self.program("swarm"),
            ProcArgs::Router(Box::new(r)),
        )
    }
}

impl Recipe {
    /// Robot `id`'s `swarm-ros2-bridge` for a robot that keeps DDS: its ROS 2 topics (on DDS
    /// domain `id`, un-namespaced as a robot's bringup makes them) onto Zenoh as
    /// `robot<id>/<topic>`, where `robot-agent --ros-keys bridge` finds them.
    pub fn bridge(&self, id: usize, endpoint: &str) -> anyhow::Result<ProcSpec> {
        use swarm_args::bridge_flags::BridgeArgs;
        let mut b: BridgeArgs = swarm_args::defaults()?;
        b.namespace = format!("robot{id}");
        b.domain = Some(id as u32);
        b.zenoh = self.zenoh(&b.zenoh, endpoint, &b.identity()?);
        Ok(ProcSpec::new(
            format!("bridge-{id}"),
            id + 1,
            self.program("swarm-ros2-bridge"),
            ProcArgs::Bridge(Box::new(b)),
        ))
    }
}

/// Where the sibling binaries are: `--bin-dir`, else the directory of the running `swarm`.
pub fn bin_dir(explicit: Option<&Path>) -> anyhow::Result<PathBuf> {
    child::bin_dir(explicit)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recipe() -> Recipe {
        let mut r = Recipe::new(
            "r1",
            "tcp/127.0.0.1:7447",
            PlanSource::Builtin("B".into()),
            PathBuf::from("/bin-dir"),
            20.0,
        );
        r.stats_json = true;
        r.agent.brain.range = 3.0;
        r
    }

    fn flag(p: &ProcSpec, f: &str) -> Option<String> {
        let words = p.argv().unwrap().1;
        let f = format!("{f}=");
        words
            .iter()
            .find_map(|w| w.strip_prefix(&f).map(str::to_string))
    }

    #[test]
    fn every_process_gets_the_run_router_and_plan() {
        let r = recipe();
        let world = r.world(WorldRun {
            robots: 3,
            seed: 9,
            duration_s: 60.0,
        });
        let agent = r.agent(2);
        let face = r.face(0);
        for p in [&world, &agent, &face] {
            assert_eq!(flag(p, "--run").as_deref(), Some("r1"), "{p:?}");
            assert_eq!(
                flag(p, "--connect").as_deref(),
                Some("tcp/127.0.0.1:7447"),
                "{p:?}"
            );
            assert_eq!(flag(p, "--env").as_deref(), Some("B"), "{p:?}");
            assert!(p.argv().unwrap().1.contains(&"--stats-json".to_string()));
        }
        assert_eq!(agent.program, PathBuf::from("/bin-dir/robot-agent"));
        assert_eq!(flag(&agent, "--id").as_deref(), Some("2"));
        assert_eq!(flag(&agent, "--range").as_deref(), Some("3.0"));
        // 20 x real time: half a wall second of clock skew is 10 simulated seconds.
        assert_eq!(
            flag(&agent, "--future-tolerance-ms").as_deref(),
            Some("10000")
        );
        assert_eq!(flag(&world, "--robots").as_deref(), Some("3"));
        assert_eq!(flag(&world, "--speed").as_deref(), Some("20.0"));
        assert_eq!(face.argv().unwrap().1[0], "serve");
    }

    /// What a process is started with parses, in its own binary's flags, to the value the
    /// recipe built.
    #[test]
    fn every_command_line_parses_back_to_its_value() {
        let r = recipe();
        let world = r.world(WorldRun {
            robots: 3,
            seed: 9,
            duration_s: 60.0,
        });
        let ProcArgs::World(w) = &world.args else {
            panic!("a world")
        };
        let back: WorldArgs = swarm_args::parse_bare(&world.argv().unwrap().1).unwrap();
        assert_eq!(&back, w.as_ref());
        let agent = r.agent(1);
        let ProcArgs::Agent(a) = &agent.args else {
            panic!("an agent")
        };
        let back: AgentArgs = swarm_args::parse_bare(&agent.argv().unwrap().1).unwrap();
        assert_eq!(&back, a.as_ref());
    }

    #[test]
    fn a_restarted_world_resumes_and_wrapping_keeps_the_command() {
        let mut w = recipe().world(WorldRun {
            robots: 1,
            seed: 1,
            duration_s: 0.0,
        });
        w.resume_at(12.5);
        w.resume_at(30.0);
        assert_eq!(flag(&w, "--start-at").as_deref(), Some("30.0"));
        let a = recipe().agent(0);
        let n = a.argv().unwrap().1.len();
        let wrapped = a.wrapped(&["ip".into(), "netns".into(), "exec".into(), "h1".into()]);
        let (program, words) = wrapped.argv().unwrap();
        assert_eq!(program, PathBuf::from("ip"));
        assert_eq!(words[3], "/bin-dir/robot-agent");
        assert_eq!(words.len(), n + 4);
    }
}
