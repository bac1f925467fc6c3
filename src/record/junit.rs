//! JUnit XML for CI: one test case per scenario, failures carrying the failed criteria.

use std::fmt::Write as _;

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
}

fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && !matches!(c, '\n' | '\t' | '\r') => {}
            c => out.push(c),
        }
    }
    out
}

/// The XML document for `cases`, in their order.
pub fn junit_xml(suite: &str, cases: &[JunitCase]) -> String {
    let failures = cases
        .iter()
        .filter(|c| matches!(c.outcome, CaseOutcome::Failed { .. }))
        .count();
    let errors = cases
        .iter()
        .filter(|c| matches!(c.outcome, CaseOutcome::Error { .. }))
        .count();
    let total: f64 = cases.iter().map(|c| c.seconds).sum();
    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        xml,
        "<testsuites name=\"{0}\" tests=\"{1}\" failures=\"{2}\" errors=\"{3}\" time=\"{4:.3}\">\n  <testsuite name=\"{0}\" tests=\"{1}\" failures=\"{2}\" errors=\"{3}\" time=\"{4:.3}\">",
        escape(suite),
        cases.len(),
        failures,
        errors,
        total
    );
    for case in cases {
        let _ = write!(
            xml,
            "    <testcase classname=\"{}\" name=\"{}\" time=\"{:.3}\"",
            escape(&case.file),
            escape(&case.name),
            case.seconds
        );
        match &case.outcome {
            CaseOutcome::Passed => xml.push_str("/>\n"),
            CaseOutcome::Failed { message, details } => {
                let _ = writeln!(
                    xml,
                    ">\n      <failure message=\"{}\">{}</failure>\n    </testcase>",
                    escape(message),
                    escape(&details.join("\n"))
                );
            }
            CaseOutcome::Error { message } => {
                let _ = writeln!(
                    xml,
                    ">\n      <error message=\"{}\">{}</error>\n    </testcase>",
                    escape(message),
                    escape(message)
                );
            }
        }
    }
    xml.push_str("  </testsuite>\n</testsuites>\n");
    xml
}
