//! A host of its own for one agent: a network namespace joined to this one by a veth pair, where
//! iptables drops packets at random (`-m statistic --mode random`), so the agent's TCP links see
//! real loss, retransmissions and stalls. Needs root, `ip` and `iptables`; removed on drop.

use anyhow::{bail, Context};
use std::net::Ipv4Addr;
use std::process::Command;

pub struct LossyHost {
    pub name: String,
    host_veth: String,
    /// This side of the veth pair: what the namespace reaches us at.
    pub host_ip: Ipv4Addr,
}

pub(super) fn run(args: &[&str]) -> anyhow::Result<String> {
    let out = Command::new(args[0])
        .args(&args[1..])
        .output()
        .with_context(|| format!("cannot run {}", args[0]))?;
    if !out.status.success() {
        bail!(
            "`{}` failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// A third octet `x` of `10.<second>.x.0/24` that no interface of this machine uses, held with a
/// machine-wide lock until dropped: two chaos runs at once (a soak beside the test suite) must
/// neither pick the same private subnet (its routes would collide) nor set namespaces up at the
/// same moment (`ip netns` is not safe against itself). Taken, the subnet shows in `ip addr`.
pub(super) struct Subnet {
    _lock: std::fs::File,
    pub x: u8,
}

pub(super) fn claim_subnet(second: u8, preferred: u32) -> anyhow::Result<Subnet> {
    use std::os::fd::AsRawFd;
    let path = std::env::temp_dir().join("swarm-chaos-netns.lock");
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .with_context(|| format!("cannot open {}", path.display()))?;
    // SAFETY: flock on a descriptor we own; released when the file is closed.
    if unsafe { libc::flock(lock.as_raw_fd(), libc::LOCK_EX) } != 0 {
        bail!("cannot lock {}", path.display());
    }
    let used = run(&["ip", "-o", "-4", "addr", "show"])?;
    let taken = |x: u8| used.contains(&format!(" 10.{second}.{x}."));
    let first = (preferred % 250) as u8;
    let x = (0..250u8)
        .map(|i| (first.wrapping_add(i) % 250) + 1)
        .find(|&x| !taken(x))
        .ok_or_else(|| anyhow::anyhow!("every 10.{second}.x.0/24 here is in use"))?;
    Ok(Subnet { _lock: lock, x })
}

/// Why random loss cannot be injected here, if it cannot.
pub fn unavailable() -> Option<String> {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        return Some("needs root (network namespaces, iptables, mounts)".into());
    }
    for tool in ["ip", "iptables"] {
        if Command::new(tool).arg("-V").output().is_err()
            && Command::new(tool).arg("--version").output().is_err()
        {
            return Some(format!(
                "needs `{tool}` (Debian packages iproute2, iptables)"
            ));
        }
    }
    None
}

impl LossyHost {
    /// Namespace `swarm-loss-<x>`, veth `vl<x>a` (here) / `vl<x>b` (there), 10.251.x.1/30 and
    /// .2/30 with x a subnet no one here uses (the tag's, if free): private addresses that exist
    /// only between the two ends.
    pub fn create(tag: u32) -> anyhow::Result<LossyHost> {
        let subnet = claim_subnet(251, tag)?;
        let x = subnet.x;
        let name = format!("swarm-loss-{x}");
        let (a, b) = (format!("vl{x}a"), format!("vl{x}b"));
        let host_ip = Ipv4Addr::new(10, 251, x, 1);
        let ns_ip = Ipv4Addr::new(10, 251, x, 2);
        let _ = run(&["ip", "netns", "del", &name]);
        let _ = run(&["ip", "link", "del", &a]);
        let host = LossyHost {
            name: name.clone(),
            host_veth: a.clone(),
            host_ip,
        };
        run(&["ip", "netns", "add", &name])?;
        run(&["ip", "link", "add", &a, "type", "veth", "peer", "name", &b])?;
        run(&["ip", "link", "set", &b, "netns", &name])?;
        run(&["ip", "addr", "add", &format!("{host_ip}/30"), "dev", &a])?;
        run(&["ip", "link", "set", &a, "up"])?;
        let ns = |args: &[&str]| {
            let mut v = vec!["ip", "netns", "exec", name.as_str()];
            v.extend_from_slice(args);
            run(&v)
        };
        ns(&["ip", "addr", "add", &format!("{ns_ip}/30"), "dev", &b])?;
        ns(&["ip", "link", "set", &b, "up"])?;
        ns(&["ip", "link", "set", "lo", "up"])?;
        Ok(host)
    }

    fn ns(&self, args: &[&str]) -> anyhow::Result<String> {
        let mut v = vec!["ip", "netns", "exec", self.name.as_str()];
        v.extend_from_slice(args);
        run(&v)
    }

    /// Drop each packet in and out of the namespace with probability `p`.
    pub fn set_loss(&self, p: f64) -> anyhow::Result<()> {
        let p = format!("{:.3}", p.clamp(0.0, 1.0));
        for chain in ["INPUT", "OUTPUT"] {
            self.ns(&[
                "iptables",
                "-A",
                chain,
                "-m",
                "statistic",
                "--mode",
                "random",
                "--probability",
                &p,
                "-j",
                "DROP",
            ])?;
        }
        Ok(())
    }

    /// Packets dropped so far (the DROP rules' counters).
    pub fn dropped(&self) -> u64 {
        let Ok(out) = self.ns(&["iptables", "-L", "-v", "-x", "-n"]) else {
            return 0;
        };
        out.lines()
            .filter(|l| l.contains("DROP") && l.contains("statistic"))
            .filter_map(|l| l.split_whitespace().next()?.parse::<u64>().ok())
            .sum()
    }

    pub fn clear_loss(&self) -> anyhow::Result<()> {
        self.ns(&["iptables", "-F"]).map(|_| ())
    }

    /// The command prefix that runs a program inside the namespace.
    pub fn exec(&self) -> [String; 4] {
        [
            "ip".into(),
            "netns".into(),
            "exec".into(),
            self.name.clone(),
        ]
    }
}

impl Drop for LossyHost {
    fn drop(&mut self) {
        let _ = run(&["ip", "netns", "del", &self.name]);
        let _ = run(&["ip", "link", "del", &self.host_veth]);
    }
}
