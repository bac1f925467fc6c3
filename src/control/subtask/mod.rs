//! The null-space sub-task controller (39)–(47).
//!
//! A sub-task is a "larger is better" measure β(θ) of the controller's own URDF model. With
//! y_a = exp(−αβ) (39) and J_s = ∂y_a/∂θ = −α y_a ∇βᵀ (41), the null-space input of (32) is
//! h = −k_s1 [J_s (I − J⁺J)]ᵀ y_a = k_s1 α y_a² N∇β (43): self-motion climbs β. u̇_d contains ḣ,
//! so ∇β and the Hessian-vector product ∇²β θ̇ are computed exactly, with hyper-dual numbers
//! (one evaluation of β per joint).

mod impact_force;
mod joint_limits;
mod manipulability;
mod posture;
mod potential_energy;
pub mod theorem2;

use nalgebra::{DVector, RealField, Vector3};
use num_dual::{Dual64, HyperDual64};

use super::geometry::Geometry;
use crate::robot::Chain;

pub use joint_limits::minimum_margin as joint_limit_margin;
pub use potential_energy::potential as potential_energy;

/// The measure a sub-task raises.
#[derive(Debug, Clone, PartialEq)]
pub enum Objective {
    /// Singularity avoidance: √det(JJᵀ).
    Manipulability,
    /// Joint-limit avoidance: normalised distance from mid-range.
    JointLimits,
    /// Impact-force bounding along a unit direction: uᵀJ_pM₀⁻¹J_pᵀu with the nominal M₀.
    ImpactForce {
        direction: Vector3<f64>,
        nominal: DVector<f64>,
    },
    /// Potential-energy bounding: P_max − P(θ) with the nominal masses (`nominal`, the URDF's φ).
    PotentialEnergy { p_max: f64, nominal: DVector<f64> },
    /// Posture preference: closeness to a preferred configuration.
    Posture { target: Vec<f64> },
}

impl Objective {
    pub fn name(&self) -> &'static str {
        match self {
            Self::Manipulability => "manipulability",
            Self::JointLimits => "joint-limits",
            Self::ImpactForce { .. } => "impact-force",
            Self::PotentialEnergy { .. } => "potential-energy",
            Self::Posture { .. } => "posture",
        }
    }

    /// β(θ), generic over the scalar so dual numbers give its derivatives.
    pub fn beta<T: RealField + Copy>(&self, chain: &Chain, q: &[T]) -> T {
        match self {
            Self::Manipulability => manipulability::beta(chain, q),
            Self::JointLimits => joint_limits::beta(chain, q),
            Self::ImpactForce { direction, nominal } => {
                impact_force::beta(chain, nominal, direction, q)
            }
            Self::PotentialEnergy { p_max, .. } => potential_energy::beta(chain, *p_max, q),
            Self::Posture { target } => posture::beta(chain, target, q),
        }
    }
}

impl Objective {
    /// β, ∇β and ∇²βθ̇ for any measure: β at θ + ε₁eᵢ + ε₂θ̇ with hyper-dual numbers, one
    /// evaluation per joint; ε₁ gives ∂ᵢβ and ε₁ε₂ gives (∇²βθ̇)ᵢ.
    pub fn hyper_dual_derivatives(&self, chain: &Chain, q: &[f64], qd: &[f64]) -> BetaDerivatives {
        let n = q.len();
        let mut gradient = DVector::zeros(n);
        let mut hessian_times_velocity = DVector::zeros(n);
        let mut beta = 0.0;
        let mut point: Vec<HyperDual64> = q
            .iter()
            .zip(qd)
            .map(|(&x, &v)| HyperDual64::new(x, 0.0, v, 0.0))
            .collect();
        for i in 0..n {
            point[i].eps1 = 1.0;
            let b = self.beta(chain, &point);
            point[i].eps1 = 0.0;
            beta = b.re;
            gradient[i] = b.eps1;
            hessian_times_velocity[i] = b.eps1eps2;
        }
        BetaDerivatives {
            beta,
            gradient,
            hessian_times_velocity,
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

/// A sub-task: its measure and the constants of (39), (43), (46), (47).
#[derive(Debug, Clone, PartialEq)]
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

    /// β, ∇β and ∇²βθ̇ exactly, by [`Objective::hyper_dual_derivatives`]. The potential energy
    /// has a cheaper exact form: ∇P = G(θ), the
    /// gravity torque (one Newton–Euler pass), and ∇²Pθ̇ = Ġ (one dual-number pass along θ̇).
    pub fn derivatives(&self, chain: &Chain, q: &[f64], qd: &[f64]) -> BetaDerivatives {
        if let Objective::Manipulability = self.objective
            && let Some(d) = manipulability::derivatives(chain, q, qd)
        {
            return d;
        }
        if let Objective::ImpactForce { direction, nominal } = &self.objective
            && let Some(d) = impact_force::derivatives(chain, nominal, direction, q, qd)
        {
            return d;
        }
        if let Objective::PotentialEnergy { p_max, nominal } = &self.objective {
            let along: Vec<Dual64> = q.iter().zip(qd).map(|(&x, &v)| Dual64::new(x, v)).collect();
            let g = chain.gravity_torque(&along, nominal);
            return BetaDerivatives {
                beta: potential_energy::beta(chain, *p_max, q),
                gradient: -g.map(|x| x.re),
                hessian_times_velocity: -g.map(|x| x.eps),
            };
        }
        self.objective.hyper_dual_derivatives(chain, q, qd)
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
        let d = self.derivatives(chain, q, qd);
        let qd = DVector::from_column_slice(qd);
        let y_a = (-self.alpha * d.beta).exp();
        let y_a_dot = -self.alpha * y_a * d.gradient.dot(&qd);
        let projected = &geometry.projector * &d.gradient;
        let scale = if self.active {
            self.gain * self.alpha
        } else {
            0.0
        };
        let h = &projected * (scale * y_a * y_a);
        let h_dot = if self.active {
            (&projected * (2.0 * y_a * y_a_dot)
                + (geometry.projector_dot_times(&d.gradient)
                    + &geometry.projector * &d.hessian_times_velocity)
                    * (y_a * y_a))
                * scale
        } else {
            DVector::zeros(q.len())
        };
        // J_s N = −α y_a (N∇β)ᵀ.
        let js_n_norm_sq = (self.alpha * y_a).powi(2) * projected.norm_squared();
        let disturbance = -self.alpha * y_a * d.gradient.dot(&(&qd - &h));
        SubTaskEvaluation {
            beta: d.beta,
            y_a,
            y_a_dot,
            h,
            h_dot,
            js_n_norm_sq,
            condition_46: js_n_norm_sq > self.delta_bar,
            disturbance,
        }
    }
}
