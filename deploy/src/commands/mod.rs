//! The `swarm` subcommands that run things: `experiment`, `run`, `models`.

pub mod experiment;
pub mod models;
pub mod run;

use crate::report;

pub fn print_summary(summaries: &[report::SizeSummary]) {
    println!("robots  events  detected  reach25  reach50  reach75  median_detect");
    for s in summaries {
        println!(
            "{:>6}  {:>6}  {:>7.0}%  {:>6.0}%  {:>6.0}%  {:>6.0}%  {:>12}",
            s.robots,
            s.events,
            100.0 * s.detected,
            100.0 * s.reach[0],
            100.0 * s.reach[1],
            100.0 * s.reach[2],
            s.median_detect_s
                .map(|v| format!("{v:.0} s"))
                .unwrap_or("-".into())
        );
    }
}
