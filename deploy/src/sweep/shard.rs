//! `swarm sweep --shard I/N` and `swarm sweep --merge DIR...`: a grid split over machines by an
//! engine that exists (a Kubernetes Indexed Job or a Slurm array, `deploy/cluster/`), not a
//! scheduler of our own. Shard I runs the points whose index is I modulo N (interleaved, so slow
//! and fast corners of the grid spread evenly) and writes their results exactly (postcard) to
//! `shard-I-of-N.bin`; the merge reads every shard, checks they are slices of one sweep that cover
//! it once, and writes what the sweep on one machine writes, byte for byte.

use super::point::PointResult;
use super::SweepPlan;
use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Debug, Serialize, Deserialize)]
pub struct ShardFile {
    pub shard: usize,
    pub of: usize,
    /// The sweep it is a slice of: every shard must agree on it.
    pub plan: SweepPlan,
    pub total_points: usize,
    /// (index in the whole grid, result).
    pub points: Vec<(usize, PointResult)>,
    pub wall_seconds: f64,
}

/// `I/N` with 0 <= I < N (Kubernetes' JOB_COMPLETION_INDEX and a 0-based Slurm array count so).
pub fn parse(s: &str) -> anyhow::Result<(usize, usize)> {
    let bad = || anyhow::anyhow!("--shard takes I/N with 0 <= I < N, e.g. 0/4; got {s:?}");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    anyhow::ensure!(n >= 1 && i < n, bad());
    Ok((i, n))
}

pub fn file_name(shard: usize, of: usize) -> String {
    format!("shard-{shard}-of-{of}.bin")
}

pub fn write(dir: &Path, file: &ShardFile) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let path = dir.join(file_name(file.shard, file.of));
    std::fs::write(&path, postcard::to_allocvec(file)?)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

/// Every shard file in `dirs` (a folder, or a shard file itself).
fn read_all(dirs: &[PathBuf]) -> anyhow::Result<Vec<(PathBuf, ShardFile)>> {
    let mut paths = Vec::new();
    for d in dirs {
        if d.is_file() {
            paths.push(d.clone());
            continue;
        }
        let entries =
            std::fs::read_dir(d).with_context(|| format!("cannot read {}", d.display()))?;
        let mut found: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                let n = p.file_name().map(|n| n.to_string_lossy().into_owned());
                n.is_some_and(|n| n.starts_with("shard-") && n.ends_with(".bin"))
            })
            .collect();
        anyhow::ensure!(
            !found.is_empty(),
            "{} holds no shard-I-of-N.bin",
            d.display()
        );
        found.sort();
        paths.extend(found);
    }
    paths
        .into_iter()
        .map(|p| {
            let bytes =
                std::fs::read(&p).with_context(|| format!("cannot read {}", p.display()))?;
            let f: ShardFile = postcard::from_bytes(&bytes).with_context(|| {
                format!(
                    "{} is not a shard of this version's `swarm sweep` (shards are merged by \
                         the version that wrote them)",
                    p.display()
                )
            })?;
            Ok((p, f))
        })
        .collect()
}

/// The whole sweep from its shards: its plan, results in grid order, wall s.
pub type Merged = (SweepPlan, Vec<PointResult>, f64);

pub fn merge(dirs: &[PathBuf]) -> anyhow::Result<Merged> {
    let shards = read_all(dirs)?;
    let (first_path, first) = shards.first().context("no shard to merge")?;
    let mut slots: Vec<Option<PointResult>> = vec![None; first.total_points];
    let mut seen = vec![false; first.of];
    let mut wall = 0.0;
    for (path, s) in &shards {
        anyhow::ensure!(
            s.plan == first.plan && s.of == first.of && s.total_points == first.total_points,
            "{} is a slice of another sweep than {} (flags, grid, seeds or shard count differ)",
            path.display(),
            first_path.display()
        );
        anyhow::ensure!(
            !std::mem::replace(&mut seen[s.shard], true),
            "shard {} of {} given twice",
            s.shard,
            s.of
        );
        for (i, r) in &s.points {
            let slot = slots
                .get_mut(*i)
                .with_context(|| format!("{}: point {i} outside the grid", path.display()))?;
            *slot = Some(r.clone());
        }
        wall += s.wall_seconds;
    }
    let missing: Vec<usize> = (0..first.of).filter(|k| !seen[*k]).collect();
    anyhow::ensure!(
        missing.is_empty(),
        "shards {missing:?} of {} are missing",
        first.of
    );
    let results = slots
        .into_iter()
        .enumerate()
        .map(|(i, r)| r.with_context(|| format!("point {i} is in no shard")))
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok((first.plan.clone(), results, wall))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_specs_are_checked() {
        assert_eq!(parse("0/4").unwrap(), (0, 4));
        assert_eq!(parse("3/4").unwrap(), (3, 4));
        for bad in ["4/4", "1", "a/2", "0/0", "-1/2"] {
            assert!(parse(bad).is_err(), "{bad}");
        }
    }
}
