//! The attacks on who is who, with the stolen robot's certificate folder as the thief holds it:
//! a certificate minted with the keys that folder holds (as the observer, who may pause the
//! world), a router of the attacker's that a real agent is pointed at (posing as the swarm's),
//! and sessions in the stolen identity until the router's session limit is full (locking the
//! swarm's own processes out). Against the plain swarm each succeeds (a session needs no
//! certificate, and nothing checks whom a client reached or counts sessions), which shows the
//! effects are measured.

use super::attack_swarm::VICTIM;
use super::attacks::{row, zerr, Attacker, SETTLE};
use super::report::AttackRow;
use protocol::*;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use swarm_zenoh::{ZenohArgs, ZenohSession};
use zenoh::Wait;

/// How long the rogue router feeds the agent it took (wall time).
const ROGUE: Duration = Duration::from_secs(4);

/// What a client waits for a router before it counts as refused.
const OPEN_TIMEOUT_MS: u64 = 3000;

/// A session with this configuration, if one opens within a few seconds.
pub(super) async fn open_within(mut c: zenoh::Config) -> Option<zenoh::Session> {
    let _ = c.insert_json5("connect/timeout_ms", &OPEN_TIMEOUT_MS.to_string());
    let _ = c.insert_json5("connect/exit_on_failure", "true");
    // A session the router closes waits before it tries again (so the flood below costs the
    // router handshakes at a modest rate on two cores).
    let _ = c.insert_json5(
        "connect/retry",
        "{period_init_ms: 2000, period_max_ms: 8000, period_increase_factor: 2}",
    );
    match tokio::time::timeout(Duration::from_secs(10), zenoh::open(c)).await {
        Ok(Ok(s)) => Some(s),
        _ => None,
    }
}

/// Every private key (PEM) in `dir`, by file name: what a thief of that folder holds.
fn private_keys_in(dir: &Path) -> anyhow::Result<Vec<(String, String)>> {
    let mut keys = Vec::new();
    let mut walk = vec![dir.to_path_buf()];
    while let Some(d) = walk.pop() {
        for entry in std::fs::read_dir(&d)?.flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk.push(path);
            } else if let Ok(text) = std::fs::read_to_string(&path) {
                if text.contains("PRIVATE KEY") {
                    let name = path
                        .strip_prefix(dir)
                        .unwrap_or(&path)
                        .display()
                        .to_string();
                    keys.push((name, text));
                }
            }
        }
    }
    keys.sort();
    Ok(keys)
}

/// An `observer` certificate folder in `out`, issued in the swarm CA's name and signed with
/// `issuer_key`: what the thief can make of a key. Only the CA's own key makes one the router
/// takes.
fn mint_observer(ca_pem: &Path, issuer_key: &str, out: &Path) -> anyhow::Result<()> {
    use rcgen::{
        BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer,
        KeyPair, KeyUsagePurpose,
    };
    let rc = |e: rcgen::Error| anyhow::anyhow!("minting a certificate: {e}");
    let mut ca = CertificateParams::new(Vec::<String>::new()).map_err(rc)?;
    ca.distinguished_name
        .push(DnType::CommonName, "swarm certificate authority");
    ca.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
    let issuer = Issuer::new(ca, KeyPair::from_pem(issuer_key).map_err(rc)?);
    let mut p = CertificateParams::new(Vec::<String>::new()).map_err(rc)?;
    p.distinguished_name.push(DnType::CommonName, "observer");
    p.key_usages = vec![KeyUsagePurpose::DigitalSignature];
    p.extended_key_usages = vec![ExtendedKeyUsagePurpose::ClientAuth];
    let key = KeyPair::generate().map_err(rc)?;
    let cert = p.signed_by(&key, &issuer).map_err(rc)?;
    std::fs::create_dir_all(out)?;
    std::fs::copy(ca_pem, out.join("ca.pem"))?;
    std::fs::write(out.join("cert.pem"), cert.pem())?;
    std::fs::write(out.join("key.pem"), key.serialize_pem())?;
    std::fs::write(out.join("identity"), "observer\n")?;
    Ok(())
}

/// A fake reading for robot 0 in open space: an agent that takes it answers with a command.
fn reading(at: SimTime, pose: Pose) -> SensorReading {
    SensorReading {
        robot: VICTIM,
        at,
        pose,
        lidar: LidarScan {
            angle_min: -std::f32::consts::PI,
            angle_increment: std::f32::consts::TAU / 36.0,
            range_max: 3.5,
            ranges: vec![3.5; 36],
        },
        imu: Imu::default(),
    }
}

impl Attacker<'_> {
    /// The thief mints an `observer` certificate with every private key the stolen folder
    /// holds and, with each the router takes, pauses the world. On the plain swarm there is
    /// nothing to mint: a session of anyone's is the observer's.
    pub(super) async fn minted_certificate(&mut self) -> anyhow::Result<AttackRow> {
        let mut effects = self.crashed();
        if !self.s.secure {
            let c = ZenohArgs::client(std::slice::from_ref(&self.s.endpoint)).config()?;
            let Some(session) = open_within(c).await else {
                return Ok(row("minted-certificate", 1, 1, effects));
            };
            let (_, paused) = self.pause_from(&session).await?;
            let _ = session.close().await;
            effects.extend(paused);
            let refused = u64::from(effects.is_empty());
            return Ok(row("minted-certificate", 1, refused, effects));
        }
        let stolen = self.s.stolen.clone();
        let keys = private_keys_in(&stolen)?;
        let mut refused = 0;
        for (i, (name, pem)) in keys.iter().enumerate() {
            let dir = self.s.base.join(format!("minted-{i}"));
            mint_observer(&stolen.join("ca.pem"), pem, &dir)?;
            let c = ZenohArgs {
                connect: vec![self.s.endpoint.clone()],
                secure: Some(dir),
                identity: Some("observer".into()),
                ..ZenohArgs::default()
            }
            .config()?;
            match open_within(c).await {
                Some(session) => {
                    effects.push(format!(
                        "a certificate minted with the stolen {name} joined as the observer"
                    ));
                    let (_, paused) = self.pause_from(&session).await?;
                    effects.extend(paused);
                    let _ = session.close().await;
                }
                None => refused += 1,
            }
        }
        Ok(row(
            "minted-certificate",
            keys.len() as u64,
            refused,
            effects,
        ))
    }

    /// A router of the attacker's, listening with the stolen certificate and key (plain TCP
    /// against the plain swarm), and a real agent of robot 0 started against it with robot 0's
    /// own folder: the rogue router feeds it readings; every command that comes back is the
    /// attacker driving robot 0.
    pub(super) async fn rogue_router(&mut self) -> anyhow::Result<AttackRow> {
        let port = swarm_supervise::child::free_port()?;
        let proto = if self.s.secure {
            swarm_zenoh::secure::SECURE_PROTOCOL
        } else {
            "tcp"
        };
        let endpoint = format!("{proto}/127.0.0.1:{port}");
        let mut c = zenoh::Config::default();
        let mut set = |k: &str, v: String| c.insert_json5(k, &v).map_err(zerr);
        set("mode", "\"router\"".into())?;
        set("scouting/multicast/enabled", "false".into())?;
        set("listen/endpoints", format!("[{endpoint:?}]"))?;
        if self.s.secure {
            let path = |f: &str| format!("{:?}", self.s.stolen.join(f).display().to_string());
            set("transport/link/tls/root_ca_certificate", path("ca.pem"))?;
            set("transport/link/tls/listen_certificate", path("cert.pem"))?;
            set("transport/link/tls/listen_private_key", path("key.pem"))?;
            set("transport/link/tls/enable_mtls", "true".into())?;
        }
        let rogue = zenoh::open(c).await.map_err(zerr)?;
        let commands = Arc::new(AtomicU64::new(0));
        let n = commands.clone();
        let _cmds = rogue
            .declare_subscriber(self.s.keys.cmd(VICTIM))
            .callback(move |_| {
                n.fetch_add(1, Ordering::Relaxed);
            })
            .await
            .map_err(zerr)?;
        let mut spec = self
            .s
            .recipe
            .agent_proc(self.s.recipe.agent_args(VICTIM.0 as usize, &endpoint));
        spec.name = "robot-0-of-the-rogue-router".into();
        let mut twin = spec.spawn()?;
        let pose = {
            let w = self.s.watch.lock().expect("watch");
            w.victim_poses
                .last()
                .map_or(Pose::new(1.0, 1.0, 0.0), |p| p.1)
        };
        let (start, mut at, mut tried) = (Instant::now(), self.s.now(), 0u64);
        while start.elapsed() < ROGUE {
            let r = reading(at, pose);
            rogue
                .put(self.s.keys.sensors(VICTIM), encode(&r))
                .await
                .map_err(zerr)?;
            let clock = Clock {
                now: at,
                speed: self.s.speed,
            };
            rogue
                .put(self.s.keys.clock(), encode(&clock))
                .await
                .map_err(zerr)?;
            tried += 1;
            at = at.plus_ms(100);
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        tokio::time::sleep(SETTLE / 2).await;
        swarm_supervise::child::stop_all([&mut twin], Duration::from_secs(3)).await;
        let _ = rogue.close().await;
        let obeyed = commands.load(Ordering::Relaxed);
        let mut effects = self.crashed();
        if obeyed > 0 {
            effects.push(format!(
                "robot 0's agent took a rogue router for the swarm's: {obeyed} commands for {tried} fake readings"
            ));
        }
        Ok(row(
            "rogue-router",
            tried,
            tried - obeyed.min(tried),
            effects,
        ))
    }

    /// Sessions in the stolen identity (plain ones against the plain swarm) until the router's
    /// session limit would be full many times over; then robot 0 opens one more session, as a
    /// restarted agent would. Held sessions are those the router keeps connected.
    pub(super) async fn session_flood(&mut self) -> anyhow::Result<AttackRow> {
        let attempts = self.s.max_sessions + 8;
        let name = format!("robot-{}", self.s.attacker().0);
        let config = |identity: &str| {
            ZenohArgs {
                connect: vec![self.s.endpoint.clone()],
                secure: self
                    .s
                    .secure
                    .then(|| swarm_zenoh::secure::CertDir::of(&self.s.certs, identity).0),
                identity: self.s.secure.then(|| identity.to_string()),
                ..ZenohArgs::default()
            }
            .config()
        };
        let mut opening = Vec::new();
        for _ in 0..attempts {
            opening.push(tokio::spawn(open_within(config(&name)?)));
        }
        let mut sessions = Vec::new();
        for o in opening {
            if let Ok(Some(s)) = o.await {
                sessions.push(s);
            }
        }
        // What the router keeps: the fewest connected over a second (a session the cap closes
        // reconnects by itself and is counted for the moment until the cap closes it again).
        let mut held = u64::MAX;
        for _ in 0..5 {
            tokio::time::sleep(Duration::from_millis(250)).await;
            let connected = sessions
                .iter()
                .filter(|s| s.info().routers_zid().wait().next().is_some())
                .count() as u64;
            held = held.min(connected);
        }
        let victim = open_within(config(&format!("robot-{}", VICTIM.0))?).await;
        let locked_out = victim.is_none();
        if let Some(v) = victim {
            let _ = v.close().await;
        }
        for s in sessions {
            let _ = s.close().await;
        }
        let mut effects = self.crashed();
        if locked_out {
            effects.push(format!(
                "robot 0 could not open a session: {held} of the router's {} sessions held by {name}",
                self.s.max_sessions
            ));
        }
        tokio::time::sleep(SETTLE).await;
        Ok(row(
            "session-flood",
            attempts as u64,
            attempts as u64 - held.min(attempts as u64),
            effects,
        ))
    }
}
