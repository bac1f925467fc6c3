//! JUnit XML for CI through `quick-junit` (schema and escaping done by the crate): one test case
//! per scenario, failures carrying the failed criteria, properties the key metrics and
//! system-out the run's table.

use std::time::Duration;

use quick_junit::{NonSuccessKind, Property, Report, TestCase, TestCaseStatus, TestSuite};

/// How one case of a suite ended.
#[derive(Debug, Clone, PartialEq)]
pub enum CaseOutcome {
    Passed,
    /// The run completed or stopped, and did not meet its criteria; the lines say why.
    Failed {
        message: String,
        details: Vec<String>,
    },
    /// The scenario could not be run (bad input).
    Error {
        message: String,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub struct JunitCase {
    /// The scenario file, as the class name (so CI groups cases by file).
    pub file: String,
    pub name: String,
    pub seconds: f64,
    pub outcome: CaseOutcome,
    /// Key metrics as (name, value).
    pub properties: Vec<(String, String)>,
    /// The run's table, as `mjharness run` prints it.
    pub system_out: Option<String>,
}

/// The XML document for `cases`, in their order.
pub fn junit_xml(suite: &str, cases: &[JunitCase]) -> Result<String, String> {
    let mut test_suite = TestSuite::new(suite);
    let total: f64 = cases.iter().map(|c| c.seconds).sum();
    test_suite.set_time(Duration::from_secs_f64(total.max(0.0)));
    for case in cases {
        let status = match &case.outcome {
            CaseOutcome::Passed => TestCaseStatus::success(),
            CaseOutcome::Failed { message, details } => {
                let mut status = TestCaseStatus::non_success(NonSuccessKind::Failure);
                status.set_message(message.as_str());
                status.set_description(details.join("\n"));
                status
            }
            CaseOutcome::Error { message } => {
                let mut status = TestCaseStatus::non_success(NonSuccessKind::Error);
                status.set_message(message.as_str());
                status.set_description(message.as_str());
                status
            }
        };
        let mut test_case = TestCase::new(case.name.as_str(), status);
        test_case
            .set_classname(case.file.as_str())
            .set_time(Duration::from_secs_f64(case.seconds.max(0.0)));
        for (name, value) in &case.properties {
            test_case.add_property(Property::new(name.as_str(), value.as_str()));
        }
        if let Some(out) = &case.system_out {
            test_case.set_system_out(out.as_str());
        }
        test_suite.add_test_case(test_case);
    }
    let mut report = Report::new(suite);
    report.add_test_suite(test_suite);
    report.to_string().map_err(|e| e.to_string())
}
