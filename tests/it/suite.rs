//! `mjharness suite`: parallel runs, JUnit XML for CI, error cases, determinism across --jobs.

use std::path::Path;
use std::process::{Command, Output};

use mjharness::scenario::DEFAULT_SCENARIO;

fn suite(dir: &Path, out: &str, jobs: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mjharness"))
        .args([
            "suite",
            dir.to_str().expect("utf-8"),
            "--out",
            out,
            "--jobs",
            jobs,
            "--no-record",
        ])
        .arg("--junit")
        .arg(format!("{out}/junit.xml"))
        .output()
        .expect("run mjharness suite")
}

/// Three scenarios: one that passes, one that fails its criteria, one that cannot be parsed.
fn scenario_set(dir: &Path) {
    let short = DEFAULT_SCENARIO
        .replace("duration = 10.0\n\n[plant]", "duration = 3.0\n\n[plant]")
        .replace("duration = 10.0\nposition", "duration = 3.0\nposition");
    std::fs::write(
        dir.join("a-passes.toml"),
        short
            .replace("final_window = 2.0", "final_window = 1.0")
            .replace(
                "max_final_position_error = 1e-3",
                "max_final_position_error = 5e-2",
            )
            .replace(
                "max_final_orientation_error = 1e-3",
                "max_final_orientation_error = 5e-2",
            )
            .replace(r#"name = "default""#, r#"name = "passes""#),
    )
    .expect("write");
    std::fs::write(
        dir.join("b-fails.toml"),
        short
            .replace(
                "max_final_position_error = 1e-3",
                "max_final_position_error = 1e-9",
            )
            .replace(r#"name = "default""#, r#"name = "fails""#),
    )
    .expect("write");
    std::fs::write(dir.join("c-broken.toml"), "duration = [").expect("write");
}

#[test]
fn the_junit_report_lists_every_case_and_a_failure_fails_the_suite() {
    let dir = tempfile::tempdir().expect("temp dir");
    scenario_set(dir.path());
    let out = dir.path().join("out");
    let result = suite(dir.path(), out.to_str().expect("utf-8"), "2");
    let stdout = String::from_utf8_lossy(&result.stdout);
    assert_eq!(result.status.code(), Some(1), "{stdout}");
    let xml = std::fs::read_to_string(out.join("junit.xml")).expect("junit.xml");
    let doc = roxmltree::Document::parse(&xml).expect("valid XML");
    let cases: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("testcase"))
        .collect();
    assert_eq!(cases.len(), 3);
    let case = |name: &str| {
        cases
            .iter()
            .find(|c| c.attribute("name") == Some(name))
            .copied()
            .unwrap_or_else(|| panic!("no case {name}: {xml}"))
    };
    assert!(
        case("passes")
            .children()
            .all(|c| !c.has_tag_name("failure") && !c.has_tag_name("error")),
        "a passing case has no failure or error"
    );
    let failure = case("fails")
        .children()
        .find(|c| c.has_tag_name("failure"))
        .expect("a failure element");
    assert!(
        failure
            .text()
            .unwrap_or_default()
            .contains("final-window max ‖e_p‖"),
        "{xml}"
    );
    let error = case("c-broken")
        .children()
        .find(|c| c.has_tag_name("error"))
        .expect("an error element");
    assert!(
        error
            .attribute("message")
            .unwrap_or_default()
            .contains("c-broken.toml"),
        "{xml}"
    );
    let suite = doc
        .descendants()
        .find(|n| n.has_tag_name("testsuite"))
        .expect("testsuite");
    assert_eq!(
        (
            suite.attribute("tests"),
            suite.attribute("failures"),
            suite.attribute("errors")
        ),
        (Some("3"), Some("1"), Some("1"))
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(summary["total"], 3);
    assert_eq!(summary["passed"], 1);
    assert!(
        out.join("passes/summary.json").is_file(),
        "each scenario has its own folder, by name"
    );
}

#[test]
fn runs_are_deterministic_whatever_the_number_of_jobs() {
    let dir = tempfile::tempdir().expect("temp dir");
    scenario_set(dir.path());
    std::fs::remove_file(dir.path().join("c-broken.toml")).expect("remove");
    let metrics = |jobs: &str| {
        let out = dir.path().join(format!("out{jobs}"));
        suite(dir.path(), out.to_str().expect("utf-8"), jobs);
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("summary.json")).expect("summary"),
        )
        .expect("json");
        summary["scenarios"]
            .as_array()
            .expect("list")
            .iter()
            .map(|s| s["report"]["metrics"].clone())
            .collect::<Vec<_>>()
    };
    let (one, two) = (metrics("1"), metrics("2"));
    assert_eq!(one.len(), 2);
    assert_eq!(one, two, "--jobs 2 gives the same numbers as --jobs 1");
}

#[test]
fn a_matrix_expands_into_every_combination_of_its_variants() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("out");
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/friction-study.toml");
    let result = Command::new(env!("CARGO_BIN_EXE_mjharness"))
        .args([
            "suite",
            study.to_str().expect("utf-8"),
            "--no-record",
            "--out",
            out.to_str().expect("utf-8"),
            "--junit",
        ])
        .arg(out.join("junit.xml"))
        .output()
        .expect("run");
    assert_eq!(
        result.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&result.stdout)
    );
    let xml = std::fs::read_to_string(out.join("junit.xml")).expect("junit");
    let doc = roxmltree::Document::parse(&xml).expect("valid XML");
    let names: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("testcase"))
        .filter_map(|n| n.attribute("name"))
        .collect();
    const CONTROLLERS: [&str; 4] = ["adaptive", "osc", "computed-torque", "pd-gravity"];
    assert_eq!(names.len(), 4 * 4 * 6, "controller × friction × sub-task");
    for controller in CONTROLLERS {
        for friction in ["none", "viscous", "coulomb", "gaz"] {
            for sub_task in [
                "none",
                "manipulability",
                "joint-limits",
                "impact-force",
                "potential-energy",
                "posture",
            ] {
                let name = format!("friction-study-{controller}-{friction}-{sub_task}");
                assert!(
                    names.contains(&name.as_str()),
                    "{name} missing from {names:?}"
                );
            }
        }
    }
    // The variants really changed the plant and the controller.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    let report = |name: &str| {
        summary["scenarios"]
            .as_array()
            .expect("list")
            .iter()
            .find(|s| s["name"] == name)
            .map(|s| s["report"].clone())
            .expect("run")
    };
    assert!(report("friction-study-adaptive-none-none")["metrics"]["sub_task"].is_null());
    assert_eq!(
        report("friction-study-osc-none-posture")["metrics"]["sub_task"]["objective"],
        "posture"
    );
    for controller in CONTROLLERS {
        let run = report(&format!("friction-study-{controller}-none-none"));
        assert_eq!(run["controller"], controller);
        // Only the adaptive law has φ̂ and a Lyapunov function.
        assert_eq!(
            run["final_phi_hat"].is_array(),
            controller == "adaptive",
            "{controller}"
        );
        assert_eq!(
            run["metrics"]["lyapunov"].is_object(),
            controller == "adaptive",
            "{controller}"
        );
    }
    let window = |name: &str| {
        report(name)["metrics"]["position_error"]["window_max"]
            .as_f64()
            .expect("number")
    };
    assert!(
        window("friction-study-adaptive-coulomb-none")
            > 2.0 * window("friction-study-adaptive-none-none"),
        "unmodelled Coulomb friction costs accuracy"
    );

    // The comparison recording holds every run per metric (β only where there is a sub-task),
    // under a tab per sub-task and a view per friction law: no view overlays more than the four
    // controllers of one cell.
    let compare =
        mjharness::record::read_rrd(&out.join("compare.rrd")).expect("readable comparison");
    assert!(compare.has_blueprint);
    let count = |prefix: &str| {
        compare
            .rows
            .keys()
            .filter(|k| k.starts_with(&format!("/compare/{prefix}")))
            .count()
    };
    assert_eq!(count("ep_norm/"), 96);
    assert_eq!(count("log10_ep_norm/"), 96);
    assert_eq!(
        count("beta/"),
        80,
        "the sixteen runs without a sub-task have no β"
    );
    for friction in ["none", "viscous", "coulomb", "gaz"] {
        assert_eq!(
            count(&format!("log10_ep_norm/no-sub-task/{friction}/")),
            4,
            "{friction}"
        );
        assert_eq!(
            count(&format!("beta/sub-task-manipulability/{friction}/")),
            4,
            "{friction}"
        );
    }
    // The report: what the study found first — the controller × friction table, then one β
    // table per sub-task — then every run's numbers, with β gained against the run without one.
    let report = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    let found = report.find("## What the suite found").expect("the answer");
    let every = report.find("## Every run").expect("every run");
    assert!(found < every, "the answer first");
    let answer: Vec<&str> = report[found..every]
        .lines()
        .skip_while(|l| !l.starts_with("### Final-window max true ‖e_p‖"))
        .skip_while(|l| !l.starts_with("| "))
        .take_while(|l| l.starts_with("| "))
        .collect();
    assert_eq!(answer[0], "| controller | coulomb | gaz | none | viscous |");
    for controller in CONTROLLERS {
        let row = answer
            .iter()
            .find(|l| l.starts_with(&format!("| {controller} |")))
            .unwrap_or_else(|| panic!("no {controller} row: {answer:?}"));
        // The table's numbers are the runs' own.
        let none: f64 = row
            .split('|')
            .nth(4)
            .and_then(|c| c.split_whitespace().next())
            .and_then(|c| c.parse().ok())
            .expect("a number");
        let run = window(&format!("friction-study-{controller}-none-none")) * 1e3;
        assert!(
            (none - run).abs() < 5e-4,
            "{controller}: {none} against {run}"
        );
    }
    for sub_task in [
        "manipulability",
        "joint-limits",
        "impact-force",
        "potential-energy",
        "posture",
    ] {
        assert!(
            report[found..every].contains(&format!("### Sub-task {sub_task}: β gained")),
            "{report}"
        );
        let plot = out.join(format!("plots/sub-task-{sub_task}.svg"));
        let svg = std::fs::read_to_string(&plot).expect("plot");
        roxmltree::Document::parse(&svg).expect("valid SVG");
        for text in ["β", "‖e_p‖ (m)", "none", "coulomb"] {
            assert!(svg.contains(text), "{sub_task}: {text} in the figure");
        }
    }
    let manipulability_row = report
        .lines()
        .skip_while(|l| !l.contains("### Sub-task manipulability"))
        .skip(1)
        .find(|l| l.starts_with("| adaptive, none |"))
        .expect("frictionless manipulability row");
    let gained: f64 = manipulability_row
        .split('|')
        .nth(5)
        .and_then(|c| c.trim().parse().ok())
        .expect("β gained");
    assert!(
        gained > 0.03,
        "manipulability gained {gained}: {manipulability_row}"
    );

    // Per friction law, the controllers side by side; one figure of them, a panel per law.
    for friction in ["none", "viscous", "coulomb", "gaz"] {
        let table: Vec<&str> = report
            .lines()
            .skip_while(|l| *l != format!("### Controllers, friction {friction}"))
            .skip(1)
            .take_while(|l| !l.starts_with("###") && !l.starts_with("## "))
            .filter(|l| l.starts_with("| ") && !l.starts_with("| controller"))
            .filter(|l| !l.starts_with("| ---"))
            .collect();
        assert_eq!(table.len(), 4 * 6, "{friction}: {table:?}");
        for controller in CONTROLLERS {
            assert!(
                table
                    .iter()
                    .any(|l| l.starts_with(&format!("| {controller} | none |"))),
                "{friction}: no {controller} row"
            );
        }
    }
    let svg = std::fs::read_to_string(out.join("plots/ep-controllers.svg")).expect("plot");
    roxmltree::Document::parse(&svg).expect("valid SVG");
    for text in CONTROLLERS
        .iter()
        .chain(&["none", "viscous", "coulomb", "gaz"])
    {
        assert!(
            svg.contains(&format!("\n{text}\n</text>")),
            "{text} in the figure"
        );
    }

    // `run` refuses a matrix file with a pointer to `suite`.
    let single = Command::new(env!("CARGO_BIN_EXE_mjharness"))
        .args([
            "run",
            study.to_str().expect("utf-8"),
            "--no-record",
            "--out",
            out.to_str().expect("utf-8"),
        ])
        .output()
        .expect("run");
    assert_eq!(single.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&single.stderr).contains("mjharness suite"));
}

/// `--record failures`: the failing run keeps its recording and the page links it; the passing
/// run's is gone and unlinked; the comparison recording stays. `--record` and `--no-record` are
/// one choice.
#[test]
fn record_failures_keeps_only_the_failing_runs_recordings() {
    let dir = tempfile::tempdir().expect("temp dir");
    scenario_set(dir.path());
    std::fs::remove_file(dir.path().join("c-broken.toml")).expect("remove");
    let out = dir.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_mjharness"))
        .args(["suite", dir.path().to_str().expect("utf-8"), "--out"])
        .arg(&out)
        .args(["--record", "failures", "--no-explain", "--quiet"])
        .output()
        .expect("suite");
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    assert!(
        out.join("fails/fails.rrd").is_file(),
        "the failure's recording"
    );
    assert!(
        !out.join("passes/passes.rrd").exists(),
        "no passing recording"
    );
    assert!(out.join("passes/summary.json").is_file());
    assert!(out.join("compare.rrd").is_file(), "the comparison");
    // The page escapes the path's slash (minijinja's HTML escaping): "/" is "&#x2f;".
    let page = std::fs::read_to_string(out.join("report.html"))
        .expect("page")
        .replace("&#x2f;", "/");
    assert!(page.contains("href=\"fails/fails.rrd\""), "linked: {page}");
    assert!(!page.contains("passes/passes.rrd"), "not linked");
    let both = Command::new(env!("CARGO_BIN_EXE_mjharness"))
        .args(["suite", dir.path().to_str().expect("utf-8"), "--out"])
        .arg(dir.path().join("out2"))
        .args(["--record", "failures", "--no-record"])
        .output()
        .expect("suite");
    assert_eq!(both.status.code(), Some(2), "{both:?}");
}
