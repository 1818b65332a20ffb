//! How the chaos swarm's processes are started and restarted: the recipe (agents with their
//! histories, the long radio range), each robot's radio link through its proxy, and the faults a
//! scenario puts into a robot's next start.

use super::{netns, proxy, ChaosSpec};
use robot_agent::cli::ClockRuleArg;
use std::collections::HashMap;
use std::path::PathBuf;
use swarm_supervise::child::{self, Proc};
use swarm_supervise::recipe::{ProcSpec, Recipe, WorldRun};
use world_service::PerceptionKind;

/// The chaos swarm's radio range, m: every robot in range of every other, so what the checker
/// measures is the network's doing, not the floor's (robots in far rooms would otherwise meet
/// only by chance).
const CHAOS_RANGE_M: f64 = 100.0;

/// The radio network: two routers, A and B, joined through a proxy (cut it: a partition), and
/// each robot's radio link through its own proxy to router A (even ids) or B (odd ids).
pub(super) struct Radio {
    pub(super) routers: [Proc; 2],
    pub(super) endpoints: [String; 2],
    pub(super) between: proxy::Proxy,
    pub(super) links: Vec<proxy::Proxy>,
}

pub(super) fn socket_of(endpoint: &str) -> anyhow::Result<std::net::SocketAddr> {
    Ok(endpoint.trim_start_matches("tcp/").parse()?)
}

/// Radio group of a robot: 0 (router A) or 1 (router B).
pub(super) fn group(id: usize) -> usize {
    id % 2
}

impl Radio {
    pub(super) async fn start(recipe: &Recipe, robots: usize) -> anyhow::Result<Radio> {
        let a = format!("tcp/127.0.0.1:{}", child::free_port()?);
        let b = format!("tcp/127.0.0.1:{}", child::free_port()?);
        let ra = recipe.router("radio-a", 8, &a, &[]).spawn()?;
        let between = proxy::Proxy::start(socket_of(&a)?).await?;
        let rb = recipe
            .router("radio-b", 9, &b, &[between.endpoint()])
            .spawn()?;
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

/// A fault a scenario puts into one robot's next start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum AgentFault {
    /// The state file's disk dies at this operation (`--chaos-power-cut`).
    PowerCut(u64),
    /// The robot's clock runs this many ms ahead (`--clock-offset-ms`).
    ClockOffset(i64),
}

/// How the chaos swarm's processes are started: the recipe (with `--state-dir` for every agent),
/// each robot's radio link, and what the world is told.
pub(super) struct Launcher {
    pub(super) recipe: Recipe,
    /// Each robot's radio endpoint (its proxy).
    pub(super) radio: Vec<String>,
    pub(super) state_dir: PathBuf,
    pub(super) world: WorldRun,
    /// Robot whose agent ignores all gossip (the checker's own failure test).
    pub(super) sabotaged: Option<usize>,
    /// Robot whose agent relays nothing it heard (the gossip audit's failure test).
    pub(super) no_relay: Option<usize>,
    /// Every agent stamps by its own clock alone (the clock-skew scenario's sabotage).
    pub(super) physical_clock: bool,
    /// Every agent's records writer gives up after a failed save (disk-full's sabotage).
    pub(super) no_save_retry: bool,
    /// KiB every agent leaks per sensor reading (the leak sabotage).
    pub(super) leak_kib: usize,
    /// Robots whose state lives elsewhere (the disk-full scenario's tmpfs).
    pub(super) state_dir_of: HashMap<usize, PathBuf>,
    /// What a scenario does to one robot's next start (a power cut, a clock offset).
    pub(super) extra_of: HashMap<usize, AgentFault>,
}

impl Launcher {
    pub(super) fn face(&self) -> anyhow::Result<Proc> {
        self.recipe.face(0).spawn()
    }

    fn agent_spec(&self, id: usize, body: &str, radio: &str) -> ProcSpec {
        let mut a = self.recipe.agent_args(id, body);
        a.radio_connect = vec![radio.to_string()];
        a.state_dir = Some(
            self.state_dir_of
                .get(&id)
                .unwrap_or(&self.state_dir)
                .clone(),
        );
        a.chaos_drop_gossip = self.sabotaged == Some(id);
        a.chaos_no_relay = self.no_relay == Some(id);
        if self.physical_clock {
            a.clock_rule = ClockRuleArg::Physical;
        }
        a.chaos_no_save_retry = self.no_save_retry;
        a.chaos_leak_kib = self.leak_kib;
        match self.extra_of.get(&id) {
            Some(AgentFault::PowerCut(op)) => a.chaos_power_cut = Some(*op),
            Some(AgentFault::ClockOffset(ms)) => a.clock_offset_ms = *ms,
            None => {}
        }
        self.recipe.agent_proc(a)
    }

    /// Where the agents append their histories.
    pub(super) fn history_dir(&self) -> PathBuf {
        self.state_dir.join("history")
    }

    pub(super) fn agent(&self, id: usize) -> anyhow::Result<Proc> {
        self.agent_spec(id, &self.recipe.endpoint, &self.radio[id])
            .spawn()
    }

    /// The agent on a host of its own (a network namespace), reaching the swarm at `body` and
    /// `radio` (forwarders on this side of the veth pair).
    pub(super) fn agent_in(
        &self,
        id: usize,
        host: &netns::LossyHost,
        body: &str,
        radio: &str,
    ) -> anyhow::Result<Proc> {
        self.agent_spec(id, body, radio)
            .wrapped(&host.exec())
            .spawn()
    }

    pub(super) fn world(&self, start_at: f64) -> anyhow::Result<Proc> {
        let mut w = self.recipe.world(self.world);
        w.resume_at(start_at);
        w.spawn()
    }

    pub(super) fn router(&self) -> anyhow::Result<Proc> {
        self.recipe
            .router("router", 7, &self.recipe.endpoint, &[])
            .spawn()
    }
}

/// The chaos swarm's recipe: agents with histories and a long radio range (faults are the
/// subject, not the walk), perception real only where a scenario needs the face service.
pub(super) fn chaos_recipe(
    spec: &ChaosSpec,
    run: &str,
    endpoint: &str,
    state_dir: &std::path::Path,
    images: bool,
) -> anyhow::Result<Recipe> {
    let mut recipe = Recipe {
        stats_json: true,
        ..Recipe::new(
            run,
            endpoint,
            swarm_files::PlanSource::Builtin("A".into()),
            child::bin_dir(spec.bin_dir.as_deref())?,
            spec.speed,
        )
    };
    recipe.agent.history_dir = Some(state_dir.join("history"));
    recipe.agent.brain.range = CHAOS_RANGE_M;
    // One queue for all robots, first come first served: the face-flood sabotage.
    if spec.sabotaged(super::Sabotage::FifoFace) {
        recipe.face.batch.queue_per_robot = 256;
    }
    // Messages of any size reassembled by every process: payload-64mib's sabotage.
    if spec.sabotaged(super::Sabotage::UnboundedTransport) {
        recipe.world.zenoh.chaos_unbounded_transport = true;
        recipe.agent.zenoh.chaos_unbounded_transport = true;
        recipe.router.chaos_unbounded_transport = true;
    }
    recipe.world.sim.perception = if images {
        PerceptionKind::Images
    } else {
        PerceptionKind::Parametric
    };
    recipe.check_binaries(images)?;
    child::binary(&recipe.bins, "swarm")?;
    Ok(recipe)
}
