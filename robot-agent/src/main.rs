//! `robot-agent`: one robot's brain as a process. Sensors and camera in, commands out, gossip
//! with the robots around it, identification through the face service (or the identities a
//! simulator attaches to its frames). The same binary is meant to run on a real robot.

mod shell;

use clap::Parser;
use protocol::RobotId;
use robot_agent::{BrainArgs, BrainConfig};
use std::path::PathBuf;
use std::process::ExitCode;
use swarm_net::{SwarmArgs, ZenohArgs};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ClockRuleArg {
    Hybrid,
    Physical,
}

#[derive(Debug, Parser)]
#[command(
    name = "robot-agent",
    version,
    about = "One robot of the swarm: random walk, face-based sightings, gossip of records",
    long_about = "One robot of the swarm: random walk, face-based sightings, gossip of records.\n\n\
Subscribes to swarm/<run>/robot/<id>/{sensors,camera} and to the 3x3 gossip cells around it; \
publishes robot/<id>/{cmd,pose,belief} and gossip to its own cell. Logs: RUST_LOG."
)]
pub struct Args {
    /// This robot's id. Defaults to the trailing number of $SWARM_ROBOT_ID or of the host name
    /// (so `docker compose --scale robot=12` works).
    #[arg(long)]
    pub id: Option<u32>,
    /// Run and floor plan (the robot localises in the plan).
    #[command(flatten)]
    pub swarm: SwarmArgs,
    #[command(flatten)]
    pub brain: BrainArgs,
    /// Side of a gossip cell, m (at least the range; the whole floor on a real radio).
    #[arg(long = "cell-size")]
    pub cell_size: Option<f64>,
    /// Records stamped more than this after the robot's clock are refused, simulated ms. Clocks
    /// of simulated robots differ by their lag times the speed: raise it with --speed.
    #[arg(long = "future-tolerance-ms", default_value_t = 2000)]
    pub future_tolerance_ms: u64,
    /// How long to wait for the face service, ms (wall).
    #[arg(long = "face-timeout-ms", default_value_t = 2000)]
    pub face_timeout_ms: u64,
    /// Remember records across restarts in this directory (one small file per robot).
    #[arg(long = "state-dir", env = "SWARM_STATE_DIR")]
    pub state_dir: Option<PathBuf>,
    /// Append every change of the records table to DIR/robot-<id>.history.jsonl (what `swarm
    /// chaos` audits).
    #[arg(long = "history-dir")]
    pub history_dir: Option<PathBuf>,
    /// Sabotage, for the chaos checker's own failure test: ignore all incoming gossip.
    #[arg(long = "chaos-drop-gossip", hide = true)]
    pub chaos_drop_gossip: bool,
    /// Fault injection: the power goes at the N-th operation on the state file's disk (a save
    /// is 4: write, fsync, rename, fsync of the folder); what survives is left on disk, then abort.
    #[arg(long = "chaos-power-cut", hide = true, value_name = "N")]
    pub chaos_power_cut: Option<u64>,
    /// This robot's clock runs this many ms ahead (negative: behind) of the one it reads, the
    /// world's or the ROS 2 robot's: a skewed clock, for testing what the merge does with one.
    #[arg(
        long = "clock-offset-ms",
        default_value_t = 0,
        allow_hyphen_values = true
    )]
    pub clock_offset_ms: i64,
    /// How own sightings are stamped: `hybrid` (a hybrid logical clock: after every record held
    /// when the photo was taken) or `physical` (the photo's time alone).
    #[arg(long = "clock-rule", value_enum, default_value = "hybrid")]
    pub clock_rule: ClockRuleArg,
    /// Measure what the state file's durability costs: N saves of a 4-person table in
    /// --state-dir (default: the temp dir) with and without fsync, printed as JSON; then exit.
    #[arg(long = "bench-state-file", value_name = "N")]
    pub bench_state_file: Option<u32>,
    /// Print the agent's counters as one JSON line on stdout when stopping.
    #[arg(long = "stats-json")]
    pub stats_json: bool,
    /// Endpoints of a separate peer network for gossip (default: gossip goes over the same
    /// session as everything else).
    #[arg(long = "radio-connect", value_delimiter = ',')]
    pub radio_connect: Vec<String>,
    /// What the agent drives: the swarm's own keys (the world-service), or a ROS 2 robot over
    /// Zenoh (rmw_zenoh or zenoh-bridge-ros2dds; see the --ros-* flags).
    #[arg(long, value_enum, default_value = "native")]
    pub body: shell::ros2::BodyKind,
    #[command(flatten)]
    pub ros2: shell::ros2::Ros2Args,
    #[command(flatten)]
    pub zenoh: ZenohArgs,
}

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

impl Args {
    fn robot_id(&self) -> anyhow::Result<RobotId> {
        if let Some(id) = self.id {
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
    /// of the certificate directory.
    fn brain(&self, id: RobotId) -> anyhow::Result<BrainConfig> {
        let (signer, sighting_keys) = match &self.zenoh.secure {
            Some(dir) => {
                let (s, k) = swarm_net::secure::CertDir(dir.clone()).sighting(id)?;
                (Some(std::sync::Arc::new(s)), Some(std::sync::Arc::new(k)))
            }
            None => (None, None),
        };
        Ok(BrainConfig {
            future_tolerance_ms: self.future_tolerance_ms,
            signer,
            sighting_keys,
            clock_rule: match self.clock_rule {
                ClockRuleArg::Hybrid => robot_agent::ClockRule::Hybrid,
                ClockRuleArg::Physical => robot_agent::ClockRule::Physical,
            },
            ..self.brain.config()?
        })
    }
}

#[tokio::main]
async fn main() -> ExitCode {
    swarm_net::init_logging();
    swarm_net::exit_code(run(Args::parse()).await)
}

async fn run(args: Args) -> anyhow::Result<()> {
    if let Some(n) = args.bench_state_file {
        let dir = args.state_dir.clone().unwrap_or_else(std::env::temp_dir);
        println!("{}", shell::bench_state_file(&dir, n)?);
        return Ok(());
    }
    let id = args.robot_id()?;
    let plan = args.swarm.plan()?;
    let brain = args.brain(id)?;
    let cell_size = args.cell_size.unwrap_or(args.brain.range);
    anyhow::ensure!(
        cell_size.is_finite() && cell_size >= brain.range,
        "--cell-size must be at least the range ({} m), got {cell_size}",
        brain.range
    );
    let keys = args.swarm.keys()?;
    if args.body == shell::ros2::BodyKind::Ros2 {
        // Bad flags fail before waiting for a router.
        args.ros2.start_pose()?;
    }
    let zenoh = args.zenoh.identified_as(&format!("robot-{}", id.0));
    let session = zenoh.open().await?;
    let radio = if args.radio_connect.is_empty() {
        session.clone()
    } else {
        // The radio network is secured like the body link, with the same certificate.
        ZenohArgs {
            connect: args.radio_connect.clone(),
            secure: zenoh.secure.clone(),
            identity: zenoh.identity.clone(),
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
            drop_gossip: args.chaos_drop_gossip,
            power_cut: args.chaos_power_cut,
            clock_offset_ms: args.clock_offset_ms,
            body: match args.body {
                shell::ros2::BodyKind::Native => shell::BodyLink::Native,
                shell::ros2::BodyKind::Ros2 => shell::BodyLink::Ros2(Box::new(args.ros2.clone())),
            },
        },
    )
    .await?;
    if args.stats_json {
        println!("{}", serde_json::to_string(&stats)?);
    }
    if !args.radio_connect.is_empty() {
        swarm_net::close(radio).await?;
    }
    swarm_net::close(session).await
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
