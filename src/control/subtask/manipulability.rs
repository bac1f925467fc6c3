//! Singularity avoidance: Yoshikawa's manipulability β = √det(JJᵀ).

use nalgebra::{Matrix6, RealField, Vector3, Vector6};
use num_dual::Dual64;

use serde::Deserialize;

use super::{BetaDerivatives, Measure, Objective, SubTaskConfig, SubTaskKind, TrueArm};
use crate::config::{KeyErrors, KindTable, ScenarioError};
use crate::robot::{Chain, Frames, PerJoint};

/// `[sub_task] kind = "manipulability"` (no keys of its own).
pub struct ManipulabilityKind;

/// The measure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Manipulability;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct NoKeys {}

impl SubTaskKind for ManipulabilityKind {
    fn name(&self) -> &str {
        "manipulability"
    }

    fn check(
        &self,
        table: &mut KindTable<'_>,
    ) -> Result<std::sync::Arc<dyn SubTaskConfig>, ScenarioError> {
        let NoKeys {} = table.parse()?;
        Ok(std::sync::Arc::new(Manipulability))
    }
}

impl SubTaskConfig for Manipulability {
    fn objective(&self, _: &Chain, _: &dyn KeyErrors) -> Result<Objective, ScenarioError> {
        Ok(Objective::new(*self))
    }
}

impl Measure for Manipulability {
    fn name(&self) -> &str {
        "manipulability"
    }

    crate::measure_beta!(|self, chain, q| beta(chain, q));

    fn derivatives_into(
        &self,
        chain: &Chain,
        frames: &Frames<f64>,
        _: &[f64],
        qd: &[f64],
        out: &mut BetaDerivatives,
    ) -> bool {
        derivatives_into(chain, frames, qd, out)
    }

    /// √det(JJᵀ) with MuJoCo's Jacobian.
    fn true_beta(&self, arm: &TrueArm, _: &Chain) -> f64 {
        (&arm.jacobian * arm.jacobian.transpose())
            .determinant()
            .max(0.0)
            .sqrt()
    }
}

/// β = √det(JJᵀ) = Π Lᵢᵢ for the Cholesky factor L of JJᵀ (0 at a singularity).
pub fn beta<T: RealField + Copy>(chain: &Chain, q: &[T]) -> T {
    let j = chain.kinematics(q).jacobian;
    let jjt: Matrix6<T> = &j * j.transpose();
    match jjt.cholesky() {
        Some(c) => {
            let l = c.l_dirty();
            (0..6).fold(T::one(), |acc, i| acc * l[(i, i)])
        }
        None => T::zero(),
    }
}

/// Column c of J as one 6-vector.
fn column<T: RealField + Copy>(frames: &Frames<T>, c: usize) -> Vector6<T> {
    let (l, a) = frames.jacobian_column(c);
    Vector6::new(l.x, l.y, l.z, a.x, a.y, a.z)
}

/// β and ∇β analytically: ∂β/∂θᵢ = β ⟨W, ∂J/∂θᵢ⟩ with W = (JJᵀ)⁻¹J (from ∂ log det A =
/// tr(A⁻¹∂A)), with the geometric Jacobian's own derivative, column c of ∂J/∂θᵢ being
/// [zᵢ × (z_c × l_c); zᵢ × z_c] for i ≤ c and [z_c × (zᵢ × lᵢ); 0] for i > c (l_c = p − o_c).
/// With a·(b × c) = b·(c × a) the double sum over (i, c) collapses to one pass:
/// ⟨W, ∂J/∂θᵢ⟩ = zᵢ·Sᵢ + (zᵢ × lᵢ)·Pᵢ, with the suffix sums Sᵢ = Σ_{c≥i} (z_c × l_c) × w_c +
/// z_c × ω_c and the prefix sums Pᵢ = Σ_{c<i} w_c × z_c (w_c, ω_c: the linear and angular
/// parts of W's column c). `kin` are the joint frames; `gradient` gets ∇β (n entries); `None`
/// at a singularity. Allocates nothing.
fn beta_and_gradient<T: RealField + Copy>(kin: &Frames<T>, gradient: &mut [T]) -> Option<T> {
    let n = gradient.len();
    let columns: PerJoint<Vector6<T>> = (0..n).map(|c| column(kin, c)).collect();
    let jjt: Matrix6<T> = columns
        .iter()
        .fold(Matrix6::zeros(), |acc, c| acc + c * c.transpose());
    let cholesky = jjt.cholesky()?;
    let l = cholesky.l_dirty();
    let beta = (0..6).fold(T::one(), |acc, i| acc * l[(i, i)]);
    // (JJᵀ)⁻¹J, column by column, split into its linear and angular parts.
    let weights: PerJoint<(Vector3<T>, Vector3<T>)> = columns
        .iter()
        .map(|c| {
            let w = cholesky.solve(c);
            (
                Vector3::new(w[0], w[1], w[2]),
                Vector3::new(w[3], w[4], w[5]),
            )
        })
        .collect();
    let mut suffix = Vector3::zeros();
    for c in (0..n).rev() {
        let (linear, angular) = &weights[c];
        let (jc_linear, z) = kin.jacobian_column(c);
        suffix += jc_linear.cross(linear) + z.cross(angular);
        gradient[c] = kin.axes[c].dot(&suffix);
    }
    let mut prefix = Vector3::zeros();
    for (i, g) in gradient.iter_mut().enumerate() {
        let (ji_linear, z) = kin.jacobian_column(i);
        *g = (*g + ji_linear.dot(&prefix)) * beta;
        prefix += weights[i].0.cross(&z);
    }
    Some(beta)
}

/// β, ∇β and ∇²βθ̇ into `out`, in one dual-number evaluation of the analytic gradient along θ̇
/// (on the frames at θ + εθ̇ from those at θ, `frames`); false at a singularity.
pub fn derivatives_into(
    chain: &Chain,
    frames: &Frames<f64>,
    qd: &[f64],
    out: &mut BetaDerivatives,
) -> bool {
    let mut along = Frames::empty();
    chain.frames_along_into(frames, qd, &mut along);
    let mut gradient: PerJoint<Dual64> = qd.iter().map(|_| Dual64::from_re(0.0)).collect();
    let Some(beta) = beta_and_gradient(&along, &mut gradient) else {
        return false;
    };
    out.set(beta.re, &gradient);
    true
}
