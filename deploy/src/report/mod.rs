//! Reports of a finished experiment: `events.csv`, `summary.json`, `report.md`, `ecdf.svg/.png`.

pub mod aggregate;
pub mod ecdf_plot;
pub mod files;
pub mod markdown;

pub use aggregate::{summarize, SizeSummary};
pub use files::{write_all, ReportContext};
