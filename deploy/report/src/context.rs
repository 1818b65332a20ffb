//! What a report says about the run besides its events: title, perception, parameters, times.

/// What the report says about how the results were produced.
#[derive(Debug, Clone)]
pub struct ReportContext {
    pub title: String,
    /// What produced the figures, for their titles (preset, reading of the metric, seeds).
    pub figure_label: String,
    /// Whether the folder holds Figure 1 (`environments.png`) for the report to show.
    pub figure_1: bool,
    pub perception: String,
    /// `(name, value, why)` for every parameter.
    pub parameters: Vec<(String, String, String)>,
    pub wall_seconds: f64,
    pub sim_seconds: f64,
    /// The reading of when an event ends that the main tables use (the other is shown beside).
    pub cutoff: swarm_sim::metrics::Cutoff,
}
