//! What a suite found, as tables and figures shared by `report.md` and `report.html`, and
//! `compare.rrd` with every run's key series.
//!
//! For a matrix over controllers the answer comes first: the controller × (other axes) table of
//! final-window errors with verdicts for the runs without a sub-task, then one table per sub-task
//! of β gained (and the true β gained on the plant). Then every run's numbers, grouped by
//! friction law and by sub-task. Figures with more than [`MAX_LINES`] series are small multiples:
//! one panel per value of the other axes, the controllers in one colour each throughout.

use std::path::Path;

use super::case::Case;
use crate::record::{
    Cell, ColourKey, ComparedRun, Figure, Line, MAX_RUNS_PER_VIEW, METRICS, PageFigure, Panel,
    PanelRow, RunSeries, SmallMultiples, Table, html_id, write_atomically, write_comparison_rrd,
    write_figure, write_small_multiples,
};
use crate::sim::RunReport;

/// Self-motion below this counts as stalled, rad/s.
const STALL_SPEED: f64 = 1e-3;

/// The most series one plot overlays; more become small multiples.
const MAX_LINES: usize = 5;

/// Runs per panel when a plain suite's runs are split into small multiples.
const RUNS_PER_PANEL: usize = 4;

/// What a suite's report shows, built once for both pages.
pub(super) struct Study {
    /// What the suite found (empty for a suite of unrelated scenarios): first on both pages.
    pub answer: Vec<Table>,
    /// Every run's numbers, grouped.
    pub details: Vec<Table>,
    pub figures: Vec<PageFigure>,
}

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

/// The cases by their variant on `axis` (sorted), or all of them as one group named "" when the
/// matrix has no such axis.
fn groups_by<'c>(cases: &'c [Case], axis: &str) -> Vec<(String, Vec<&'c Case>)> {
    let variants = variants_of(cases, axis);
    if variants.is_empty() {
        return vec![(String::new(), cases.iter().collect())];
    }
    variants
        .into_iter()
        .map(|v| {
            let members = cases
                .iter()
                .filter(|c| c.variant(axis) == Some(v.as_str()))
                .collect();
            (v, members)
        })
        .collect()
}

/// The distinct values of `key` over `cases`, in the order they first appear.
fn distinct(cases: &[&Case], key: impl Fn(&Case) -> String) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for c in cases {
        let k = key(c);
        if !out.contains(&k) {
            out.push(k);
        }
    }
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

fn verdict(c: &Case) -> Cell {
    match &c.result {
        Ok(r) => Cell::judged(if r.passed { "pass" } else { "FAIL" }, r.passed),
        Err(_) => Cell::judged("error", false),
    }
}

/// The runs without a sub-task (all of them when the matrix has no sub-task axis).
fn without_sub_task(c: &Case) -> bool {
    c.variant("sub_task").is_none_or(|v| v == "none")
}

/// The column a run falls in beside its controller: its variants on the other axes.
fn column_of(c: &Case) -> String {
    let label = label_without(c, &["controller", "sub_task"]);
    if label.is_empty() {
        "all".to_string()
    } else {
        label
    }
}

/// The suite's comparison recording, its report's tables and figures, and `report.md`.
pub(super) fn write_study(out: &Path, cases: &[Case]) -> Result<Study, String> {
    let controllers = ColourKey::new(cases.iter().filter_map(|c| c.variant("controller")));
    write_comparison_rrd(
        &out.join("compare.rrd"),
        &compared_runs(cases, &controllers),
    )?;
    let plots = out.join("plots");
    std::fs::create_dir_all(&plots)
        .map_err(|e| format!("cannot create {}: {e}", plots.display()))?;
    let mut study = Study {
        answer: Vec::new(),
        details: Vec::new(),
        figures: Vec::new(),
    };
    let by_controller = cases.iter().any(|c| c.variant("controller").is_some());
    if by_controller {
        study.answer.push(controller_table(cases));
        if cases
            .iter()
            .any(|c| c.result.as_ref().is_ok_and(|r| r.hardware.is_some()))
        {
            study.answer.push(acceptance_table(cases));
        }
        for sub_task in variants_of(cases, "sub_task") {
            if sub_task != "none" {
                let first = study.answer.len() == 1;
                study.answer.push(beta_table(cases, &sub_task, first));
            }
        }
        controller_figures(&plots, cases, &controllers, &mut study.figures)?;
        controllers_by_friction(cases, &mut study.details);
    } else {
        plain_figures(&plots, cases, &mut study.figures)?;
    }
    sub_task_tables(cases, &mut study.details);
    write_atomically(&out.join("report.md"), markdown(cases, &study).as_bytes())?;
    Ok(study)
}

/// The runs as `compare.rrd` lays them out: a tab per sub-task, and in it a view per friction
/// law with the controllers in their colours (a matrix over controllers), or a view per
/// [`MAX_RUNS_PER_VIEW`] runs.
fn compared_runs<'c>(cases: &'c [Case], controllers: &ColourKey) -> Vec<ComparedRun<'c>> {
    let by_controller = cases.iter().any(|c| c.variant("controller").is_some());
    let tab = |c: &Case| match c.variant("sub_task") {
        None => "all runs".to_string(),
        Some("none") => "no sub-task".to_string(),
        Some(s) => format!("sub-task {s}"),
    };
    let mut placed: Vec<(String, usize)> = Vec::new();
    cases
        .iter()
        .filter_map(|c| {
            let series = c.series.as_ref()?;
            let tab = tab(c);
            Some(if by_controller {
                let controller = c.variant("controller").unwrap_or(&c.name);
                ComparedRun {
                    series,
                    tab,
                    panel: column_of(c),
                    label: controller.to_string(),
                    colour: Some(controllers.colour(controller)),
                }
            } else {
                let index = match placed.iter_mut().find(|(t, _)| *t == tab) {
                    Some((_, n)) => {
                        *n += 1;
                        *n - 1
                    }
                    None => {
                        placed.push((tab.clone(), 1));
                        0
                    }
                };
                let first = index / MAX_RUNS_PER_VIEW * MAX_RUNS_PER_VIEW;
                ComparedRun {
                    series,
                    tab,
                    panel: format!("runs {}–{}", first + 1, first + MAX_RUNS_PER_VIEW),
                    label: c.name.clone(),
                    colour: None,
                }
            })
        })
        .collect()
}

/// `report.md`: what the suite found, then every run's numbers, with the figures.
fn markdown(cases: &[Case], study: &Study) -> String {
    let mut md = String::from("# Comparison report\n\n");
    md.push_str(&format!(
        "{} runs. Tracking errors are the plant's true end-effector errors (MuJoCo's pose, what \
         the verdicts judge), in the tables, the figures and `compare.rrd`; β gained is the run's final β \
         minus β at the final configuration of the same run without a sub-task, and the true β \
         gained is β on the plant's own configuration at the end minus at the start; the \
         self-motion stalls when ‖(I − J⁺J)θ̇‖ stays below {STALL_SPEED} rad/s; torque use is \
         ‖mean |τ|‖ over the joints. The series are in `compare.rrd` ({}).\n\n",
        cases.len(),
        METRICS
            .iter()
            .map(|(m, _)| format!("`compare/{m}/…`"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    if !study.answer.is_empty() {
        md.push_str("## What the suite found\n\n");
        for table in &study.answer {
            md.push_str(&table.markdown());
        }
    }
    if !study.figures.is_empty() {
        md.push_str("## Figures\n\n");
        for f in &study.figures {
            let file = f
                .files
                .svg
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
            md.push_str(&format!("![{}](plots/{file})\n\n", f.title));
        }
    }
    if !study.details.is_empty() {
        md.push_str("## Every run\n\n");
    }
    for table in &study.details {
        md.push_str(&table.markdown());
    }
    md
}

/// A controller × (other axes) table of `members`, one run per cell: its `text`, coloured by
/// its verdict.
fn pivot(
    members: &[&Case],
    id: String,
    title: String,
    caption: String,
    text: impl Fn(&Case, &RunReport) -> String,
    judge: impl Fn(&RunReport) -> bool,
) -> Table {
    let controller_of = |c: &Case| c.variant("controller").unwrap_or("–").to_string();
    let columns = distinct(members, column_of);
    let mut header = vec!["controller".to_string()];
    header.extend(columns.iter().cloned());
    let rows = distinct(members, controller_of)
        .into_iter()
        .map(|controller| {
            let mut row = vec![Cell::text(controller.clone())];
            for column in &columns {
                let run = members
                    .iter()
                    .find(|c| controller_of(c) == controller && &column_of(c) == column);
                row.push(match run.map(|c| (c, &c.result)) {
                    Some((c, Ok(r))) => Cell::judged(text(c, r), judge(r)),
                    Some((_, Err(_))) => Cell::judged("error", false),
                    None => Cell::text("–"),
                });
            }
            row
        })
        .collect();
    Table {
        id,
        title,
        caption,
        header,
        rows,
    }
}

/// Controller × (other axes): final-window max ‖e_p‖ and the verdict, for the runs without a
/// sub-task.
fn controller_table(cases: &[Case]) -> Table {
    let members: Vec<&Case> = cases.iter().filter(|c| without_sub_task(c)).collect();
    pivot(
        &members,
        "answer-controllers".into(),
        "Final-window max true ‖e_p‖ (mm) and verdict, controller × friction, no sub-task".into(),
        "Each cell is one run: the largest true position error in the final window (the \
         plant's end effector), and whether the run met its criteria."
            .into(),
        |_, r| {
            format!(
                "{:.3} {}",
                r.metrics.position_error.window_max * 1e3,
                if r.passed { "pass" } else { "FAIL" }
            )
        },
        |r| r.passed,
    )
}

/// Controller × (other axes): whether the real robot's interface (`[hardware]`) would have
/// accepted each run without a sub-task, and where it would have stopped.
fn acceptance_table(cases: &[Case]) -> Table {
    let members: Vec<&Case> = cases.iter().filter(|c| without_sub_task(c)).collect();
    pivot(
        &members,
        "answer-robot".into(),
        "Accepted by the robot, controller × friction, no sub-task".into(),
        "Each cell is one run judged against the robot's controller interface ([hardware]): \
         accepted, or when and why the robot would have stopped it."
            .into(),
        |_, r| match &r.hardware {
            Some(h) => match &h.stop {
                None => "accepted".to_string(),
                Some(stop) => format!(
                    "stops at t = {:.3} s ({} on {})",
                    stop.first_t,
                    stop.limit.name(),
                    stop.joint
                ),
            },
            None => "not judged".to_string(),
        },
        |r| r.hardware.as_ref().is_some_and(|h| h.accepted),
    )
}

/// Controller × (other axes) for one sub-task: β gained against the same run without it, and
/// the true β gained on the plant.
fn beta_table(cases: &[Case], sub_task: &str, first: bool) -> Table {
    let members: Vec<&Case> = cases
        .iter()
        .filter(|c| c.variant("sub_task") == Some(sub_task))
        .collect();
    let caption = if first {
        "β gained against the same run without a sub-task, as the controller computes β; in \
         brackets the true β gained over the run, on the plant's configuration; coloured by the \
         run's verdict (the same for every sub-task below)."
    } else {
        ""
    };
    pivot(
        &members,
        html_id(&format!("answer-sub-task-{sub_task}")),
        format!("Sub-task {sub_task}: β gained (true β gained), controller × friction"),
        caption.into(),
        |c, r| {
            format!(
                "{} ({})",
                fmt(beta_gained(c, cases), 4),
                fmt(r.metrics.sub_task.as_ref().map(|s| s.beta_true.gained), 4)
            )
        },
        |r| r.passed,
    )
}

/// One line per run of `members` for metric `k` of [`METRICS`], coloured by its controller.
fn controller_lines<'c>(members: &[&'c Case], k: usize, controllers: &ColourKey) -> Vec<Line<'c>> {
    members
        .iter()
        .filter_map(|c| {
            let s = c.series.as_ref()?;
            let controller = c.variant("controller").unwrap_or(&c.name);
            Some(Line {
                label: controller.to_string(),
                time: &s.time,
                values: &s.values[k],
                reference: false,
                colour: Some(controllers.colour(controller)),
            })
        })
        .collect()
}

/// One panel per column (see [`column_of`]) of `members`, with metric `k` of [`METRICS`] by
/// controller.
fn column_panels<'c>(members: &[&'c Case], k: usize, controllers: &ColourKey) -> Vec<Panel<'c>> {
    distinct(members, column_of)
        .into_iter()
        .map(|column| {
            let in_column: Vec<&Case> = members
                .iter()
                .copied()
                .filter(|c| column_of(c) == column)
                .collect();
            Panel {
                title: column,
                lines: controller_lines(&in_column, k, controllers),
            }
        })
        .collect()
}

/// Writes `grid` under `plots/<stem>` and adds it to `figures`.
fn push_grid(
    plots: &Path,
    stem: &str,
    grid: &SmallMultiples<'_>,
    figures: &mut Vec<PageFigure>,
) -> Result<(), String> {
    let files = write_small_multiples(grid, &plots.join(html_id(stem)))?;
    figures.push(PageFigure {
        title: grid.title.clone(),
        files,
    });
    Ok(())
}

/// For a matrix over controllers: ‖e_p‖ without a sub-task, one panel per friction law; then
/// per sub-task β and ‖e_p‖, one panel per friction law; the controllers in their colours.
fn controller_figures<'c>(
    plots: &Path,
    cases: &'c [Case],
    controllers: &ColourKey,
    figures: &mut Vec<PageFigure>,
) -> Result<(), String> {
    let legend: Vec<(String, crate::record::Rgb)> = controllers
        .entries()
        .map(|(n, c)| (n.to_string(), c))
        .collect();
    let panels = |members: &[&'c Case], k: usize| column_panels(members, k, controllers);
    let without: Vec<&Case> = cases.iter().filter(|c| without_sub_task(c)).collect();
    push_grid(
        plots,
        "ep-controllers",
        &SmallMultiples {
            title: "True ‖e_p‖ (m) by controller, one panel per friction law, no sub-task".into(),
            rows: vec![PanelRow {
                y_label: "true ‖e_p‖ (m)".into(),
                log_y: true,
                panels: panels(&without, 0),
            }],
            legend: legend.clone(),
        },
        figures,
    )?;
    for sub_task in variants_of(cases, "sub_task") {
        if sub_task == "none" {
            continue;
        }
        let members: Vec<&Case> = cases
            .iter()
            .filter(|c| c.variant("sub_task") == Some(sub_task.as_str()))
            .collect();
        push_grid(
            plots,
            &format!("sub-task-{sub_task}"),
            &SmallMultiples {
                title: format!(
                    "Sub-task {sub_task}: β and ‖e_p‖ by controller, one panel per friction law"
                ),
                rows: vec![
                    PanelRow {
                        y_label: "β".into(),
                        log_y: false,
                        panels: panels(&members, 2),
                    },
                    PanelRow {
                        y_label: "true ‖e_p‖ (m)".into(),
                        log_y: true,
                        panels: panels(&members, 0),
                    },
                ],
                legend: legend.clone(),
            },
            figures,
        )?;
    }
    Ok(())
}

/// For a suite without a controller axis: ‖e_p‖ of every run, per sub-task when there is that
/// axis; one plot while it has at most [`MAX_LINES`] runs, else panels of [`RUNS_PER_PANEL`].
fn plain_figures<'c>(
    plots: &Path,
    cases: &'c [Case],
    figures: &mut Vec<PageFigure>,
) -> Result<(), String> {
    for (group, members) in groups_by(cases, "sub_task") {
        let members: Vec<&Case> = members.into_iter().filter(|c| c.series.is_some()).collect();
        if members.is_empty() {
            continue;
        }
        let title = if group.is_empty() {
            "all runs".to_string()
        } else {
            format!("sub-task {group}")
        };
        let label = |c: &Case| {
            let label = label_without(c, &["sub_task"]);
            if label.is_empty() {
                c.name.clone()
            } else {
                label
            }
        };
        let lines = |runs: &[&'c Case]| ep_lines(runs, label);
        let stem = format!("ep-{}", if group.is_empty() { "all" } else { &group });
        if members.len() <= MAX_LINES {
            let figure = Figure {
                title: format!("‖e_p‖ (m), {title}"),
                y_label: "true ‖e_p‖ (m)".into(),
                log_y: true,
                lines: lines(&members),
            };
            let files = write_figure(&figure, &plots.join(html_id(&stem)))?;
            figures.push(PageFigure {
                title: figure.title,
                files,
            });
            continue;
        }
        let panels: Vec<Panel<'_>> = members
            .chunks(RUNS_PER_PANEL)
            .map(|runs| Panel {
                title: runs.iter().map(|c| label(c)).collect::<Vec<_>>().join(", "),
                lines: lines(runs),
            })
            .collect();
        let rows = panels
            .chunks(RUNS_PER_PANEL)
            .map(|row| PanelRow {
                y_label: "true ‖e_p‖ (m)".into(),
                log_y: true,
                panels: row.to_vec(),
            })
            .collect();
        push_grid(
            plots,
            &stem,
            &SmallMultiples {
                title: format!("‖e_p‖ (m), {title}, {RUNS_PER_PANEL} runs per panel"),
                rows,
                legend: Vec::new(),
            },
            figures,
        )?;
    }
    Ok(())
}

/// ‖e_p‖ of each of `runs`, labelled by `label`, in the figure's own colour sequence.
fn ep_lines<'c>(runs: &[&'c Case], label: impl Fn(&Case) -> String) -> Vec<Line<'c>> {
    runs.iter()
        .filter_map(|c| {
            let s = c.series.as_ref()?;
            Some(Line {
                label: label(c),
                time: &s.time,
                values: &s.values[0],
                reference: false,
                colour: None,
            })
        })
        .collect()
}

/// Per friction law, the controllers side by side with every sub-task.
fn controllers_by_friction(cases: &[Case], details: &mut Vec<Table>) {
    for (friction, members) in groups_by(cases, "friction") {
        let title = if friction.is_empty() {
            "Controllers, all runs".to_string()
        } else {
            format!("Controllers, friction {friction}")
        };
        details.push(Table {
            id: html_id(&format!("controllers-{friction}")),
            title,
            caption: String::new(),
            header: [
                "controller",
                "sub-task",
                "final-window max ‖e_p‖ (mm)",
                "final-window max ‖e_v‖",
                "RMS ‖e_p‖ (mm)",
                "torque use (N·m)",
                "min σ(J)",
                "β gained",
                "verdict",
            ]
            .map(str::to_string)
            .to_vec(),
            rows: members
                .iter()
                .map(|c| {
                    let mut row = vec![
                        Cell::text(c.variant("controller").unwrap_or("–")),
                        Cell::text(c.variant("sub_task").unwrap_or("–")),
                    ];
                    match &c.result {
                        Ok(report) => {
                            let m = &report.metrics;
                            row.extend([
                                Cell::text(format!("{:.3}", m.position_error.window_max * 1e3)),
                                Cell::text(format!("{:.2e}", m.orientation_error.window_max)),
                                Cell::text(format!("{:.3}", m.position_error.rms * 1e3)),
                                Cell::text(fmt(torque_use(c), 2)),
                                Cell::text(format!("{:.4}", m.min_sigma)),
                                Cell::text(fmt(beta_gained(c, cases), 4)),
                            ]);
                        }
                        Err(_) => row.extend((0..6).map(|_| Cell::text(""))),
                    }
                    row.push(verdict(c));
                    row
                })
                .collect(),
        });
    }
}

/// One table per sub-task variant, a row per value of the other axes.
fn sub_task_tables(cases: &[Case], details: &mut Vec<Table>) {
    let others = |c: &Case| label_without(c, &["sub_task"]);
    for (group, members) in groups_by(cases, "sub_task") {
        if members.is_empty() {
            continue;
        }
        let title = if group.is_empty() {
            "All runs".to_string()
        } else {
            format!("Sub-task {group}")
        };
        details.push(Table {
            id: html_id(&format!(
                "sub-task-{}",
                if group.is_empty() { "all" } else { &group }
            )),
            title,
            caption: String::new(),
            header: [
                "run",
                "RMS ‖e_p‖ (mm)",
                "final-window max ‖e_p‖ (mm)",
                "final β",
                "β gained vs no sub-task",
                "true β gained over the run",
                "self-motion stalls at (s)",
                "Lyapunov increases",
                "torque use (N·m)",
                "verdict",
            ]
            .map(str::to_string)
            .to_vec(),
            rows: members
                .iter()
                .map(|c| {
                    let label = if others(c).is_empty() {
                        c.name.clone()
                    } else {
                        others(c)
                    };
                    let mut row = vec![Cell::text(label)];
                    match &c.result {
                        Ok(report) => {
                            let m = &report.metrics;
                            row.extend([
                                Cell::text(format!("{:.3}", m.position_error.rms * 1e3)),
                                Cell::text(format!("{:.3}", m.position_error.window_max * 1e3)),
                                Cell::text(fmt(m.sub_task.as_ref().map(|s| s.beta_final), 4)),
                                Cell::text(fmt(beta_gained(c, cases), 4)),
                                Cell::text(fmt(m.sub_task.as_ref().map(|s| s.beta_true.gained), 4)),
                                Cell::text(fmt(c.series.as_ref().and_then(stall_time), 2)),
                                Cell::text(
                                    m.lyapunov.map_or_else(
                                        || "–".to_string(),
                                        |v| v.increases.to_string(),
                                    ),
                                ),
                                Cell::text(fmt(torque_use(c), 2)),
                            ]);
                        }
                        Err(_) => row.extend((0..8).map(|_| Cell::text(""))),
                    }
                    row.push(verdict(c));
                    row
                })
                .collect(),
        });
    }
}
