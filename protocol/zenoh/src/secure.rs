//! Mutual TLS for the swarm's sessions: a directory made by `swarm certs` (a CA, and one
//! certificate and key per identity whose common name is the identity) applied to a Zenoh
//! configuration, and the rule that nothing listens beyond loopback in the clear.
//!
//! The secure transport is QUIC (TLS 1.3 inside, `quic/host:port` endpoints). Zenoh's `tls/` link
//! shares one rustls stream between a reading and a writing task through an `UnsafeCell`, which
//! rustls does not support (zenoh issue 2557): under a swarm's traffic we saw it corrupt memory.

use std::path::{Path, PathBuf};

/// One identity's folder, made by `swarm certs` as `CERTS/<identity>/`: the CA's certificate,
/// this identity's certificate and key, its name, every robot's public sighting key, and for a
/// robot its own sighting key. Nothing else: a process refuses a folder holding the CA's key or
/// another identity's private key (what one stolen robot would otherwise give away).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CertDir(pub PathBuf);

/// The files of an identity's folder.
pub const CA_PEM: &str = "ca.pem";
pub const CERT_PEM: &str = "cert.pem";
pub const KEY_PEM: &str = "key.pem";
pub const IDENTITY: &str = "identity";
pub const SIGHTING_SEED: &str = "sighting";
pub const SIGHTING_KEYS: &str = "sighting-keys.txt";
/// Identities the router refuses (one per line), in the router's own folder.
pub const REVOKED: &str = "revoked.txt";
/// The folder of the CA inside a swarm's certificate folder (never handed to a process).
pub const CA_DIR: &str = "ca";

impl CertDir {
    /// `identity`'s folder inside a swarm's certificate folder `certs`.
    pub fn of(certs: &Path, identity: &str) -> CertDir {
        CertDir(certs.join(identity))
    }
    pub fn ca(&self) -> PathBuf {
        self.0.join(CA_PEM)
    }
    pub fn cert(&self) -> PathBuf {
        self.0.join(CERT_PEM)
    }
    pub fn key(&self) -> PathBuf {
        self.0.join(KEY_PEM)
    }
    /// A robot's sighting signing key (an ed25519 seed, hex).
    pub fn sighting_seed(&self) -> PathBuf {
        self.0.join(SIGHTING_SEED)
    }
    /// Every robot's public sighting key (`robot-<id> <hex>` per line).
    pub fn sighting_keys(&self) -> PathBuf {
        self.0.join(SIGHTING_KEYS)
    }
    /// The identities this folder's router refuses (empty when there is no list).
    pub fn revoked(&self) -> anyhow::Result<Vec<String>> {
        match std::fs::read_to_string(self.0.join(REVOKED)) {
            Ok(text) => Ok(text
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with('#'))
                .map(String::from)
                .collect()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Vec::new()),
            Err(e) => anyhow::bail!("{}: {e}", self.0.join(REVOKED).display()),
        }
    }

    fn read(&self, p: PathBuf) -> anyhow::Result<String> {
        std::fs::read_to_string(&p).map_err(|e| {
            anyhow::anyhow!(
                "{}: {e} (make it with `swarm certs --out CERTS --robots N`, then give this \
                 process CERTS/<its identity>)",
                p.display()
            )
        })
    }

    /// Robot `id`'s signer and the swarm's sighting keys.
    pub fn sighting(
        &self,
        id: protocol::RobotId,
    ) -> anyhow::Result<(protocol::SightingSigner, protocol::SightingKeys)> {
        self.check(&format!("robot-{}", id.0))?;
        let seed = protocol::sighting::unhex(self.read(self.sighting_seed())?.trim())
            .ok_or_else(|| anyhow::anyhow!("{} is not hex", self.sighting_seed().display()))?;
        let signer = protocol::SightingSigner::from_seed(id, &seed).map_err(anyhow::Error::msg)?;
        let keys = protocol::SightingKeys::parse(&self.read(self.sighting_keys())?)
            .map_err(anyhow::Error::msg)?;
        anyhow::ensure!(
            keys.get(id) == Some(&signer.public_key()),
            "{}: this sighting key is not robot {}'s in {}",
            self.sighting_seed().display(),
            id.0,
            self.sighting_keys().display()
        );
        Ok((signer, keys))
    }

    /// The folder is `identity`'s own, complete, and holds no one else's secrets; else one line
    /// that says what to give instead.
    pub fn check(&self, identity: &str) -> anyhow::Result<()> {
        let dir = self.0.display();
        anyhow::ensure!(
            !self.0.join(CA_DIR).exists() && !self.0.join(identity).is_dir(),
            "{dir} is a whole swarm's certificate folder: give this process only its own, \
             {}",
            self.0.join(identity).display()
        );
        for f in [self.ca(), self.cert(), self.key(), self.0.join(IDENTITY)] {
            anyhow::ensure!(
                f.is_file(),
                "{} is missing: give this process the folder `swarm certs --out CERTS` made for \
                 it, CERTS/{identity}",
                f.display()
            );
        }
        let holder = self.read(self.0.join(IDENTITY))?.trim().to_string();
        anyhow::ensure!(
            holder == identity,
            "{dir} holds {holder:?}'s certificate, and this process is {identity:?}: give it \
             CERTS/{identity}"
        );
        let entries = std::fs::read_dir(&self.0).map_err(|e| anyhow::anyhow!("{dir}: {e}"))?;
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().to_string();
            if name == KEY_PEM || name == SIGHTING_SEED {
                continue;
            }
            let secret = name.ends_with(".key")
                || name.ends_with(".sighting")
                || entry.path().is_dir()
                || std::fs::read_to_string(entry.path()).is_ok_and(|t| t.contains("PRIVATE KEY"));
            anyhow::ensure!(
                !secret,
                "{dir} holds {name}, a secret that is not {identity}'s own: a process's folder \
                 holds only its own key (the CA's key stays with whoever makes certificates)"
            );
        }
        Ok(())
    }
}

/// Mutual TLS as `identity`: the connecting side always, the listening side too when `listening`.
pub fn apply_tls(
    c: &mut zenoh::Config,
    dir: &CertDir,
    identity: &str,
    listening: bool,
) -> anyhow::Result<()> {
    dir.check(identity)?;
    let path = |p: PathBuf| format!("{:?}", p.display().to_string());
    // The peer a client reaches must present a certificate made for the address it dialled
    // (only the router's carries names and serverAuth), so another identity's cannot pose as it.
    set_verify_name(c)?;
    let mut set = |key: &str, value: String| {
        c.insert_json5(key, &value)
            .map_err(|e| anyhow::anyhow!("zenoh config {key} = {value}: {e}"))
    };
    set("transport/link/tls/root_ca_certificate", path(dir.ca()))?;
    set("transport/link/tls/enable_mtls", "true".into())?;
    set("transport/link/tls/connect_certificate", path(dir.cert()))?;
    set("transport/link/tls/connect_private_key", path(dir.key()))?;
    if listening {
        set("transport/link/tls/listen_certificate", path(dir.cert()))?;
        set("transport/link/tls/listen_private_key", path(dir.key()))?;
    }
    Ok(())
}

fn set_verify_name(c: &mut zenoh::Config) -> anyhow::Result<()> {
    c.insert_json5("transport/link/tls/verify_name_on_connect", "true")
        .map_err(|e| anyhow::anyhow!("zenoh config verify_name_on_connect: {e}"))
}

/// Whether a Zenoh endpoint (`proto/host:port[#...]`) is on a loopback address.
pub fn is_loopback_endpoint(endpoint: &str) -> bool {
    let Some((_, addr)) = endpoint.split_once('/') else {
        return false;
    };
    let addr = addr.split(['#', '?']).next().unwrap_or(addr);
    let host = match addr.rsplit_once(':') {
        Some((h, _)) => h.trim_start_matches('[').trim_end_matches(']'),
        None => addr,
    };
    host == "localhost"
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

/// The transport of a secure swarm.
pub const SECURE_PROTOCOL: &str = "quic";

/// The protocol of an endpoint (`tcp`, `quic`, ...).
pub fn protocol_of(endpoint: &str) -> &str {
    endpoint.split_once('/').map_or("", |(p, _)| p)
}

/// Refuse what would expose the swarm: listening beyond loopback without TLS (unless the user
/// said `--insecure`), plain TCP beside TLS (it would bypass the certificates), and TLS without
/// certificates.
pub fn check_listen(
    listen: &[String],
    secure: Option<&Path>,
    insecure: bool,
) -> anyhow::Result<()> {
    for ep in listen {
        let proto = protocol_of(ep);
        match (secure, proto) {
            (Some(_), SECURE_PROTOCOL) => {}
            (Some(dir), _) => anyhow::bail!(
                "with --secure {} every listener must be {SECURE_PROTOCOL}/ (TLS 1.3 over QUIC; \
                 {proto} would bypass the certificates or, for tls/, is unsound in Zenoh): {ep}",
                dir.display()
            ),
            (None, "tls" | SECURE_PROTOCOL) => anyhow::bail!(
                "{ep} needs certificates: pass --secure DIR (a directory made by `swarm certs`)"
            ),
            (None, _) if !insecure && !is_loopback_endpoint(ep) => anyhow::bail!(
                "refusing to listen on {ep} without TLS: anyone on that network could drive the \
                 robots and read the camera frames. Pass --secure DIR (made by `swarm certs`), \
                 or --insecure if this network is yours alone"
            ),
            _ => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loopback_endpoints() {
        assert!(is_loopback_endpoint("tcp/127.0.0.1:7447"));
        assert!(is_loopback_endpoint("tls/localhost:7447"));
        assert!(is_loopback_endpoint("tcp/[::1]:7447"));
        assert!(!is_loopback_endpoint("tcp/0.0.0.0:7447"));
        assert!(!is_loopback_endpoint("tcp/192.0.2.1:7447#iface=eth0"));
    }

    #[test]
    fn what_may_listen() {
        let l = |e: &str| vec![e.to_string()];
        let dir = Path::new("/certs");
        assert!(check_listen(&l("tcp/127.0.0.1:1"), None, false).is_ok());
        let open = check_listen(&l("tcp/0.0.0.0:1"), None, false).unwrap_err();
        assert!(open.to_string().contains("--insecure"), "{open}");
        assert!(check_listen(&l("tcp/0.0.0.0:1"), None, true).is_ok());
        assert!(check_listen(&l("quic/0.0.0.0:1"), Some(dir), false).is_ok());
        assert!(check_listen(&l("tcp/127.0.0.1:1"), Some(dir), false).is_err());
        assert!(check_listen(&l("tls/127.0.0.1:1"), Some(dir), false).is_err());
        assert!(check_listen(&l("quic/127.0.0.1:1"), None, false).is_err());
    }
}
