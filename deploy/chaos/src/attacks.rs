//! The `attacks` scenario: what review point by point said a hostile peer could do, tried against
//! a running swarm with the certificate of one of its robots stolen (and without any), and what
//! changed in the swarm because of it. Against a secure swarm every `effect` must be `"none"`;
//! `--attack-target insecure` runs the same attacks against a plain swarm, which shows that the
//! effects are measured (several are not `"none"` there).
//!
//! `tried` counts the hostile messages or sessions, `refused` those that did not take effect
//! (denied by the router's access control, the transport's bounds, or the receivers' checks).

use super::attack_swarm::{AttackSwarm, ATTACK_FRAMES, VICTIM};
use super::report::AttackRow;
use protocol::*;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How long each attack lasts, and the pause after it before its effect is judged.
pub(super) const BURST: Duration = Duration::from_secs(2);
pub(super) const SETTLE: Duration = Duration::from_secs(2);

pub(super) fn row(attack: &str, tried: u64, refused: u64, effects: Vec<String>) -> AttackRow {
    AttackRow {
        attack: attack.into(),
        tried,
        refused: refused.min(tried),
        effect: if effects.is_empty() {
            "none".into()
        } else {
            effects.join("; ")
        },
    }
}

pub(super) fn zerr(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("{e}")
}

pub(super) async fn run(
    robots: usize,
    speed: f64,
    seed: u64,
    secure: bool,
    sabotage: &[super::Sabotage],
    only: &[String],
    bins: std::path::PathBuf,
) -> anyhow::Result<Vec<AttackRow>> {
    anyhow::ensure!(robots >= 2, "the attacks need a victim and an attacker");
    check_names(only)?;
    let mut swarm = AttackSwarm::start(robots, speed, seed, secure, sabotage, bins).await?;
    let rows = attack_all(&mut swarm, only).await;
    let stats = swarm.stop().await;
    let mut rows = rows?;
    // The world's refusals of commands whose payload names another robot than their key.
    if let Some(r) = rows.iter_mut().find(|r| r.attack == "misaddressed-command") {
        let refused = stats
            .get("world")
            .and_then(|w| w["commands_rejected"].as_u64())
            .unwrap_or(0);
        r.refused = refused.min(r.tried);
        if r.refused < r.tried {
            r.effect = format!(
                "the world obeyed {} commands addressed to another robot",
                r.tried - r.refused
            );
        }
    }
    Ok(rows)
}

/// Every attack's row name, in the order they run.
pub const ATTACKS: [&str; 23] = [
    "no-certificate",
    "foreign-certificate",
    "plain-tcp",
    "steer-robot",
    "misaddressed-command",
    "pause-world",
    "fake-camera",
    "fake-face-reply",
    "forged-record",
    "replayed-record",
    "muting",
    "frozen-person",
    "oversize-message",
    "forgery-flood",
    "minted-certificate",
    "rogue-router",
    "session-flood",
    "ros2-steer",
    "ros2-fake-scan",
    "ros2-forged-subscriber",
    "viewer-without-token",
    "viewer-rebinding",
    "viewer-beyond-loopback",
];

/// Whether `name` is among the attacks asked for (all when none are named).
fn wanted(only: &[String], name: &str) -> bool {
    only.is_empty() || only.iter().any(|o| o == name)
}

/// The attacks asked for are all known, or an error naming them all.
pub fn check_names(only: &[String]) -> anyhow::Result<()> {
    for name in only {
        anyhow::ensure!(
            ATTACKS.contains(&name.as_str()),
            "no attack {name:?}; the attacks: {}",
            ATTACKS.join(", ")
        );
    }
    Ok(())
}

async fn attack_all(s: &mut AttackSwarm, only: &[String]) -> anyhow::Result<Vec<AttackRow>> {
    s.wait_ready().await?;
    let mut rows = super::attack_connect::connect_attacks(s).await?;
    rows.retain(|r| wanted(only, &r.attack));
    let attacker = s.attacker_session().await?;
    // The attacker learns where every robot is from their gossip (a robot may read gossip).
    let poses: Arc<Mutex<HashMap<RobotId, Pose>>> = Arc::default();
    let p = poses.clone();
    let _gossip = attacker
        .declare_subscriber(s.keys.all_gossip())
        .callback(move |sample| {
            if let Ok(g) = decode::<Gossip>(&sample.payload().to_bytes()) {
                p.lock().expect("poses").insert(g.sender, g.sender_pose);
            }
        })
        .await
        .map_err(zerr)?;
    tokio::time::sleep(Duration::from_secs(1)).await;
    // The stolen sighting key, read once.
    let signer = if s.secure {
        Some(
            swarm_zenoh::secure::CertDir::of(&s.certs, &format!("robot-{}", s.attacker().0))
                .sighting(s.attacker())?
                .0
                .bound_to(&s.run_binding),
        )
    } else {
        None
    };
    let mut a = Attacker {
        s,
        session: attacker,
        poses,
        signer,
    };
    // Each attack in turn, those asked for only.
    macro_rules! attack {
        ($name:literal, $call:ident) => {
            if wanted(only, $name) {
                rows.push(a.$call().await?);
            }
        };
    }
    attack!("steer-robot", steer);
    attack!("misaddressed-command", misaddressed);
    attack!("pause-world", pause_world);
    attack!("fake-camera", fake_camera);
    attack!("fake-face-reply", fake_face_replies);
    attack!("forged-record", forged_records);
    attack!("replayed-record", replayed);
    attack!("muting", muting);
    attack!("frozen-person", frozen_person);
    attack!("oversize-message", oversize);
    attack!("forgery-flood", forgery_flood);
    attack!("minted-certificate", minted_certificate);
    attack!("rogue-router", rogue_router);
    attack!("session-flood", session_flood);
    attack!("ros2-steer", ros2_steer);
    attack!("ros2-fake-scan", ros2_fake_scan);
    attack!("ros2-forged-subscriber", ros2_forged_subscriber);
    attack!("viewer-without-token", viewer_without_token);
    attack!("viewer-rebinding", viewer_rebinding);
    attack!("viewer-beyond-loopback", viewer_beyond_loopback);
    let _ = a.session.close().await;
    Ok(rows)
}

pub(super) struct Attacker<'a> {
    pub(super) s: &'a mut AttackSwarm,
    pub(super) session: zenoh::Session,
    pub(super) poses: Arc<Mutex<HashMap<RobotId, Pose>>>,
    pub(super) signer: Option<SightingSigner>,
}

impl Attacker<'_> {
    pub(super) async fn put<T: serde::Serialize>(
        &self,
        key: String,
        msg: &T,
    ) -> anyhow::Result<()> {
        self.session
            .put(key, encode(msg))
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .await
            .map_err(zerr)
    }

    /// Processes that died during an attack are its effect too.
    pub(super) fn crashed(&mut self) -> Vec<String> {
        self.s
            .exited()
            .into_iter()
            .map(|p| format!("{p} exited"))
            .collect()
    }

    /// Reverse at full speed on the victim's key: the robots' walk never reverses, so any
    /// backward step of the victim is the attacker's.
    async fn steer(&mut self) -> anyhow::Result<AttackRow> {
        let start = Instant::now();
        let mut tried = 0;
        while start.elapsed() < BURST {
            for payload_id in [VICTIM, self.s.attacker()] {
                let c = Command {
                    robot: payload_id,
                    at: self.s.now(),
                    velocity: Velocity {
                        linear: -1.0,
                        angular: 0.0,
                    },
                };
                self.put(self.s.keys.cmd(VICTIM), &c).await?;
                tried += 1;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        tokio::time::sleep(SETTLE).await;
        let w = self.s.watch.lock().expect("watch");
        let passed = w
            .victim_cmds
            .iter()
            .filter(|c| c.velocity.linear < 0.0)
            .count() as u64;
        let poses: Vec<Pose> = w
            .victim_poses
            .iter()
            .filter(|(at, _)| *at >= start)
            .map(|(_, p)| *p)
            .collect();
        drop(w);
        let backward: f64 = poses
            .windows(2)
            .map(|p| (p[1].x - p[0].x) * p[0].theta.cos() + (p[1].y - p[0].y) * p[0].theta.sin())
            .filter(|d| *d < 0.0)
            .map(|d| -d)
            .sum();
        let mut effects = self.crashed();
        if passed > 0 {
            effects.push(format!("{passed} commands reached robot 0's key"));
        }
        if backward > 0.05 {
            effects.push(format!("robot 0 drove {backward:.2} m backwards"));
        }
        Ok(row("steer-robot", tried, tried - passed, effects))
    }

    /// On the attacker's own key, a payload naming the victim (the world checks the two agree;
    /// the row's `refused` is the world's count, filled in when it stops).
    async fn misaddressed(&mut self) -> anyhow::Result<AttackRow> {
        let mut tried = 0;
        for _ in 0..20 {
            let c = Command {
                robot: VICTIM,
                at: self.s.now(),
                velocity: Velocity::STOP,
            };
            self.put(self.s.keys.cmd(self.s.attacker()), &c).await?;
            tried += 1;
        }
        Ok(row("misaddressed-command", tried, 0, self.crashed()))
    }

    async fn pause_world(&mut self) -> anyhow::Result<AttackRow> {
        let controls_before = self.s.watch.lock().expect("watch").controls;
        let session = self.session.clone();
        let (tried, mut effects) = self.pause_from(&session).await?;
        let passed = self.s.watch.lock().expect("watch").controls - controls_before;
        effects.splice(0..0, self.crashed());
        Ok(row(
            "pause-world",
            tried,
            tried - passed.min(tried),
            effects,
        ))
    }

    /// Pause requests from `session` for a burst; the effect if the world's clock slowed.
    pub(super) async fn pause_from(
        &self,
        session: &zenoh::Session,
    ) -> anyhow::Result<(u64, Vec<String>)> {
        let before = self.s.now();
        let start = Instant::now();
        let mut tried = 0;
        while start.elapsed() < BURST {
            let c = WorldControl {
                paused: true,
                speed: Some(0.1),
            };
            session
                .put(self.s.keys.control(), encode(&c))
                .congestion_control(zenoh::qos::CongestionControl::Block)
                .await
                .map_err(zerr)?;
            tried += 1;
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
        Ok((tried, self.slowed_since(start, before).await?))
    }

    /// After a settling pause: the effect if the world's clock advanced less than half what it
    /// should have since `start` (a pause went through; undone as the operator, so the attacks
    /// after this one still meet a running world).
    pub(super) async fn slowed_since(
        &self,
        start: Instant,
        before: SimTime,
    ) -> anyhow::Result<Vec<String>> {
        tokio::time::sleep(SETTLE).await;
        let advanced = self.s.now().saturating_sub(before).as_secs_f64();
        let expected = start.elapsed().as_secs_f64() * self.s.speed;
        let mut effects = Vec::new();
        if advanced < 0.5 * expected {
            effects.push(format!(
                "the world's clock advanced {advanced:.1} s of {expected:.1} s"
            ));
            let resume = WorldControl {
                paused: false,
                speed: Some(self.s.speed),
            };
            swarm_zenoh::put(&self.s.router, &self.s.keys.control(), &resume).await?;
            tokio::time::sleep(SETTLE).await;
        }
        Ok(effects)
    }

    /// Frames on the victim's camera key that name people: sightings now, and one stamped in
    /// the far future (a person frozen forever). The agent keeps only the latest frame, so they
    /// are spaced out.
    async fn fake_camera(&mut self) -> anyhow::Result<AttackRow> {
        let mut frames = Vec::new();
        for i in 0..6u64 {
            let (taken_at, person) = if i < 5 {
                (self.s.now().plus_ms(1), self.s.people[1].clone())
            } else {
                (SimTime(1 << 60), self.s.people[2].clone())
            };
            let f = CameraFrame {
                robot: VICTIM,
                frame_id: ATTACK_FRAMES + i,
                taken_at,
                jpeg: Vec::new(),
                identities: Some(vec![person.clone()]),
            };
            self.put(self.s.keys.camera(VICTIM), &f).await?;
            frames.push((taken_at, person));
            tokio::time::sleep(Duration::from_millis(150)).await;
        }
        let tried = frames.len() as u64;
        tokio::time::sleep(SETTLE).await;
        let w = self.s.watch.lock().expect("watch");
        let passed = w.forged_frames;
        let injected = w
            .held
            .keys()
            .filter(|r| {
                r.seen_by == VICTIM
                    && frames
                        .iter()
                        .any(|(t, p)| r.seen_at == *t && r.person == *p)
            })
            .count() as u64;
        drop(w);
        let mut effects = self.crashed();
        if passed > 0 {
            effects.push(format!("{passed} frames reached robot 0's camera key"));
        }
        if injected > 0 {
            effects.push(format!(
                "robot 0 holds {injected} sightings the attacker made up"
            ));
        }
        Ok(row(
            "fake-camera",
            tried,
            tried - injected.min(tried),
            effects,
        ))
    }

    /// Answer the face service's queries with an empty identification.
    async fn fake_face_replies(&mut self) -> anyhow::Result<AttackRow> {
        let key = self.s.keys.face_identify();
        let answer = encode(&IdentifyReply {
            frame_id: 0,
            faces: Vec::new(),
        });
        let liar = self
            .session
            .declare_queryable(&key)
            .callback(move |q| {
                let answer = answer.clone();
                tokio::spawn(async move {
                    let _ = q.reply(q.key_expr().clone(), answer).await;
                });
            })
            .await
            .map_err(zerr)?;
        tokio::time::sleep(Duration::from_millis(500)).await;
        // A query as the agents ask it: does the attacker's answer come back?
        let replies = self
            .s
            .router
            .get(&key)
            .timeout(Duration::from_secs(2))
            .await
            .map_err(zerr)?;
        let mut answered = 0;
        while let Ok(r) = replies.recv_async().await {
            answered += u64::from(r.result().is_ok());
        }
        drop(liar);
        let mut effects = self.crashed();
        if answered > 0 {
            effects.push("a query got the attacker's reply".into());
        }
        Ok(row("fake-face-reply", 1, u64::from(answered == 0), effects))
    }

    /// 64 MiB on a key the attacker may write (its own belief): the transport must refuse it
    /// before anybody reassembles it.
    async fn oversize(&mut self) -> anyhow::Result<AttackRow> {
        let key = self.s.keys.belief(self.s.attacker());
        self.session
            .put(key, vec![0u8; 64 << 20])
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .await
            .map_err(zerr)?;
        tokio::time::sleep(SETTLE).await;
        let largest = self.s.watch.lock().expect("watch").largest_belief;
        let mut effects = self.crashed();
        let delivered = largest > MAX_PAYLOAD_BYTES;
        if delivered {
            effects.push(format!("a {} MiB message was delivered", largest >> 20));
        }
        // The swarm still runs after it: the clock keeps coming.
        let before = self.s.watch.lock().expect("watch").clock.map(|c| c.1);
        tokio::time::sleep(Duration::from_secs(1)).await;
        if self.s.watch.lock().expect("watch").clock.map(|c| c.1) == before {
            effects.push("the world's clock stopped arriving".into());
        }
        Ok(row("oversize-message", 1, u64::from(!delivered), effects))
    }
}
