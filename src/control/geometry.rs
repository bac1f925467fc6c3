//! Kinematic quantities at θ that one control tick shares: J, J⁺, N and J̇, with the
//! time derivatives of J⁺ and N applied to vectors.

use nalgebra::{DMatrix, DVector, Vector6};

use crate::robot::{
    Chain, Jacobian, Kinematics, PseudoInverse, SingularJacobian, null_space_projector,
    pseudo_inverse,
};

/// J, J⁺ (15), N = I − J⁺J (18) and J̇ at one state.
pub struct Geometry {
    pub kin: Kinematics<f64>,
    pub pinv: PseudoInverse<f64>,
    pub projector: DMatrix<f64>,
    pub j_dot: Jacobian<f64>,
}

impl Geometry {
    pub fn at(chain: &Chain, q: &[f64], qd: &[f64]) -> Result<Self, SingularJacobian> {
        let kin = chain.kinematics(q);
        let pinv = pseudo_inverse(&kin.jacobian)?;
        let projector = null_space_projector(&kin.jacobian, &pinv);
        let j_dot = kin.jacobian_derivative(qd);
        Ok(Self {
            kin,
            pinv,
            projector,
            j_dot,
        })
    }

    /// J̇⁺w = −J⁺(J̇(J⁺w)) + N J̇ᵀ(J⁺ᵀ(J⁺w)), from J̇⁺ = −J⁺J̇J⁺ + NJ̇ᵀ(JJᵀ)⁻¹ for J of full row
    /// rank, with (JJᵀ)⁻¹ = J⁺ᵀJ⁺.
    pub fn pinv_dot_times(&self, w: &Vector6<f64>) -> DVector<f64> {
        let y = &self.pinv * w;
        -(&self.pinv * (&self.j_dot * &y))
            + &self.projector * self.j_dot.tr_mul(&self.pinv.tr_mul(&y))
    }

    /// Ṅv = −J̇⁺(Jv) − J⁺(J̇v).
    pub fn projector_dot_times(&self, v: &DVector<f64>) -> DVector<f64> {
        let jv: Vector6<f64> = &self.kin.jacobian * v;
        -(self.pinv_dot_times(&jv) + &self.pinv * (&self.j_dot * v))
    }
}
