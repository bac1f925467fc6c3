//! Kinematic quantities at θ that one control tick shares: J, J⁺, N and J̇, with the
//! time derivatives of J⁺ and N applied to vectors.

use nalgebra::{DMatrix, DVector, DVectorViewMut, Vector6};

use crate::robot::{
    Chain, Jacobian, Kinematics, PseudoInverse, SingularJacobian, null_space_projector_into,
    per_joint, pseudo_inverse_into,
};

/// J, J⁺ (15), N = I − J⁺J (18) and J̇ at one state. [`Geometry::update`] refills it in place:
/// a tick that keeps one allocates nothing.
#[derive(Debug, Clone)]
pub struct Geometry {
    pub kin: Kinematics<f64>,
    pub pinv: PseudoInverse<f64>,
    pub projector: DMatrix<f64>,
    pub j_dot: Jacobian<f64>,
    /// (J⁺)ᵀ, as [`pseudo_inverse_into`] leaves it: its columns are J⁺'s rows, contiguous.
    scratch: Jacobian<f64>,
}

impl Geometry {
    /// The geometry at (θ, θ̇).
    pub fn at(chain: &Chain, q: &[f64], qd: &[f64]) -> Result<Self, SingularJacobian> {
        let mut geometry = Self::for_chain(chain);
        geometry.update(chain, q, qd)?;
        Ok(geometry)
    }

    /// Storage for `chain`, at its zero configuration (not yet a valid geometry).
    pub fn for_chain(chain: &Chain) -> Self {
        let n = chain.dof();
        Self {
            kin: chain.kinematics(&vec![0.0; n]),
            pinv: PseudoInverse::zeros(n),
            projector: DMatrix::zeros(n, n),
            j_dot: Jacobian::zeros(n),
            scratch: Jacobian::zeros(n),
        }
    }

    /// The geometry at (θ, θ̇), in place. On error J is that of θ; the rest is unspecified.
    pub fn update(&mut self, chain: &Chain, q: &[f64], qd: &[f64]) -> Result<(), SingularJacobian> {
        chain.kinematics_into(q, &mut self.kin);
        pseudo_inverse_into(&self.kin.jacobian, &mut self.pinv, &mut self.scratch)?;
        null_space_projector_into(&self.kin.jacobian, &self.scratch, &mut self.projector);
        self.kin.jacobian_derivative_into(qd, &mut self.j_dot);
        Ok(())
    }

    /// J̇⁺w = −J⁺(J̇(J⁺w)) + N J̇ᵀ(J⁺ᵀ(J⁺w)), from J̇⁺ = −J⁺J̇J⁺ + NJ̇ᵀ(JJᵀ)⁻¹ for J of full row
    /// rank, with (JJᵀ)⁻¹ = J⁺ᵀJ⁺.
    pub fn pinv_dot_times(&self, w: &Vector6<f64>) -> DVector<f64> {
        let mut out = DVector::zeros(self.pinv.nrows());
        self.add_pinv_dot_times(w, 1.0, &mut out);
        out
    }

    /// out += s · J̇⁺w ([`Geometry::pinv_dot_times`]), without allocating.
    pub fn add_pinv_dot_times(&self, w: &Vector6<f64>, s: f64, out: &mut DVector<f64>) {
        let n = self.pinv.nrows();
        let mut y_store = per_joint(0.0, n);
        let mut y = DVectorViewMut::from_slice(&mut y_store, n);
        y.gemv(1.0, &self.pinv, w, 0.0);
        let j_dot_y: Vector6<f64> = &self.j_dot * &y;
        let pinv_t_y: Vector6<f64> = self.pinv.tr_mul(&y);
        // y is free again: it takes J̇ᵀ(J⁺ᵀy).
        y.gemv_tr(1.0, &self.j_dot, &pinv_t_y, 0.0);
        out.gemv(-s, &self.pinv, &j_dot_y, 1.0);
        out.gemv(s, &self.projector, &y, 1.0);
    }

    /// Ṅv = −J̇⁺(Jv) − J⁺(J̇v).
    pub fn projector_dot_times(&self, v: &DVector<f64>) -> DVector<f64> {
        let mut out = DVector::zeros(v.len());
        self.add_projector_dot_times(v, 1.0, &mut out);
        out
    }

    /// out += s · Ṅv ([`Geometry::projector_dot_times`]), without allocating.
    pub fn add_projector_dot_times(&self, v: &DVector<f64>, s: f64, out: &mut DVector<f64>) {
        let jv: Vector6<f64> = &self.kin.jacobian * v;
        let j_dot_v: Vector6<f64> = &self.j_dot * v;
        self.add_pinv_dot_times(&jv, -s, out);
        out.gemv(-s, &self.pinv, &j_dot_v, 1.0);
    }
}
