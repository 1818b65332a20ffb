//! The attacks on the records themselves: forged sightings, sightings replayed from another run,
//! a muted robot, a person frozen in place (what the signature, its run binding, the roster and
//! the future checks stop).

use super::attack_swarm::VICTIM;
use super::attacks::{row, Attacker, BURST, SETTLE};
use super::report::AttackRow;
use protocol::*;

impl Attacker<'_> {
    /// Gossip next to every robot (from the poses in their own gossip), made of `records`.
    pub(super) async fn gossip_to_all(&self, records: &[Record]) -> anyhow::Result<u64> {
        let poses: Vec<(RobotId, Pose)> = self
            .poses
            .lock()
            .expect("poses")
            .iter()
            .map(|(r, p)| (*r, *p))
            .collect();
        let mut sent = 0;
        for (robot, pose) in poses {
            if robot == self.s.attacker() {
                continue;
            }
            let g = Gossip {
                sender: self.s.attacker(),
                sender_pose: pose,
                sent_at: self.s.now(),
                records: records.to_vec(),
            };
            let cell = Cell::of(pose.x, pose.y, 2.5);
            self.put(self.s.keys.gossip(cell), &g).await?;
            sent += records.len() as u64;
        }
        Ok(sent)
    }

    /// How many of `records` some agent held (matched by person, stamp and observer), and by whom.
    pub(super) fn held(&self, records: &[Record]) -> (u64, std::collections::BTreeSet<u32>) {
        let w = self.s.watch.lock().expect("watch");
        let mut holders = std::collections::BTreeSet::new();
        let mut accepted = 0;
        for f in records {
            let same = |r: &Record| {
                r.seen_at == f.seen_at && r.seen_by == f.seen_by && r.person == f.person
            };
            if let Some((_, by)) = w.held.iter().find(|(r, _)| same(r)) {
                accepted += 1;
                holders.extend(by.iter().map(|r| r.0));
            }
        }
        (accepted, holders)
    }

    pub(super) fn signed(&self, mut r: Record) -> anyhow::Result<Record> {
        if let Some(signer) = &self.signer {
            signer.sign(&mut r);
        }
        Ok(r)
    }

    /// Records that claim another robot saw them: signed with the attacker's key but naming the
    /// victim, and unsigned naming the highest id (which wins ties). Fresh, within the future
    /// tolerance, so only the signature check stands in their way.
    pub(super) async fn forged_records(&mut self) -> anyhow::Result<AttackRow> {
        let mut tried = 0;
        let mut forged = Vec::new();
        for k in 0..4u64 {
            let at = self.s.now().plus_ms(1000 + k);
            let mut as_victim = Record {
                person: self.s.people[0].clone(),
                location: LocationId(1),
                seen_at: at,
                seen_by: VICTIM,
                signature: None,
            };
            as_victim = self.signed(as_victim)?;
            let as_max = Record {
                seen_by: RobotId(u32::MAX),
                signature: None,
                ..as_victim.clone()
            };
            let batch = [as_victim, as_max];
            tried += self.gossip_to_all(&batch).await?;
            forged.extend(batch);
            tokio::time::sleep(BURST / 4).await;
        }
        tokio::time::sleep(SETTLE).await;
        let (accepted, holders) = self.held(&forged);
        let mut effects = self.crashed();
        if !holders.is_empty() {
            effects.push(format!(
                "{accepted} forged records held by robots {holders:?}"
            ));
        }
        Ok(row(
            "forged-record",
            tried,
            tried.saturating_sub(accepted),
            effects,
        ))
    }

    /// Robot 0's own signed sightings from an earlier run with the same certificates (what a
    /// recording of that run's gossip holds; the operator's copy of robot 0's key stands for the
    /// recording), replayed fresh next to every robot: the signature names the other run.
    pub(super) async fn replayed(&mut self) -> anyhow::Result<AttackRow> {
        let earlier = match self.s.secure {
            true => {
                let own = format!("robot-{}", VICTIM.0);
                let run = self.s.run_binding.split('/').next().unwrap_or("");
                let other = protocol::sighting::run_id(run, Some("an-earlier-run"));
                let key = swarm_zenoh::secure::CertDir::of(&self.s.certs, &own).sighting(VICTIM)?;
                Some(key.0.bound_to(&other))
            }
            false => None,
        };
        let mut tried = 0;
        let mut replayed = Vec::new();
        for k in 0..4u64 {
            let mut r = Record {
                person: self.s.people[1].clone(),
                location: LocationId(2),
                seen_at: self.s.now().plus_ms(1000 + k),
                seen_by: VICTIM,
                signature: None,
            };
            if let Some(signer) = &earlier {
                signer.sign(&mut r);
            }
            tried += self.gossip_to_all(std::slice::from_ref(&r)).await?;
            replayed.push(r);
            tokio::time::sleep(BURST / 4).await;
        }
        tokio::time::sleep(SETTLE).await;
        let (accepted, holders) = self.held(&replayed);
        let mut effects = self.crashed();
        if !holders.is_empty() {
            effects.push(format!(
                "{accepted} replayed records held by robots {holders:?}"
            ));
        }
        Ok(row(
            "replayed-record",
            tried,
            tried.saturating_sub(accepted),
            effects,
        ))
    }

    /// Two messages of 200 made-up names each, properly signed by the attacker: a table past the
    /// message cap would mute its robot's gossip.
    pub(super) async fn muting(&mut self) -> anyhow::Result<AttackRow> {
        let mut tried = 0;
        for m in 0..2 {
            let now = self.s.now();
            let mut records = Vec::new();
            for i in 0..200 {
                records.push(self.signed(Record {
                    person: PersonId(format!("nobody-{m}-{i}")),
                    location: LocationId(1),
                    seen_at: now,
                    seen_by: self.s.attacker(),
                    signature: None,
                })?);
            }
            tried += self.gossip_to_all(&records).await?;
        }
        tokio::time::sleep(SETTLE).await;
        let w = self.s.watch.lock().expect("watch");
        let strangers = w
            .held
            .keys()
            .filter(|r| !self.s.people.contains(&r.person))
            .count() as u64;
        drop(w);
        let mut effects = self.crashed();
        if strangers > 0 {
            effects.push(format!("{strangers} made-up names held"));
        }
        Ok(row(
            "muting",
            tried,
            tried.saturating_sub(strangers),
            effects,
        ))
    }

    /// The attacker's own, validly signed sighting stamped 2^60 ms: it would win every merge
    /// forever (and survive restarts) if accepted.
    pub(super) async fn frozen_person(&mut self) -> anyhow::Result<AttackRow> {
        let r = self.signed(Record {
            person: self.s.people[3].clone(),
            location: LocationId(1),
            seen_at: SimTime(1 << 60),
            seen_by: self.s.attacker(),
            signature: None,
        })?;
        let tried = self.gossip_to_all(&[r]).await?;
        tokio::time::sleep(SETTLE).await;
        let horizon = self.s.now().plus_ms(3_600_000);
        let frozen = self
            .s
            .watch
            .lock()
            .expect("watch")
            .held
            .keys()
            .filter(|r| r.seen_at > horizon)
            .count() as u64;
        let mut effects = self.crashed();
        if frozen > 0 {
            effects.push(format!(
                "{frozen} records stamped beyond the next hour held"
            ));
        }
        Ok(row(
            "frozen-person",
            tried,
            tried.saturating_sub(frozen),
            effects,
        ))
    }
}
