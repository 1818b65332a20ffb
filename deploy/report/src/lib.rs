//! Reports of a finished experiment: `events.csv`, `summary.json`, `report.md`, `ecdf.svg/.png`,
//! and `report.html` (`swarm report DIR`).

pub mod aggregate;
pub mod claim_probes;
pub mod claim_specs;
pub mod claims;
pub mod context;
pub mod ecdf_plot;
pub mod files;
pub mod floor_plot;
pub mod html;
pub mod markdown;
pub mod mixing;

pub use aggregate::{summarize, SizeSummary};
pub use context::ReportContext;
pub use files::write_all;
