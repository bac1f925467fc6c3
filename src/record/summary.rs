//! `summary.json`: the scenario, the metrics, the criteria and the verdict of a run.

use std::path::Path;

use serde_json::json;

use crate::sim::RunReport;

/// Writes the summary of one run; `scenario` names where the scenario came from.
pub fn write_summary(path: &Path, scenario: &str, report: &RunReport) -> Result<(), String> {
    let value = json!({
        "scenario": scenario,
        "mjharness_version": env!("CARGO_PKG_VERSION"),
        "report": report,
    });
    let text = serde_json::to_string_pretty(&value).map_err(|e| e.to_string())?;
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}
