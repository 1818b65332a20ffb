//! Reports of a finished experiment: `events.csv`, `summary.json`, `report.md`, `ecdf.svg/.png`,
//! and `report.html` (`swarm report DIR`), with the paper's claims judged on them.
//!
//! Pure: results in, files out. It starts no process, opens no socket and parses no command line
//! (no Zenoh, tokio or clap; `tests/tests/sans_io.rs` checks it), so a report can be made again
//! from a run's files anywhere.

pub mod aggregate;
pub mod claim_probes;
pub mod claim_specs;
pub mod claims;
pub mod context;
pub mod ecdf_plot;
pub mod files;
pub mod floor_plot;
pub mod format;
pub mod html;
pub mod markdown;
pub mod mixing;

pub use aggregate::{summarize, SizeSummary};
pub use context::ReportContext;
pub use files::write_all;
