//! The process recipe: the one place that knows how each process of a swarm is started: its
//! program, its name and log colour, and its flags (run name, router, floor plan, model flags,
//! ids, clock). `swarm run`, `swarm up`, `swarm chaos` and the benches start processes only
//! through it, so a flag every agent needs is one line here.

use super::child::{self, Proc};
use std::path::{Path, PathBuf};
use swarm_files::PlanSource;

/// One process to start: what `docker-compose` calls a service's command.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcSpec {
    pub name: String,
    /// Picks its log colour.
    pub colour: usize,
    pub program: PathBuf,
    pub args: Vec<String>,
}

impl ProcSpec {
    pub fn spawn(&self) -> anyhow::Result<Proc> {
        child::spawn(&self.name, self.colour, &self.program, &self.args)
    }

    /// The same process, started through `launcher` (e.g. `ip netns exec NAME`).
    pub fn wrapped(self, launcher: &[String]) -> ProcSpec {
        let Some((program, first)) = launcher.split_first() else {
            return self;
        };
        let mut args = first.to_vec();
        args.push(self.program.display().to_string());
        args.extend(self.args);
        ProcSpec {
            program: PathBuf::from(program),
            args,
            ..self
        }
    }

    /// Start the world's clock at `t` simulated seconds (a restarted world resumes the run).
    pub fn resume_at(&mut self, t: f64) {
        if let Some(i) = self.args.iter().position(|a| a == "--start-at") {
            self.args.drain(i..(i + 2).min(self.args.len()));
        }
        self.args
            .extend(["--start-at".to_string(), format!("{t:.3}")]);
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
    /// Where `swarm`, `world-service`, `robot-agent` and `face-service` are.
    pub bins: PathBuf,
    /// Simulated seconds per real second.
    pub speed: f64,
    /// Each process prints its statistics as one JSON line on stdout when it stops.
    pub stats_json: bool,
    /// Flags passed on to every world, agent and face service (model parameters, a compose
    /// file's `args`).
    pub world_flags: Vec<String>,
    pub agent_flags: Vec<String>,
    pub face_flags: Vec<String>,
    /// Mutual TLS with the certificates in this directory: each process connects as its role
    /// (`robot-<id>`, `world`, `face`).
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
    /// A recipe with no extra flags.
    pub fn new(run: &str, endpoint: &str, plan: PlanSource, bins: PathBuf, speed: f64) -> Recipe {
        Recipe {
            run: run.to_string(),
            endpoint: endpoint.to_string(),
            plan,
            bins,
            speed,
            stats_json: false,
            world_flags: Vec::new(),
            agent_flags: Vec::new(),
            face_flags: Vec::new(),
            secure: None,
        }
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

    /// Flags of every swarm process: run, router, floor plan, then `extra`.
    fn common(&self, endpoint: &str, extra: &[String]) -> Vec<String> {
        let mut v = vec![
            "--run".to_string(),
            self.run.clone(),
            "--connect".into(),
            endpoint.to_string(),
        ];
        v.extend(self.plan.flags());
        if let Some(dir) = &self.secure {
            v.extend(["--secure".into(), dir.display().to_string()]);
        }
        v.extend(extra.iter().cloned());
        if self.stats_json {
            v.push("--stats-json".into());
        }
        v
    }

    /// Agent flags that depend on the speed: at `speed` x real time the robots' clocks (their
    /// last sensor readings) differ by their lag times the speed, so the future-record tolerance
    /// allows half a wall second of it.
    fn agent_speed_args(&self) -> Vec<String> {
        let tolerance = (500.0 * self.speed).max(2000.0).round() as u64;
        vec!["--future-tolerance-ms".into(), tolerance.to_string()]
    }

    /// The world-service of a run.
    pub fn world(&self, run: WorldRun) -> ProcSpec {
        let mut args = self.common(&self.endpoint, &self.world_flags);
        args.extend([
            "--robots".into(),
            run.robots.to_string(),
            "--speed".into(),
            self.speed.to_string(),
            "--seed".into(),
            run.seed.to_string(),
            "--duration".into(),
            run.duration_s.to_string(),
        ]);
        ProcSpec {
            name: "world".into(),
            colour: 0,
            program: self.program("world-service"),
            args,
        }
    }

    /// Robot `id`'s agent.
    pub fn agent(&self, id: usize) -> ProcSpec {
        self.agent_via(id, &self.endpoint, &[])
    }

    /// Robot `id`'s agent reaching its router at `endpoint` (a proxy, another host), with
    /// `extra` flags of its own (its radio link, say).
    pub fn agent_via(&self, id: usize, endpoint: &str, extra: &[String]) -> ProcSpec {
        let mut args = self.common(endpoint, &self.agent_flags);
        args.extend(self.agent_speed_args());
        args.extend(["--id".into(), id.to_string()]);
        args.extend(extra.iter().cloned());
        ProcSpec {
            name: format!("robot-{id}"),
            colour: id + 1,
            program: self.program("robot-agent"),
            args,
        }
    }

    /// Face service number `i`.
    pub fn face(&self, i: usize) -> ProcSpec {
        let mut args = vec!["serve".to_string()];
        args.extend(self.common(&self.endpoint, &self.face_flags));
        ProcSpec {
            name: format!("face-{i}"),
            colour: 100 + i,
            program: self.program("face-service"),
            args,
        }
    }

    /// A bare Zenoh router (`swarm router`) listening on `listen`, joined to `connect`.
    pub fn router(&self, name: &str, colour: usize, listen: &str, connect: &[String]) -> ProcSpec {
        let mut args = vec!["router".to_string(), "--listen".into(), listen.to_string()];
        if !connect.is_empty() {
            args.extend(["--connect".into(), connect.join(",")]);
        }
        ProcSpec {
            name: name.to_string(),
            colour,
            program: self.program("swarm"),
            args,
        }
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
        r.agent_flags = vec!["--range".into(), "3".into()];
        r
    }

    fn flag<'a>(p: &'a ProcSpec, f: &str) -> Option<&'a str> {
        p.args.windows(2).find(|w| w[0] == f).map(|w| w[1].as_str())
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
            assert_eq!(flag(p, "--run"), Some("r1"), "{p:?}");
            assert_eq!(flag(p, "--connect"), Some("tcp/127.0.0.1:7447"), "{p:?}");
            assert_eq!(flag(p, "--env"), Some("B"), "{p:?}");
            assert!(p.args.contains(&"--stats-json".to_string()), "{p:?}");
        }
        assert_eq!(agent.program, PathBuf::from("/bin-dir/robot-agent"));
        assert_eq!(flag(&agent, "--id"), Some("2"));
        assert_eq!(flag(&agent, "--range"), Some("3"));
        // 20 x real time: half a wall second of clock skew is 10 simulated seconds.
        assert_eq!(flag(&agent, "--future-tolerance-ms"), Some("10000"));
        assert_eq!(flag(&world, "--robots"), Some("3"));
        assert_eq!(flag(&world, "--speed"), Some("20"));
        assert_eq!(face.args[0], "serve");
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
        assert_eq!(flag(&w, "--start-at"), Some("30.000"));
        assert_eq!(w.args.iter().filter(|a| *a == "--start-at").count(), 1);
        let a = recipe().agent(0);
        let n = a.args.len();
        let wrapped = a.wrapped(&["ip".into(), "netns".into(), "exec".into(), "h1".into()]);
        assert_eq!(wrapped.program, PathBuf::from("ip"));
        assert_eq!(wrapped.args[3], "/bin-dir/robot-agent");
        assert_eq!(wrapped.args.len(), n + 4);
    }
}
