//! Every scenario shipped in `scenarios/` (matrices expanded) loads, runs to the end and meets
//! its own criteria.

use std::sync::atomic::AtomicBool;

use mjharness::scenario::expand_scenario_file;
use mjharness::sim::{Run, RunEnd};

#[test]
fn every_shipped_scenario_passes_its_criteria() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("scenarios/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 4, "the default plus a few more: {files:?}");
    for file in files {
        for scenario in expand_scenario_file(&file).unwrap_or_else(|e| panic!("{e}")) {
            let name = scenario.name.clone();
            let report = Run::prepare(scenario)
                .unwrap_or_else(|e| panic!("{name}: {e}"))
                .execute(&mut [], &AtomicBool::new(false));
            assert_eq!(report.end, RunEnd::Completed, "{name}");
            assert!(report.passed, "{name}: {:?}", report.criteria);
        }
    }
}
