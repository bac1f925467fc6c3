//! `mjharness run [SCENARIO.toml] [--out DIR] [--no-record]`: one closed-loop run, its recording,
//! summary and verdict.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use super::CommandResult;
use crate::record::{RerunRecorder, write_summary};
use crate::scenario::{DEFAULT_SCENARIO, expand_scenario_file, load_scenario_str};
use crate::sim::{Observer, Run, RunReport, TickSample};

#[derive(clap::Args)]
pub(super) struct Args {
    /// Scenario file (default: the embedded default scenario on the embedded Panda).
    scenario: Option<PathBuf>,
    /// Output folder for `<name>.rrd` and `summary.json`.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Do not write a Rerun recording.
    #[arg(long)]
    no_record: bool,
    /// Also stream to a Rerun viewer spawned on this machine.
    #[arg(long)]
    spawn: bool,
    /// Also stream to a running Rerun viewer at this gRPC URL (e.g. rerun+http://127.0.0.1:9876/proxy);
    /// an unreachable viewer is a warning, and the run records to the file only.
    #[arg(long)]
    connect: Option<String>,
    /// Refuse a run that needs more physics steps than this (duration / timestep).
    #[arg(long, default_value_t = super::DEFAULT_MAX_STEPS)]
    max_steps: f64,
}

/// Exit 0 when the criteria pass, 1 when they fail (or the run diverged), 2 on bad input.
pub(super) fn run(args: &Args) -> CommandResult {
    let scenario = match &args.scenario {
        Some(path) => {
            let mut scenarios = expand_scenario_file(path)?;
            if scenarios.len() > 1 {
                return Err(format!(
                    "{} declares a [matrix] of {} scenarios: run it with `mjharness suite {}`",
                    path.display(),
                    scenarios.len(),
                    path.display()
                )
                .into());
            }
            scenarios.remove(0)
        }
        None => load_scenario_str("builtin:default", DEFAULT_SCENARIO, Path::new(""))?,
    };
    let run = Run::prepare(scenario)?;
    super::check_work(&run, args.max_steps)?;
    let cancel = Arc::new(AtomicBool::new(false));
    {
        let cancel = cancel.clone();
        // Ctrl-C stops the run at the next tick; the recording so far is flushed and complete.
        let _ = ctrlc::set_handler(move || cancel.store(true, Ordering::Relaxed));
    }
    let sink = (!args.no_record).then(|| Viewer {
        spawn: args.spawn,
        connect: args.connect.clone(),
    });
    let mut progress = Progress::new(run.scenario.duration);
    let label = run_summary_scenario(&args.scenario);
    let (report, rrd) = execute(run, &label, &args.out, sink, Some(&mut progress), &cancel)?;
    print_report(&report);
    if let Some(rrd) = rrd {
        say!("recording: {}", rrd.display());
    }
    say!("summary:   {}", args.out.join("summary.json").display());
    Ok(if report.passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// Where a recording also goes, beside its `.rrd` file.
pub(super) struct Viewer {
    pub spawn: bool,
    pub connect: Option<String>,
}

/// Runs a prepared scenario into `out`: `<name>.rrd` (unless `record` is `None` or the scenario
/// disables recording) and `summary.json`. Returns the report and the recording's path.
pub(super) fn execute(
    run: Run,
    label: &str,
    out: &Path,
    record: Option<Viewer>,
    progress: Option<&mut dyn Observer>,
    cancel: &AtomicBool,
) -> Result<(RunReport, Option<PathBuf>), String> {
    std::fs::create_dir_all(out)
        .map_err(|e| format!("cannot create output folder {}: {e}", out.display()))?;
    let record = record.filter(|_| run.scenario.record.enabled);
    let rrd_path = out.join(format!("{}.rrd", run.scenario.name));
    let mut recorder = match &record {
        Some(viewer) => Some(
            RerunRecorder::create(&rrd_path, viewer.spawn, viewer.connect.as_deref())
                .map_err(|e| e.to_string())?,
        ),
        None => None,
    };
    let report = {
        let mut observers: Vec<&mut dyn Observer> = Vec::new();
        if let Some(p) = progress {
            observers.push(p);
        }
        if let Some(r) = recorder.as_mut() {
            observers.push(r);
        }
        run.execute(&mut observers, cancel)
    };
    // The summary first: it is small and may still fit when the recording did not.
    let summary = write_summary(&out.join("summary.json"), label, &report);
    if let Some(r) = recorder.take() {
        r.close().map_err(|e| e.to_string())?;
    }
    summary?;
    Ok((report, record.map(|_| rrd_path)))
}

fn run_summary_scenario(path: &Option<PathBuf>) -> String {
    path.as_ref()
        .map_or_else(|| "builtin:default".into(), |p| p.display().to_string())
}

fn print_report(report: &RunReport) {
    let m = &report.metrics;
    say!(
        "\nscenario {} ({} controller) — {}",
        report.scenario,
        report.controller,
        report.end.describe()
    );
    say!(
        "start {:.1} mm / {:.1}° from the trajectory; {:.2} s simulated in {:.2} s ({:.0}x real time)",
        report.initial_position_error * 1e3,
        report.initial_orientation_error.to_degrees(),
        m.simulated_time,
        report.wall_time,
        report.real_time_factor
    );
    say!("{:<28} {:>12} {:>12} {:>12}", "", "RMS", "max", "final");
    let row = |label: &str, s: &crate::sim::metrics::SignalStats, scale: f64| {
        say!(
            "{label:<28} {:>12.4e} {:>12.4e} {:>12.4e}",
            s.rms * scale,
            s.max * scale,
            s.final_value * scale
        );
        say!(
            "{:<28} {:>12.4e} {:>12.4e}",
            format!("  last {:.1} s", m.final_window),
            s.window_rms * scale,
            s.window_max * scale
        );
    };
    row("‖e_p‖ (m)", &m.position_error, 1.0);
    row("‖e_v‖", &m.orientation_error, 1.0);
    if let (Some(p), Some(o)) = (&m.true_position_error, &m.true_orientation_error) {
        row("true ‖e_p‖ (m)", p, 1.0);
        row("true ‖e_v‖", o, 1.0);
    }
    if let Some(r) = &m.filtered_error {
        row("‖r‖ (rad/s)", r, 1.0);
    }
    let probe = |v: &crate::sim::lyapunov::LyapunovMetrics| {
        format!(
            "largest ΔV/V {:.3e} ({:.3e} absolute) on {} increasing ticks{}, V {:.3e} → {:.3e}",
            v.max_increase,
            v.max_absolute_increase,
            v.increases,
            if v.excluded_ticks > 0 {
                format!(" ({} jump ticks left out)", v.excluded_ticks)
            } else {
                String::new()
            },
            v.initial,
            v.final_value
        )
    };
    let mut lyapunov = m.lyapunov.as_ref().map_or_else(
        || "no Lyapunov function".to_string(),
        |v| format!("Lyapunov: {}", probe(v)),
    );
    if let Some(v) = &m.lyapunov_true_state {
        lyapunov.push_str(&format!("; from the true state: {}", probe(v)));
    }
    say!(
        "saturation {:.2} % of ticks; min σ(J) {:.4}; e₀ < 0 on {} ticks; {lyapunov}",
        m.saturation_any * 100.0,
        m.min_sigma,
        m.negative_e0_ticks,
    );
    if let Some(st) = &m.sub_task {
        say!(
            "sub-task {}{}: β {:.5} → {:.5} (min {:.5}, max {:.5}); y_a {:.5} → {:.5}; self-motion RMS {:.3e} rad/s",
            st.objective,
            if st.active { "" } else { " (monitored only)" },
            st.beta_initial,
            st.beta_final,
            st.beta_min,
            st.beta_max,
            st.y_a_initial,
            st.y_a_final,
            m.self_motion.rms
        );
        if st.redundancy == 0 {
            say!("  the arm has no redundancy (n = 6): the sub-task cannot act");
        }
        say!(
            "  (46) ‖J_sN‖² > δ̄ = {:.1e}: failed on {} ticks of the run (min {:.3e}); (47) k_s1 > 1/(δ̄δ₂) with δ₂ = {:.3e}: {}",
            st.delta_bar,
            st.condition_46_failed_ticks,
            st.min_js_n_norm_sq,
            st.delta_2,
            if st.condition_47 { "holds" } else { "FAILS" },
        );
        let t2 = &st.theorem2;
        say!(
            "  Theorem 2 over [{:.2}, {:.2}] s: {}",
            t2.window[0],
            t2.window[1],
            t2.reason
        );
        if let Some(bound) = t2.bound {
            say!(
                "    ultimate bound on |y_a| {bound:.4e} (d̄ = {:.3e}, min ‖J_sN‖² {:.3e}); observed max |y_a| {:.4e}; smallest margin of (45) {}; {} violations",
                t2.max_disturbance,
                t2.min_js_n_norm_sq.unwrap_or(f64::NAN),
                t2.observed_max_y_a,
                t2.min_margin
                    .map_or_else(|| "–".into(), |m| format!("{m:.3e}")),
                t2.violations
            );
        }
    }
    say!(
        "joint-limit margin: min {:.3}, final {:.3} (fraction of range)",
        m.min_joint_limit_margin,
        m.final_joint_limit_margin
    );
    for c in &report.criteria {
        say!(
            "  [{}] {}",
            if c.passed { "pass" } else { "FAIL" },
            c.describe()
        );
    }
    say!("verdict: {}", if report.passed { "PASS" } else { "FAIL" });
}

/// A progress line on a terminal (stderr), nothing otherwise.
struct Progress {
    duration: f64,
    enabled: bool,
    last: Instant,
}

impl Progress {
    fn new(duration: f64) -> Self {
        Self {
            duration,
            enabled: std::io::stderr().is_terminal(),
            last: Instant::now(),
        }
    }
}

impl Observer for Progress {
    fn tick(&mut self, sample: &TickSample<'_>) {
        if !self.enabled || self.last.elapsed().as_millis() < 100 {
            return;
        }
        self.last = Instant::now();
        let fraction = (sample.time / self.duration).clamp(0.0, 1.0);
        let filled = (fraction * 30.0) as usize;
        complain_part!(
            "\r[{}{}] {:5.1}% t = {:.2} s ‖e_p‖ = {:.2e} m",
            "#".repeat(filled),
            " ".repeat(30 - filled),
            fraction * 100.0,
            sample.time,
            sample.output.errors.e_p.norm()
        );
        let _ = std::io::stderr().flush();
    }

    fn finish(&mut self, _report: &RunReport) {
        if self.enabled {
            complain!();
        }
    }
}
