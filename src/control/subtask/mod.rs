//! The null-space sub-task controller (39)–(47).
//!
//! A sub-task is a "larger is better" measure β(θ) of the controller's own URDF model. With
//! y_a = exp(−αβ) (39) and J_s = ∂y_a/∂θ = −α y_a ∇βᵀ (41), the null-space input of (32) is
//! h = −k_s1 [J_s (I − J⁺J)]ᵀ y_a = k_s1 α y_a² N∇β (43): self-motion climbs β. u̇_d contains ḣ,
//! so ∇β and the Hessian-vector product ∇²β θ̇ are computed exactly, with hyper-dual numbers
//! (one evaluation of β per joint).

pub mod impact_force;
pub mod joint_limits;
pub mod manipulability;
pub mod posture;
pub mod potential_energy;
pub mod theorem2;

use std::any::Any;
use std::fmt;
use std::sync::Arc;

use nalgebra::{DVector, DVectorView};
/// The dual numbers β is evaluated in, for [`measure_beta!`](crate::measure_beta) in any crate.
pub use num_dual::{Dual64, HyperDual64};

use super::geometry::Geometry;
use crate::config::{KeyErrors, KindTable, ScenarioError};
pub use crate::robot::TrueArm;
use crate::robot::{Chain, Frames, PerJoint};

pub use joint_limits::minimum_margin as joint_limit_margin;
pub use potential_energy::potential as potential_energy;

/// A sub-task's measure β(θ) of the controller's URDF model: one file each here, registered as
/// a sub-task kind in [`crate::registry::Registry`]. β is evaluated in plain, dual and
/// hyper-dual numbers (its derivatives come from the last); a measure with a cheaper exact form
/// of ∇β and ∇²βθ̇ gives it in [`Measure::derivatives_into`].
pub trait Measure: fmt::Debug + Send + Sync + Any {
    /// The kind as scenarios name it.
    fn name(&self) -> &str;

    fn beta(&self, chain: &Chain, q: &[f64]) -> f64;
    fn beta_dual(&self, chain: &Chain, q: &[Dual64]) -> Dual64;
    fn beta_hyper_dual(&self, chain: &Chain, q: &[HyperDual64]) -> HyperDual64;

    /// β, ∇β and ∇²βθ̇ into `out` by a cheaper exact form (`frames` are the joint frames at
    /// `q`), allocating nothing in steady state; false: none applies here, and the hyper-dual
    /// evaluation is used.
    fn derivatives_into(
        &self,
        _chain: &Chain,
        _frames: &Frames<f64>,
        _q: &[f64],
        _qd: &[f64],
        _out: &mut BetaDerivatives,
    ) -> bool {
        false
    }

    /// β as the plant's truth defines it at its current state ([`TrueArm`]): what this β, from
    /// the nominal URDF model on `chain`, stands for.
    fn true_beta(&self, arm: &TrueArm, chain: &Chain) -> f64;

    /// For downcasting to the measure's own type.
    fn as_any(&self) -> &dyn Any;
}

/// Implements [`Measure`]'s three evaluations of β (and `as_any`) with one expression generic
/// over the scalar.
#[macro_export]
macro_rules! measure_beta {
    (|$self:ident, $chain:ident, $q:ident| $body:expr) => {
        fn beta(&$self, $chain: &$crate::robot::Chain, $q: &[f64]) -> f64 {
            $body
        }
        fn beta_dual(
            &$self,
            $chain: &$crate::robot::Chain,
            $q: &[$crate::control::subtask::Dual64],
        ) -> $crate::control::subtask::Dual64 {
            $body
        }
        fn beta_hyper_dual(
            &$self,
            $chain: &$crate::robot::Chain,
            $q: &[$crate::control::subtask::HyperDual64],
        ) -> $crate::control::subtask::HyperDual64 {
            $body
        }
        fn as_any(&self) -> &dyn std::any::Any {
            self
        }
    };
}

/// A sub-task measure as `[sub_task] kind` names it, with the check of its own keys of
/// `[sub_task]` (all but `kind`, `active`, `alpha`, `gain`, `delta_bar`, `delta_2` and
/// `theorem2_window`).
pub trait SubTaskKind: Send + Sync {
    fn name(&self) -> &str;

    fn check(&self, table: &mut KindTable<'_>) -> Result<Arc<dyn SubTaskConfig>, ScenarioError>;
}

/// A measure's checked keys, until the controller's chain is known.
pub trait SubTaskConfig: fmt::Debug + Send + Sync {
    /// The measure on `chain` (the URDF's, with the nominal armature), checked against it.
    fn objective(&self, chain: &Chain, errors: &dyn KeyErrors) -> Result<Objective, ScenarioError>;
}

/// The measure a sub-task raises.
#[derive(Clone)]
pub struct Objective(Arc<dyn Measure>);

impl fmt::Debug for Objective {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

/// The scalars β is evaluated in.
pub trait BetaScalar: Copy {
    fn beta(measure: &dyn Measure, chain: &Chain, q: &[Self]) -> Self;
}

impl BetaScalar for f64 {
    fn beta(measure: &dyn Measure, chain: &Chain, q: &[Self]) -> Self {
        measure.beta(chain, q)
    }
}

impl BetaScalar for Dual64 {
    fn beta(measure: &dyn Measure, chain: &Chain, q: &[Self]) -> Self {
        measure.beta_dual(chain, q)
    }
}

impl BetaScalar for HyperDual64 {
    fn beta(measure: &dyn Measure, chain: &Chain, q: &[Self]) -> Self {
        measure.beta_hyper_dual(chain, q)
    }
}

impl Objective {
    pub fn new(measure: impl Measure + 'static) -> Self {
        Self(Arc::new(measure))
    }

    pub fn name(&self) -> &str {
        self.0.name()
    }

    /// β(θ), in plain, dual or hyper-dual numbers.
    pub fn beta<T: BetaScalar>(&self, chain: &Chain, q: &[T]) -> T {
        T::beta(self.0.as_ref(), chain, q)
    }

    /// β on the plant's truth.
    pub fn true_beta(&self, arm: &TrueArm, chain: &Chain) -> f64 {
        self.0.true_beta(arm, chain)
    }

    /// The measure as its own type (`None` for another).
    pub fn measure<M: Measure>(&self) -> Option<&M> {
        self.0.as_any().downcast_ref::<M>()
    }

    /// β, ∇β and ∇²βθ̇ for any measure: β at θ + ε₁eᵢ + ε₂θ̇ with hyper-dual numbers, one
    /// evaluation per joint; ε₁ gives ∂ᵢβ and ε₁ε₂ gives (∇²βθ̇)ᵢ.
    pub fn hyper_dual_derivatives(&self, chain: &Chain, q: &[f64], qd: &[f64]) -> BetaDerivatives {
        let mut out = BetaDerivatives::zeros(q.len());
        self.hyper_dual_derivatives_into(chain, q, qd, &mut out);
        out
    }

    /// [`Objective::hyper_dual_derivatives`] into `out`; allocates nothing for a measure whose
    /// β allocates nothing (joint limits, posture).
    pub fn hyper_dual_derivatives_into(
        &self,
        chain: &Chain,
        q: &[f64],
        qd: &[f64],
        out: &mut BetaDerivatives,
    ) {
        let mut point: PerJoint<HyperDual64> = q
            .iter()
            .zip(qd)
            .map(|(&x, &v)| HyperDual64::new(x, 0.0, v, 0.0))
            .collect();
        for i in 0..q.len() {
            point[i].eps1 = 1.0;
            let b = self.0.beta_hyper_dual(chain, &point);
            point[i].eps1 = 0.0;
            out.beta = b.re;
            out.gradient[i] = b.eps1;
            out.hessian_times_velocity[i] = b.eps1eps2;
        }
    }
}

/// β with its gradient and ∇²β θ̇ at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct BetaDerivatives {
    pub beta: f64,
    pub gradient: DVector<f64>,
    /// ∇²β θ̇ = d(∇β)/dt.
    pub hessian_times_velocity: DVector<f64>,
}

impl BetaDerivatives {
    pub fn zeros(n: usize) -> Self {
        Self {
            beta: 0.0,
            gradient: DVector::zeros(n),
            hessian_times_velocity: DVector::zeros(n),
        }
    }

    /// β, and ∇β with ∇²βθ̇ from the gradient evaluated in dual numbers along θ̇.
    fn set(&mut self, beta: f64, gradient_along_velocity: &[Dual64]) {
        self.beta = beta;
        for (i, g) in gradient_along_velocity.iter().enumerate() {
            self.gradient[i] = g.re;
            self.hessian_times_velocity[i] = g.eps;
        }
    }
}

/// What a sub-task's evaluation keeps between ticks so that it allocates nothing.
#[derive(Debug, Clone)]
pub struct SubTaskWorkspace {
    derivatives: BetaDerivatives,
    /// N∇β.
    projected: DVector<f64>,
    scratch: DVector<f64>,
}

impl SubTaskWorkspace {
    pub fn new(n: usize) -> Self {
        Self {
            derivatives: BetaDerivatives::zeros(n),
            projected: DVector::zeros(n),
            scratch: DVector::zeros(n),
        }
    }
}

/// A sub-task: its measure and the constants of (39), (43), (46), (47).
#[derive(Debug, Clone)]
pub struct SubTask {
    pub objective: Objective,
    /// α of (39).
    pub alpha: f64,
    /// k_s1 of (43).
    pub gain: f64,
    /// δ̄ of (46): the lower bound ‖J_s N‖² must keep for Theorem 2.
    pub delta_bar: f64,
    /// δ₂ of (47).
    pub delta_2: f64,
    /// false: β is monitored, but h = 0 (a comparison run).
    pub active: bool,
}

/// Everything one tick computes for the sub-task.
#[derive(Debug, Clone, PartialEq)]
pub struct SubTaskEvaluation {
    pub beta: f64,
    /// y_a = exp(−αβ) (39).
    pub y_a: f64,
    /// ẏ_a = J_s θ̇.
    pub y_a_dot: f64,
    /// h of (43) and its time derivative.
    pub h: DVector<f64>,
    pub h_dot: DVector<f64>,
    /// ‖J_s (I − J⁺J)‖², compared with δ̄ in (46).
    pub js_n_norm_sq: f64,
    /// Whether (46) holds at this state.
    pub condition_46: bool,
    /// The part of ẏ_a that h does not control, J_s(θ̇ − Nh): the disturbance of Theorem 2.
    pub disturbance: f64,
}

impl SubTask {
    /// Whether k_s1 > 1/(δ̄δ₂), condition (47): γ = k_s1δ̄ − 1/δ₂ > 0 (see [`theorem2`]).
    pub fn condition_47(&self) -> bool {
        theorem2::decay_rate(self) > 0.0
    }

    /// β, ∇β and ∇²βθ̇ exactly, by [`Objective::hyper_dual_derivatives`], except where a
    /// measure has a cheaper exact form: manipulability and impact force differentiate their
    /// analytic gradients along θ̇ in dual numbers, and the potential energy has ∇P = G(θ), the
    /// gravity torque (one Newton–Euler pass), and ∇²Pθ̇ = Ġ (the same pass in dual numbers).
    pub fn derivatives(&self, chain: &Chain, q: &[f64], qd: &[f64]) -> BetaDerivatives {
        let mut ws = SubTaskWorkspace::new(q.len());
        self.derivatives_into(chain, &chain.frames(q), q, qd, &mut ws);
        ws.derivatives
    }

    /// [`SubTask::derivatives`] into `ws.derivatives`, without allocating; `frames` are the
    /// joint frames at `q`.
    fn derivatives_into(
        &self,
        chain: &Chain,
        frames: &Frames<f64>,
        q: &[f64],
        qd: &[f64],
        ws: &mut SubTaskWorkspace,
    ) {
        let out = &mut ws.derivatives;
        if !self.objective.0.derivatives_into(chain, frames, q, qd, out) {
            self.objective
                .hyper_dual_derivatives_into(chain, q, qd, out);
        }
    }

    /// y_a, h = k_s1 α y_a² N∇β (43) (zero when inactive) and ḣ = k_s1 α [2y_aẏ_a N∇β + y_a²(Ṅ∇β + N∇²βθ̇)], with
    /// ẏ_a = −α y_a ∇β·θ̇, plus the monitoring of (46).
    pub fn evaluate(
        &self,
        chain: &Chain,
        geometry: &Geometry,
        q: &[f64],
        qd: &[f64],
    ) -> SubTaskEvaluation {
        let mut out = SubTaskEvaluation::zeros(q.len());
        self.evaluate_into(
            chain,
            geometry,
            q,
            qd,
            &mut SubTaskWorkspace::new(q.len()),
            &mut out,
        );
        out
    }

    /// [`SubTask::evaluate`] into `out`, allocating nothing.
    pub fn evaluate_into(
        &self,
        chain: &Chain,
        geometry: &Geometry,
        q: &[f64],
        qd: &[f64],
        ws: &mut SubTaskWorkspace,
        out: &mut SubTaskEvaluation,
    ) {
        self.derivatives_into(chain, &geometry.kin.frames, q, qd, ws);
        let d = &ws.derivatives;
        let qd = DVectorView::from_slice(qd, qd.len());
        let y_a = (-self.alpha * d.beta).exp();
        let y_a_dot = -self.alpha * y_a * d.gradient.dot(&qd);
        let projected = &mut ws.projected;
        geometry.projector.mul_to(&d.gradient, projected);
        let scale = if self.active {
            self.gain * self.alpha
        } else {
            0.0
        };
        out.h.copy_from(projected);
        out.h *= scale * y_a * y_a;
        if self.active {
            // Ṅ∇β + N∇²βθ̇, then the whole bracket of ḣ.
            let bracket = &mut ws.scratch;
            geometry
                .projector
                .mul_to(&d.hessian_times_velocity, bracket);
            geometry.add_projector_dot_times(&d.gradient, 1.0, bracket);
            out.h_dot.copy_from(projected);
            out.h_dot *= 2.0 * y_a * y_a_dot;
            out.h_dot.axpy(y_a * y_a, bracket, 1.0);
            out.h_dot *= scale;
        } else {
            out.h_dot.fill(0.0);
        }
        // J_s N = −α y_a (N∇β)ᵀ.
        let js_n_norm_sq = (self.alpha * y_a).powi(2) * projected.norm_squared();
        ws.scratch.copy_from(&qd);
        ws.scratch -= &out.h;
        let disturbance = -self.alpha * y_a * d.gradient.dot(&ws.scratch);
        out.beta = d.beta;
        out.y_a = y_a;
        out.y_a_dot = y_a_dot;
        out.js_n_norm_sq = js_n_norm_sq;
        out.condition_46 = js_n_norm_sq > self.delta_bar;
        out.disturbance = disturbance;
    }
}

impl SubTaskEvaluation {
    /// An evaluation of n joints, to be filled by [`SubTask::evaluate_into`].
    pub fn zeros(n: usize) -> Self {
        Self {
            beta: 0.0,
            y_a: 0.0,
            y_a_dot: 0.0,
            h: DVector::zeros(n),
            h_dot: DVector::zeros(n),
            js_n_norm_sq: 0.0,
            condition_46: false,
            disturbance: 0.0,
        }
    }
}
