//! The `swarm` subcommands that run things: `experiment`, `run`, `models`.

pub mod experiment;
pub mod models;
pub mod run;

use crate::report;

/// `--jobs N`: the experiment's worker threads (default: all cores).
pub fn set_threads(jobs: Option<usize>) -> anyhow::Result<()> {
    if let Some(jobs) = jobs {
        anyhow::ensure!(jobs > 0, "--jobs must be at least 1");
        rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build_global()
            .map_err(|e| anyhow::anyhow!("thread pool: {e}"))?;
    }
    Ok(())
}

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
