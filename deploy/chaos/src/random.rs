//! Runs a drawn fault schedule ([`super::schedule`]) on the harness: each epoch's faults start
//! and heal at their drawn times, overlapping, and the history checker scores the epoch once the
//! last has healed (one report row per epoch, fault `random`).

use super::harness::{AgentFault, Harness};
use super::report::{FaultRow, MemorySample};
use super::schedule::Planned;
use super::stall::signal;
use super::Scenario;
use std::time::{Duration, Instant};

impl Harness {
    /// The checker's row and every process's memory after each epoch.
    pub(super) async fn random(
        &mut self,
        plan: &[Planned],
    ) -> anyhow::Result<(Vec<FaultRow>, Vec<MemorySample>)> {
        let epochs = plan.last().map_or(0, |p| p.epoch + 1);
        let mut rows = Vec::new();
        let mut memory = Vec::new();
        let began = Instant::now();
        let bar = indicatif::ProgressBar::new(epochs as u64).with_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} random schedule: epoch {pos}/{len} [{elapsed_precise}] {msg}",
            )
            .expect("a valid template"),
        );
        for e in 0..epochs {
            let faults: Vec<&Planned> = plan.iter().filter(|p| p.epoch == e).collect();
            let mut events: Vec<(f64, bool, &Planned)> = faults
                .iter()
                .flat_map(|p| [(p.at_s, true, *p), (p.end_s(), false, *p)])
                .collect();
            events.sort_by(|a, b| a.0.total_cmp(&b.0));
            let t0 = Instant::now();
            for (at, start, p) in events {
                let due = t0 + Duration::from_secs_f64(at);
                tokio::time::sleep_until(due.into()).await;
                tracing::info!(
                    epoch = e,
                    fault = %p.fault,
                    victim = p.victim,
                    start,
                    "random fault"
                );
                if start {
                    self.start_fault(p).await?;
                } else {
                    self.heal_fault(p).await?;
                }
            }
            // The checker's K periods run from when the network is back, as in the scenarios:
            // Zenoh's reconnection takes wall seconds (up to ~2 s for a router link), which at
            // 10x are more simulated periods than K. How long it took is the reconnect column.
            let reconnect = self.everyone_heard(Instant::now()).await;
            if let Some(face) = self.face.as_mut() {
                swarm_supervise::distributed::wait_for_face_service(
                    &self.observer,
                    &self.keys,
                    std::slice::from_mut(face),
                )
                .await?;
            }
            let mut row = self
                .finish("random", faults.len() as u64, self.processes(), reconnect)
                .await?;
            row.counters.insert("epoch".into(), e as u64);
            bar.set_message(format!(
                "{} violations so far",
                rows.iter()
                    .chain(std::iter::once(&row))
                    .map(|r: &FaultRow| r.violations.len())
                    .sum::<usize>()
            ));
            bar.inc(1);
            rows.push(row);
            memory.push(MemorySample {
                epoch: e,
                wall_s: began.elapsed().as_secs_f64(),
                processes: self.memory(),
            });
        }
        bar.finish_and_clear();
        Ok((rows, memory))
    }

    /// Wall ms from `since` until every agent and the world are heard on the body router and
    /// every agent's gossip on both radio routers (one entry per process and router heard).
    async fn everyone_heard(&self, since: Instant) -> Vec<f64> {
        let mut heard = Vec::new();
        heard.extend(self.heard_after("world", since).await);
        for id in 0..self.agents.len() {
            heard.extend(self.heard_after(&format!("robot-{id}"), since).await);
            for g in [0, 1] {
                heard.extend(self.gossip_after(g, id, since).await);
            }
        }
        heard
    }

    fn victim(&self, p: &Planned) -> anyhow::Result<usize> {
        let v = p
            .victim
            .ok_or_else(|| anyhow::anyhow!("{} needs a victim", p.fault))? as usize;
        anyhow::ensure!(v < self.agents.len(), "no robot {v}");
        Ok(v)
    }

    async fn start_fault(&mut self, p: &Planned) -> anyhow::Result<()> {
        match p.fault {
            Scenario::AgentCrash => {
                let v = self.victim(p)?;
                Self::kill9(&mut self.agents[v]).await
            }
            Scenario::SlowConsumer => {
                let v = self.victim(p)?;
                if let Some(pid) = self.agents[v].pid() {
                    signal(pid, libc::SIGSTOP);
                }
            }
            Scenario::LinkCut => self.radio.links[self.victim(p)?].cut(),
            Scenario::SlowLink => self.radio.links[self.victim(p)?].slow(200, 100),
            Scenario::Partition => self.radio.between.cut(),
            Scenario::RadioRouterCrash => Self::kill9(&mut self.radio.routers[0]).await,
            Scenario::RouterCrash => Self::kill9(&mut self.router).await,
            Scenario::WorldCrash => Self::kill9(&mut self.world).await,
            Scenario::Blackhole | Scenario::RandomLoss => {
                let v = self.victim(p)?;
                // A namespace per victim: two of these may overlap in one epoch.
                let tag = std::process::id()
                    .wrapping_mul(8)
                    .wrapping_add(v as u32 + 2);
                let away = self.move_to_own_host(v, tag, false).await?;
                away.host.set_loss(if p.fault == Scenario::Blackhole {
                    1.0
                } else {
                    0.3
                })?;
                self.away.insert(v, away);
            }
            Scenario::DiskFull => {
                let v = self.victim(p)?;
                self.fill_disk_of(v).await?
            }
            Scenario::FaceOutage => {
                let Some(face) = self.face.as_mut() else {
                    anyhow::bail!("face-outage needs the schedule's swarm to run a face service");
                };
                Self::kill9(face).await
            }
            Scenario::PowerLoss | Scenario::ClockSkew => {
                let v = self.victim(p)?;
                let param = p.param.unwrap_or(0);
                let fault = if p.fault == Scenario::PowerLoss {
                    AgentFault::PowerCut(param.unsigned_abs())
                } else {
                    AgentFault::ClockOffset(param)
                };
                let _ = self.agents[v].stop(Duration::from_secs(5)).await;
                self.launcher.extra_of.insert(v, fault);
                self.agents[v] = self.launcher.agent(v)?;
            }
            other => anyhow::bail!("the random schedule has no fault {other}"),
        }
        Ok(())
    }

    async fn heal_fault(&mut self, p: &Planned) -> anyhow::Result<()> {
        match p.fault {
            Scenario::AgentCrash => {
                let v = self.victim(p)?;
                self.agents[v] = self.launcher.agent(v)?;
            }
            Scenario::SlowConsumer => {
                let v = self.victim(p)?;
                if let Some(pid) = self.agents[v].pid() {
                    signal(pid, libc::SIGCONT);
                }
            }
            Scenario::LinkCut | Scenario::SlowLink => self.radio.links[self.victim(p)?].restore(),
            Scenario::Partition => self.radio.between.restore(),
            Scenario::RadioRouterCrash => self.spawn_radio_router_a()?,
            Scenario::RouterCrash => self.router = self.launcher.router()?,
            Scenario::WorldCrash => {
                let resume = self.seen.lock().expect("seen").clock.as_secs_f64();
                self.world = self.launcher.world(resume)?;
            }
            Scenario::Blackhole | Scenario::RandomLoss => {
                let v = self.victim(p)?;
                if let Some(away) = self.away.remove(&v) {
                    away.host.clear_loss()?;
                    self.bring_home(v, away, false).await?;
                }
            }
            Scenario::DiskFull => {
                let v = self.victim(p)?;
                self.heal_disk_of(v).await?
            }
            // Started, not waited for: the body router may be down under another fault of the
            // epoch, whose heal is queued after this one (the epoch's end waits for an answer).
            Scenario::FaceOutage => self.face = Some(self.launcher.face()?),
            Scenario::PowerLoss | Scenario::ClockSkew => {
                // A power cut not reached by now is a plain crash; a skewed clock is set right.
                let v = self.victim(p)?;
                if p.fault == Scenario::PowerLoss {
                    Self::kill9(&mut self.agents[v]).await;
                } else {
                    let _ = self.agents[v].stop(Duration::from_secs(5)).await;
                }
                self.launcher.extra_of.remove(&v);
                self.agents[v] = self.launcher.agent(v)?;
            }
            other => anyhow::bail!("the random schedule has no fault {other}"),
        }
        Ok(())
    }
}
