//! `robot-agent`: one robot's brain as a process. Sensors and camera in, commands out, gossip
//! with the robots around it, identification through the face service (or the identities a
//! simulator attaches to its frames). The same binary is meant to run on a real robot.

mod shell;

use clap::Parser;
use protocol::RobotId;
use robot_agent::cli::{AgentArgs, BodyKind, ClockRuleArg};
use robot_agent::BrainConfig;
use std::process::ExitCode;
use swarm_zenoh::{ZenohArgs, ZenohSession};

/// The trailing number of a name like `robot-7` or `swarm_robot_12` (digits after a `-` or `_`,
/// so a hex container id such as `3fa91` is not mistaken for one).
fn trailing_number(s: &str) -> Option<u32> {
    let (head, digits) = s.rsplit_once(['-', '_'])?;
    if head.is_empty() || digits.is_empty() || !digits.chars().all(|c| c.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// The DNS name of this host's own IPv4 address (Docker's DNS answers with the container name,
/// e.g. `swarm-robot-3.swarm_default`, for replicas started with `--scale`).
fn own_dns_name(host: &str) -> Option<String> {
    use std::net::{IpAddr, ToSocketAddrs};
    let ip = (host, 0)
        .to_socket_addrs()
        .ok()?
        .find_map(|a| match a.ip() {
            IpAddr::V4(v4) if !v4.is_loopback() => Some(v4),
            _ => None,
        })?;
    // SAFETY: getnameinfo reads the sockaddr we built and writes at most `buf.len()` bytes.
    unsafe {
        let mut sa: libc::sockaddr_in = std::mem::zeroed();
        sa.sin_family = libc::AF_INET as libc::sa_family_t;
        sa.sin_addr.s_addr = u32::from(ip).to_be();
        let mut buf = [0 as libc::c_char; 256];
        let rc = libc::getnameinfo(
            &sa as *const libc::sockaddr_in as *const libc::sockaddr,
            std::mem::size_of::<libc::sockaddr_in>() as libc::socklen_t,
            buf.as_mut_ptr(),
            buf.len() as libc::socklen_t,
            std::ptr::null_mut(),
            0,
            libc::NI_NAMEREQD,
        );
        (rc == 0).then(|| {
            std::ffi::CStr::from_ptr(buf.as_ptr())
                .to_string_lossy()
                .into_owned()
        })
    }
}

/// The robot's id: --id, else $SWARM_ROBOT_ID, else the host's name.
fn robot_id(args: &AgentArgs) -> anyhow::Result<RobotId> {
    if let Some(id) = args.id {
        return Ok(RobotId(id));
    }
    if let Ok(v) = std::env::var("SWARM_ROBOT_ID") {
        return v
            .trim()
            .parse()
            .ok()
            .or_else(|| trailing_number(v.trim()))
            .map(RobotId)
            .ok_or_else(|| {
                anyhow::anyhow!("SWARM_ROBOT_ID={v:?} is not a number or a name ending in -N")
            });
    }
    let host = std::fs::read_to_string("/etc/hostname").unwrap_or_default();
    let host = host.trim();
    // The first label of our DNS name (replica containers), then the host name itself.
    let dns = own_dns_name(host);
    let dns_label = dns.as_deref().and_then(|n| n.split('.').next());
    dns_label
            .and_then(trailing_number)
            .or_else(|| trailing_number(host))
            .map(RobotId)
            .ok_or_else(|| {
                anyhow::anyhow!(
                    "no robot id: pass --id, set SWARM_ROBOT_ID, or name the host like robot-7 (host {host:?})"
                )
            })
}

/// The brain's configuration; in a secure swarm it signs and checks sightings with the keys
/// of its own certificate folder.
fn brain(args: &AgentArgs, id: RobotId) -> anyhow::Result<BrainConfig> {
    let (signer, sighting_keys) = match &args.zenoh.secure {
        Some(dir) => {
            let (s, k) = swarm_zenoh::secure::CertDir(dir.clone()).sighting(id)?;
            let run = protocol::sighting::run_id(&args.swarm.run, args.run_nonce.as_deref());
            (
                Some(std::sync::Arc::new(s.bound_to(&run))),
                Some(std::sync::Arc::new(k.bound_to(&run))),
            )
        }
        None => (None, None),
    };
    Ok(BrainConfig {
        future_tolerance_ms: args.future_tolerance_ms,
        verify_budget: args.verify_budget,
        verify_all: args.chaos_verify_all,
        // The history (what the chaos checker reads) records the gossip heard.
        note_gossip: args.history_dir.is_some(),
        merge_gossip: !args.chaos_drop_gossip,
        relay_gossip: !args.chaos_no_relay,
        signer,
        sighting_keys,
        clock_rule: match args.clock_rule {
            ClockRuleArg::Hybrid => robot_agent::ClockRule::Hybrid,
            ClockRuleArg::Physical => robot_agent::ClockRule::Physical,
        },
        ..args.brain.config()?
    })
}

fn main() -> ExitCode {
    swarm_zenoh::init_logging();
    let args = AgentArgs::parse();
    swarm_zenoh::exit_code(swarm_zenoh::threads::block_on(args.threads, run(args)))
}

async fn run(args: AgentArgs) -> anyhow::Result<()> {
    if let Some(n) = args.bench_state_file {
        let dir = args.state_dir.clone().unwrap_or_else(std::env::temp_dir);
        println!("{}", shell::bench_state_file(&dir, n)?);
        return Ok(());
    }
    let id = robot_id(&args)?;
    let plan = args.swarm.plan()?;
    let brain = brain(&args, id)?;
    let cell_size = args.cell_size.unwrap_or(args.brain.range);
    anyhow::ensure!(
        cell_size.is_finite() && cell_size >= brain.range,
        "--cell-size must be at least the range ({} m), got {cell_size}",
        brain.range
    );
    let keys = args.swarm.keys()?;
    if args.body == BodyKind::Ros2 {
        // Bad flags fail before waiting for a router.
        args.ros2.start_pose()?;
    }
    let zenoh = args.zenoh.identified_as(&format!("robot-{}", id.0))?;
    let session = zenoh.open().await?;
    let radio = if args.radio_connect.is_empty() {
        session.clone()
    } else {
        // The radio network is secured like the body link, with the same certificate.
        ZenohArgs {
            connect: args.radio_connect.clone(),
            secure: zenoh.secure.clone(),
            identity: zenoh.identity.clone(),
            chaos_unbounded_transport: zenoh.chaos_unbounded_transport,
            ..ZenohArgs::default()
        }
        .open()
        .await?
    };
    let stats = shell::run(
        &session,
        &radio,
        shell::AgentSetup {
            id,
            plan,
            brain,
            keys,
            cell_size,
            face_timeout: std::time::Duration::from_millis(args.face_timeout_ms),
            // Each robot's random turns differ; a restarted robot picks a new stream.
            seed: u64::from(id.0) ^ std::process::id() as u64,
            state_dir: args.state_dir.clone(),
            history_dir: args.history_dir.clone(),
            power_cut: args.chaos_power_cut,
            no_save_retry: args.chaos_no_save_retry,
            leak_kib: args.chaos_leak_kib,
            clock_offset_ms: args.clock_offset_ms,
            body: match args.body {
                BodyKind::Native => shell::BodyLink::Native,
                BodyKind::Ros2 => shell::BodyLink::Ros2(Box::new(args.ros2.clone())),
            },
        },
    )
    .await?;
    if args.stats_json {
        println!("{}", serde_json::to_string(&stats)?);
    }
    if !args.radio_connect.is_empty() {
        swarm_zenoh::close(radio).await?;
    }
    swarm_zenoh::close(session).await
}

#[cfg(test)]
mod tests {
    use super::trailing_number;

    #[test]
    fn ids_from_names() {
        assert_eq!(trailing_number("robot-7"), Some(7));
        assert_eq!(trailing_number("swarm_robot_12"), Some(12));
        assert_eq!(trailing_number("robot"), None);
        assert_eq!(
            trailing_number("3fa91"),
            None,
            "a container id is not an index"
        );
        assert_eq!(trailing_number("robot-"), None);
    }
}
