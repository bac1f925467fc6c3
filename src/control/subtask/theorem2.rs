//! Theorem 2 checked sample by sample: the bound (45) on |y_a| over a window, and only where its
//! hypotheses (46) and (47) held.
//!
//! With h = −k_s1 (J_sN)ᵀ y_a (43), ẏ_a = J_s θ̇ = −k_s1‖J_sN‖² y_a + d with d = J_s(θ̇ − Nh),
//! whatever drives θ̇. While ‖J_sN‖² > δ̄ (46), and with |y_a d| ≤ y_a²/δ₂ + δ₂d²/4 (Young),
//! d(½y_a²)/dt ≤ −γ y_a² + ε with γ = k_s1δ̄ − 1/δ₂ and ε = δ₂d̄²/4, d̄ ≥ |d|. γ > 0 is exactly
//! (47), k_s1 > 1/(δ̄δ₂), and then for t ≥ t₀
//!
//! y_a²(t) ≤ y_a²(t₀) e^{−2γ(t − t₀)} + ε/γ                                            (45)
//!
//! The ultimate bound is √(ε/γ) = d̄ √(δ₂ / (4(k_s1δ̄δ₂ − 1))), smallest for δ₂ = 2/(k_s1δ̄), where
//! it is d̄/(k_s1δ̄). The check uses the running d̄ = max |d| over [t₀, t], so each sample's bound
//! is known when the sample is.
//!
//! What the check can show: with d̄ measured on the run itself, (45) follows from (46) by
//! Grönwall's inequality for any trajectory whatever, so a violation can only come from what
//! happens between ticks (the sampling), never from the controller. The bound says something
//! only when it is below 1 (0 < y_a ≤ 1 always) and below y_a at the window's start
//! (`informative`); it is reached within a few decay times 1/(2γ).
//!
//! (46) is a hypothesis about the run, not a consequence: ‖J_sN‖² = α²y_a²‖N∇β‖², so it can hold
//! only while y_a > √δ̄ / (α‖N∇β‖), and it fails as β reaches a self-motion maximum (N∇β → 0) —
//! as the sub-task succeeds. The report says so instead of printing a bound.

use serde::Serialize;

use super::{SubTask, SubTaskEvaluation};

/// γ of (45) for a sub-task: k_s1δ̄ − 1/δ₂, positive exactly when (47) holds.
pub fn decay_rate(task: &SubTask) -> f64 {
    task.gain * task.delta_bar - 1.0 / task.delta_2
}

/// δ₂ = 2/(k_s1δ̄): the δ₂ that makes Theorem 2's ultimate bound smallest, d̄/(k_s1δ̄); with it
/// (47) holds for any gain.
pub fn optimal_delta_2(gain: f64, delta_bar: f64) -> f64 {
    2.0 / (gain * delta_bar)
}

/// What Theorem 2 says about a run, over its window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Theorem2Report {
    /// (46) held on every tick of the window, (47) held and the sub-task acted.
    pub applies: bool,
    /// Why it applies or not, in words.
    pub reason: String,
    /// [t₀, t₁], s.
    pub window: [f64; 2],
    /// γ = k_s1δ̄ − 1/δ₂.
    pub gamma: f64,
    /// The ultimate bound √(ε/γ) on |y_a| with the window's d̄, when the theorem applies.
    pub bound: Option<f64>,
    /// The same √(ε/γ), under the name the README uses.
    pub ultimate_bound: Option<f64>,
    /// Whether the bound says anything: below 1 (y_a never exceeds 1) and below y_a at the
    /// window's start.
    pub informative: bool,
    /// 1/(2γ), s: the time (45)'s transient takes to shrink by e; beside the window's length.
    pub decay_time: Option<f64>,
    pub window_length: f64,
    /// δ₂ is 2/(k_s1δ̄) (the default), so (47) holds by that choice, not by the gains.
    pub delta_2_default: bool,
    /// d̄: the largest |J_s(θ̇ − Nh)| in the window.
    pub max_disturbance: f64,
    pub observed_max_y_a: f64,
    /// Smallest (bound of (45)) − |y_a| over the window's ticks, while the theorem applied.
    pub min_margin: Option<f64>,
    /// Ticks where |y_a| exceeded (45) while the theorem applied. With d̄ from the run this can
    /// only catch the sampling between ticks (see the module's notes).
    pub violations: usize,
    /// Ticks of the window, those where (46) failed, and the smallest ‖J_sN‖² there (the
    /// largest δ̄ the window satisfies).
    pub ticks: usize,
    pub condition_46_failed_ticks: usize,
    pub min_js_n_norm_sq: Option<f64>,
}

/// Added to every reason: what a zero count of violations does and does not show.
const WHAT_IT_SHOWS: &str = "with d̄ measured on this run, (45) follows from (46) by Grönwall's \
     inequality for any trajectory, so `violations` can only catch the sampling between ticks";

/// Follows a run's sub-task through the window of Theorem 2.
#[derive(Debug, Clone)]
pub struct Theorem2Monitor {
    window: [f64; 2],
    gamma: f64,
    delta_bar: f64,
    delta_2: f64,
    /// δ₂ = 2/(k_s1δ̄): (47) holds by the choice of δ₂.
    delta_2_optimal: bool,
    alpha: f64,
    active: bool,
    /// n − 6: without redundancy the sub-task cannot act.
    redundancy: usize,
    start: Option<(f64, f64)>,
    max_disturbance: f64,
    observed_max_y_a: f64,
    ticks: usize,
    failed_46: usize,
    /// At the tick with the smallest ‖J_sN‖² in the window: (‖J_sN‖², y_a, ‖N∇β‖).
    weakest: Option<(f64, f64, f64)>,
    min_margin: Option<f64>,
    violations: usize,
}

/// Samples within this of the window's edges belong to it.
const EDGE: f64 = 1e-9;

impl Theorem2Monitor {
    /// The monitor of `task` on an arm with `redundancy` = n − 6 over `window`.
    pub fn new(task: &SubTask, redundancy: usize, window: [f64; 2]) -> Self {
        Self {
            window,
            gamma: decay_rate(task),
            delta_bar: task.delta_bar,
            delta_2: task.delta_2,
            delta_2_optimal: task.delta_2 == optimal_delta_2(task.gain, task.delta_bar),
            alpha: task.alpha,
            active: task.active,
            redundancy,
            start: None,
            max_disturbance: 0.0,
            observed_max_y_a: 0.0,
            ticks: 0,
            failed_46: 0,
            weakest: None,
            min_margin: None,
            violations: 0,
        }
    }

    /// The bound of (45) at `t` with the running d̄.
    fn bound_at(&self, t: f64) -> Option<f64> {
        let (t0, y0) = self.start?;
        (self.gamma > 0.0).then(|| {
            let epsilon = 0.25 * self.delta_2 * self.max_disturbance * self.max_disturbance;
            (y0 * y0 * (-2.0 * self.gamma * (t - t0)).exp() + epsilon / self.gamma).sqrt()
        })
    }

    /// Whether the theorem has applied on every tick of the window so far.
    fn applies_so_far(&self) -> bool {
        self.active && self.redundancy > 0 && self.gamma > 0.0 && self.failed_46 == 0
    }

    /// Adds a tick; returns (45)'s margin, bound − |y_a|, while the theorem applies in the window.
    pub fn add(&mut self, t: f64, e: &SubTaskEvaluation) -> Option<f64> {
        if t < self.window[0] - EDGE || t > self.window[1] + EDGE {
            return None;
        }
        self.start.get_or_insert((t, e.y_a));
        self.ticks += 1;
        self.failed_46 += usize::from(!e.condition_46);
        self.max_disturbance = self.max_disturbance.max(e.disturbance.abs());
        self.observed_max_y_a = self.observed_max_y_a.max(e.y_a.abs());
        if self.weakest.is_none_or(|(w, _, _)| e.js_n_norm_sq < w) {
            let projected = if e.y_a > 0.0 {
                e.js_n_norm_sq.sqrt() / (self.alpha * e.y_a)
            } else {
                0.0
            };
            self.weakest = Some((e.js_n_norm_sq, e.y_a, projected));
        }
        if !self.applies_so_far() {
            return None;
        }
        let margin = self.bound_at(t)? - e.y_a.abs();
        if margin < 0.0 {
            self.violations += 1;
        }
        self.min_margin = Some(self.min_margin.map_or(margin, |m| m.min(margin)));
        Some(margin)
    }

    pub fn finish(&self) -> Theorem2Report {
        let applies = self.applies_so_far() && self.ticks > 0;
        let reason = if self.redundancy == 0 {
            "the arm has no redundancy (n = 6): I − J⁺J = 0, so the sub-task cannot act".into()
        } else if !self.active {
            "the sub-task is monitored only (h = 0): Theorem 2 is about the sub-task acting".into()
        } else if self.gamma <= 0.0 {
            format!(
                "(47) fails: k_s1 ≤ 1/(δ̄δ₂) = {:.3e} (γ = k_s1δ̄ − 1/δ₂ = {:.3e})",
                1.0 / (self.delta_bar * self.delta_2),
                self.gamma
            )
        } else if self.ticks == 0 {
            "the run has no tick in the window".into()
        } else if self.failed_46 > 0 {
            let (js_n, y_a, projected) = self.weakest.unwrap_or_default();
            format!(
                "(46) fails on {} of {} ticks in the window: ‖J_sN‖² fell to {js_n:.3e} ≤ δ̄ = {:.1e} \
                 (y_a = {y_a:.3e}, ‖N∇β‖ = {projected:.3e}). ‖J_sN‖² = α²y_a²‖N∇β‖², so (46) holds \
                 only while y_a > √δ̄/(α‖N∇β‖): it fails as β approaches a self-motion maximum, \
                 i.e. as the sub-task succeeds",
                self.failed_46, self.ticks, self.delta_bar
            )
        } else {
            let by_choice = if self.delta_2_optimal {
                " by the choice δ₂ = 2/(k_s1δ̄), as it does for any gain"
            } else {
                ""
            };
            format!(
                "(46) held on all {} ticks of the window and (47) holds{by_choice} (γ = {:.3e}); \
                 {WHAT_IT_SHOWS}",
                self.ticks, self.gamma
            )
        };
        let bound = applies.then(|| {
            (0.25 * self.delta_2 * self.max_disturbance * self.max_disturbance / self.gamma).sqrt()
        });
        let y_a_at_start = self.start.map_or(f64::NAN, |(_, y)| y.abs());
        let informative = bound.is_some_and(|b| b < 1.0 && b < y_a_at_start);
        Theorem2Report {
            applies,
            reason,
            window: self.window,
            gamma: self.gamma,
            bound,
            ultimate_bound: bound,
            informative,
            decay_time: (self.gamma > 0.0).then(|| 0.5 / self.gamma),
            window_length: self.window[1] - self.window[0],
            delta_2_default: self.delta_2_optimal,
            max_disturbance: self.max_disturbance,
            observed_max_y_a: self.observed_max_y_a,
            min_margin: if applies { self.min_margin } else { None },
            violations: self.violations,
            ticks: self.ticks,
            condition_46_failed_ticks: self.failed_46,
            min_js_n_norm_sq: self.weakest.map(|(w, _, _)| w),
        }
    }
}
