//! Mutual TLS for the swarm's sessions: a directory made by `swarm certs` (a CA, and one
//! certificate and key per identity whose common name is the identity) applied to a Zenoh
//! configuration, and the rule that nothing listens beyond loopback in the clear.
//!
//! The secure transport is QUIC (TLS 1.3 inside, `quic/host:port` endpoints). Zenoh's `tls/` link
//! shares one rustls stream between a reading and a writing task through an `UnsafeCell`, which
//! rustls does not support (zenoh issue 2557): under a swarm's traffic we saw it corrupt memory.

use std::path::{Path, PathBuf};

/// A directory made by `swarm certs`: `ca.pem`, and `<name>.pem` + `<name>.key` per identity.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CertDir(pub PathBuf);

impl CertDir {
    pub fn ca(&self) -> PathBuf {
        self.0.join("ca.pem")
    }
    pub fn cert(&self, name: &str) -> PathBuf {
        self.0.join(format!("{name}.pem"))
    }
    pub fn key(&self, name: &str) -> PathBuf {
        self.0.join(format!("{name}.key"))
    }
    /// A robot's sighting signing key (an ed25519 seed, hex).
    pub fn sighting_seed(&self, name: &str) -> PathBuf {
        self.0.join(format!("{name}.sighting"))
    }
    /// Every robot's public sighting key (`robot-<id> <hex>` per line).
    pub fn sighting_keys(&self) -> PathBuf {
        self.0.join("sighting-keys.txt")
    }

    /// Robot `id`'s signer and the swarm's sighting keys.
    pub fn sighting(
        &self,
        id: protocol::RobotId,
    ) -> anyhow::Result<(protocol::SightingSigner, protocol::SightingKeys)> {
        let name = format!("robot-{}", id.0);
        let read = |p: PathBuf| {
            std::fs::read_to_string(&p).map_err(|e| {
                anyhow::anyhow!(
                    "{}: {e} (make the directory with `swarm certs --out {} --robots N`)",
                    p.display(),
                    self.0.display()
                )
            })
        };
        let seed = protocol::sighting::unhex(read(self.sighting_seed(&name))?.trim())
            .ok_or_else(|| anyhow::anyhow!("{} is not hex", self.sighting_seed(&name).display()))?;
        let signer = protocol::SightingSigner::from_seed(id, &seed).map_err(anyhow::Error::msg)?;
        let keys = protocol::SightingKeys::parse(&read(self.sighting_keys())?)
            .map_err(anyhow::Error::msg)?;
        Ok((signer, keys))
    }

    /// The CA and `name`'s certificate and key are there, or an error that names the command.
    pub fn check(&self, name: &str) -> anyhow::Result<()> {
        for f in [self.ca(), self.cert(name), self.key(name)] {
            anyhow::ensure!(
                f.is_file(),
                "{} is missing: make the directory with `swarm certs --out {} --robots N` (it \
                 needs a certificate for {name:?})",
                f.display(),
                self.0.display()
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
    let mut set = |key: &str, value: String| {
        c.insert_json5(key, &value)
            .map_err(|e| anyhow::anyhow!("zenoh config {key} = {value}: {e}"))
    };
    set("transport/link/tls/root_ca_certificate", path(dir.ca()))?;
    set("transport/link/tls/enable_mtls", "true".into())?;
    set(
        "transport/link/tls/connect_certificate",
        path(dir.cert(identity)),
    )?;
    set(
        "transport/link/tls/connect_private_key",
        path(dir.key(identity)),
    )?;
    if listening {
        set(
            "transport/link/tls/listen_certificate",
            path(dir.cert(identity)),
        )?;
        set(
            "transport/link/tls/listen_private_key",
            path(dir.key(identity)),
        )?;
    }
    Ok(())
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
