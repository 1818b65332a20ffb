//! The attacks of sessions that must not get in at all: none with no certificate, another
//! CA's certificate, plain TCP to the router's port.

use super::attack_swarm::AttackSwarm;
use super::attacks::{row, zerr};
use super::report::AttackRow;
use std::time::Duration;
use swarm_zenoh::ZenohSession;

/// Whether a session with this configuration opens within a few seconds.
async fn opens(mut c: zenoh::Config) -> bool {
    let _ = c.insert_json5("connect/timeout_ms", "3000");
    let _ = c.insert_json5("connect/exit_on_failure", "true");
    match tokio::time::timeout(Duration::from_secs(10), zenoh::open(c)).await {
        Ok(Ok(s)) => {
            let _ = s.close().await;
            true
        }
        _ => false,
    }
}

pub(super) fn plain_client(endpoint: &str) -> anyhow::Result<zenoh::Config> {
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"client\"").map_err(zerr)?;
    c.insert_json5("scouting/multicast/enabled", "false")
        .map_err(zerr)?;
    c.insert_json5("connect/endpoints", &format!("[{endpoint:?}]"))
        .map_err(zerr)?;
    Ok(c)
}

/// Sessions that must not get in: none at all, another CA's certificate, plain TCP.
pub(super) async fn connect_attacks(s: &AttackSwarm) -> anyhow::Result<Vec<AttackRow>> {
    let port = s.endpoint.rsplit(':').next().unwrap_or("0").to_string();
    let mut attempts: Vec<(&str, zenoh::Config)> = Vec::new();
    let mut no_cert = plain_client(&s.endpoint)?;
    if s.secure {
        let ca = s.certs.join("ca/ca.pem").display().to_string();
        no_cert
            .insert_json5("transport/link/tls/root_ca_certificate", &format!("{ca:?}"))
            .map_err(zerr)?;
        let mut foreign = swarm_zenoh::ZenohArgs {
            connect: vec![s.endpoint.clone()],
            secure: Some(
                swarm_zenoh::secure::CertDir::of(&s.foreign, &format!("robot-{}", s.attacker().0))
                    .0,
            ),
            identity: Some(format!("robot-{}", s.attacker().0)),
            ..swarm_zenoh::ZenohArgs::default()
        }
        .config()?;
        // Trusting the swarm's CA, presenting a stranger's certificate.
        foreign
            .insert_json5("transport/link/tls/root_ca_certificate", &format!("{ca:?}"))
            .map_err(zerr)?;
        attempts.push(("foreign-certificate", foreign));
    }
    attempts.insert(0, ("no-certificate", no_cert));
    attempts.push(("plain-tcp", plain_client(&format!("tcp/127.0.0.1:{port}"))?));
    let mut rows = Vec::new();
    for (name, c) in attempts {
        let joined = opens(c).await;
        let effect = if joined {
            vec!["a session joined the swarm".to_string()]
        } else {
            vec![]
        };
        rows.push(row(name, 1, u64::from(!joined), effect));
    }
    Ok(rows)
}
