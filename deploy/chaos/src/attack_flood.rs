//! The forgery flood, harder than the red team ran it (~40 messages a second): gossip on robot 0's
//! cell 100 times a second, each message 256 fresh records that claim robot 0 saw them, under
//! well-formed but wrong signatures (so each check that is made runs in full: ~25 000 a second,
//! more than one core's worth). What it must not do is slow the victim down or eat its CPU: the
//! effects are robot 0's commands per control step, and the cores its process used, during the
//! flood against the same length just before it. The agents' cheap-first checks (one record per
//! person per message, a budget of checks per sender) are what holds; `--sabotage verify-all`
//! lifts both to show the measures bite. Which of the two bites depends on the machine: an
//! agent given a core of its own checks everything and still answers its sensors in time (the
//! loop takes a reading between two messages), so only its CPU shows the flood; an agent short
//! of CPU falls behind.

use super::attack_swarm::VICTIM;
use super::attacks::{row, Attacker, SETTLE};
use super::report::AttackRow;
use protocol::*;
use std::time::{Duration, Instant};

/// How long the flood lasts, and the baseline before it (wall time).
const FLOOD: Duration = Duration::from_secs(4);
const RECORDS_PER_MESSAGE: usize = 256;
/// One message per period: 100 a second.
const PERIOD: Duration = Duration::from_millis(10);
/// The world's control step: a robot that keeps up sends one command per step.
const CONTROL_STEP_MS: u64 = 100;
/// Below this fraction of its own rate before the flood, a victim has been slowed down.
const KEPT: f64 = 0.8;
/// More CPU than this (cores) spent under the flood than before it, and the flood has cost the
/// victim. Defended, robot 0 spends ~0.05 cores more (decoding, one check per person per
/// message); checking every signature, ~0.95 more: the work the budget keeps out.
const EXTRA_CORES: f64 = 0.3;

impl Attacker<'_> {
    /// Robot 0's own commands (not the attacker's reversing ones) per control step in `[from, to)`.
    fn commands_per_step(&self, from: SimTime, to: SimTime) -> f64 {
        let w = self.s.watch.lock().expect("watch");
        let n = w
            .victim_cmds
            .iter()
            .filter(|c| c.robot == VICTIM && c.velocity.linear >= 0.0)
            .filter(|c| c.at >= from && c.at < to)
            .count();
        let steps = to.0.saturating_sub(from.0) as f64 / CONTROL_STEP_MS as f64;
        if steps > 0.0 {
            n as f64 / steps
        } else {
            0.0
        }
    }

    /// Robot 0's CPU seconds so far (0 if its process cannot be read).
    fn victim_cpu(&self) -> f64 {
        self.s.agents[VICTIM.0 as usize]
            .usage()
            .map_or(0.0, |u| u.cpu_s)
    }

    /// A message's records: fresh, named after the run's people in turn, "seen by" robot 0, and
    /// carrying the signature of the first one (made with the stolen key), wrong for all.
    fn flood_records(&self, now: SimTime, k: u64) -> anyhow::Result<Vec<Record>> {
        let people = &self.s.people;
        anyhow::ensure!(!people.is_empty(), "the world has no people to name");
        let first = self.signed(Record {
            person: people[0].clone(),
            location: LocationId(1),
            seen_at: now.plus_ms(500 + k % 1000),
            seen_by: VICTIM,
            signature: None,
        })?;
        Ok((0..RECORDS_PER_MESSAGE)
            .map(|i| Record {
                person: people[i % people.len()].clone(),
                seen_at: first.seen_at.plus_ms(i as u64),
                ..first.clone()
            })
            .collect())
    }

    pub(super) async fn forgery_flood(&mut self) -> anyhow::Result<AttackRow> {
        let before_from = self.s.now();
        let cpu_before_from = self.victim_cpu();
        tokio::time::sleep(FLOOD).await;
        let from = self.s.now();
        let before = self.commands_per_step(before_from, from);
        let cpu_from = self.victim_cpu();
        let start = Instant::now();
        let (mut tried, mut k) = (0, 0u64);
        let mut sent = Vec::new();
        while start.elapsed() < FLOOD {
            let Some(pose) = self.poses.lock().expect("poses").get(&VICTIM).copied() else {
                anyhow::bail!("robot 0 has not gossiped: no pose to flood next to");
            };
            let records = self.flood_records(self.s.now(), k)?;
            let g = Gossip {
                sender: self.s.attacker(),
                sender_pose: pose,
                sent_at: self.s.now(),
                records: records.clone(),
            };
            self.put(self.s.keys.gossip(Cell::of(pose.x, pose.y, 2.5)), &g)
                .await?;
            tried += records.len() as u64;
            // A sample to look for in the beliefs: each person's newest of the message (the
            // one a swarm without signatures would keep).
            if k % 40 == 0 {
                sent.extend(records.into_iter().rev().take(4));
            }
            k += 1;
            tokio::time::sleep(PERIOD).await;
        }
        let to = self.s.now();
        let during = self.commands_per_step(from, to);
        let flood_wall = start.elapsed().as_secs_f64();
        let cores_before = (cpu_from - cpu_before_from) / FLOOD.as_secs_f64();
        let cores_during = (self.victim_cpu() - cpu_from) / flood_wall;
        tokio::time::sleep(SETTLE).await;
        let (accepted, holders) = self.held(&sent);
        let mut effects = self.crashed();
        if during < KEPT * before {
            effects.push(format!(
                "robot 0 sent {during:.2} commands per control step under the flood, {before:.2} \
                 before it"
            ));
        }
        if cores_during - cores_before > EXTRA_CORES {
            effects.push(format!(
                "robot 0 spent {cores_during:.2} cores under the flood, {cores_before:.2} before it"
            ));
        }
        if !holders.is_empty() {
            effects.push(format!(
                "{accepted} flooded records held by robots {holders:?}"
            ));
        }
        tracing::info!(
            before,
            during,
            cores_before,
            cores_during,
            messages = k,
            "forgery flood"
        );
        Ok(row(
            "forgery-flood",
            tried,
            tried.saturating_sub(accepted),
            effects,
        ))
    }
}
