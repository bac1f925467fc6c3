//! One scenario's result in a suite: what `suite` makes, and what the suite's outputs
//! (`suite_outputs`, `study`) read.

use std::path::PathBuf;

use crate::control::SubTask;
use crate::record::RunSeries;
use crate::robot::Chain;
use crate::sim::RunReport;

/// One scenario's result.
pub(super) struct Case {
    pub file: PathBuf,
    pub name: String,
    pub seconds: f64,
    pub result: Result<RunReport, String>,
    /// Matrix variants (axis, variant), and the decimated series for the comparison.
    pub variants: Vec<(String, String)>,
    pub series: Option<RunSeries>,
    /// The controller's model and sub-task, to evaluate β at another run's final configuration.
    pub model: Option<(Chain, Option<SubTask>)>,
    /// The scenario's description.
    pub description: String,
    /// The scenario's digest (provenance), when it loaded.
    pub digest: Option<String>,
}

impl Case {
    /// This case's variant on a matrix axis.
    pub fn variant(&self, axis: &str) -> Option<&str> {
        self.variants
            .iter()
            .find(|(a, _)| a == axis)
            .map(|(_, v)| v.as_str())
    }
}
