//! Points of `swarm experiment` (seed 1, the paper's grid otherwise) chosen so that each of the
//! paper's claims fails at one of them and holds at another: a claim that no point can fail is
//! not a check (a test runs them all). They probe the claims, not the paper: several are far
//! from any office (a 1.2 m radio, a 4x floor).

/// `(name, flags)`.
pub const PROBES: [(&str, &[&str]); 6] = [
    ("paper", &[]),
    // A deliberately wrong model: plans x3, slow robots, people hardly ever in view.
    (
        "wrong",
        &["--floor-scale=3", "--speed-cruise=0.08", "--p-visible=0.05"],
    ),
    // What the `calibrated` preset was before the metric fix.
    (
        "wide-doors",
        &[
            "--floor-scale=1.5",
            "--door-width=2",
            "--speed-cruise=0.12",
            "--turn=automode",
            "--no-cutoff",
        ],
    ),
    (
        "short-radio",
        &["--range=1.2", "--no-cutoff", "--people-rate=any-move"],
    ),
    (
        "slow-gossip",
        &[
            "--floor-scale=1.5",
            "--door-width=1.2",
            "--speed-cruise=0.12",
            "--p-visible=0.15",
            "--camera-period=4",
            "--people-rate=any-move",
            "--no-cutoff",
            "--gossip-period=20",
        ],
    ),
    (
        "twelve-on-a-4x-floor",
        &[
            "--robots=12",
            "--floor-scale=4",
            "--no-cutoff",
            "--people-rate=any-move",
        ],
    ),
];
