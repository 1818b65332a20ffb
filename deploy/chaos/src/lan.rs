//! Several hosts on one machine: a network namespace per host, all on one LAN (a bridge in a
//! namespace of its own), plus a port into the LAN from this namespace for the observer. Each
//! host has its own loopback, ports and routes, as separate machines would; a host can be cut
//! off the LAN by dropping every packet that leaves or enters it other than on its loopback.
//! Needs root, `ip` and `iptables`; removed on drop.

use super::netns::run;
use std::net::Ipv4Addr;

pub struct Lan {
    lan: String,
    /// Each host's namespace and address.
    pub hosts: Vec<(String, Ipv4Addr)>,
    /// This namespace's address on the LAN.
    pub observer_ip: Ipv4Addr,
    observer_veth: String,
}

impl Lan {
    /// `n` hosts `swarm-h<x>-<k>` at 10.252.x.(k+1)/24, the observer at .254 (x a subnet no one
    /// here uses, the tag's if free; claimed until the observer's address shows it taken).
    pub fn create(tag: u32, n: usize) -> anyhow::Result<Lan> {
        let subnet = super::netns::claim_subnet(252, tag)?;
        let x = subnet.x;
        let t = x;
        let lan = format!("swarm-lan{t}");
        let observer_veth = format!("vo{t}a");
        let mut me = Lan {
            lan: lan.clone(),
            hosts: Vec::new(),
            observer_ip: Ipv4Addr::new(10, 252, x, 254),
            observer_veth: observer_veth.clone(),
        };
        let _ = run(&["ip", "netns", "del", &lan]);
        let _ = run(&["ip", "link", "del", &observer_veth]);
        run(&["ip", "netns", "add", &lan])?;
        let in_lan = |args: &[&str]| {
            let mut v = vec!["ip", "netns", "exec", lan.as_str()];
            v.extend_from_slice(args);
            run(&v)
        };
        in_lan(&["ip", "link", "add", "br0", "type", "bridge"])?;
        in_lan(&["ip", "link", "set", "br0", "up"])?;
        // A port of the bridge, its other end `end` in namespace `ns` (None: this one).
        let plug = |end: &str, port: &str, ns: Option<&str>, ip: Ipv4Addr| -> anyhow::Result<()> {
            run(&[
                "ip", "link", "add", end, "type", "veth", "peer", "name", port,
            ])?;
            run(&["ip", "link", "set", port, "netns", &lan])?;
            in_lan(&["ip", "link", "set", port, "master", "br0"])?;
            in_lan(&["ip", "link", "set", port, "up"])?;
            let mut pre: Vec<&str> = Vec::new();
            if let Some(ns) = ns {
                run(&["ip", "link", "set", end, "netns", ns])?;
                pre = vec!["ip", "netns", "exec", ns];
            }
            let cmd = |args: &[&str]| {
                let mut v = pre.clone();
                v.extend_from_slice(args);
                run(&v)
            };
            cmd(&["ip", "addr", "add", &format!("{ip}/24"), "dev", end])?;
            cmd(&["ip", "link", "set", end, "up"])?;
            if ns.is_some() {
                cmd(&["ip", "link", "set", "lo", "up"])?;
            }
            Ok(())
        };
        for k in 0..n {
            let name = format!("swarm-h{t}-{k}");
            let _ = run(&["ip", "netns", "del", &name]);
            run(&["ip", "netns", "add", &name])?;
            let ip = Ipv4Addr::new(10, 252, x, k as u8 + 1);
            me.hosts.push((name.clone(), ip));
            plug(
                &format!("vh{t}e{k}"),
                &format!("vh{t}p{k}"),
                Some(&name),
                ip,
            )?;
        }
        plug(&observer_veth, &format!("vo{t}p"), None, me.observer_ip)?;
        Ok(me)
    }

    fn on(&self, k: usize, args: &[&str]) -> anyhow::Result<String> {
        let mut v = vec!["ip", "netns", "exec", self.hosts[k].0.as_str()];
        v.extend_from_slice(args);
        run(&v)
    }

    /// The command prefix that runs a program on host `k`.
    pub fn exec(&self, k: usize) -> [String; 4] {
        [
            "ip".into(),
            "netns".into(),
            "exec".into(),
            self.hosts[k].0.clone(),
        ]
    }

    /// Host `k` off the LAN: every packet in or out, but for its loopback, dropped.
    pub fn cut_off(&self, k: usize) -> anyhow::Result<()> {
        self.on(
            k,
            &["iptables", "-A", "INPUT", "!", "-i", "lo", "-j", "DROP"],
        )?;
        self.on(
            k,
            &["iptables", "-A", "OUTPUT", "!", "-o", "lo", "-j", "DROP"],
        )?;
        Ok(())
    }

    /// Packets host `k`'s DROP rules have dropped.
    pub fn dropped(&self, k: usize) -> u64 {
        let Ok(out) = self.on(k, &["iptables", "-L", "-v", "-x", "-n"]) else {
            return 0;
        };
        out.lines()
            .filter(|l| l.contains("DROP"))
            .filter_map(|l| l.split_whitespace().next()?.parse::<u64>().ok())
            .sum()
    }

    pub fn reconnect(&self, k: usize) -> anyhow::Result<()> {
        self.on(k, &["iptables", "-F"]).map(|_| ())
    }
}

impl Drop for Lan {
    fn drop(&mut self) {
        for (name, _) in &self.hosts {
            let _ = run(&["ip", "netns", "del", name]);
        }
        let _ = run(&["ip", "netns", "del", &self.lan]);
        let _ = run(&["ip", "link", "del", &self.observer_veth]);
    }
}
