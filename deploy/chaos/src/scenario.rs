//! The chaos suite's faults as one type: each name is written once, here; the suite's order,
//! `--only`'s check, what each needs (root, the face service, a swarm of its own) and the random
//! schedule's kinds derive from it.

use serde::Serialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scenario {
    AgentCrash,
    WorldCrash,
    RouterCrash,
    RadioRouterCrash,
    RouterCrashUnderLoad,
    StateCorrupt,
    DiskFull,
    PowerLoss,
    ClockSkew,
    ReorderDuplicate,
    SlowConsumer,
    LinkCut,
    RandomLoss,
    Blackhole,
    SlowLink,
    Partition,
    BadInput,
    Overload,
    #[serde(rename = "payload-64mib")]
    Payload64Mib,
    FaceFlood,
    FaceOutage,
    HostPartition,
    SecureHostPartition,
    Attacks,
}

use Scenario::*;

impl Scenario {
    /// Every scenario, in the order the suite runs them.
    pub const ALL: [Scenario; 24] = [
        AgentCrash,
        WorldCrash,
        RouterCrash,
        RadioRouterCrash,
        RouterCrashUnderLoad,
        StateCorrupt,
        DiskFull,
        PowerLoss,
        ClockSkew,
        ReorderDuplicate,
        SlowConsumer,
        LinkCut,
        RandomLoss,
        Blackhole,
        SlowLink,
        Partition,
        BadInput,
        Overload,
        Payload64Mib,
        FaceFlood,
        FaceOutage,
        HostPartition,
        SecureHostPartition,
        Attacks,
    ];

    /// The random schedule's faults that need root, drawn too with `--kinds all` where the
    /// machine has it (blackhole and random loss move their victim onto a network namespace of
    /// its own; disk-full puts its state on a tmpfs that is then filled).
    pub const RANDOM_ROOT: [Scenario; 3] = [Blackhole, RandomLoss, DiskFull];

    /// The random schedule's faults of the face service, drawn too with `--kinds all` (the
    /// schedule's swarm then runs on real images with a face service).
    pub const RANDOM_FACES: [Scenario; 1] = [FaceOutage];

    /// What the random schedule draws from by default: what any machine can run.
    pub const RANDOM: [Scenario; 10] = [
        AgentCrash,
        SlowConsumer,
        LinkCut,
        SlowLink,
        Partition,
        RadioRouterCrash,
        RouterCrash,
        WorldCrash,
        PowerLoss,
        ClockSkew,
    ];

    /// Its name on the command line and in reports (`agent-crash`).
    pub fn name(self) -> &'static str {
        match self {
            AgentCrash => "agent-crash",
            WorldCrash => "world-crash",
            RouterCrash => "router-crash",
            RadioRouterCrash => "radio-router-crash",
            RouterCrashUnderLoad => "router-crash-under-load",
            StateCorrupt => "state-corrupt",
            DiskFull => "disk-full",
            PowerLoss => "power-loss",
            ClockSkew => "clock-skew",
            ReorderDuplicate => "reorder-duplicate",
            SlowConsumer => "slow-consumer",
            LinkCut => "link-cut",
            RandomLoss => "random-loss",
            Blackhole => "blackhole",
            SlowLink => "slow-link",
            Partition => "partition",
            BadInput => "bad-input",
            Overload => "overload",
            Payload64Mib => "payload-64mib",
            FaceFlood => "face-flood",
            FaceOutage => "face-outage",
            HostPartition => "host-partition",
            SecureHostPartition => "secure-host-partition",
            Attacks => "attacks",
        }
    }

    /// The scenario of `name`, or an error listing them all.
    pub fn parse(name: &str) -> anyhow::Result<Scenario> {
        Scenario::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| {
                let known: Vec<&str> = Scenario::ALL.iter().map(|s| s.name()).collect();
                anyhow::anyhow!("unknown scenario {name:?}; known: {}", known.join(", "))
            })
    }

    /// Needs root: network namespaces, iptables or a tmpfs mount.
    pub fn needs_root(self) -> bool {
        matches!(
            self,
            DiskFull | RandomLoss | Blackhole | HostPartition | SecureHostPartition
        )
    }

    /// Runs the world on real images with a face service.
    pub fn needs_faces(self) -> bool {
        matches!(self, FaceFlood | FaceOutage)
    }

    /// Runs on a swarm of its own, not the suite's shared one.
    pub fn own_swarm(self) -> bool {
        matches!(self, HostPartition | SecureHostPartition | Attacks)
    }

    /// Hits one robot: the random schedule draws a victim for it.
    pub fn of_one_robot(self) -> bool {
        matches!(
            self,
            AgentCrash
                | SlowConsumer
                | LinkCut
                | SlowLink
                | PowerLoss
                | ClockSkew
                | Blackhole
                | RandomLoss
                | DiskFull
        )
    }
}

impl std::fmt::Display for Scenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_parse_back_and_match_the_json() {
        for s in Scenario::ALL {
            assert_eq!(Scenario::parse(s.name()).unwrap(), s);
            assert_eq!(
                serde_json::to_string(&s).unwrap(),
                format!("{:?}", s.name())
            );
        }
        let mut names: Vec<&str> = Scenario::ALL.iter().map(|s| s.name()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), Scenario::ALL.len());
        assert!(Scenario::RANDOM
            .iter()
            .all(|s| !s.needs_root() && !s.needs_faces()));
        assert!(Scenario::RANDOM_ROOT.iter().all(|s| s.needs_root()));
        assert!(Scenario::RANDOM_FACES.iter().all(|s| s.needs_faces()));
        assert!(Scenario::parse("agent-crahs")
            .unwrap_err()
            .to_string()
            .contains("agent-crash"));
    }
}
