//! How a run ended, what it logged as events, and its report against the criteria.

use serde::Serialize;

use super::hardware::HardwareReport;
use super::metrics::Metrics;
use super::tick_time::TickTime;
use crate::control::AutoGains;
use crate::scenario::Criteria;

pub use super::events::Event;

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum RunEnd {
    Completed,
    Diverged { time: f64, reason: String },
    Singular { time: f64, reason: String },
    Interrupted { time: f64 },
}

impl RunEnd {
    pub fn describe(&self) -> String {
        match self {
            Self::Completed => "completed".into(),
            Self::Diverged { time, reason } => format!("diverged at t = {time:.4} s: {reason}"),
            Self::Singular { time, reason } => format!("stopped at t = {time:.4} s: {reason}"),
            Self::Interrupted { time } => format!("interrupted at t = {time:.4} s"),
        }
    }
}

/// One criterion against its threshold.
#[derive(Debug, Clone, Serialize)]
pub struct CriterionResult {
    pub name: String,
    pub value: f64,
    pub threshold: f64,
    /// "at most" (value ≤ threshold) or "at least".
    pub bound: &'static str,
    pub passed: bool,
    /// When the criterion first failed, s, where that is known.
    pub at: Option<f64>,
    /// What a failure means, where the harness can say.
    pub note: Option<String>,
    /// Why there is no value to judge (the value is then NaN, `null` in JSON): "not reached: the
    /// run stopped at t = … s" for a window the run never got to.
    pub reason: Option<String>,
}

impl CriterionResult {
    fn at_most(name: &str, value: f64, threshold: f64) -> Self {
        Self {
            name: name.to_string(),
            value,
            threshold,
            bound: "at most",
            passed: value.is_finite() && value <= threshold,
            at: None,
            note: None,
            reason: None,
        }
    }

    fn at_least(name: &str, value: f64, threshold: f64) -> Self {
        Self {
            bound: "at least",
            passed: value.is_finite() && value >= threshold,
            ..Self::at_most(name, value, threshold)
        }
    }

    /// "value (limit threshold)", with the time and the note when there are any; the reason
    /// instead of a value that does not exist.
    pub fn describe(&self) -> String {
        let value = match &self.reason {
            Some(reason) => reason.clone(),
            None => format!("{:.4e}", self.value),
        };
        let mut text = format!(
            "{}: {value} ({} {:.4e})",
            self.name, self.bound, self.threshold
        );
        if let Some(t) = self.at {
            text.push_str(&format!(", first at t = {t:.3} s"));
        }
        if let Some(note) = &self.note {
            text.push_str(&format!("; {note}"));
        }
        text
    }
}

/// The outcome of a run.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    pub scenario: String,
    pub end: RunEnd,
    pub metrics: Metrics,
    pub criteria: Vec<CriterionResult>,
    pub passed: bool,
    /// Distance of the start pose from the trajectory's, m and rad.
    pub initial_position_error: f64,
    pub initial_orientation_error: f64,
    pub wall_time: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
    /// The controller's kind ("adaptive", "osc", …).
    pub controller: String,
    /// φ̂ at the end (for a law that adapts it), and the plant's true φ (for the summary; the
    /// controller never saw it).
    pub final_phi_hat: Option<Vec<f64>>,
    pub true_phi: Vec<f64>,
    /// Joint angles at the start and at the end.
    pub initial_q: Vec<f64>,
    pub final_q: Vec<f64>,
    /// The law's sampled-data figures at the start, on the plant's mass matrix (which the run
    /// is refused on) and on its nominal model (see `sim::sampled_data`).
    pub sampled_data: Option<super::sampled_data::SampledDataFigures>,
    /// The task pre-flight's kinematic roll-out (see `sim::preflight`).
    pub preflight: super::preflight::Preflight,
    /// The gains `gains = "auto"` chose (`None`: the scenario gave them).
    pub auto_gains: Option<AutoGains>,
    /// Warnings given at set-up (a sampled-data check overridden by `--force`).
    pub warnings: Vec<String>,
    /// The run against the real robot's interface (`[hardware]`).
    pub hardware: Option<HardwareReport>,
    /// The law's compute time per tick on this machine.
    pub tick_time: Option<TickTime>,
    /// The scenario's thresholds the criteria were judged against (`track` among them).
    pub thresholds: Criteria,
    /// On a FAIL explained by counterfactuals: each unmodelled effect present, removed in turn,
    /// and what the run did without it (see `sim::attribution`); empty otherwise.
    pub attribution: Vec<Attribution>,
}

impl RunReport {
    /// "PASS" or "FAIL", and for a monitoring run (`track = false`) what its PASS means.
    pub fn verdict(&self) -> String {
        match (self.passed, self.thresholds.track) {
            (true, true) => "PASS".into(),
            (false, _) => "FAIL".into(),
            (true, false) => "PASS (a monitoring run, [criteria] track = false: judged on its \
                              health alone, not on tracking)"
                .into(),
        }
    }
}

/// The final-window limits on the plant's true end effector (MuJoCo's pose), never the
/// controller's view of it, which a wrong model or a sensor bias can make look perfect; a window
/// the run never reached is said so, and a failure while a joint sat on its limit names it.
fn tracking_criteria(
    criteria: &Criteria,
    m: &Metrics,
    joint_names: &[String],
) -> Vec<CriterionResult> {
    let mut out: Vec<CriterionResult> = [
        (
            "final-window max ‖e_p‖ (m)",
            m.position_error.window_max,
            criteria.max_final_position_error,
        ),
        (
            "final-window max ‖e_v‖",
            m.orientation_error.window_max,
            criteria.max_final_orientation_error,
        ),
    ]
    .into_iter()
    .filter_map(|(name, value, limit)| limit.map(|l| CriterionResult::at_most(name, value, l)))
    .collect();
    for c in out.iter_mut().filter(|c| c.value.is_nan()) {
        c.reason = Some(format!(
            "not reached: the run stopped at t = {:.4} s, before the final window from \
             t = {:.4} s",
            m.simulated_time,
            m.planned_duration - m.final_window
        ));
    }
    let limits = &m.joint_limits;
    if let (Some(joint), Some(first)) = (limits.worst_joint, limits.first_at) {
        let note = format!(
            "{} (#{}) sat on its limit on {:.1} % of the ticks (a joint first reached one at \
             t = {first:.3} s): the arm could not follow there",
            joint_names.get(joint).map_or("joint", String::as_str),
            joint + 1,
            100.0 * limits.fraction_per_joint[joint]
        );
        for c in out.iter_mut().filter(|c| !c.passed) {
            c.note = Some(note.clone());
        }
    }
    out
}

/// The scenario's criteria against the metrics of a run that ended as `end`.
pub fn evaluate(
    criteria: &Criteria,
    m: &Metrics,
    end: &RunEnd,
    has_sub_task: bool,
    hardware: Option<&HardwareReport>,
    joint_names: &[String],
) -> Vec<CriterionResult> {
    let mut out = tracking_criteria(criteria, m, joint_names);
    if let Some(h) = hardware {
        out.push(hardware_criterion(h));
    }
    let mut at_most = |name: &str, value: f64, threshold: Option<f64>| {
        if let Some(threshold) = threshold {
            out.push(CriterionResult::at_most(name, value, threshold));
        }
    };
    at_most(
        "saturated tick fraction",
        m.saturation_any,
        criteria.max_saturation,
    );
    at_most(
        "largest |τ| / URDF effort",
        m.effort.worst_ratio,
        criteria.max_effort_ratio,
    );
    if let Some(lyapunov) = &m.lyapunov {
        at_most(
            "largest relative Lyapunov increase ΔV/V",
            lyapunov.max_increase,
            criteria.max_lyapunov_increase,
        );
    }
    let mut sigma =
        CriterionResult::at_least("min σ(J) (Remark 1)", m.min_sigma, criteria.min_sigma);
    sigma.at = m.sigma_below_min_at;
    if !sigma.passed {
        sigma.note = sigma_advice(m, end, has_sub_task);
    }
    out.push(sigma);
    if let Some(st) = &m.sub_task {
        if let Some(threshold) = criteria.min_final_beta {
            out.push(CriterionResult::at_least(
                "final β",
                st.beta_final,
                threshold,
            ));
        }
        if let Some(threshold) = criteria.min_beta_gain {
            out.push(CriterionResult::at_least(
                "β gained over the run",
                st.beta_final - st.beta_initial,
                threshold,
            ));
        }
    }
    out
}

/// Whether the real robot would have accepted the run: the largest ratio to a limit whose breach
/// stops it, at most 1; a failure says where it would have stopped.
fn hardware_criterion(h: &HardwareReport) -> CriterionResult {
    let name = format!(
        "largest ratio to {}'s stopping limits",
        h.profile.as_deref().unwrap_or("the [hardware]")
    );
    let mut c = CriterionResult::at_most(&name, h.worst_stopping_ratio(), 1.0);
    c.passed = h.accepted;
    if let Some(stop) = &h.stop {
        c.at = Some(stop.first_t);
    }
    if !h.accepted {
        c.note = Some(h.describe());
    }
    c
}

/// Why σ_min fell, as far as the run shows: the uncontrolled self-motion only when the loop was
/// tracking until then (it completed, and it was not saturated on most ticks from before σ
/// fell); a run that saturated from the start or diverged lost the loop, not the null space.
fn sigma_advice(m: &Metrics, end: &RunEnd, has_sub_task: bool) -> Option<String> {
    let fell_at = m.sigma_below_min_at.unwrap_or(f64::INFINITY);
    if let Some(saturated) = m
        .saturation_started_at
        .filter(|&t| t <= fell_at && m.saturation_any > 0.5)
    {
        return Some(format!(
            "the torques saturated from t = {saturated:.3} s, before σ_min fell: the loop had \
             stopped tracking, so this is not the self-motion (check the gains against the \
             control rate)"
        ));
    }
    if !matches!(end, RunEnd::Completed) {
        return Some(format!(
            "the run did not complete ({}): σ_min fell with it",
            end.describe()
        ));
    }
    (!has_sub_task).then(|| {
        "no sub-task: the self-motion is uncontrolled and drifts; a [sub_task] (kind = \
         \"posture\" or \"manipulability\") keeps the arm away from singular poses"
            .into()
    })
}

/// One counterfactual run: the effect removed, and what the run then did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Attribution {
    /// What was removed, e.g. "the plant's Coulomb friction (frictionloss)".
    pub effect: String,
    pub passed: bool,
    /// The judged final-window max ‖e_p‖ (m) and ‖e_v‖ of the run without it (NaN: not reached).
    pub position_error: f64,
    pub orientation_error: f64,
    /// How that run ended ("completed", or why not), or why it could not be set up.
    pub end: String,
}
