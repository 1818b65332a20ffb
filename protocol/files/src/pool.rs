//! Image pool folders: their frames (a `manifest.csv` or `<location>/<people>/*.jpg` folders) and
//! the outcomes the real face pipeline recorded on them.

use anyhow::Context;
use protocol::pool::{
    frames_from_paths, parse_manifest, parse_outcomes, Outcome, PoolFrame, CURRENT_OUTCOMES,
};
use std::path::{Path, PathBuf};

/// The frames of an image pool folder: its `manifest.csv` (`location,people,file`) if it has one,
/// else its `<location>/<people>/<file>.jpg` folders (see `protocol::pool::frames_from_paths`).
pub fn pool_frames(dir: &Path) -> anyhow::Result<Vec<PoolFrame>> {
    let manifest = dir.join("manifest.csv");
    if manifest.is_file() {
        let text = std::fs::read_to_string(&manifest)
            .with_context(|| format!("reading {}", manifest.display()))?;
        return parse_manifest(&text).with_context(|| manifest.display().to_string());
    }
    let mut paths = Vec::new();
    let read = |d: &Path| {
        std::fs::read_dir(d).with_context(|| {
            format!(
                "no image pool at {} (neither manifest.csv nor <location>/<people>/*.jpg folders; \
                 `swarm models fetch` generates the default pool)",
                d.display()
            )
        })
    };
    for loc in read(dir)?.flatten().filter(|e| e.path().is_dir()) {
        for people in read(&loc.path())?.flatten().filter(|e| e.path().is_dir()) {
            for file in read(&people.path())?.flatten() {
                paths.push(format!(
                    "{}/{}/{}",
                    loc.file_name().to_string_lossy(),
                    people.file_name().to_string_lossy(),
                    file.file_name().to_string_lossy()
                ));
            }
        }
    }
    frames_from_paths(paths).with_context(|| dir.display().to_string())
}

/// The outcomes recorded on a pool with the installed models (the file its `current-outcomes`
/// names), and that file's path.
pub fn read_recorded_outcomes(pool: &Path) -> anyhow::Result<(Vec<Outcome>, PathBuf)> {
    let current = std::fs::read_to_string(pool.join(CURRENT_OUTCOMES)).with_context(|| {
        format!(
            "the pool {} has no recorded outcomes (run `swarm models fetch` for the default \
             pool, or `face-service record --pool DIR` for your own)",
            pool.display()
        )
    })?;
    let file = pool.join(current.trim());
    let text =
        std::fs::read_to_string(&file).with_context(|| format!("reading {}", file.display()))?;
    let outcomes = parse_outcomes(&text).with_context(|| file.display().to_string())?;
    Ok((outcomes, file))
}
