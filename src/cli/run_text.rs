//! The run's text as `run` prints it and the JUnit keeps it: one helper per part of the table
//! (the errors, the probes, the sub-task, the checks before the run, the limits, the verdict with
//! its explanation).

use std::fmt::Write as _;

use crate::sim::RunReport;
use crate::sim::metrics::SignalStats;

/// The run's table of metrics, criteria and verdict, as `run` prints it (and the JUnit keeps it).
pub(super) fn report_text(report: &RunReport) -> String {
    let mut out = String::new();
    header(&mut out, report);
    errors(&mut out, report);
    probes(&mut out, report);
    sub_task(&mut out, report);
    checks(&mut out, report);
    limits(&mut out, report);
    verdict(&mut out, report);
    out
}

/// The scenario, the controller, how the run ended, where it started and how fast it ran.
fn header(out: &mut String, report: &RunReport) {
    let m = &report.metrics;
    let _ = writeln!(
        out,
        "\nscenario {} ({} controller) — {}",
        report.scenario,
        report.controller,
        report.end.describe()
    );
    let _ = writeln!(
        out,
        "start {:.1} mm / {:.1}° from the trajectory; {:.2} s simulated in {:.2} s ({:.0}x real time)",
        report.initial_position_error * 1e3,
        report.initial_orientation_error.to_degrees(),
        m.simulated_time,
        report.wall_time,
        report.real_time_factor
    );
    let _ = writeln!(
        out,
        "{:<28} {:>12} {:>12} {:>12}",
        "", "RMS", "max", "final"
    );
}

/// RMS, max and final of one error, and over the final window.
fn error_row(out: &mut String, report: &RunReport, label: &str, s: &SignalStats) {
    let m = &report.metrics;
    let _ = writeln!(
        out,
        "{label:<28} {:>12.4e} {:>12.4e} {:>12.4e}",
        s.rms, s.max, s.final_value
    );
    let window = format!("  last {:.1} s", m.final_window);
    let _ = if s.window_max.is_nan() {
        writeln!(
            out,
            "{window:<28} not reached: the run stopped at t = {:.4} s",
            m.simulated_time
        )
    } else {
        writeln!(
            out,
            "{window:<28} {:>12.4e} {:>12.4e}",
            s.window_rms, s.window_max
        )
    };
}

/// The errors the verdict judges (the plant's) and the controller's own view of them.
fn errors(out: &mut String, report: &RunReport) {
    let m = &report.metrics;
    error_row(out, report, "true ‖e_p‖ (m)", &m.position_error);
    error_row(out, report, "true ‖e_v‖", &m.orientation_error);
    error_row(
        out,
        report,
        "controller's ‖e_p‖ (m)",
        &m.controller_position_error,
    );
    error_row(
        out,
        report,
        "controller's ‖e_v‖",
        &m.controller_orientation_error,
    );
    if let Some(r) = &m.filtered_error {
        error_row(out, report, "‖r‖ (rad/s)", r);
    }
}

/// Saturation, σ_min, e₀ and the Lyapunov probe.
fn probes(out: &mut String, report: &RunReport) {
    let m = &report.metrics;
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
    let _ = writeln!(
        out,
        "saturation {:.2} % of ticks; min σ(J) {:.4}; e₀ < 0 on {} ticks; {lyapunov}",
        m.saturation_any * 100.0,
        m.min_sigma,
        m.negative_e0_ticks,
    );
}

/// The sub-task's β, y_a, (46), (47) and Theorem 2.
fn sub_task(out: &mut String, report: &RunReport) {
    let m = &report.metrics;
    if let Some(st) = &m.sub_task {
        let _ = writeln!(
            out,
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
        let _ = writeln!(
            out,
            "  on the plant's truth: β {:.5} → {:.5} (gained {:.5})",
            st.beta_true.initial, st.beta_true.final_value, st.beta_true.gained
        );
        if st.redundancy == 0 {
            let _ = writeln!(
                out,
                "  the arm has no redundancy (n = 6): I − J⁺J = 0 and the sub-task cannot act"
            );
        }
    }
    if let Some(st) = m.sub_task.as_ref().filter(|s| s.redundancy > 0) {
        let _ = writeln!(
            out,
            "  (46) ‖J_sN‖² > δ̄ = {:.1e}: failed on {} ticks of the run (min {:.3e}); (47) k_s1 > 1/(δ̄δ₂) with δ₂ = {:.3e}: {}",
            st.delta_bar,
            st.condition_46_failed_ticks,
            st.min_js_n_norm_sq,
            st.delta_2,
            if st.condition_47 { "holds" } else { "FAILS" },
        );
        let t2 = &st.theorem2;
        let _ = writeln!(
            out,
            "  Theorem 2 over [{:.2}, {:.2}] s: {}",
            t2.window[0], t2.window[1], t2.reason
        );
        if let Some(bound) = t2.bound {
            let _ = writeln!(
                out,
                "    ultimate bound on |y_a| {bound:.4e} ({}: {}; decay time 1/(2γ) {} s over a {:.2} s window) (d̄ = {:.3e}, min ‖J_sN‖² {:.3e}); observed max |y_a| {:.4e}; smallest margin of (45) {}; {} violations",
                if t2.informative {
                    "informative"
                } else {
                    "not informative"
                },
                if t2.informative {
                    "below 1 and below y_a at the window's start"
                } else {
                    "not below both 1 and y_a at the window's start"
                },
                t2.decay_time
                    .map_or_else(|| "–".into(), |d| format!("{d:.3e}")),
                t2.window_length,
                t2.max_disturbance,
                t2.min_js_n_norm_sq.unwrap_or(f64::NAN),
                t2.observed_max_y_a,
                t2.min_margin
                    .map_or_else(|| "–".into(), |m| format!("{m:.3e}")),
                t2.violations
            );
        }
    }
}

/// The checks before the run: the sampled-data figures, the pre-flight, derived gains.
fn checks(out: &mut String, report: &RunReport) {
    if let Some(figures) = &report.sampled_data {
        let _ = writeln!(
            out,
            "sampled-data check: {} = {:.4} on {} (limit {}); {:.4} on {}",
            figures.plant.quantity,
            figures.plant.figure,
            crate::sim::sampled_data::ON_PLANT,
            figures.plant.limit,
            figures.nominal.figure,
            crate::sim::sampled_data::ON_NOMINAL,
        );
    }
    let _ = writeln!(out, "pre-flight: {}", report.preflight.describe());
    if let Some(auto) = &report.auto_gains {
        let _ = writeln!(out, "gains = \"auto\": {auto}");
        let _ = writeln!(out, "  chose {}", auto.gains_line());
    }
}

/// Joint limits, URDF efforts, the robot's interface, compute time, warnings and margins.
fn limits(out: &mut String, report: &RunReport) {
    let m = &report.metrics;
    let limits = &m.joint_limits;
    match (limits.worst_joint, limits.first_at) {
        (Some(j), Some(t)) => {
            let _ = writeln!(
                out,
                "joint limits: reached on {:.2} % of ticks (first at t = {t:.3} s); worst {} (#{}) \
                 ({:.2} %)",
                100.0 * limits.fraction_any,
                report
                    .preflight
                    .joints
                    .get(j)
                    .map_or("joint", |p| p.joint.as_str()),
                j + 1,
                100.0 * limits.fraction_per_joint[j]
            );
        }
        _ => {
            let _ = writeln!(out, "joint limits: never reached");
        }
    }
    let effort = &m.effort;
    let _ = writeln!(
        out,
        "URDF effort: exceeded on {:.2} % of ticks; largest |τ|/effort {:.3}{}",
        100.0 * effort.fraction,
        effort.worst_ratio,
        match (effort.joint, effort.at) {
            (Some(j), Some(t)) => format!(
                " ({} (#{}), t = {t:.3} s)",
                report
                    .preflight
                    .joints
                    .get(j)
                    .map_or("joint", |p| p.joint.as_str()),
                j + 1
            ),
            _ => String::new(),
        }
    );
    if let Some(h) = &report.hardware {
        let _ = writeln!(out, "{}", hardware_text(h));
    }
    if let Some(t) = &report.tick_time {
        let _ = writeln!(out, "{}", t.describe());
    }
    for warning in &report.warnings {
        let _ = writeln!(out, "warning: {warning}");
    }
    let _ = writeln!(
        out,
        "joint-limit margin: min {:.3}, final {:.3} (fraction of range)",
        m.min_joint_limit_margin, m.final_joint_limit_margin
    );
}

/// The criteria, the verdict and, for a FAIL, what explains it.
fn verdict(out: &mut String, report: &RunReport) {
    for c in &report.criteria {
        let _ = writeln!(
            out,
            "  [{}] {}",
            if c.passed { "pass" } else { "FAIL" },
            c.describe()
        );
    }
    let _ = writeln!(out, "verdict: {}", report.verdict());
    for a in &report.attribution {
        let at = match a.position_error.is_nan() {
            true => "without reaching its final window".to_string(),
            false => format!(
                "at {:.4} mm / {:.2e}",
                a.position_error * 1e3,
                a.orientation_error
            ),
        };
        let _ = writeln!(
            out,
            "  without {}: {} {at} ({})",
            a.effect,
            if a.passed { "passes" } else { "still fails" },
            a.end
        );
    }
    if let Some(line) = crate::sim::attribution::describe(&report.attribution) {
        let m = &report.metrics;
        let fails = match m.position_error.window_max.is_nan() {
            true => "fails before its final window".to_string(),
            false => format!(
                "fails at {:.4} mm / {:.2e}",
                m.position_error.window_max * 1e3,
                m.orientation_error.window_max
            ),
        };
        let _ = writeln!(out, "explained: {fails}; {line}");
    }
}

/// The run against the robot's interface: the verdict's line, how the command was formed, and
/// the largest ratio to each limit.
fn hardware_text(h: &crate::sim::hardware::HardwareReport) -> String {
    use crate::plant::hardware::Consequence;
    let mut text = format!(
        "the robot: {}\n  judged on what its interface receives: τ{}{}, every {:.1} ms",
        h.describe(),
        if h.gravity_compensated {
            " − g(θ) (the interface compensates gravity)"
        } else {
            ""
        },
        if h.rate_limited {
            ", through its torque rate limiter"
        } else {
            ""
        },
        h.cycle * 1e3
    );
    let ratios: Vec<String> = h
        .worst_ratio
        .iter()
        .map(|w| {
            format!(
                "{} {:.3}{}",
                w.limit.name(),
                w.ratio,
                if w.consequence == Consequence::Clips {
                    " (clipped, not stopped)"
                } else {
                    ""
                }
            )
        })
        .collect();
    text.push_str(&format!(
        "\n  largest ratio to each limit: {}",
        ratios.join(", ")
    ));
    for v in &h.violations {
        text.push_str(&format!(
            "\n  exceeded: {} from t = {:.3} s on {} ticks",
            v.describe(),
            v.first_t,
            v.ticks
        ));
    }
    text
}
