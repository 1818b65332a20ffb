//! The face models and the default image pool: fetched and generated on first use (only runs on
//! real images need them), and the real pipeline's outcomes checked against the embedded copy.

use protocol::pool::Outcome;
use std::collections::BTreeMap;

/// Models, the default image pool and its recorded outcomes, fetched and generated on first use.
pub fn ensure_default_pool() -> anyhow::Result<()> {
    let paths = face_service::ModelPaths::new(None);
    if paths.is_complete()
        && paths
            .pool_dir()
            .join(protocol::pool::CURRENT_OUTCOMES)
            .is_file()
    {
        return Ok(());
    }
    tracing::info!(cache = %paths.dir.display(), "first use: fetching the face models and generating the image pool");
    face_service::provision::provision(&paths)?;
    Ok(())
}

/// How the outcomes the installed pipeline recorded on the default pool compare with the copy
/// embedded in the binary (what `swarm experiment` uses).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutcomesCheck {
    pub frames: usize,
    /// Frames whose JPEG differs (another pool) or that one side lacks.
    pub other_frames: Vec<String>,
    /// Same JPEG, different identities.
    pub other_identities: Vec<String>,
}

impl OutcomesCheck {
    pub fn agrees(&self) -> bool {
        self.other_frames.is_empty() && self.other_identities.is_empty()
    }

    pub fn compare(recorded: &[Outcome], embedded: &[Outcome]) -> OutcomesCheck {
        let index = |v: &[Outcome]| -> BTreeMap<String, Outcome> {
            v.iter().map(|o| (o.file.clone(), o.clone())).collect()
        };
        let (a, b) = (index(recorded), index(embedded));
        let mut check = OutcomesCheck {
            frames: b.len(),
            other_frames: Vec::new(),
            other_identities: Vec::new(),
        };
        for file in a.keys().chain(b.keys().filter(|f| !a.contains_key(*f))) {
            match (a.get(file), b.get(file)) {
                (Some(x), Some(y)) if x.sha256 == y.sha256 => {
                    let (mut p, mut q) = (x.identities.clone(), y.identities.clone());
                    p.sort();
                    q.sort();
                    if p != q {
                        check.other_identities.push(file.clone());
                    }
                }
                _ => check.other_frames.push(file.clone()),
            }
        }
        check
    }
}

/// The recorded outcomes in the model cache against the embedded ones.
pub fn check_embedded_outcomes() -> anyhow::Result<OutcomesCheck> {
    let (recorded, _) = swarm_files::read_recorded_outcomes(&swarm_files::default_pool_dir())?;
    let embedded = world_service::perception::embedded_outcomes()?;
    Ok(OutcomesCheck::compare(&recorded, &embedded))
}
