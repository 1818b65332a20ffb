//! The `swarm` subcommands that run things: `experiment`, `run`, `models`.

pub mod experiment;
pub mod models;
pub mod ops;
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

/// The headline per size: `report.md`'s cells, formatted by the same functions.
pub fn print_summary(
    summaries: &[report::SizeSummary],
    results: &[swarm_sim::experiment::RunResult],
) {
    print!(
        "{}",
        report::format::terminal_table(summaries, report::format::fewest_runs_per_stratum(results))
    );
}

/// A run that cannot produce an event says so before it starts.
pub fn warn_if_no_event_can_count(spec: &swarm_sim::ExperimentSpec) {
    if spec.duration_ms <= spec.excluded_tail_ms {
        tracing::warn!(
            duration_s = spec.duration_ms / 1000,
            excluded_tail_s = spec.excluded_tail_ms / 1000,
            "no event can count: the paper leaves out events in the last {} s of a run; give a \
             --duration longer than that",
            spec.excluded_tail_ms / 1000
        );
    }
}

/// The output folder is made (and so known to be writable) before any work: a bad `--out` fails
/// in a second, not after the whole experiment.
pub fn ensure_out_dir(dir: &std::path::Path) -> anyhow::Result<()> {
    use anyhow::Context;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("--out {}: cannot create it", dir.display()))?;
    let probe = dir.join(".swarm-write-check");
    std::fs::write(&probe, b"")
        .with_context(|| format!("--out {}: cannot write into it", dir.display()))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}
