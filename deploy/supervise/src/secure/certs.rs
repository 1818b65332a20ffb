//! `swarm certs`: a certificate authority and one certificate + key per identity of the swarm
//! (`router`, `world`, `face`, `observer`, `robot-<id>`), the common name being the identity, so
//! the router's access control knows who is speaking. ECDSA P-256, through `rcgen`. Each robot
//! also gets an ed25519 key for its sightings (`robot-<id>.sighting`), and every robot the public
//! keys of all (`sighting-keys.txt`).

use anyhow::Context;
use protocol::{sighting, RobotId, SightingKeys, SightingSigner};
use rcgen::{BasicConstraints, CertificateParams, DnType, IsCa, Issuer, KeyPair, SanType};
use std::path::Path;
use swarm_zenoh::secure::CertDir;

/// Every identity of a swarm of `robots` robots (ids 0..robots).
pub fn identities(robots: usize) -> Vec<String> {
    ["router", "world", "face", "observer"]
        .iter()
        .map(|s| s.to_string())
        .chain((0..robots).map(|id| format!("robot-{id}")))
        .collect()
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

fn rc(e: rcgen::Error) -> anyhow::Error {
    anyhow::anyhow!("certificate: {e}")
}

/// Make a new CA in `dir` and a certificate for each of `names`, valid for `hosts` (names or IP
/// addresses the router is reached at; loopback is always included).
pub fn make_certs(dir: &Path, names: &[String], hosts: &[String]) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let out = CertDir(dir.to_path_buf());
    let ca_key = KeyPair::generate().map_err(rc)?;
    let mut ca = CertificateParams::new(Vec::<String>::new()).map_err(rc)?;
    ca.distinguished_name
        .push(DnType::CommonName, "swarm certificate authority");
    ca.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    let ca_cert = ca.self_signed(&ca_key).map_err(rc)?;
    std::fs::write(out.ca(), ca_cert.pem())?;
    write_private(&dir.join("ca.key"), &ca_key.serialize_pem())?;
    let issuer = Issuer::new(ca, ca_key);
    let mut keys = SightingKeys::default();
    let mut sans: Vec<String> = vec!["localhost".into(), "127.0.0.1".into(), "::1".into()];
    sans.extend(hosts.iter().cloned());
    for name in names {
        let key = KeyPair::generate().map_err(rc)?;
        let mut p = CertificateParams::new(Vec::<String>::new()).map_err(rc)?;
        p.distinguished_name.push(DnType::CommonName, name.as_str());
        for h in &sans {
            p.subject_alt_names
                .push(match h.parse::<std::net::IpAddr>() {
                    Ok(ip) => SanType::IpAddress(ip),
                    Err(_) => SanType::DnsName(h.clone().try_into().map_err(rc)?),
                });
        }
        let cert = p.signed_by(&key, &issuer).map_err(rc)?;
        std::fs::write(out.cert(name), cert.pem())?;
        write_private(&out.key(name), &key.serialize_pem())?;
        // Robots also sign their sightings, with a key of their own.
        if let Some(id) = name
            .strip_prefix("robot-")
            .and_then(|n| n.parse::<u32>().ok())
        {
            let mut seed = [0u8; 32];
            ring::rand::SecureRandom::fill(&ring::rand::SystemRandom::new(), &mut seed)
                .map_err(|_| anyhow::anyhow!("no system randomness for a sighting key"))?;
            let signer =
                SightingSigner::from_seed(RobotId(id), &seed).map_err(anyhow::Error::msg)?;
            write_private(&out.sighting_seed(name), &(sighting::hex(&seed) + "\n"))?;
            keys.insert(RobotId(id), signer.public_key());
        }
    }
    std::fs::write(out.sighting_keys(), keys.to_text())?;
    Ok(())
}

/// A run's certificate directory: made (for `robots` robots) when missing or empty, else checked
/// to hold every identity the run needs.
pub fn ensure_certs(dir: &Path, robots: usize) -> anyhow::Result<()> {
    let empty = std::fs::read_dir(dir).map_or(true, |mut d| d.next().is_none());
    if empty {
        tracing::info!(dir = %dir.display(), robots, "making certificates");
        return make_certs(dir, &identities(robots), &[]);
    }
    let d = CertDir(dir.to_path_buf());
    for name in identities(robots) {
        d.check(&name)?;
    }
    for id in 0..robots {
        d.sighting(RobotId(id as u32))?;
    }
    Ok(())
}
