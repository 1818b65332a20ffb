//! Where a floor plan comes from: a built-in environment or a TOML file. The one loader of plans.

use anyhow::Context;
use protocol::{FloorPlan, FloorPlanFile};
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PlanSource {
    /// A built-in environment (`A`..`D`, see `protocol::BUILTIN_ENVIRONMENTS`).
    Builtin(String),
    /// A floor-plan TOML file (the format of `protocol/plans/A.toml`).
    File(PathBuf),
}

impl PlanSource {
    /// A path if such a file exists (made absolute, so child processes in other folders find
    /// it), else a built-in environment name.
    pub fn from_name_or_path(s: &str) -> anyhow::Result<PlanSource> {
        let p = Path::new(s);
        Ok(if p.exists() {
            PlanSource::File(
                std::fs::canonicalize(p)
                    .with_context(|| format!("cannot resolve floor plan {}", p.display()))?,
            )
        } else {
            PlanSource::Builtin(s.to_string())
        })
    }

    /// `--floor-plan FILE` if given, else `--env NAME`: the flags every swarm process takes.
    pub fn from_flags(env: &str, floor_plan: Option<&Path>) -> PlanSource {
        match floor_plan {
            Some(p) => PlanSource::File(p.to_path_buf()),
            None => PlanSource::Builtin(env.to_string()),
        }
    }

    /// The plan as written (not yet validated): what tiling works on.
    pub fn read(&self) -> anyhow::Result<FloorPlanFile> {
        match self {
            PlanSource::Builtin(name) => {
                let text = protocol::builtin_source(name).map_err(anyhow::Error::msg)?;
                protocol::parse_plan_file(text).map_err(anyhow::Error::msg)
            }
            PlanSource::File(path) => {
                let text = std::fs::read_to_string(path).map_err(|e| {
                    anyhow::anyhow!("cannot read floor plan {}: {e}", path.display())
                })?;
                protocol::parse_plan_file(&text)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
            }
        }
    }

    /// The validated plan.
    pub fn load(&self) -> anyhow::Result<Arc<FloorPlan>> {
        let file = self.read()?;
        FloorPlan::from_file(file)
            .map(Arc::new)
            .map_err(|e| anyhow::anyhow!("{}: floor plan: {e}", self.describe()))
    }

    pub fn describe(&self) -> String {
        match self {
            PlanSource::Builtin(n) => format!("built-in environment {n}"),
            PlanSource::File(p) => p.display().to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_files_and_errors() {
        let a = PlanSource::from_name_or_path("A").unwrap();
        assert_eq!(a, PlanSource::Builtin("A".into()));
        assert_eq!(a.load().unwrap().name, "A");
        let err = PlanSource::Builtin("Z".into()).load().unwrap_err();
        assert!(format!("{err:#}").contains('Z'), "{err:#}");
        let dir = std::env::temp_dir().join(format!("swarm-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("plan.toml");
        std::fs::write(&file, protocol::builtin_source("B").unwrap()).unwrap();
        let f = PlanSource::from_name_or_path(file.to_str().unwrap()).unwrap();
        assert!(matches!(f, PlanSource::File(_)));
        assert_eq!(f.load().unwrap().name, "B");
        std::fs::write(&file, "not = [a plan").unwrap();
        let err = f.load().unwrap_err();
        assert!(format!("{err:#}").contains("plan.toml"), "{err:#}");
        let missing = PlanSource::File(dir.join("missing.toml"))
            .load()
            .unwrap_err();
        assert!(
            format!("{missing:#}").contains("cannot read"),
            "{missing:#}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
