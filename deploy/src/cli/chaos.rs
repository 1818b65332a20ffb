//! `swarm chaos`'s flags.

use super::{AttackTarget, RandomKinds, Sabotage};
use clap::Args;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ChaosArgs {
    /// Robots in each scenario's swarm.
    #[arg(long, default_value_t = 4)]
    pub robots: usize,
    /// Simulated seconds per real second.
    #[arg(long, default_value_t = 10.0)]
    pub speed: f64,
    /// Seed of the worlds and of the random schedule (`--random`).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Scenarios to run (default: all): agent-crash, world-crash, router-crash,
    /// radio-router-crash, router-crash-under-load (radio router A killed under a 10x gossip
    /// flood), slow-consumer (SIGSTOP an agent 30 s), reorder-duplicate (captured
    /// gossip replayed shuffled and twice), state-corrupt (an agent's state file damaged while
    /// it is down), disk-full (an agent's state on a full tmpfs), power-loss (power cut at three
    /// points of a save), clock-skew (agents +-0.5 s and +-5 s off), blackhole (iptables DROP of every packet of one agent for 60 s), link-cut,
    /// slow-link, partition, bad-input, overload, face-outage and face-flood (these run the
    /// world on real images with a face service; the flood mixes in 4096 x 4096 JPEG bombs),
    /// payload-64mib (64 MiB puts on every kind of key), attacks (a hostile peer with a stolen robot certificate
    /// against a secure swarm of its own).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// What the attacks scenario attacks: the secure swarm, or a plain one (the baseline that
    /// shows what the security stops).
    #[arg(long = "attack-target", value_enum, default_value = "secure")]
    pub attack_target: AttackTarget,
    /// The attacks scenario's attacks to run, comma-separated (default: all 23; an unknown
    /// name is an error that lists them).
    #[arg(long = "attack", value_delimiter = ',')]
    pub attack: Vec<String>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Directory holding world-service, robot-agent and face-service (default: beside swarm).
    #[arg(long = "bin-dir")]
    pub bin_dir: Option<PathBuf>,
    /// Break the swarm on purpose, to show the checks catch it (comma-separated for several):
    /// `no-merge` makes robot 1 ignore all gossip (its violations must then be reported);
    /// `physical-clock` drops the hybrid clock (clock-skew must then report sightings
    /// outranked by stale records); `fifo-face` drops the face service's per-robot turns
    /// (face-flood starves the robots); see each value's help for the others.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub sabotage: Vec<Sabotage>,
    /// Instead of the scenarios: faults drawn from --seed (kinds, victims, overlaps,
    /// durations), epoch after epoch for --minutes, the history checker after each. The
    /// report adds "seed" and "schedule"; the same seed draws the same schedule.
    #[arg(long)]
    pub random: bool,
    /// With --random: minutes of faults (the checker's waits come on top).
    #[arg(long, default_value_t = 10.0)]
    pub minutes: f64,
    /// With --random: `default` draws the faults any machine can run (crashes, stops, cuts,
    /// slow links, partitions, router and world crashes, power cuts, skewed clocks); `all` adds
    /// those that need root (blackhole, random loss, disk-full) where the machine has it and
    /// the face service's outage (the swarm then runs on real images with a face service),
    /// and lists as skipped, with why, those the machine cannot run.
    #[arg(long, value_enum, default_value = "default")]
    pub kinds: RandomKinds,
}
