//! Recordings are complete and readable with Rerun's own decoder, whatever the run's outcome.

use crate::common::mjharness;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use mjharness::models::PANDA_MJCF;
use mjharness::record::read_rrd;
use mjharness::scenario::DEFAULT_SCENARIO;

fn path_str(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[test]
fn the_default_run_passes_and_its_recording_holds_every_stream() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = mjharness(&["run", "--out", path_str(dir.path())]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("verdict: PASS"), "{stdout}");

    let contents = read_rrd(&dir.path().join("default.rrd")).expect("readable recording");
    assert!(contents.has_blueprint);
    // 10 s at 1 kHz at the default series rate of 250 Hz: one row per 4 ticks (the tick of the
    // largest true error in each), the last tick if it is not one of them, and the static series
    // style row. The default run's recording stays under 3 MB (7.5 MB with every tick).
    let size = std::fs::metadata(dir.path().join("default.rrd"))
        .expect("rrd")
        .len();
    assert!(size <= 3_000_000, "{size} bytes");
    for series in [
        "/errors/position",
        "/errors/orientation",
        "/errors/e0",
        "/joints/angle",
        "/torque/applied",
        "/errors/filtered",
        "/adaptation/phi_norm",
        "/adaptation/link_mass",
        "/lyapunov/V",
        "/lyapunov/increase",
        "/jacobian/sigma_min",
    ] {
        assert!(
            contents.rows.get(series).is_some_and(|&n| decimated(n)),
            "{series}: {:?}",
            contents.rows.get(series)
        );
    }
    // The scene at 50 Hz: 500 frames plus the final one.
    for entity in ["/world/arm/link7", "/world/actual_trail"] {
        assert_eq!(contents.rows.get(entity), Some(&501), "{entity}");
    }
    assert!(contents.rows.contains_key("/world/desired/path"));
    assert!(contents.rows.contains_key("/world/ee/desired"));
    assert!(
        contents.rows.get("/events").is_some_and(|&n| n >= 1),
        "the verdict is logged"
    );

    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("summary.json")).expect("summary"),
    )
    .expect("json");
    assert_eq!(summary["report"]["passed"], serde_json::Value::Bool(true));
    assert!(
        summary["report"]["metrics"]["position_error"]["window_max"]
            .as_f64()
            .expect("number")
            < 1e-3
    );
}

/// A plant without torque limits and a much too stiff K_r: the loop blows up within ~10 ms.
fn diverging_scenario(dir: &Path) -> std::path::PathBuf {
    let model = PANDA_MJCF
        .replace(r#"ctrlrange="-87 87""#, r#"ctrlrange="-1e12 1e12""#)
        .replace(r#"ctrlrange="-12 12""#, r#"ctrlrange="-1e12 1e12""#);
    std::fs::write(dir.join("unlimited.xml"), model).expect("write model");
    let scenario = DEFAULT_SCENARIO
        .replace(r#"model = "builtin:panda""#, r#"model = "unlimited.xml""#)
        .replace("kr = [40.0, 40.0, 40.0, 40.0, 8.0, 8.0, 8.0]", "kr = 300.0")
        .replace(r#"name = "default""#, r#"name = "diverging""#);
    let path = dir.join("diverging.toml");
    std::fs::write(&path, scenario).expect("write scenario");
    path
}

#[test]
fn a_diverging_run_is_reported_and_still_leaves_a_readable_recording() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = diverging_scenario(dir.path());
    // The sampled-data check refuses these gains; forced, the run diverges as it predicted.
    let refused = mjharness(&["run", path_str(&scenario), "--out", path_str(dir.path())]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("sampled-data"));
    let out = mjharness(&[
        "run",
        path_str(&scenario),
        "--out",
        path_str(dir.path()),
        "--force",
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("diverged at t = "), "{stdout}");
    assert!(
        stdout.contains("mjWARN_BADQACC") || stdout.contains("non-finite"),
        "{stdout}"
    );
    let contents = read_rrd(&dir.path().join("diverging.rrd")).expect("readable recording");
    let rows = contents.rows.get("/errors/position").copied().unwrap_or(0);
    assert!(
        rows >= 3,
        "the ticks before the blow-up are in the file ({rows} rows)"
    );
    assert!(
        contents.rows.get("/events").is_some_and(|&n| n >= 2),
        "divergence and verdict logged"
    );
    let summary = std::fs::read_to_string(dir.path().join("summary.json")).expect("summary");
    assert!(summary.contains("\"diverged\""));
}

#[test]
fn ctrl_c_stops_the_run_and_the_recording_is_complete() {
    let dir = tempfile::tempdir().expect("temp dir");
    // A long run, interrupted once it has started.
    let scenario = DEFAULT_SCENARIO
        .replace("duration = 10.0\n\n[plant]", "duration = 600.0\n\n[plant]")
        .replace("duration = 10.0\nposition", "duration = 600.0\nposition")
        .replace(r#"name = "default""#, r#"name = "long""#);
    let path = dir.path().join("long.toml");
    std::fs::write(&path, scenario).expect("write");
    let child = Command::new(env!("CARGO_BIN_EXE_mjharness"))
        .args(["run", path_str(&path), "--out", path_str(dir.path())])
        .stdout(Stdio::piped())
        .spawn()
        .expect("spawn");
    let rrd = dir.path().join("long.rrd");
    let started = Instant::now();
    while std::fs::metadata(&rrd).map(|m| m.len()).unwrap_or(0) < 1_000_000 {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "the run did not start writing"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let out = child.wait_with_output().expect("wait");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("interrupted at t = "), "{stdout}");
    let contents = read_rrd(&rrd).expect("readable after Ctrl-C");
    assert!(
        contents
            .rows
            .get("/errors/position")
            .is_some_and(|&n| n > 100)
    );
}

#[test]
fn a_sub_task_run_records_beta_and_ya_beside_the_tracking_errors() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/subtask-manipulability.toml");
    let out = mjharness(&["run", path_str(&scenario), "--out", path_str(dir.path())]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("sub-task manipulability: β"), "{stdout}");
    let contents = read_rrd(&dir.path().join("subtask-manipulability.rrd")).expect("readable");
    for series in [
        "/subtask/beta",
        "/subtask/y_a",
        "/subtask/condition_46",
        "/errors/position",
        "/jacobian/self_motion",
    ] {
        assert!(
            contents.rows.get(series).is_some_and(|&n| decimated(n)),
            "{series}: {:?}",
            contents.rows.get(series)
        );
    }
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("summary.json")).expect("summary"),
    )
    .expect("json");
    let st = &summary["report"]["metrics"]["sub_task"];
    assert_eq!(st["objective"], "manipulability");
    assert!(st["beta_final"].as_f64().expect("β") > st["beta_initial"].as_f64().expect("β"));
}

#[test]
fn a_baseline_run_records_only_the_signals_its_controller_has() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/osc.toml");
    let out = mjharness(&["run", path_str(&scenario), "--out", path_str(dir.path())]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("(osc controller)"));
    let contents = read_rrd(&dir.path().join("osc.rrd")).expect("readable recording");
    assert!(contents.has_blueprint);
    for series in ["/errors/position", "/errors/orientation", "/torque/applied"] {
        assert!(
            contents.rows.get(series).is_some_and(|&n| decimated(n)),
            "{series}: {:?}",
            contents.rows.get(series)
        );
    }
    // No φ̂, no Lyapunov function, no filtered error r: nothing recorded for them.
    for absent in [
        "/errors/filtered",
        "/adaptation/phi_norm",
        "/adaptation/link_mass",
        "/lyapunov/V",
        "/lyapunov/increase",
    ] {
        assert!(!contents.rows.contains_key(absent), "{absent} recorded");
    }
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("summary.json")).expect("summary"),
    )
    .expect("json");
    assert_eq!(summary["report"]["controller"], "osc");
    assert!(summary["report"]["final_phi_hat"].is_null());
    assert!(summary["report"]["metrics"]["lyapunov"].is_null());
}

/// The values of `column` in a CSV text whose header names it.
fn csv_column(text: &str, column: &str) -> Vec<f64> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == column)
        .unwrap_or_else(|| panic!("{column} not in {header:?}"));
    lines
        .map(|l| {
            l.split(',')
                .nth(k)
                .expect("a cell")
                .parse()
                .expect("a number")
        })
        .collect()
}

/// `export` writes the recorded series as tables a person can load: each CSV has every row the
/// recording holds for its series (counted by Rerun's decoder), and the Parquet table (read back
/// with the parquet crate) holds the same numbers to the bit. They are the run's: the exported
/// true ‖e_p‖ has the maximum and the final value summary.json reports, and the applied torque
/// is the commanded one clamped at the plant's limits, which the limit lines give.
#[test]
fn export_writes_the_recorded_series_as_csv_and_parquet() {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let dir = tempfile::tempdir().expect("temp dir");
    let at = |name: &str| dir.path().join(name);
    let scenario = DEFAULT_SCENARIO.replace("duration = 10.0", "duration = 2.0");
    std::fs::write(at("s.toml"), &scenario).expect("write");
    let out = mjharness(&["run", path_str(&at("s.toml")), "--out", path_str(&at("o"))]);
    assert!(out.status.code().is_some_and(|c| c <= 1), "{out:?}");
    let rrd = at("o/default.rrd");
    let o = mjharness(&[
        "export",
        path_str(&rrd),
        "--csv",
        path_str(&at("csv")),
        "--parquet",
        path_str(&at("all.parquet")),
    ]);
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    let contents = read_rrd(&rrd).expect("readable");
    let csv = |entity: &str| {
        std::fs::read_to_string(at("csv").join(format!("{}.csv", entity.replace('/', "-"))))
            .unwrap_or_else(|e| panic!("{entity}: {e}"))
    };
    for entity in [
        "errors/true",
        "errors/position",
        "joints/angle",
        "joints/velocity",
        "torque/commanded",
        "torque/applied",
        "adaptation/phi_norm",
        "adaptation/link_mass",
    ] {
        // Every temporal row; the recording also counts the static row naming the lines.
        let rows = csv(entity).lines().count() - 1;
        assert_eq!(
            Some(&(rows + 1)),
            contents.rows.get(&format!("/{entity}")),
            "{entity}"
        );
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(at("o/summary.json")).expect("summary"))
            .expect("json");
    let position = &summary["report"]["metrics"]["position_error"];
    let true_ep = csv_column(&csv("errors/true"), "true ‖e_p‖ (m)");
    let max = true_ep.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(max, position["max"].as_f64().expect("max"));
    assert_eq!(
        true_ep.last().copied(),
        position["final_value"].as_f64(),
        "the last row is the run's final value"
    );

    // Clamping: applied = commanded within the limits, the limit beyond them.
    let (commanded, applied, limits) = (
        csv("torque/commanded"),
        csv("torque/applied"),
        csv("torque/limits"),
    );
    for j in 1..=7 {
        let name = format!("joint{j}");
        let upper = csv_column(&limits, &format!("upper {name}"))[0];
        let c = csv_column(&commanded, &format!("τ commanded {name}"));
        let a = csv_column(&applied, &format!("τ {name}"));
        assert_eq!(c.len(), a.len());
        for (c, a) in c.iter().zip(&a) {
            assert_eq!(
                *a,
                c.clamp(-upper, upper),
                "{name}: commanded {c}, applied {a}"
            );
        }
    }

    // The Parquet table: the same numbers, a column per series and line.
    let file = std::fs::File::open(at("all.parquet")).expect("parquet");
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .expect("a Parquet file")
        .build()
        .expect("reader");
    let mut from_parquet: Vec<f64> = Vec::new();
    for batch in reader {
        let batch = batch.expect("batch");
        let column = batch
            .column_by_name("errors/true/true ‖e_p‖ (m)")
            .expect("the true error's column");
        let values = column
            .as_any()
            .downcast_ref::<arrow_array::Float64Array>()
            .expect("f64");
        // Null only at the instants other series have and this one lacks (the limit lines' end).
        from_parquet.extend(values.iter().flatten());
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&from_parquet), bits(&true_ep));

    // A recording cut short is refused, and nothing is written.
    let bytes = std::fs::read(&rrd).expect("read");
    std::fs::write(at("cut.rrd"), &bytes[..bytes.len() / 2]).expect("write");
    let o = mjharness(&[
        "export",
        path_str(&at("cut.rrd")),
        "--csv",
        path_str(&at("c2")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("incomplete"),
        "{o:?}"
    );
    assert!(!at("c2").exists());
    // Neither output may be the recording, nor overwrite a folder in use.
    let o = mjharness(&["export", path_str(&rrd), "--parquet", path_str(&rrd)]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        std::fs::read(&rrd).expect("read"),
        bytes,
        "the recording is intact"
    );
    let o = mjharness(&["export", path_str(&rrd), "--csv", path_str(&at("csv"))]);
    assert_eq!(o.status.code(), Some(2));
}

/// The rows of a 10 s, 1 kHz series at the default 250 Hz: 2500 buckets of 4 ticks, the last
/// tick when it is not its bucket's, and the static style row.
fn decimated(rows: usize) -> bool {
    (2501..=2502).contains(&rows)
}

/// `[record] series_rate` at the control rate keeps every tick; half of it, one row in two.
#[test]
fn the_series_rate_decimates_by_buckets_that_keep_the_largest_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (rate, rows) in [(1000.0, 3000), (500.0, 1500)] {
        let scenario = DEFAULT_SCENARIO
            .replace("duration = 10.0", "duration = 3.0")
            .replace("[record]", &format!("[record]\nseries_rate = {rate:?}"));
        let file = dir.path().join(format!("s{rate}.toml"));
        std::fs::write(&file, &scenario).expect("write");
        let out_dir = dir.path().join(format!("o{rate}"));
        let out = mjharness(&["run", path_str(&file), "--out", path_str(&out_dir)]);
        assert!(out.status.code().is_some_and(|c| c <= 1), "{out:?}");
        let contents = read_rrd(&out_dir.join("default.rrd")).expect("readable");
        // Plus the static style row, and when decimated the last tick if its pair's other won.
        let extra = if rate == 1000.0 { 1..=1 } else { 1..=2 };
        let got = contents.rows.get("/errors/true").copied().unwrap_or(0);
        assert!(
            extra.contains(&(got - rows.min(got))),
            "series_rate {rate}: {got} rows"
        );
    }
}

/// The σ_min(J) series is exact on every row it keeps, though only the kept rows' σ is solved
/// for (one tick in four at the default series rate, not every tick): each row equals σ_min of
/// the URDF chain's Jacobian at that row's recorded joint angles.
#[test]
fn the_recorded_sigma_min_is_exact_at_every_kept_row() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("s.toml");
    std::fs::write(
        &file,
        DEFAULT_SCENARIO.replace("duration = 10.0", "duration = 3.0"),
    )
    .expect("write");
    let out = mjharness(&["run", path_str(&file), "--out", path_str(dir.path())]);
    assert!(out.status.code().is_some_and(|c| c <= 1), "{out:?}");
    let csv = dir.path().join("csv");
    let o = mjharness(&[
        "export",
        path_str(&dir.path().join("default.rrd")),
        "--csv",
        path_str(&csv),
    ]);
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    let rows = |name: &str| -> Vec<Vec<f64>> {
        std::fs::read_to_string(csv.join(name))
            .expect("csv")
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().expect("number")).collect())
            .collect()
    };
    let (sigma, angles) = (rows("jacobian-sigma_min.csv"), rows("joints-angle.csv"));
    assert_eq!(sigma.len(), angles.len());
    assert!(sigma.len() >= 750, "{} rows", sigma.len());
    let chain = crate::common::panda_chain();
    for (s, a) in sigma.iter().zip(&angles) {
        assert_eq!(s[0], a[0], "the same kept tick");
        let exact = mjharness::robot::smallest_singular_value(&chain.kinematics(&a[2..]).jacobian);
        assert!(
            (s[2] - exact).abs() <= 1e-12 * exact,
            "t = {}: recorded {} against σ_min {exact}",
            s[1],
            s[2]
        );
    }
}
