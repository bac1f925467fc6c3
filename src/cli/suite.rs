//! `mjharness suite [DIR|FILES...] [--out DIR] [--junit FILE] [--jobs N]`: many scenarios in
//! parallel, each with its recording and summary, then a JUnit XML and an overall summary.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use serde_json::json;

use super::campaign::{CampaignCase, campaign_forest, campaign_markdown, run_campaign};
use super::lock::lock_output_folder;
use super::plan::{Job, check_unique_names, jobs, scenario_files};
use super::progress::SuiteProgress;
use super::run::{Viewer, execute};
use super::shard::{parse_shard, run_shard};
use super::study::write_study;
use super::{CommandResult, Interrupted, cancel_on_signal};
use crate::control::SubTask;
use crate::record::{
    CaseOutcome, JunitCase, PageFigure, RunSeries, SeriesCollector, SuitePage, VerdictRow,
    junit_xml, write_atomically, write_suite_report,
};
use crate::robot::Chain;
use crate::scenario::DEFAULT_MAX_RUNS;
use crate::sim::{Run, RunEnd, RunReport};

#[derive(clap::Args)]
pub(super) struct Args {
    /// Scenario files, or folders whose `*.toml` files are all run (default: `scenarios`); a file
    /// with a `[matrix]` runs every combination of its variants.
    inputs: Vec<PathBuf>,
    /// Output folder: one subfolder per scenario, plus `summary.json`.
    #[arg(long, default_value = "out/suite")]
    out: PathBuf,
    /// Also write a JUnit XML report here.
    #[arg(long)]
    junit: Option<PathBuf>,
    /// Scenarios run at once, 1 to 1024 (default: one per core).
    #[arg(long, value_parser = super::parse_jobs)]
    jobs: Option<usize>,
    /// Do not write Rerun recordings.
    #[arg(long)]
    no_record: bool,
    /// No progress display and no per-scenario lines.
    #[arg(long, short)]
    quiet: bool,
    /// Refuse a matrix that expands into more runs than this.
    #[arg(long, default_value_t = DEFAULT_MAX_RUNS)]
    max_runs: usize,
    /// Refuse a scenario whose run needs more physics steps than this (duration / timestep).
    #[arg(long, default_value_t = super::DEFAULT_MAX_STEPS, value_parser = super::parse_max_steps)]
    max_steps: f64,
    /// Run only this share of the campaigns' samples, `I/N` (0 ≤ I < N) or `auto` (from a Slurm
    /// job array or a Kubernetes Indexed Job), into a partial result for `mjharness merge`.
    #[arg(long, value_name = "I/N|auto")]
    shard: Option<String>,
    /// Run scenarios whose gains fail the sampled-data check at their control rate (warned).
    #[arg(long)]
    force: bool,
}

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

/// Control ticks per kept sample of the comparison series (100 Hz at 1 kHz).
const COMPARE_DECIMATION: usize = 10;

/// Prepares and runs one scenario into `out/<scenario name>/`.
fn run_case(job: &Job, out: &Path, record: bool, max_steps: f64, cancel: &AtomicBool) -> Case {
    let started = Instant::now();
    match job {
        Job::Broken { file, error } => Case {
            file: file.clone(),
            name: file
                .file_stem()
                .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned()),
            seconds: started.elapsed().as_secs_f64(),
            result: Err(error.clone()),
            variants: Vec::new(),
            series: None,
            model: None,
            description: String::new(),
            digest: None,
        },
        Job::Run { file, scenario } => {
            let name = scenario.name.clone();
            let mut collector = SeriesCollector::new(&name, COMPARE_DECIMATION);
            let mut model = None;
            let result = Run::prepare((**scenario).clone())
                .map_err(|e| e.to_string())
                .and_then(|run| {
                    super::check_work(&run, max_steps)?;
                    model = Some((
                        run.controller.chain().clone(),
                        run.controller.sub_task().cloned(),
                    ));
                    let viewer = record.then_some(Viewer {
                        spawn: false,
                        connect: None,
                    });
                    execute(
                        run,
                        &scenario.source,
                        &out.join(&name),
                        viewer,
                        &mut [&mut collector],
                        cancel,
                    )
                    .map(|(report, _)| report)
                });
            Case {
                file: file.clone(),
                name,
                seconds: started.elapsed().as_secs_f64(),
                result,
                variants: scenario.variants.clone(),
                series: Some(collector.series),
                model,
                description: scenario.description.clone(),
                digest: Some(scenario.digest.clone()),
            }
        }
    }
}

fn outcome(case: &Case) -> CaseOutcome {
    match &case.result {
        Err(message) => CaseOutcome::Error {
            message: message.clone(),
        },
        Ok(report) if report.passed => CaseOutcome::Passed,
        Ok(report) => {
            let mut details: Vec<String> = report
                .criteria
                .iter()
                .filter(|c| !c.passed)
                .map(|c| c.describe())
                .collect();
            if report.end != RunEnd::Completed {
                details.insert(0, report.end.describe());
            }
            CaseOutcome::Failed {
                message: details
                    .first()
                    .cloned()
                    .unwrap_or_else(|| "criteria failed".into()),
                details,
            }
        }
    }
}

/// A case as the HTML report's verdict table shows it.
fn verdict_row(case: &Case, junit: &JunitCase, recorded: bool) -> VerdictRow {
    let report = case.result.as_ref().ok();
    let (verdict, failed) = match &junit.outcome {
        CaseOutcome::Passed => ("pass", Vec::new()),
        CaseOutcome::Failed { details, .. } => ("FAIL", details.clone()),
        CaseOutcome::Error { message } => ("ERROR", vec![message.clone()]),
    };
    let rrd = format!("{}/{}.rrd", case.name, case.name);
    VerdictRow {
        name: case.name.clone(),
        file: case.file.display().to_string(),
        controller: report.map_or_else(String::new, |r| r.controller.clone()),
        verdict: verdict.to_string(),
        failed,
        position_error: report.map(|r| r.metrics.position_error.window_max),
        orientation_error: report.map(|r| r.metrics.orientation_error.window_max),
        description: case.description.clone(),
        variants: variants_label(&case.variants),
        rrd: (recorded && report.is_some()).then_some(rrd),
    }
}

/// A matrix cell's variants as the verdict table names them: "axis = variant, …".
fn variants_label(variants: &[(String, String)]) -> String {
    variants
        .iter()
        .map(|(axis, v)| format!("{axis} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A campaign as the HTML report's verdict table shows it.
fn campaign_verdict_row(case: &CampaignCase, junit: &JunitCase) -> VerdictRow {
    let (verdict, failed) = match &junit.outcome {
        CaseOutcome::Passed => ("pass", Vec::new()),
        CaseOutcome::Failed { details, .. } => ("FAIL", details.iter().take(6).cloned().collect()),
        CaseOutcome::Error { message } => ("ERROR", vec![message.clone()]),
    };
    VerdictRow {
        name: case.name.clone(),
        file: case.file.display().to_string(),
        controller: "campaign".to_string(),
        verdict: verdict.to_string(),
        failed,
        position_error: None,
        orientation_error: None,
        description: match &case.result {
            Ok(s) => format!("{} — {}", case.description, s.describe()),
            Err(_) => case.description.clone(),
        },
        variants: variants_label(&case.variants),
        rrd: None,
    }
}

/// The metrics a CI dashboard shows beside a case.
fn key_metrics(report: &RunReport) -> Vec<(String, String)> {
    let m = &report.metrics;
    // A window the run never reached has no value to show.
    let window = |value: f64| match value.is_nan() {
        true => format!(
            "not reached: the run stopped at t = {:.4} s",
            m.simulated_time
        ),
        false => format!("{value:e}"),
    };
    let mut out = vec![
        ("engine".to_string(), crate::mujoco::engine()),
        ("controller".to_string(), report.controller.clone()),
        ("end".to_string(), report.end.describe()),
        (
            "final_window_max_position_error_m".to_string(),
            window(m.position_error.window_max),
        ),
        (
            "final_window_max_orientation_error".to_string(),
            window(m.orientation_error.window_max),
        ),
        ("min_sigma".to_string(), format!("{:e}", m.min_sigma)),
        ("saturation".to_string(), format!("{:e}", m.saturation_any)),
        (
            "real_time_factor".to_string(),
            format!("{:.1}", report.real_time_factor),
        ),
    ];
    if let Some(st) = &m.sub_task {
        out.push(("beta_final".to_string(), format!("{:e}", st.beta_final)));
        out.push((
            "theorem2_applies".to_string(),
            st.theorem2.applies.to_string(),
        ));
    }
    out
}

/// `--junit PATH` must be a file that can be written: checked before any run, so that no run's
/// work is lost to a typo.
pub(super) fn check_junit_path(path: &Path) -> Result<(), String> {
    if path.is_dir() {
        return Err(format!(
            "--junit {} is a folder: give the path of the XML file to write",
            path.display()
        ));
    }
    let mut probe = path.as_os_str().to_owned();
    probe.push(".probe");
    let probe = PathBuf::from(probe);
    write_atomically(&probe, b"").map_err(|e| {
        format!(
            "--junit {}: {e} (checked before running anything)",
            path.display()
        )
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// `--jobs`, or one per core.
fn workers(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, super::MAX_JOBS)
}

/// Exit 0 only if every scenario passes; 1 if any fails or cannot be run; 2 on bad arguments;
/// 130 when a signal stopped it (the summary then says `"interrupted": true`).
pub(super) fn run(args: &Args) -> CommandResult {
    let files = scenario_files(&args.inputs)?;
    if let Some(spec) = &args.shard {
        let shard = parse_shard(spec)?;
        if args.junit.is_some() {
            return Err("--junit belongs to `mjharness merge`, which sees every shard".into());
        }
        return run_shard(
            &files,
            shard,
            &args.out,
            workers(args.jobs),
            args.max_runs,
            args.max_steps,
            &cancel_on_signal(),
        );
    }
    let all = jobs(&files, args.max_runs, args.force);
    check_unique_names(all.iter().filter_map(|job| match job {
        Job::Run { file, scenario } => Some((scenario.name.as_str(), file.as_path())),
        Job::Broken { .. } => None,
    }))?;
    // Campaigns run their samples in parallel, one campaign after another; the plain scenarios
    // run in parallel with each other.
    let (campaigns, work): (Vec<Job>, Vec<Job>) = all
        .into_iter()
        .partition(|job| matches!(job, Job::Run { scenario, .. } if scenario.randomize.is_some()));
    let samples: usize = campaigns
        .iter()
        .map(|job| match job {
            Job::Run { scenario, .. } => scenario.randomize.as_ref().map_or(0, |r| r.samples),
            Job::Broken { .. } => 0,
        })
        .sum();
    if work.len() + samples > args.max_runs {
        return Err(format!(
            "the suite holds {} runs ({} scenarios and {samples} campaign samples), more than \
             --max-runs {}",
            work.len() + samples,
            work.len(),
            args.max_runs
        )
        .into());
    }
    let workers = workers(args.jobs);
    let jobs = workers.clamp(1, work.len().max(1));
    // One writer per output folder: a second suite on it would interleave files.
    let _lock = lock_output_folder(&args.out, "suite")?;
    if let Some(path) = &args.junit {
        check_junit_path(path)?;
    }
    let cancel = cancel_on_signal();
    say!(
        "suite: {} scenarios and {} campaigns ({samples} samples) from {} files, {workers} at a time",
        work.len(),
        campaigns.len(),
        files.len()
    );
    let started = Instant::now();
    let progress = Mutex::new(SuiteProgress::new(work.len(), args.quiet));
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Case>>> = Mutex::new((0..work.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = work.get(i) else { break };
                    let case = run_case(job, &args.out, !args.no_record, args.max_steps, &cancel);
                    let verdict = match outcome(&case) {
                        CaseOutcome::Passed => "pass".to_string(),
                        CaseOutcome::Failed { message, .. } => format!("FAIL ({message})"),
                        CaseOutcome::Error { message } => format!("ERROR ({message})"),
                    };
                    let failed = !matches!(outcome(&case), CaseOutcome::Passed);
                    let line = format!("  {:<32} {verdict} [{:.1} s]", case.name, case.seconds);
                    // Quiet still says why a scenario could not be run.
                    if args.quiet && case.result.is_err() {
                        complain!("{}", line.trim_start());
                    }
                    if let Ok(mut p) = progress.lock() {
                        p.finished(&line, failed);
                    }
                    if let Ok(mut all) = results.lock() {
                        all[i] = Some(case);
                    }
                }
            });
        }
    });
    if let Ok(p) = progress.lock() {
        p.finish();
    }
    let cases: Vec<Case> = results
        .into_inner()
        .map_err(|_| "a scenario worker panicked")?
        .into_iter()
        .flatten()
        .collect();
    let campaign_cases: Vec<CampaignCase> = campaigns
        .iter()
        .filter_map(|job| match job {
            Job::Run { file, scenario } => {
                let case = run_campaign(
                    file,
                    scenario,
                    &args.out,
                    workers,
                    !args.no_record,
                    args.max_steps,
                    &cancel,
                );
                if !args.quiet || case.result.is_err() {
                    let verdict = match &case.result {
                        Ok(s) if s.meets_min_pass_rate => format!("pass, {}", s.describe()),
                        Ok(s) => format!("FAIL, {}", s.describe()),
                        Err(e) => format!("ERROR ({e})"),
                    };
                    say!("  {:<32} {verdict} [{:.1} s]", case.name, case.seconds);
                }
                Some(case)
            }
            Job::Broken { .. } => None,
        })
        .collect();
    let interrupted = cancel.load(Ordering::Relaxed);
    let code = write_outputs(
        &SuiteOutputs {
            out: &args.out,
            shown_as: &args.out,
            title: suite_title(&files),
            junit: args.junit.as_deref(),
            record: !args.no_record,
            started,
            interrupted,
        },
        &cases,
        &campaign_cases,
    )?;
    if interrupted {
        return Err(Box::new(Interrupted(format!(
            "the suite was stopped by a signal; {} says what ran (\"interrupted\": true)",
            args.out.join("summary.json").display()
        ))));
    }
    Ok(code)
}

/// Most campaigns whose histograms `report.html` embeds.
const MAX_CAMPAIGNS_ON_PAGE: usize = 8;

/// "mjharness suite: a.toml, b.toml" (at most a few names).
pub(super) fn suite_title(files: &[PathBuf]) -> String {
    let names: Vec<String> = files
        .iter()
        .map(|f| {
            f.file_name().map_or_else(
                || f.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            )
        })
        .collect();
    if names.len() <= 4 {
        format!("mjharness suite: {}", names.join(", "))
    } else {
        format!(
            "mjharness suite: {}, … ({} files)",
            names[..3].join(", "),
            names.len()
        )
    }
}

/// What a suite writes once its runs are done: the JUnit, `summary.json`, `report.md` (with the
/// campaigns' section), `report.html`; the exit code. `merge` writes the same from partials.
pub(super) struct SuiteOutputs<'a> {
    pub out: &'a Path,
    /// The folder the messages name (a merge writes into a hidden sibling renamed to this).
    pub shown_as: &'a Path,
    /// The HTML report's title (from the inputs, so that a merge writes the same page).
    pub title: String,
    pub junit: Option<&'a Path>,
    pub record: bool,
    pub started: Instant,
    /// A signal stopped the work: the summary says so and nothing counts as passed.
    pub interrupted: bool,
}

pub(super) fn write_outputs(
    o: &SuiteOutputs<'_>,
    cases: &[Case],
    campaign_cases: &[CampaignCase],
) -> CommandResult {
    let junit: Vec<JunitCase> = cases
        .iter()
        .map(|c| JunitCase {
            file: c.file.display().to_string(),
            name: c.name.clone(),
            seconds: c.seconds,
            outcome: outcome(c),
            properties: c.result.as_ref().map(key_metrics).unwrap_or_default(),
            system_out: c.result.as_ref().ok().map(super::run::report_text),
        })
        .chain(campaign_cases.iter().map(CampaignCase::junit))
        .collect();
    if let Some(path) = &o.junit {
        write_atomically(path, junit_xml("mjharness", &junit)?.as_bytes())?;
    }
    let passed = junit
        .iter()
        .filter(|c| c.outcome == CaseOutcome::Passed)
        .count();
    let summary = json!({
        "scenarios": cases.iter().zip(&junit).map(|(c, j)| json!({
            "file": c.file.display().to_string(),
            "name": c.name,
            "passed": j.outcome == CaseOutcome::Passed,
            "error": match &c.result { Err(e) => Some(e.clone()), Ok(_) => None },
            "scenario_sha256": c.digest,
            "wall_time": c.seconds,
            "report": c.result.as_ref().ok(),
        })).collect::<Vec<_>>(),
        "campaigns": campaign_cases.iter().map(|c| json!({
            "file": c.file.display().to_string(),
            "name": c.name,
            "wall_time": c.seconds,
            "error": c.result.as_ref().err(),
            "provenance": c.provenance,
            "summary": c.result.as_ref().ok().map(|s| s.to_json()),
        })).collect::<Vec<_>>(),
        "passed": passed,
        "total": junit.len(),
        "interrupted": o.interrupted,
        "mjharness": env!("CARGO_PKG_VERSION"),
        "mujoco": crate::mujoco::version(),
        "wall_time": o.started.elapsed().as_secs_f64(),
    });
    let mut study = write_study(o.out, cases)?;
    let forest = match campaign_cases.is_empty() {
        true => None,
        false => Some(campaign_forest(campaign_cases, o.out)?),
    };
    if let Some(files) = &forest {
        study.figures.push(PageFigure {
            title: "Campaigns: pass rates with their 95 % intervals".into(),
            files: files.clone(),
        });
    }
    // The campaigns' histograms go into the page too, while it stays a reasonable size; a large
    // matrix of campaigns keeps them in report.md and the campaign folders.
    if campaign_cases.len() <= MAX_CAMPAIGNS_ON_PAGE {
        for c in campaign_cases {
            for (name, files) in &c.figures {
                study.figures.push(PageFigure {
                    title: format!("{}: {name}", c.name),
                    files: files.clone(),
                });
            }
        }
    }
    if let Some(forest) = &forest {
        let path = o.out.join("report.md");
        let mut md = std::fs::read_to_string(&path).unwrap_or_default();
        md.push_str(&campaign_markdown(campaign_cases, o.out, forest));
        write_atomically(&path, md.as_bytes())?;
    }
    write_suite_report(
        &o.out.join("report.html"),
        SuitePage {
            title: &o.title,
            answer: &study.answer,
            details: &study.details,
            figures: &study.figures,
        },
        cases
            .iter()
            .zip(&junit)
            .map(|(c, j)| verdict_row(c, j, o.record))
            .chain(
                campaign_cases
                    .iter()
                    .zip(&junit[cases.len()..])
                    .map(|(c, j)| campaign_verdict_row(c, j)),
            )
            .collect(),
    )?;
    say!(
        "comparison: {}, {} and {}",
        o.shown_as.join("compare.rrd").display(),
        o.shown_as.join("report.md").display(),
        o.shown_as.join("report.html").display()
    );
    let summary_path = o.out.join("summary.json");
    write_atomically(
        &summary_path,
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    say!(
        "suite: {passed} of {} passed in {:.1} s; summary {}",
        junit.len(),
        o.started.elapsed().as_secs_f64(),
        o.shown_as.join("summary.json").display()
    );
    Ok(if passed == junit.len() && !o.interrupted {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
