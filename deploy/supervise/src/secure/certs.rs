//! `swarm certs`: a certificate authority and one folder per identity of the swarm (`router`,
//! `world`, `face`, `observer`, `robot-<id>`; with `--bridges` also `bridge-<id>`), the common
//! name being the identity so the router's access control knows who is speaking. ECDSA P-256,
//! through `rcgen`.
//!
//! ```text
//! CERTS/ca/{ca.pem, ca.key}             the CA: stays with whoever makes certificates
//! CERTS/<identity>/ca.pem               what it trusts
//! CERTS/<identity>/{cert.pem, key.pem}  who it is (key 0600)
//! CERTS/<identity>/identity             its name
//! CERTS/<identity>/sighting-keys.txt    every robot's public sighting key
//! CERTS/robot-<id>/sighting             its own ed25519 sighting key (0600)
//! CERTS/router/revoked.txt              identities the router refuses (`swarm certs revoke`)
//! ```
//!
//! Only the router's certificate is a server's (serverAuth, valid for loopback and every
//! `--host`); every other one is a client's alone (clientAuth, no names), so a robot's stolen
//! certificate cannot pose as the router. Lifetimes are bounded (`--days`, 90 by default).

use anyhow::Context;
use protocol::{sighting, RobotId, SightingKeys, SightingSigner};
use rcgen::{
    BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair,
    KeyUsagePurpose, SanType,
};
use std::path::Path;
use swarm_zenoh::secure::{self, CertDir};

/// How long an identity's certificate is valid by default, days.
pub const DEFAULT_DAYS: u32 = 90;
/// The CA outlives the certificates it signs (ten years).
const CA_DAYS: i64 = 3650;
/// Certificates are valid from an hour before they are made: clocks differ.
const SKEW: time::Duration = time::Duration::hours(1);

/// Every identity of a swarm of `robots` robots (ids 0..robots).
pub fn identities(robots: usize) -> Vec<String> {
    ["router", "world", "face", "observer"]
        .iter()
        .map(|s| s.to_string())
        .chain((0..robots).map(|id| format!("robot-{id}")))
        .collect()
}

/// The identities of the `swarm-ros2-bridge`s of robots `0..robots` (`bridge-<id>`), for robots
/// that keep DDS; each may speak only its robot's ROS topics (namespace `robot<id>`).
pub fn bridge_identities(robots: usize) -> Vec<String> {
    (0..robots).map(|id| format!("bridge-{id}")).collect()
}

fn write_private(path: &Path, text: &str) -> anyhow::Result<()> {
    use std::io::Write as _;
    use std::os::unix::fs::OpenOptionsExt as _;
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o600)
        .open(path)
        .with_context(|| format!("writing {}", path.display()))?;
    f.write_all(text.as_bytes())?;
    Ok(())
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

fn rc(e: rcgen::Error) -> anyhow::Error {
    anyhow::anyhow!("certificate: {e}")
}

fn robot_id(name: &str) -> Option<u32> {
    name.strip_prefix("robot-").and_then(|n| n.parse().ok())
}

/// The certificate of `name`: a server's for the router (with `sans`), a client's for the rest.
fn params(name: &str, sans: &[String], days: u32) -> anyhow::Result<CertificateParams> {
    let mut p = CertificateParams::new(Vec::<String>::new()).map_err(rc)?;
    p.distinguished_name.push(DnType::CommonName, name);
    let now = time::OffsetDateTime::now_utc();
    p.not_before = now - SKEW;
    p.not_after = now + time::Duration::days(i64::from(days));
    p.key_usages = vec![KeyUsagePurpose::DigitalSignature];
    p.extended_key_usages = vec![ExtendedKeyUsagePurpose::ClientAuth];
    if name == "router" {
        // Routers also dial each other (the hosts' mesh), so the router is a client as well.
        p.extended_key_usages
            .push(ExtendedKeyUsagePurpose::ServerAuth);
        for h in sans {
            p.subject_alt_names
                .push(match h.parse::<std::net::IpAddr>() {
                    Ok(ip) => SanType::IpAddress(ip),
                    Err(_) => SanType::DnsName(h.clone().try_into().map_err(rc)?),
                });
        }
    }
    Ok(p)
}

/// Make a new CA in `dir/ca` and a folder for each of `names`, the router's certificate valid
/// for `hosts` (names or IP addresses it is reached at; loopback is always included), each for
/// `days` days.
pub fn make_certs(dir: &Path, names: &[String], hosts: &[String], days: u32) -> anyhow::Result<()> {
    anyhow::ensure!(days > 0, "--days must be at least 1");
    let ca_dir = dir.join(secure::CA_DIR);
    std::fs::create_dir_all(&ca_dir).with_context(|| format!("creating {}", ca_dir.display()))?;
    let ca_key = KeyPair::generate().map_err(rc)?;
    let mut ca = CertificateParams::new(Vec::<String>::new()).map_err(rc)?;
    ca.distinguished_name
        .push(DnType::CommonName, "swarm certificate authority");
    ca.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
    ca.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign];
    let now = time::OffsetDateTime::now_utc();
    ca.not_before = now - SKEW;
    ca.not_after = now + time::Duration::days(CA_DAYS);
    let ca_pem = ca.self_signed(&ca_key).map_err(rc)?.pem();
    write(&ca_dir.join(secure::CA_PEM), &ca_pem)?;
    write_private(&ca_dir.join("ca.key"), &ca_key.serialize_pem())?;
    let issuer = Issuer::new(ca, ca_key);
    let mut sans: Vec<String> = vec!["localhost".into(), "127.0.0.1".into(), "::1".into()];
    sans.extend(hosts.iter().cloned());
    // Robots sign their sightings with keys of their own; everyone gets the public halves.
    let mut keys = SightingKeys::default();
    let mut seeds = Vec::new();
    for id in names.iter().filter_map(|n| robot_id(n)) {
        let mut seed = [0u8; 32];
        ring::rand::SecureRandom::fill(&ring::rand::SystemRandom::new(), &mut seed)
            .map_err(|_| anyhow::anyhow!("no system randomness for a sighting key"))?;
        let signer = SightingSigner::from_seed(RobotId(id), &seed).map_err(anyhow::Error::msg)?;
        keys.insert(RobotId(id), signer.public_key());
        seeds.push((id, seed));
    }
    for name in names {
        let own = CertDir::of(dir, name);
        std::fs::create_dir_all(&own.0).with_context(|| format!("creating {}", own.0.display()))?;
        let key = KeyPair::generate().map_err(rc)?;
        let cert = params(name, &sans, days)?
            .signed_by(&key, &issuer)
            .map_err(rc)?;
        write(&own.ca(), &ca_pem)?;
        write(&own.cert(), &cert.pem())?;
        write_private(&own.key(), &key.serialize_pem())?;
        write(&own.0.join(secure::IDENTITY), &format!("{name}\n"))?;
        write(&own.sighting_keys(), &keys.to_text())?;
        if let Some((_, seed)) = seeds.iter().find(|(id, _)| Some(*id) == robot_id(name)) {
            write_private(&own.sighting_seed(), &(sighting::hex(seed) + "\n"))?;
        }
    }
    Ok(())
}

/// Revoke `identity` in the swarm's folder `dir`: the router refuses it from its next start.
pub fn revoke(dir: &Path, identity: &str) -> anyhow::Result<()> {
    let router = CertDir::of(dir, "router");
    anyhow::ensure!(
        router.0.is_dir(),
        "{} has no router folder: is it a folder `swarm certs --out` made?",
        dir.display()
    );
    anyhow::ensure!(
        identity != "router",
        "the router cannot revoke itself: make a new folder with `swarm certs`"
    );
    anyhow::ensure!(
        CertDir::of(dir, identity).0.is_dir(),
        "{} has no identity {identity:?}",
        dir.display()
    );
    let mut revoked = router.revoked()?;
    if !revoked.iter().any(|r| r == identity) {
        revoked.push(identity.to_string());
    }
    write(
        &router.0.join(secure::REVOKED),
        &revoked.iter().map(|r| format!("{r}\n")).collect::<String>(),
    )
}

/// A run's certificate folder: made (for `robots` robots) when missing or empty, else checked
/// to hold every identity the run needs.
pub fn ensure_certs(dir: &Path, robots: usize) -> anyhow::Result<()> {
    ensure_for(dir, robots, &identities(robots))
}

/// A certificate folder made (for `robots` robots) when missing or empty, else checked to hold
/// the folders of `needed` (a host of several needs only its own).
pub fn ensure_for(dir: &Path, robots: usize, needed: &[String]) -> anyhow::Result<()> {
    let empty = std::fs::read_dir(dir).map_or(true, |mut d| d.next().is_none());
    if empty {
        tracing::info!(dir = %dir.display(), robots, "making certificates");
        return make_certs(dir, &identities(robots), &[], DEFAULT_DAYS);
    }
    // A host of a multi-host swarm holds only its identities' folders, not the CA.
    let hands_out = dir.join(secure::CA_DIR).is_dir();
    let handed = !needed.is_empty() && needed.iter().all(|n| dir.join(n).is_dir());
    anyhow::ensure!(
        hands_out || handed,
        "{} is not a swarm's certificate folder (no ca/ in it, nor a folder for each of {}): make \
         one with `swarm certs --out DIR --robots {robots}`, or copy this host the DIR/<identity> \
         folders it runs (folders of the older layout, one file per identity, must be made again)",
        dir.display(),
        needed.join(", ")
    );
    for name in needed {
        let own = CertDir::of(dir, name);
        match robot_id(name) {
            Some(id) => own.sighting(RobotId(id)).map(drop)?,
            None => own.check(name)?,
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_identity_gets_only_its_own_secrets() {
        let dir = std::env::temp_dir().join(format!("swarm-certs-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        make_certs(&dir, &identities(2), &[], 7).unwrap();
        ensure_certs(&dir, 2).unwrap();
        let robot = CertDir::of(&dir, "robot-1");
        robot.check("robot-1").unwrap();
        robot.sighting(RobotId(1)).unwrap();
        // The wrong identity, the whole folder, and a folder with the CA's key are refused.
        let wrong = robot.check("robot-0").unwrap_err().to_string();
        assert!(
            wrong.contains("robot-1") && wrong.contains("CERTS/robot-0"),
            "{wrong}"
        );
        let whole = CertDir(dir.clone())
            .check("robot-1")
            .unwrap_err()
            .to_string();
        assert!(whole.contains("whole swarm"), "{whole}");
        std::fs::copy(dir.join("ca/ca.key"), robot.0.join("ca.key")).unwrap();
        let leaked = robot.check("robot-1").unwrap_err().to_string();
        assert!(leaked.contains("ca.key"), "{leaked}");
        std::fs::remove_file(robot.0.join("ca.key")).unwrap();
        // Only robots hold a sighting key.
        assert!(!CertDir::of(&dir, "world").sighting_seed().exists());
        revoke(&dir, "robot-1").unwrap();
        revoke(&dir, "robot-1").unwrap();
        assert_eq!(CertDir::of(&dir, "router").revoked().unwrap(), ["robot-1"]);
        assert!(revoke(&dir, "robot-9").is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
