//! The report of a suite: `compare.rrd` with every run overlaid per metric, and
//! `report.md` with one table and one ‖e_p‖ plot per sub-task and, when the matrix has a
//! controller axis, the controllers side by side per friction law.

use std::path::Path;

use super::suite::Case;
use crate::record::{
    Figure, Line, METRICS, PageFigure, RunSeries, write_atomically, write_comparison_rrd,
    write_figure,
};

/// Self-motion below this counts as stalled, rad/s.
const STALL_SPEED: f64 = 1e-3;

/// The first time after which the self-motion stays below [`STALL_SPEED`] to the end.
fn stall_time(series: &RunSeries) -> Option<f64> {
    let speed = &series.values[3];
    let last_moving = speed.iter().rposition(|&v| v >= STALL_SPEED)?;
    series.time.get(last_moving + 1).copied()
}

/// The variants of `c` on every axis but `skip`, joined: the row label within a group.
fn label_without(c: &Case, skip: &[&str]) -> String {
    c.variants
        .iter()
        .filter(|(a, _)| !skip.contains(&a.as_str()))
        .map(|(_, v)| v.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The distinct variants of `axis`, sorted.
fn variants_of(cases: &[Case], axis: &str) -> Vec<String> {
    let mut out: Vec<String> = cases
        .iter()
        .filter_map(|c| c.variant(axis).map(str::to_string))
        .collect();
    out.sort();
    out.dedup();
    out
}

/// β of `c` at its end minus β at the final configuration of the run that differs from it only
/// by having no sub-task.
fn beta_gained(c: &Case, cases: &[Case]) -> Option<f64> {
    let report = c.result.as_ref().ok()?;
    let beta = report.metrics.sub_task.as_ref()?.beta_final;
    let base = cases.iter().find(|b| {
        b.variant("sub_task") == Some("none")
            && label_without(b, &["sub_task"]) == label_without(c, &["sub_task"])
    })?;
    let base = base.result.as_ref().ok()?;
    let (chain, task) = c.model.as_ref()?;
    Some(beta - task.as_ref()?.objective.beta(chain, &base.final_q))
}

fn fmt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "–".to_string(), |v| format!("{v:.digits$}"))
}

/// ‖mean |τ|‖ over the joints, N·m.
fn torque_use(c: &Case) -> Option<f64> {
    let m = &c.result.as_ref().ok()?.metrics;
    Some(m.mean_abs_torque.iter().map(|t| t * t).sum::<f64>().sqrt())
}

/// Writes one log-scale plot of ‖e_p‖(t) for `members` (SVG and PNG), labelled by `label`;
/// adds it to `figures` and returns the SVG's file name.
fn ep_plot(
    plots: &Path,
    stem: &str,
    title: &str,
    members: &[&Case],
    label: impl Fn(&Case) -> String,
    figures: &mut Vec<PageFigure>,
) -> Result<String, String> {
    let figure = Figure {
        title: title.to_string(),
        y_label: "‖e_p‖ (m)".into(),
        log_y: true,
        lines: members
            .iter()
            .filter_map(|c| {
                c.series.as_ref().map(|s| Line {
                    label: label(c),
                    time: &s.time,
                    values: &s.values[0],
                    reference: false,
                })
            })
            .collect(),
    };
    let files = write_figure(&figure, &plots.join(stem))?;
    let name = files
        .svg
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    figures.push(PageFigure {
        title: figure.title,
        files,
    });
    Ok(name)
}

/// The suite's comparison recording and report; returns the figures it drew.
pub(super) fn write_study(out: &Path, cases: &[Case]) -> Result<Vec<PageFigure>, String> {
    let mut figures = Vec::new();
    let runs: Vec<RunSeries> = cases.iter().filter_map(|c| c.series.clone()).collect();
    write_comparison_rrd(&out.join("compare.rrd"), &runs)?;
    let plots = out.join("plots");
    std::fs::create_dir_all(&plots)
        .map_err(|e| format!("cannot create {}: {e}", plots.display()))?;
    let mut md = String::from("# Comparison report\n\n");
    md.push_str(&format!(
        "{} runs. Tracking errors as the controller measures them; β gained is the run's final β \
         minus β at the final configuration of the same run without a sub-task; the self-motion \
         stalls when ‖(I − J⁺J)θ̇‖ stays below {STALL_SPEED} rad/s; torque use is ‖mean |τ|‖ over \
         the joints. The overlaid series are in `compare.rrd` ({}).\n\n",
        cases.len(),
        METRICS
            .iter()
            .map(|(m, _)| format!("`compare/{m}/<run>`"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    if cases.iter().any(|c| c.variant("controller").is_some()) {
        controllers_by_friction(&mut md, &plots, cases, &mut figures)?;
    }
    sub_task_tables(&mut md, &plots, cases, &mut figures)?;
    write_atomically(&out.join("report.md"), md.as_bytes())?;
    Ok(figures)
}

/// Per friction law, the controllers side by side (every sub-task), and an ‖e_p‖ plot of the
/// controllers without a sub-task.
fn controllers_by_friction(
    md: &mut String,
    plots: &Path,
    cases: &[Case],
    figures: &mut Vec<PageFigure>,
) -> Result<(), String> {
    let mut frictions = variants_of(cases, "friction");
    if frictions.is_empty() {
        frictions.push(String::new());
    }
    md.push_str("## Controllers by friction law\n\n");
    for friction in &frictions {
        let members: Vec<&Case> = cases
            .iter()
            .filter(|c| friction.is_empty() || c.variant("friction") == Some(friction.as_str()))
            .collect();
        let title = if friction.is_empty() {
            "all runs".to_string()
        } else {
            format!("friction: {friction}")
        };
        md.push_str(&format!(
            "### {title}\n\n| controller | sub-task | final-window max ‖e_p‖ (mm) | final-window max ‖e_v‖ | RMS ‖e_p‖ (mm) | torque use (N·m) | min σ(J) | β gained | verdict |\n|---|---|---|---|---|---|---|---|---|\n"
        ));
        for c in &members {
            let controller = c.variant("controller").unwrap_or("–");
            let sub_task = c.variant("sub_task").unwrap_or("–");
            let Ok(report) = &c.result else {
                md.push_str(&format!(
                    "| {controller} | {sub_task} | error | | | | | | |\n"
                ));
                continue;
            };
            let m = &report.metrics;
            md.push_str(&format!(
                "| {controller} | {sub_task} | {:.3} | {:.2e} | {:.3} | {} | {:.4} | {} | {} |\n",
                m.position_error.window_max * 1e3,
                m.orientation_error.window_max,
                m.position_error.rms * 1e3,
                fmt(torque_use(c), 2),
                m.min_sigma,
                fmt(beta_gained(c, cases), 4),
                if report.passed { "pass" } else { "FAIL" },
            ));
        }
        let without: Vec<&Case> = members
            .iter()
            .copied()
            .filter(|c| c.variant("sub_task").is_none_or(|v| v == "none"))
            .collect();
        let stem = format!(
            "ep-controllers-{}",
            if friction.is_empty() { "all" } else { friction }
        );
        let file = ep_plot(
            plots,
            &stem,
            &format!("‖e_p‖ (m) by controller, {title}, no sub-task"),
            &without,
            |c| c.variant("controller").unwrap_or(&c.name).to_string(),
            figures,
        )?;
        md.push_str(&format!(
            "\n![‖e_p‖ by controller, {title}](plots/{file})\n\n"
        ));
    }
    Ok(())
}

/// One table and one ‖e_p‖ plot per sub-task variant, a row per value of the other axes.
fn sub_task_tables(
    md: &mut String,
    plots: &Path,
    cases: &[Case],
    figures: &mut Vec<PageFigure>,
) -> Result<(), String> {
    let mut groups = variants_of(cases, "sub_task");
    if groups.is_empty() {
        groups.push(String::new());
    }
    let others = |c: &Case| label_without(c, &["sub_task"]);
    for group in &groups {
        let members: Vec<&Case> = cases
            .iter()
            .filter(|c| group.is_empty() || c.variant("sub_task") == Some(group.as_str()))
            .collect();
        let title = if group.is_empty() {
            "all runs".to_string()
        } else {
            format!("sub-task: {group}")
        };
        md.push_str(&format!("## {title}\n\n| run | RMS ‖e_p‖ (mm) | final-window max ‖e_p‖ (mm) | final β | β gained vs no sub-task | true β gained over the run | self-motion stalls at (s) | Lyapunov increases | torque use (N·m) |\n|---|---|---|---|---|---|---|---|---|\n"));
        for c in &members {
            let label = if others(c).is_empty() {
                c.name.clone()
            } else {
                others(c)
            };
            let Ok(report) = &c.result else {
                md.push_str(&format!("| {label} | error | | | | | | | |\n"));
                continue;
            };
            let m = &report.metrics;
            md.push_str(&format!(
                "| {label} | {:.3} | {:.3} | {} | {} | {} | {} | {} | {} |\n",
                m.position_error.rms * 1e3,
                m.position_error.window_max * 1e3,
                fmt(m.sub_task.as_ref().map(|s| s.beta_final), 4),
                fmt(beta_gained(c, cases), 4),
                fmt(m.sub_task.as_ref().map(|s| s.beta_true.gained), 4),
                fmt(c.series.as_ref().and_then(stall_time), 2),
                m.lyapunov
                    .map_or_else(|| "–".to_string(), |v| v.increases.to_string()),
                fmt(torque_use(c), 2),
            ));
        }
        let stem = format!("ep-{}", if group.is_empty() { "all" } else { group });
        let file = ep_plot(
            plots,
            &stem,
            &format!("‖e_p‖ (m), {title}"),
            &members,
            |c| {
                let label = others(c);
                if label.is_empty() {
                    c.name.clone()
                } else {
                    label
                }
            },
            figures,
        )?;
        md.push_str(&format!("\n![‖e_p‖ over time, {title}](plots/{file})\n\n"));
    }
    Ok(())
}
