//! Impact-force bounding along a unit direction u: β = uᵀ J_p M₀⁻¹ J_pᵀ u, the inverse of the
//! effective mass the arm presents along u (Walker 1994; Khatib 1995). M₀ is the mass matrix of
//! the URDF's nominal inertias: larger β, a lighter arm along u, a smaller impact force.

use std::fmt;
use std::sync::{Arc, Mutex};

use nalgebra::{Cholesky, DMatrix, DVector, RealField, Vector3};
use num_dual::Dual64;
use serde::Deserialize;
use toml::Spanned;

use super::{BetaDerivatives, Measure, Objective, SubTaskConfig, SubTaskKind, TrueArm};
use crate::config::{KeyErrors, KindTable, ScenarioError};
use crate::robot::spatial::lift_vector;
use crate::robot::{Chain, Frames, PerJoint, per_joint};

/// `[sub_task] kind = "impact-force"`, with `direction`: the unit direction u (base frame).
pub struct ImpactForceKind;

/// The checked direction, before the chain's nominal model is known.
#[derive(Debug, Clone, PartialEq)]
struct ImpactForceConfig {
    direction: Vector3<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawImpactForce {
    direction: Option<Spanned<Vec<f64>>>,
}

impl SubTaskKind for ImpactForceKind {
    fn name(&self) -> &str {
        "impact-force"
    }

    fn check(&self, table: &mut KindTable<'_>) -> Result<Arc<dyn SubTaskConfig>, ScenarioError> {
        let raw: RawImpactForce = table.parse()?;
        let Some(d) = raw.direction else {
            return Err(table.error(
                table.selector_span(),
                "sub_task.direction",
                "is required for kind = \"impact-force\"",
            ));
        };
        let v = table.vector3("sub_task.direction", &d)?;
        if v.norm() < 1e-9 {
            return Err(table.error(d.span(), "sub_task.direction", "must be non-zero"));
        }
        Ok(Arc::new(ImpactForceConfig {
            direction: v.normalize(),
        }))
    }
}

impl SubTaskConfig for ImpactForceConfig {
    fn objective(&self, chain: &Chain, _: &dyn KeyErrors) -> Result<Objective, ScenarioError> {
        Ok(Objective::new(ImpactForce::new(
            self.direction,
            chain.nominal_parameters(),
        )))
    }
}

/// The measure: along `direction`, with the nominal φ `nominal`.
pub struct ImpactForce {
    pub direction: Vector3<f64>,
    pub nominal: DVector<f64>,
    /// The derivatives' storage, made at the first evaluation.
    workspace: Mutex<Option<ImpactForceWorkspace>>,
}

impl ImpactForce {
    pub fn new(direction: Vector3<f64>, nominal: DVector<f64>) -> Self {
        Self {
            direction,
            nominal,
            workspace: Mutex::new(None),
        }
    }
}

impl fmt::Debug for ImpactForce {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ImpactForce")
            .field("direction", &self.direction)
            .field("nominal", &self.nominal)
            .finish()
    }
}

impl Measure for ImpactForce {
    fn name(&self) -> &str {
        "impact-force"
    }

    crate::measure_beta!(|self, chain, q| beta(chain, &self.nominal, &self.direction, q));

    fn derivatives_into(
        &self,
        chain: &Chain,
        frames: &Frames<f64>,
        q: &[f64],
        qd: &[f64],
        out: &mut BetaDerivatives,
    ) -> bool {
        let mut workspace = self
            .workspace
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let workspace = workspace.get_or_insert_with(|| ImpactForceWorkspace::new(q.len()));
        derivatives_into(
            chain,
            &self.nominal,
            &self.direction,
            frames,
            q,
            qd,
            workspace,
            out,
        )
    }

    /// uᵀJ_pM⁻¹J_pᵀu with MuJoCo's mass matrix of the arm's dofs (armature included) and its
    /// Jacobian.
    fn true_beta(&self, arm: &TrueArm, _: &Chain) -> f64 {
        let jtu = arm.jacobian.rows(0, 3).tr_mul(&self.direction);
        match arm.mass.clone().cholesky() {
            Some(c) => jtu.dot(&c.solve(&jtu)),
            None => f64::NAN,
        }
    }
}

pub fn beta<T: RealField + Copy>(
    chain: &Chain,
    nominal: &DVector<f64>,
    direction: &Vector3<f64>,
    q: &[T],
) -> T {
    let kin = chain.kinematics(q);
    let u = lift_vector::<T>(direction);
    let jp = kin.jacobian.fixed_rows::<3>(0);
    let jtu: DVector<T> = jp.tr_mul(&u);
    let m = chain.mass_matrix(q, nominal);
    match m.cholesky() {
        Some(c) => jtu.dot(&c.solve(&jtu)),
        None => T::zero(),
    }
}

/// The storage β's derivatives need: M₀, x = M₀⁻¹J_pᵀu and ẋ.
#[derive(Debug, Clone)]
pub struct ImpactForceWorkspace {
    mass: DMatrix<f64>,
    x: DVector<f64>,
    x_dot: DVector<f64>,
}

impl ImpactForceWorkspace {
    pub fn new(n: usize) -> Self {
        Self {
            mass: DMatrix::zeros(n, n),
            x: DVector::zeros(n),
            x_dot: DVector::zeros(n),
        }
    }
}

/// β, ∇β and ∇²βθ̇ into `out`; false if M₀ is not positive definite. Allocates nothing once
/// `ws` has its shapes (a failed factorisation drops M₀'s storage).
///
/// With w = J_pᵀu and x = M₀⁻¹w, β = wᵀx and
/// ∂β/∂θᵢ = 2(∂J_p/∂θᵢ x)·u − xᵀ(∂M₀/∂θᵢ)x, where
/// * ∂J_p/∂θᵢ x = zᵢ × Aᵢ + Bᵢ × (zᵢ × (p − oᵢ)), with Aᵢ = Σ_{c≥i} x_c z_c × (p − o_c) and
///   Bᵢ = Σ_{c<i} x_c z_c (column c of ∂J_p/∂θᵢ is zᵢ × (z_c × (p − o_c)) for i ≤ c and
///   z_c × (zᵢ × (p − oᵢ)) for i > c), and
/// * ½xᵀ(∂M₀/∂θᵢ)x is the kinetic-energy gradient at velocity x
///   ([`Chain::kinetic_energy_gradient_into`], O(n)).
///
/// ∇²βθ̇ is the derivative of that gradient along θ̇: the gradient is evaluated in dual numbers
/// at θ + εθ̇, with x + εẋ from ẋ = M₀⁻¹(ẇ − Ṁ₀x) (Ṁ₀x by one dual-number pass of M₀x), so M₀
/// is formed and factorised once, in plain numbers, at the tick's link rotations. The frames at
/// θ + εθ̇ come in closed form from the tick's `frames` ([`Chain::frames_along_into`]: no dual
/// sines, cosines or matrix products), and the two dual-number passes (M₀x, the gradient) share
/// their link rotations.
#[allow(clippy::too_many_arguments)]
pub fn derivatives_into(
    chain: &Chain,
    nominal: &DVector<f64>,
    direction: &Vector3<f64>,
    frames: &Frames<f64>,
    q: &[f64],
    qd: &[f64],
    ws: &mut ImpactForceWorkspace,
    out: &mut BetaDerivatives,
) -> bool {
    type D = Dual64;
    let n = q.len();
    let mut kin = Frames::empty();
    chain.frames_along_into(frames, qd, &mut kin);
    let u = lift_vector::<D>(direction);
    // w = J_pᵀu and ẇ.
    let linear: PerJoint<Vector3<D>> = (0..n).map(|i| kin.jacobian_column(i).0).collect();
    let w: PerJoint<D> = linear.iter().map(|column| column.dot(&u)).collect();
    chain.mass_matrix_at(&frames.link_rotations, nominal, &mut ws.mass);
    let mass = std::mem::replace(&mut ws.mass, DMatrix::zeros(0, 0));
    let Some(cholesky) = Cholesky::new(mass) else {
        return false;
    };
    for (x, w) in ws.x.iter_mut().zip(&w) {
        *x = w.re;
    }
    cholesky.solve_mut(&mut ws.x);
    // Ṁ₀x: M₀(θ + εθ̇)x, differentiated in ε.
    let x_fixed: PerJoint<D> = ws.x.iter().map(|&v| D::from_re(v)).collect();
    let mut m_x = x_fixed.clone();
    chain.mass_times_at(&kin.link_rotations, &x_fixed, nominal, &mut m_x);
    for ((x_dot, w), m_x) in ws.x_dot.iter_mut().zip(&w).zip(&m_x) {
        *x_dot = w.eps - m_x.eps;
    }
    cholesky.solve_mut(&mut ws.x_dot);
    ws.mass = cholesky.unpack_dirty();
    let x: PerJoint<D> =
        ws.x.iter()
            .zip(&ws.x_dot)
            .map(|(&v, &v_dot)| D::new(v, v_dot))
            .collect();
    let beta = w.iter().zip(&ws.x).map(|(w, x)| w.re * x).sum();

    let mut gradient = x.clone();
    chain.kinetic_energy_gradient_at(&kin.link_rotations, &x, nominal, &mut gradient);
    // Aᵢ, from the tip down; Bᵢ accumulates on the way up.
    let mut suffix = per_joint(Vector3::<D>::zeros(), n + 1);
    for c in (0..n).rev() {
        suffix[c] = suffix[c + 1] + linear[c] * x[c];
    }
    let two = D::from_re(2.0);
    let mut prefix = Vector3::<D>::zeros();
    for (i, g) in gradient.iter_mut().enumerate() {
        let zi = kin.axes[i];
        let dj_x = zi.cross(&suffix[i]) + prefix.cross(&zi.cross(&kin.lever(i)));
        *g = two * dj_x.dot(&u) - two * *g;
        prefix += zi * x[i];
    }
    out.set(beta, &gradient);
    true
}
