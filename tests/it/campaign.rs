//! Campaigns: randomized plants, the pass rate's exact interval, deterministic samples that
//! replay alone, and what the suite writes for them.

use mjharness::registry::Registry;
use std::path::Path;

use mjharness::campaign::stats::{clopper_pearson, incomplete_beta, quantile};
use mjharness::mujoco::MujocoPlant;
use mjharness::scenario::{Distribution, load_scenario_str};
use mjharness::sim::Run;

use crate::common::{crate_path, mjharness};

/// P(X ≥ x) and P(X ≤ x) for X ~ Binomial(n, p), summed term by term.
fn binomial_tails(x: usize, n: usize, p: f64) -> (f64, f64) {
    let mut ln_choose = vec![0.0f64; n + 1];
    for k in 1..=n {
        ln_choose[k] = ln_choose[k - 1] + ((n - k + 1) as f64).ln() - (k as f64).ln();
    }
    let term =
        |k: usize| (ln_choose[k] + k as f64 * p.ln() + (n - k) as f64 * (1.0 - p).ln()).exp();
    let upper: f64 = (x..=n).map(term).sum();
    let lower: f64 = (0..=x).map(term).sum();
    (upper, lower)
}

/// The interval is the exact Clopper–Pearson one: at its ends the binomial tails are α/2
/// (checked by summing the binomial terms, independently of the incomplete beta function), and
/// the all-or-nothing cases have closed forms.
#[test]
fn the_pass_rate_interval_is_clopper_pearsons() {
    for (x, n) in [(38, 40), (1, 10), (45, 50), (7, 9), (500, 1000), (3, 200)] {
        let (lo, hi) = clopper_pearson(x, n, 0.95);
        let (at_lo, _) = binomial_tails(x, n, lo);
        let (_, at_hi) = binomial_tails(x, n, hi);
        assert!(
            (at_lo - 0.025).abs() < 1e-9,
            "{x}/{n}: P(X ≥ x | {lo}) = {at_lo}"
        );
        assert!(
            (at_hi - 0.025).abs() < 1e-9,
            "{x}/{n}: P(X ≤ x | {hi}) = {at_hi}"
        );
        assert!(lo < x as f64 / n as f64 && (x as f64 / n as f64) < hi);
    }
    for n in [1, 10, 40, 1000] {
        let (lo, hi) = clopper_pearson(0, n, 0.95);
        assert_eq!(lo, 0.0);
        assert!((hi - (1.0 - 0.025f64.powf(1.0 / n as f64))).abs() < 1e-12);
        let (lo, hi) = clopper_pearson(n, n, 0.95);
        assert_eq!(hi, 1.0);
        assert!((lo - 0.025f64.powf(1.0 / n as f64)).abs() < 1e-12);
    }
    // I_x(a, b) against its closed form for b = 1: x^a.
    for (a, x) in [(3.0, 0.4), (38.0, 0.97), (0.5, 0.2)] {
        assert!((incomplete_beta(a, 1.0, x) - f64::powf(x, a)).abs() < 1e-13);
    }
    let sorted = [1.0, 2.0, 3.0, 4.0, 5.0];
    assert_eq!(quantile(&sorted, 0.5), 3.0);
    assert_eq!(quantile(&sorted, 0.25), 2.0);
    assert!((quantile(&sorted, 0.95) - 4.8).abs() < 1e-12);
}

fn campaign_scenario() -> mjharness::scenario::Scenario {
    let text = std::fs::read_to_string(crate_path("scenarios/campaign-default.toml"))
        .expect("campaign-default");
    load_scenario_str("campaign.toml", &text, Path::new(""), &Registry::builtin())
        .expect("scenario")
}

/// The quick campaign cut down: `samples` runs of `seconds` (a 1 s final window), `worst` re-run.
fn small_campaign(samples: usize, seconds: f64, worst: usize) -> String {
    std::fs::read_to_string(crate_path("scenarios/campaign-default.toml"))
        .expect("campaign-default")
        .replace("samples = 40", &format!("samples = {samples}"))
        .replace("duration = 10.0\n", &format!("duration = {seconds:?}\n"))
        .replace(
            "duration = 10.0\nposition",
            &format!("duration = {seconds:?}\nposition"),
        )
        .replace("worst = 3", &format!("worst = {worst}"))
        .replace("final_window = 2.0", "final_window = 1.0")
        // 0.8 needs 17 samples to be reachable at 95 %; 0.3 needs 4.
        .replace("min_pass_rate = 0.8 ", "min_pass_rate = 0.3 ")
}

/// The rows of a `campaign.json`.
fn campaign_rows(bytes: &[u8]) -> Vec<serde_json::Value> {
    let value: serde_json::Value = serde_json::from_slice(bytes).expect("valid JSON");
    assert!(
        value["provenance"]["scenario_sha256"]
            .as_str()
            .is_some_and(|s| s.len() == 64),
        "{value}"
    );
    value["samples"].as_array().expect("samples").clone()
}

/// Sample k's draws depend on (seed, k) only, and land in the plant the campaign says: the true
/// link masses are the nominal ones times the drawn factors, the friction losses too, the start
/// offset keeps its length in the drawn direction; the controller's URDF model is untouched.
#[test]
fn a_samples_draws_depend_on_seed_and_index_only_and_reach_the_plant() {
    let scenario = campaign_scenario();
    let randomization = scenario.randomize.clone().expect("a campaign");
    let nominal = Run::prepare(scenario.clone()).expect("nominal");
    let at = |k: usize| {
        let mut s = scenario.clone();
        s.sample = Some(k);
        Run::prepare(s).expect("sample")
    };
    let (five, again, six) = (at(5), at(5), at(6));
    assert_eq!(five.sample_parameters, again.sample_parameters);
    assert_ne!(five.sample_parameters, six.sample_parameters);
    // The same draws come straight from the randomization, in any order of asking.
    assert_eq!(
        five.sample_parameters["link_mass_scale"],
        randomization.draws(5, "link_mass_scale", 7)
    );
    let factors = &five.sample_parameters["link_mass_scale"];
    assert_eq!(
        factors.len(),
        7,
        "one per body the arm moves (link1..link7)"
    );
    for (j, f) in factors.iter().enumerate() {
        assert!((0.8..=1.2).contains(f));
        let (m, m0) = (five.true_phi[12 * j], nominal.true_phi[12 * j]);
        assert!(
            (m - m0 * f).abs() < 1e-12 * m0,
            "link {j}: {m} vs {m0} × {f}"
        );
    }
    let frictionloss = |run: &Run| {
        run.plant_as::<MujocoPlant>()
            .expect("a MuJoCo plant")
            .model()
            .dof_frictionloss()
            .to_vec()
    };
    let (loss, loss0) = (frictionloss(&five), frictionloss(&nominal));
    for ((l, l0), f) in loss
        .iter()
        .zip(&loss0)
        .zip(&five.sample_parameters["frictionloss_scale"])
    {
        assert!((l - l0 * f).abs() < 1e-15);
    }
    let direction = &five.sample_parameters["initial_offset_direction"];
    assert!((direction.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-12);
    assert_eq!(
        five.controller.chain().nominal_parameters(),
        nominal.controller.chain().nominal_parameters()
    );
}

#[test]
fn distributions_stay_in_their_ranges_and_have_their_moments() {
    let mut rng = mjharness::scenario::randomize_stream(1, 0, "link_mass_scale");
    let draws =
        |d: Distribution, rng: &mut _| (0..20_000).map(|_| d.draw(rng)).collect::<Vec<f64>>();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let u = draws(
        Distribution::Uniform {
            low: 0.5,
            high: 1.5,
        },
        &mut rng,
    );
    assert!(u.iter().all(|x| (0.5..1.5).contains(x)));
    assert!((mean(&u) - 1.0).abs() < 0.01);
    let n = draws(
        Distribution::Normal {
            mean: 2.0,
            std: 0.5,
            truncate: None,
        },
        &mut rng,
    );
    let m = mean(&n);
    let sd = (n.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n.len() as f64).sqrt();
    assert!(
        (m - 2.0).abs() < 0.02 && (sd - 0.5).abs() < 0.02,
        "{m} {sd}"
    );
    let t = draws(
        Distribution::Normal {
            mean: 1.0,
            std: 1.0,
            truncate: Some([0.9, 1.5]),
        },
        &mut rng,
    );
    assert!(t.iter().all(|x| (0.9..=1.5).contains(x)));
    let l = draws(
        Distribution::LogUniform {
            low: 0.1,
            high: 10.0,
        },
        &mut rng,
    );
    assert!(l.iter().all(|x| (0.1..=10.0).contains(x)));
    // Log-uniform: the median is the geometric mean of the ends.
    let mut sorted = l.clone();
    sorted.sort_by(f64::total_cmp);
    assert!((quantile(&sorted, 0.5) - 1.0).abs() < 0.05);
}

/// A small campaign through `suite`: the same `campaign.json` whatever `--jobs`, one JUnit case
/// with the pass rate, the worst samples re-run with recordings, and `run --sample K` replays
/// row K's numbers exactly.
#[test]
fn a_campaign_is_the_same_whatever_the_jobs_and_its_samples_replay() {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = small_campaign(6, 4.0, 2);
    let file = dir.path().join("small.toml");
    std::fs::write(&file, text).expect("write");
    let file = file.to_str().expect("utf-8");
    let run_suite = |jobs: &str, out: &Path| {
        let out_str = out.to_str().expect("utf-8");
        let junit = out.join("junit.xml");
        let o = mjharness(&[
            "suite",
            file,
            "--out",
            out_str,
            "--jobs",
            jobs,
            "--quiet",
            "--junit",
            junit.to_str().expect("utf-8"),
        ]);
        assert!(o.status.code().is_some_and(|c| c <= 1), "{o:?}");
        (
            std::fs::read(out.join("campaign-default/campaign.json")).expect("campaign.json"),
            std::fs::read_to_string(junit).expect("junit"),
        )
    };
    let (one, junit) = run_suite("1", &dir.path().join("one"));
    let (two, _) = run_suite("2", &dir.path().join("two"));
    assert_eq!(one, two, "campaign.json depends on --jobs");
    let rows = campaign_rows(&one);
    assert_eq!(rows.len(), 6);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row["sample"], k);
    }
    assert_eq!(junit.matches("<testcase").count(), 1, "{junit}");
    assert!(junit.contains("pass_rate_ci95_low"), "{junit}");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            dir.path()
                .join("one/campaign-default/campaign-summary.json"),
        )
        .expect("campaign-summary"),
    )
    .expect("json");
    let worst = summary["worst"].as_array().expect("worst");
    assert_eq!(worst.len(), 2);
    let k = worst[0][0].as_u64().expect("sample") as usize;
    let folder = dir
        .path()
        .join(format!("one/campaign-default/worst/s{k:05}"));
    assert!(folder.join("campaign-default.rrd").is_file());
    assert!(folder.join("parameters.json").is_file());
    let report = std::fs::read_to_string(dir.path().join("one/report.md")).expect("report.md");
    assert!(
        report.contains("## Campaigns") && report.contains("hist-"),
        "{report}"
    );
    // The pass rate with its interval, drawn: a row for the campaign and its 6 samples.
    assert!(report.contains("plots/campaign-pass-rates.svg"), "{report}");
    let forest = std::fs::read_to_string(dir.path().join("one/plots/campaign-pass-rates.svg"))
        .expect("forest plot");
    roxmltree::Document::parse(&forest).expect("valid SVG");
    assert!(
        forest.contains("campaign-default (6)"),
        "the campaign's row"
    );
    assert!(forest.contains("min_pass_rate"), "the rate it must reach");

    // Row k again, alone.
    let out = dir.path().join("replay");
    let o = mjharness(&[
        "run",
        file,
        "--sample",
        &k.to_string(),
        "--no-record",
        "--quiet",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert!(o.status.code().is_some_and(|c| c <= 1), "{o:?}");
    let replay: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    for criterion in replay["report"]["criteria"].as_array().expect("criteria") {
        let name = criterion["name"].as_str().expect("name");
        assert_eq!(
            criterion["value"], rows[k]["metrics"][name],
            "sample {k}, {name}: the replay differs from the campaign"
        );
    }
    let o = mjharness(&["run", file, "--sample", "6", "--no-record", "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("samples 0 to 5"));
}

#[test]
fn randomize_keys_are_checked_naming_their_line() {
    let base = std::fs::read_to_string(crate_path("scenarios/campaign-default.toml"))
        .expect("campaign-default");
    let cases = [
        (
            base.replace(
                "link_mass_scale = { distribution = \"uniform\", low = 0.8, high = 1.2 }",
                "link_mass_scale = { distribution = \"uniform\", low = -0.2, high = 1.2 }",
            ),
            "randomize.link_mass_scale",
            "factor",
        ),
        (
            base.replace(
                "initial_offset_direction = { distribution = \"sphere\" }",
                "initial_offset_direction = { distribution = \"uniform\", low = 0.0, high = 1.0 }",
            ),
            "randomize.initial_offset_direction",
            "sphere",
        ),
        (
            base.replace(
                "link_mass_scale = { distribution = \"uniform\", low = 0.8, high = 1.2 }",
                "link_mass_scale = { distribution = \"normal\", mean = 1.0, low = 0.8 }",
            ),
            "randomize.link_mass_scale",
            "low does not apply",
        ),
        (
            base.replace("samples = 40", "samples = 0"),
            "randomize.samples",
            "1 to",
        ),
        (
            base.replace("[randomize]", "[randomise]"),
            "randomise",
            "unknown field",
        ),
        (
            base.replace("link_mass_scale = {", "link_mas_scale = {"),
            "randomize.link_mas_scale",
            "is not a quantity a campaign can perturb; they are armature_scale, damping_scale,",
        ),
        (
            base.replace(
                "initial_offset_direction = { distribution = \"sphere\" }",
                "initial_offset_direction = \"sphere\"",
            ),
            "randomize.initial_offset_direction",
            "a distribution table",
        ),
    ];
    for (text, key, message) in cases {
        let err = load_scenario_str("bad.toml", &text, Path::new(""), &Registry::builtin())
            .expect_err("refused");
        assert_eq!(err.key, key, "{err}");
        assert!(err.message.contains(message), "{err}");
        if !key.is_empty() {
            assert!(err.line.is_some(), "{err}");
        }
    }
    // A payload mass to draw, but no payload: refused at load, naming the key and its line.
    let err = load_scenario_str(
        "payload.toml",
        &base.replace(
            "samples = 40",
            "samples = 40\npayload_mass = { distribution = \"uniform\", low = 0.0, high = 1.0 }",
        ),
        Path::new(""),
        &Registry::builtin(),
    )
    .expect_err("refused at load");
    assert_eq!(err.key, "randomize.payload_mass", "{err}");
    // The line after `samples = 40`, where the key was written.
    let line = base
        .lines()
        .position(|l| l == "samples = 40")
        .expect("samples")
        + 2;
    assert_eq!(err.line, Some(line), "{err}");
    assert!(err.message.contains("payload disturbance"), "{err}");
    // min_pass_rate belongs to a campaign.
    let plain = std::fs::read_to_string(crate_path("scenarios/default.toml"))
        .expect("default")
        .replace(
            "max_saturation = 0.05",
            "max_saturation = 0.05\nmin_pass_rate = 0.9",
        );
    let err = load_scenario_str("plain.toml", &plain, Path::new(""), &Registry::builtin())
        .expect_err("refused");
    assert_eq!(err.key, "criteria.min_pass_rate");
}

/// `suite --shard I/N` on each share and `merge` give exactly what one `suite` writes (wall
/// times aside); a missing or repeated shard, or a used output folder, is refused with nothing
/// written.
#[test]
fn shards_merge_into_the_single_machine_result() {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = small_campaign(7, 3.0, 1)
        + "\n[matrix.gain.low]\n\n[matrix.gain.high]\ncontroller = { gains = { k1 = 12.0 } }\n";
    let file = dir.path().join("small.toml");
    std::fs::write(&file, text).expect("write");
    let file = file.to_str().expect("utf-8");
    let at = |name: &str| dir.path().join(name);
    let path = |name: &str| at(name).to_str().expect("utf-8").to_string();
    let ok = |o: std::process::Output| {
        assert!(o.status.code().is_some_and(|c| c <= 1), "{o:?}");
        o
    };
    ok(mjharness(&[
        "suite",
        file,
        "--out",
        &path("single"),
        "--junit",
        &path("single.xml"),
        "--quiet",
    ]));
    for i in 0..3 {
        ok(mjharness(&[
            "suite",
            file,
            "--shard",
            &format!("{i}/3"),
            "--out",
            &path(&format!("p{i}")),
        ]));
    }
    // Shard 1 killed and resubmitted: its rerun replaces its partial.
    ok(mjharness(&[
        "suite",
        file,
        "--shard",
        "1/3",
        "--out",
        &path("p1"),
    ]));
    ok(mjharness(&[
        "merge",
        &path("merged"),
        &path("p0"),
        &path("p1"),
        &path("p2"),
        "--junit",
        &path("merged.xml"),
    ]));
    for f in [
        "campaign-default-low/campaign.json",
        "campaign-default-high/campaign-summary.json",
        "campaign-default-high/campaign.json",
        "report.md",
        "report.html",
    ] {
        let (a, b) = (
            std::fs::read(at("single").join(f)).expect(f),
            std::fs::read(at("merged").join(f)).expect(f),
        );
        assert!(a == b, "{f} differs between the single run and the merge");
    }
    let without = |text: String, keys: &[&str]| -> String {
        text.lines()
            .filter(|l| !keys.iter().any(|k| l.contains(k)))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let read = |p: &std::path::Path| std::fs::read_to_string(p).expect("read");
    assert_eq!(
        without(read(&at("single").join("summary.json")), &["wall_time"]),
        without(read(&at("merged").join("summary.json")), &["wall_time"])
    );
    let untimed = |xml: String| {
        let mut out = String::new();
        for part in xml.split(' ') {
            if !(part.starts_with("time=") || part.starts_with("timestamp=")) {
                out.push_str(part);
                out.push(' ');
            }
        }
        out
    };
    assert_eq!(
        untimed(read(&at("single.xml"))),
        untimed(read(&at("merged.xml")))
    );

    // A matrix cell's sample replays alone with --cell, as its parameters.json says.
    let rows = campaign_rows(
        &std::fs::read(at("single/campaign-default-high/campaign.json")).expect("rows"),
    );
    ok(mjharness(&[
        "run",
        file,
        "--cell",
        "campaign-default-high",
        "--sample",
        "2",
        "--no-record",
        "--quiet",
        "--out",
        &path("replay"),
    ]));
    let replay: serde_json::Value =
        serde_json::from_str(&read(&at("replay/summary.json"))).expect("json");
    for criterion in replay["report"]["criteria"].as_array().expect("criteria") {
        let name = criterion["name"].as_str().expect("name");
        assert_eq!(criterion["value"], rows[2]["metrics"][name], "{name}");
    }
    let worst = std::fs::read_dir(at("single/campaign-default-high/worst"))
        .expect("worst")
        .next()
        .expect("one")
        .expect("entry")
        .path();
    let parameters = read(&worst.join("parameters.json"));
    assert!(
        parameters.contains("--cell campaign-default-high --sample"),
        "{parameters}"
    );

    // Refusals, each naming what is wrong, writing nothing.
    let refused = |args: &[&str], expected: &str| {
        let o = mjharness(args);
        assert_eq!(o.status.code(), Some(2), "{o:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(expected), "{err} lacks {expected:?}");
    };
    refused(
        &["merge", &path("m1"), &path("p0"), &path("p2")],
        "shard 1 is missing: the suite has 3 shards (0 to 2)",
    );
    refused(
        &[
            "merge",
            &path("m2"),
            &path("p0"),
            &path("p1"),
            &path("p1"),
            &path("p2"),
        ],
        "shard 1 is given twice",
    );
    refused(
        &[
            "merge",
            &path("merged"),
            &path("p0"),
            &path("p1"),
            &path("p2"),
        ],
        "is not an empty folder",
    );
    assert!(!at("m1").exists() && !at("m2").exists());
    refused(
        &["suite", file, "--shard", "3/3", "--out", &path("p3")],
        "does not exist",
    );
    refused(
        &[
            "suite",
            &crate_path("scenarios/default.toml").display().to_string(),
            "--shard",
            "0/2",
            "--out",
            &path("plain"),
        ],
        "not a campaign",
    );
}

/// `mjharness slurm` writes a job array of `suite --shard I/N` and a merge job over every shard;
/// a plain scenario is refused before anything is written.
#[test]
fn slurm_writes_an_array_of_shards_and_a_merge_job() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("sl");
    let file = crate_path("scenarios/campaign-default.toml");
    let o = mjharness(&[
        "slurm",
        file.to_str().expect("utf-8"),
        "--shards",
        "3",
        "--out",
        out.to_str().expect("utf-8"),
        "--partition",
        "batch",
        "--time",
        "20:00",
        "--cpus-per-task",
        "2",
    ]);
    assert!(o.status.success(), "{o:?}");
    let array = std::fs::read_to_string(out.join("slurm/array.sbatch")).expect("array script");
    for expected in [
        "#SBATCH --array=0-2",
        "#SBATCH --partition=batch",
        "#SBATCH --time=20:00",
        "#SBATCH --cpus-per-task=2",
        "--shard \"$SLURM_ARRAY_TASK_ID/3\"",
        "campaign-default.toml",
    ] {
        assert!(array.contains(expected), "{array} lacks {expected:?}");
    }
    let merge = std::fs::read_to_string(out.join("slurm/merge.sbatch")).expect("merge script");
    let listed = std::fs::read_to_string(out.join("slurm/partials.txt")).expect("partials list");
    for i in 0..3 {
        assert!(
            listed
                .lines()
                .any(|l| l.ends_with(&format!("shards/shard-{i}"))),
            "{listed}"
        );
    }
    assert!(
        merge.contains(" merge ")
            && merge.contains("--partials-from")
            && merge.contains("partials.txt")
            && merge.contains("junit.xml"),
        "{merge}"
    );
    let plain = mjharness(&[
        "slurm",
        crate_path("scenarios/default.toml")
            .to_str()
            .expect("utf-8"),
        "--shards",
        "2",
        "--out",
        dir.path().join("plain").to_str().expect("utf-8"),
    ]);
    assert_eq!(plain.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&plain.stderr).contains("not a campaign"));
    assert!(!dir.path().join("plain").exists());
}

/// Values written into the sbatch scripts are checked against Slurm's own syntax, paths that
/// cannot be written safely are refused, and the printed submit hint is shell-quoted: a newline
/// in `--partition` once became a shell line of the script.
#[test]
fn slurm_refuses_values_that_would_inject_into_its_scripts() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = crate_path("scenarios/campaign-default.toml");
    let file = file.to_str().expect("utf-8");
    let slurm = |out: &str, extra: &[&str]| {
        let mut args = vec!["slurm", file, "--shards", "2", "--out", out];
        args.extend_from_slice(extra);
        mjharness(&args)
    };
    let out = dir.path().join("ok");
    let out_str = out.to_str().expect("utf-8");
    for (extra, key) in [
        (
            &["--partition", "batch\ntouch /tmp/injected"][..],
            "--partition",
        ),
        (&["--partition", "a b"][..], "--partition"),
        (&["--time", ""][..], "--time"),
        (&["--time", "30:00\n#SBATCH --mem=1"][..], "--time"),
        (&["--time", "1:2:3:4"][..], "--time"),
    ] {
        let o = slurm(out_str, extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(key), "{extra:?}: {err}");
        assert!(!out.exists(), "{extra:?}: nothing written");
    }
    for bad in ["with space", "per%cent", "new\nline", "quo'te"] {
        let path = dir.path().join(bad);
        let o = slurm(path.to_str().expect("utf-8"), &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {err}");
        assert!(err.contains("--out"), "{bad:?}: {err}");
        assert!(!path.exists());
    }
    // Slurm's time formats pass; the hint quotes its paths.
    for time in [
        "30",
        "30:00",
        "1:30:00",
        "2-0",
        "2-12:00",
        "2-12:00:00",
        "UNLIMITED",
    ] {
        let o = slurm(out_str, &["--time", time, "--partition", "gpu_a.1,cpu-2"]);
        assert!(
            o.status.success(),
            "{time}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let hint = String::from_utf8_lossy(&o.stdout);
        assert!(
            hint.contains(&format!(
                "A=$(sbatch --parsable '{out_str}/slurm/array.sbatch')"
            )),
            "{hint}"
        );
    }
}

/// Ten thousand shards under a long `--out`: the merge job names its partials through a list
/// file, not on its command line (2.2 MB of arguments failed with "Argument list too long"),
/// and `merge --partials-from` reads them as it reads them given one by one.
#[test]
fn a_slurm_merge_of_many_shards_reads_its_partials_from_a_list() {
    let dir = tempfile::tempdir().expect("temp dir");
    let long = "a-folder-name-that-makes-every-path-long-".repeat(4);
    let out = dir.path().join(&long).join("sl");
    let file = dir.path().join("many.toml");
    std::fs::write(
        &file,
        std::fs::read_to_string(crate_path("scenarios/campaign-default.toml"))
            .expect("campaign")
            .replace("samples = 40", "samples = 10000"),
    )
    .expect("write");
    let o = mjharness(&[
        "slurm",
        file.to_str().expect("utf-8"),
        "--shards",
        "10000",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let merge = std::fs::read_to_string(out.join("slurm/merge.sbatch")).expect("merge script");
    assert!(
        merge.len() < 4096,
        "the merge script is {} bytes",
        merge.len()
    );
    let listed = std::fs::read_to_string(out.join("slurm/partials.txt")).expect("list");
    assert_eq!(listed.lines().count(), 10_000);

    // The list and the arguments name the same partials: two real shards merged both ways.
    let small = dir.path().join("small.toml");
    std::fs::write(
        &small,
        std::fs::read_to_string(crate_path("scenarios/campaign-default.toml"))
            .expect("campaign")
            .replace("samples = 40", "samples = 2")
            .replace("duration = 10.0\n", "duration = 0.5\n")
            .replace("final_window = 2.0", "final_window = 0.25")
            .replace("worst = 3", "worst = 0")
            .replace("min_pass_rate = 0.8 ", "# no min_pass_rate "),
    )
    .expect("write");
    let path = |p: &std::path::Path| p.to_str().expect("utf-8").to_string();
    for i in 0..2 {
        let o = mjharness(&[
            "suite",
            &path(&small),
            "--shard",
            &format!("{i}/2"),
            "--out",
            &path(&dir.path().join(format!("p{i}"))),
        ]);
        assert!(
            o.status.code().is_some_and(|c| c <= 1),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let list = dir.path().join("list.txt");
    std::fs::write(
        &list,
        format!(
            "{}\n{}\n",
            path(&dir.path().join("p0")),
            path(&dir.path().join("p1"))
        ),
    )
    .expect("write");
    let by_list = mjharness(&[
        "merge",
        &path(&dir.path().join("m-list")),
        "--partials-from",
        &path(&list),
        "--no-record",
    ]);
    let by_args = mjharness(&[
        "merge",
        &path(&dir.path().join("m-args")),
        &path(&dir.path().join("p0")),
        &path(&dir.path().join("p1")),
        "--no-record",
    ]);
    assert_eq!(
        by_list.status.code(),
        by_args.status.code(),
        "{}",
        String::from_utf8_lossy(&by_list.stderr)
    );
    let rows = |m: &str| {
        let v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join(m).join("campaign-default/campaign.json"))
                .expect("campaign.json"),
        )
        .expect("json");
        v["samples"].clone()
    };
    assert_eq!(rows("m-list"), rows("m-args"));
}

/// `--record failures` on a campaign: its worst samples are re-run as always (their parameters
/// kept), but only those that failed keep a recording, and the page links only what exists.
#[test]
fn record_failures_keeps_only_the_failing_worst_samples_recordings() {
    let dir = tempfile::tempdir().expect("temp dir");
    // What is kept must follow each sample's own verdict: a gate on ‖e_v‖ between the four
    // samples' final-window values (1.4e-3 to 4.8e-3) fails two of them.
    let text = small_campaign(4, 4.0, 4).replace(
        "max_final_orientation_error = 1e-2",
        "max_final_orientation_error = 3.25e-3",
    );
    assert!(text.contains("max_final_orientation_error = 3.25e-3"));
    let file = dir.path().join("small.toml");
    std::fs::write(&file, text).expect("write");
    let out = dir.path().join("out");
    let o = mjharness(&[
        "suite",
        file.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
        "--quiet",
        "--no-explain",
        "--record",
        "failures",
    ]);
    assert!(o.status.code().is_some_and(|c| c <= 1), "{o:?}");
    let rows =
        campaign_rows(&std::fs::read(out.join("campaign-default/campaign.json")).expect("rows"));
    let worst = out.join("campaign-default/worst");
    let mut kept = 0;
    for row in &rows {
        let k = row["sample"].as_u64().expect("sample");
        let folder = worst.join(format!("s{k:05}"));
        if !folder.exists() {
            continue; // not among the worst
        }
        assert!(folder.join("parameters.json").is_file(), "s{k:05}");
        let passed = row["passed"].as_bool().expect("passed");
        assert_eq!(
            folder.join("campaign-default.rrd").is_file(),
            !passed,
            "sample {k} passed = {passed}"
        );
        kept += usize::from(!passed);
    }
    let page = std::fs::read_to_string(out.join("report.html"))
        .expect("page")
        .replace("&#x2f;", "/");
    assert!(
        kept > 0 && kept < 4,
        "{kept} of 4 failed: the test shows nothing"
    );
    assert!(
        page.contains("campaign-default.rrd"),
        "the failure's recording is linked"
    );
}

/// The six quantities that change the plant's own parameters, through `Plant::perturb` since the
/// quantities act on any plant: on MuJoCo they give the true φ they gave as direct edits of the
/// compiled model (main 362a903, on each engine CI tests) to the bit, and the run's numbers to
/// 1e-9 relative, the golden test's bound (to the bit until issue 36 reorganised the tick's
/// arithmetic, which moves the last bits).
#[test]
fn the_plant_quantities_through_the_plant_trait_give_the_former_numbers() {
    let text = mjharness::scenario::DEFAULT_SCENARIO.replace(
        "[criteria]",
        "[randomize]\nsamples = 3\nseed = 5\n\
         link_mass_scale = { distribution = \"uniform\", low = 0.8, high = 1.2 }\n\
         link_inertia_scale = { distribution = \"uniform\", low = 0.8, high = 1.2 }\n\
         link_com_offset = { distribution = \"normal\", mean = 0.0, std = 0.005 }\n\
         armature_scale = { distribution = \"uniform\", low = 0.5, high = 1.5 }\n\
         damping_scale = { distribution = \"uniform\", low = 0.5, high = 1.5 }\n\
         frictionloss_scale = { distribution = \"uniform\", low = 0.5, high = 1.5 }\n\n[criteria]",
    );
    let mut s = mjharness::scenario::load_scenario_str(
        "q.toml",
        &text,
        std::path::Path::new(""),
        &Registry::builtin(),
    )
    .expect("loads");
    s.sample = Some(1);
    let run = mjharness::sim::Run::prepare(s).expect("setup");
    assert_eq!(run.true_phi[0].to_bits(), 4.483439179579082f64.to_bits());
    assert_eq!(run.sample_parameters["link_mass_scale"].len(), 7);
    let report = run.execute(&mut [], &std::sync::atomic::AtomicBool::new(false));
    let (rms, final_q): (f64, [f64; 7]) = match crate::common::engine_major() {
        2 => (
            0.005002321051791626,
            [
                -0.3130243419182205,
                0.03963630870510906,
                0.31593691789508443,
                -2.1055209494547813,
                -0.014859827606315795,
                2.1428770698453232,
                0.010718187824179035,
            ],
        ),
        _ => (
            0.0050023210486825585,
            [
                -0.31302434175786126,
                0.039636308702628194,
                0.31593691773170385,
                -2.1055209494551868,
                -0.014859827599081742,
                2.142877069845144,
                0.010718187819577688,
            ],
        ),
    };
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    assert!(
        close(report.metrics.position_error.rms, rms),
        "rms {} against {rms}",
        report.metrics.position_error.rms
    );
    assert!(
        report
            .final_q
            .iter()
            .zip(&final_q)
            .all(|(&a, &b)| close(a, b)),
        "final θ {:?} against {final_q:?}",
        report.final_q
    );
}
