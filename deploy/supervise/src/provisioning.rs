//! The face models and the default image pool: fetched and generated on first use (only runs on
//! real images need them), and the real pipeline's outcomes checked against the embedded copy.

use protocol::pool::Outcome;
use std::collections::BTreeMap;

/// Models, the default image pool and its recorded outcomes, fetched and generated on first use.
pub fn ensure_default_pool() -> anyhow::Result<()> {
    let paths = face_service::ModelPaths::new(None);
    if paths.is_complete()
        && face_service::pool::is_current(&paths.pool_dir())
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
/// embedded in the binary (what `swarm experiment` uses). What counts is whom the pipeline named
/// in each frame; the frames' bytes are compared too and reported.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutcomesCheck {
    pub frames: usize,
    /// Frames one side lacks (another pool).
    pub missing: Vec<String>,
    /// Frames whose JPEG differs (generated on a machine whose arithmetic differs in the last
    /// bits); their identities are compared all the same.
    pub other_bytes: Vec<String>,
    /// Frames named other people.
    pub other_identities: Vec<String>,
    /// Of those, the frames where the pipeline here names others with a threshold moved by the
    /// last bits ([`face_service::Pipeline::is_borderline`]): another machine may decide them
    /// the other way, so they do not count against the embedded copy.
    pub borderline: Vec<String>,
}

impl OutcomesCheck {
    pub fn agrees(&self) -> bool {
        self.missing.is_empty() && self.other_identities.len() == self.borderline.len()
    }

    pub fn compare(recorded: &[Outcome], embedded: &[Outcome]) -> OutcomesCheck {
        let index = |v: &[Outcome]| -> BTreeMap<String, Outcome> {
            v.iter().map(|o| (o.file.clone(), o.clone())).collect()
        };
        let (a, b) = (index(recorded), index(embedded));
        let mut check = OutcomesCheck {
            frames: b.len(),
            missing: Vec::new(),
            other_bytes: Vec::new(),
            other_identities: Vec::new(),
            borderline: Vec::new(),
        };
        for file in a.keys().chain(b.keys().filter(|f| !a.contains_key(*f))) {
            let (Some(x), Some(y)) = (a.get(file), b.get(file)) else {
                check.missing.push(file.clone());
                continue;
            };
            if x.sha256 != y.sha256 {
                check.other_bytes.push(file.clone());
            }
            let (mut p, mut q) = (x.identities.clone(), y.identities.clone());
            p.sort();
            q.sort();
            if p != q {
                check.other_identities.push(file.clone());
            }
        }
        check
    }

    /// Marks the disagreeing frames whose decisions are borderline here (`borderline(file)`).
    pub fn excuse(
        &mut self,
        mut borderline: impl FnMut(&str) -> anyhow::Result<bool>,
    ) -> anyhow::Result<()> {
        self.borderline.clear();
        for file in &self.other_identities {
            if borderline(file)? {
                self.borderline.push(file.clone());
            }
        }
        Ok(())
    }
}

/// The recorded outcomes in the model cache against the embedded ones; the frames named
/// otherwise are run through the pipeline again for their decisions' margins.
pub fn check_embedded_outcomes() -> anyhow::Result<OutcomesCheck> {
    check_outcomes_against(&world_service::perception::embedded_outcomes()?)
}

/// The recorded outcomes in the model cache against `embedded`.
pub fn check_outcomes_against(embedded: &[Outcome]) -> anyhow::Result<OutcomesCheck> {
    let pool = swarm_files::default_pool_dir();
    let (recorded, _) = swarm_files::read_recorded_outcomes(&pool)?;
    let mut check = OutcomesCheck::compare(&recorded, embedded);
    if !check.other_identities.is_empty() {
        let paths = face_service::ModelPaths::new(None);
        let mut pipeline =
            face_service::Pipeline::load(&paths, face_service::PipelineOptions::default())?;
        let gallery = face_service::pool::pool_gallery(
            &mut pipeline,
            &paths.pool_gallery(),
            face_service::provision::DEFAULT_THRESHOLD,
        )?;
        check.excuse(|file| {
            let jpeg = std::fs::read(pool.join(file))?;
            let borderline = pipeline.is_borderline(&gallery, &jpeg)?;
            tracing::debug!(
                file,
                borderline,
                "a frame named otherwise than the embedded copy"
            );
            Ok(borderline)
        })?;
    }
    Ok(check)
}
