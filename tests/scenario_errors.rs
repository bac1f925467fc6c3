//! Malformed scenarios: each gets a message naming the file, the line and the key, exit code 2.

use std::path::Path;
use std::process::Command;

use mjharness::scenario::{DEFAULT_SCENARIO, ScenarioError, load_scenario_str};
use mjharness::sim::{Run, SetupError};

/// The 1-based line of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle present")
        + 1
}

fn load_error(text: &str) -> ScenarioError {
    match load_scenario_str("bad.toml", text, Path::new("")) {
        Err(e) => e,
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

#[test]
fn parse_and_range_errors_name_the_file_line_and_key() {
    let cases: Vec<(String, &str, &str, &str)> = vec![
        (
            DEFAULT_SCENARIO.replace("adapt = true", "adapt = true\nadaptt = false"),
            "adaptt",
            "unknown field",
            "",
        ),
        (
            DEFAULT_SCENARIO.replace("duration = 10.0\n", "duration = \"ten\"\n"),
            "duration = \"ten\"",
            "invalid type",
            "",
        ),
        (
            DEFAULT_SCENARIO.replace("duration = 10.0\n", "duration = -1.0\n"),
            "duration = -1.0",
            "positive",
            "duration",
        ),
        (
            DEFAULT_SCENARIO.replace("k1 = 10.0", "k1 = [10.0, -1.0, 10.0]"),
            "k1 =",
            "positive",
            "controller.gains.k1",
        ),
        (
            DEFAULT_SCENARIO.replace("k2 = 10.0", "k2 = [10.0, 10.0]"),
            "k2 =",
            "3 gains",
            "controller.gains.k2",
        ),
        (
            DEFAULT_SCENARIO.replace("max_saturation = 0.05", "max_saturation = 2.0"),
            "max_saturation",
            "at most 1",
            "criteria.max_saturation",
        ),
        (
            DEFAULT_SCENARIO.replace("radius = 0.1", "radius = 0.0"),
            "radius = 0.0",
            "positive",
            "trajectory[0].position.radius",
        ),
        (
            DEFAULT_SCENARIO.replace("axis_b = [0.0, 1.0, 0.0]", "axis_b = [1.0, 1.0, 0.0]"),
            "axis_b = [1.0, 1.0",
            "perpendicular",
            "trajectory[0].position",
        ),
        (
            DEFAULT_SCENARIO.replace(r#"lambda = "corrected""#, r#"lambda = "sideways""#),
            "sideways",
            "unknown variant",
            "",
        ),
    ];
    let friction = |body: &str| {
        DEFAULT_SCENARIO.replace(
            "[controller]",
            &format!("[plant.friction]\n{body}\n\n[controller]"),
        )
    };
    let cases: Vec<(String, &str, &str, &str)> = cases
        .into_iter()
        .chain([
            (
                friction("law = \"stribeck\""),
                "law = \"stribeck\"",
                "required",
                "plant.friction.coulomb",
            ),
            (
                friction("law = \"gaz\"\ncoulomb = 0.3"),
                "coulomb = 0.3",
                "does not apply",
                "plant.friction.coulomb",
            ),
            (
                friction("law = \"gaz\"\nscale = -1.0"),
                "scale = -1.0",
                "zero or positive",
                "plant.friction.scale",
            ),
        ])
        .collect();
    for (text, needle, message, key) in cases {
        let err = load_error(&text);
        assert_eq!(err.file, "bad.toml");
        assert_eq!(err.line, Some(line_of(&text, needle)), "{needle}: {err}");
        assert!(err.message.contains(message), "{needle}: {err}");
        assert_eq!(err.key, key, "{needle}: {err}");
        assert!(
            err.to_string()
                .starts_with(&format!("scenario bad.toml:{}", line_of(&text, needle))),
            "{err}"
        );
    }
}

#[test]
fn size_errors_found_against_the_models_name_the_key_line() {
    let cases = [
        (
            DEFAULT_SCENARIO.replace(
                "kr = [40.0, 40.0, 40.0, 40.0, 8.0, 8.0, 8.0]",
                "kr = [40.0, 40.0, 40.0, 40.0, 8.0, 8.0]",
            ),
            "kr =",
            "controller.gains.kr",
            "6 entries",
        ),
        (
            DEFAULT_SCENARIO.replace(
                "q = [0.0, -0.2, 0.0, -2.2, 0.0, 2.0, 0.8]",
                "q = [0.0, -0.2, 0.0, -2.2, 0.0, 2.0]",
            ),
            "q = [0.0",
            "initial.q",
            "6 angles",
        ),
        (
            DEFAULT_SCENARIO.replace("frictionloss = 0.0 ", "frictionloss = [0.1, 0.2] "),
            "frictionloss",
            "plant.frictionloss",
            "2 entries",
        ),
        (
            DEFAULT_SCENARIO.replace("rate = 1000.0", "rate = 300.0"),
            "rate = 300.0",
            "controller.rate",
            "whole number",
        ),
        (
            DEFAULT_SCENARIO.replace(r#"site = "flange""#, r#"site = "gripper""#),
            "site = ",
            "plant.site",
            "no site",
        ),
        (
            DEFAULT_SCENARIO.replace(
                "offset_position = [0.03, -0.04, 0.025]",
                "offset_position = [3.0, 0.0, 0.0]",
            ),
            "offset_position",
            "initial.offset_position",
            "out of reach",
        ),
    ];
    let cases = cases.into_iter().chain([(
        DEFAULT_SCENARIO.replace(
            "[controller]",
            "[plant.friction]\nlaw = \"stribeck\"\ncoulomb = [0.1, 0.2]\n\n[controller]",
        ),
        "law = \"stribeck\"",
        "plant.friction",
        "one value or one per joint",
    )]);
    for (text, needle, key, message) in cases {
        let scenario = load_scenario_str("bad.toml", &text, Path::new("")).expect("parses");
        match Run::prepare(scenario) {
            Err(SetupError::Scenario(err)) => {
                assert_eq!(err.key, key, "{err}");
                assert_eq!(err.line, Some(line_of(&text, needle)), "{err}");
                assert!(err.message.contains(message), "{err}");
            }
            Err(other) => panic!("{key}: wrong error {other}"),
            Ok(_) => panic!("{key}: accepted"),
        }
    }
}

#[test]
fn the_cli_exits_2_naming_the_file_and_resolves_paths_against_it() {
    let dir = tempfile::tempdir().expect("temp dir");
    let bad = dir.path().join("broken.toml");
    std::fs::write(
        &bad,
        DEFAULT_SCENARIO.replace("duration = 10.0\n", "duration = 10.0\nspeed = 3\n"),
    )
    .expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_mjharness"))
        .args([
            "run",
            bad.to_str().expect("utf-8"),
            "--no-record",
            "--out",
            dir.path().to_str().expect("utf-8"),
        ])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("broken.toml:") && stderr.contains("speed"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"));

    // A relative model path that does not exist next to the scenario: the message names it.
    let missing = dir.path().join("missing-model.toml");
    std::fs::write(
        &missing,
        DEFAULT_SCENARIO.replace(r#"model = "builtin:panda""#, r#"model = "arms/panda.xml""#),
    )
    .expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_mjharness"))
        .args([
            "run",
            missing.to_str().expect("utf-8"),
            "--no-record",
            "--out",
            dir.path().to_str().expect("utf-8"),
        ])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let expected = dir.path().join("arms/panda.xml");
    assert!(
        stderr.contains(expected.to_str().expect("utf-8")),
        "resolved against the scenario's folder: {stderr}"
    );
}
