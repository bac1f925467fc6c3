//! Potential-energy bounding: β = P_max − P(θ), P = Σ mᵢ g₀ z_cᵢ(θ) with the URDF's nominal
//! masses and centres of mass; ∇P = G(θ), the gravity torque.

use std::sync::Arc;

use nalgebra::{DVector, RealField};
use num_dual::Dual64;
use serde::Deserialize;
use toml::Spanned;

use super::{BetaDerivatives, Measure, Objective, SubTaskConfig, SubTaskKind, TrueArm};
use crate::config::{KeyErrors, KindTable, ScenarioError};
use crate::robot::spatial::{lift, lift_vector};
use crate::robot::{Chain, Frames, PerJoint};

/// `[sub_task] kind = "potential-energy"`, with `p_max`: P_max, J.
pub struct PotentialEnergyKind;

/// The checked P_max, before the chain's nominal model is known.
#[derive(Debug, Clone, PartialEq)]
struct PotentialEnergyConfig {
    p_max: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPotentialEnergy {
    p_max: Option<Spanned<f64>>,
}

impl SubTaskKind for PotentialEnergyKind {
    fn name(&self) -> &str {
        "potential-energy"
    }

    fn check(&self, table: &mut KindTable<'_>) -> Result<Arc<dyn SubTaskConfig>, ScenarioError> {
        let raw: RawPotentialEnergy = table.parse()?;
        let Some(p) = raw.p_max else {
            return Err(table.error(
                table.selector_span(),
                "sub_task.p_max",
                "is required for kind = \"potential-energy\"",
            ));
        };
        let p_max = *p.get_ref();
        if !p_max.is_finite() {
            return Err(table.error(p.span(), "sub_task.p_max", "must be finite"));
        }
        Ok(Arc::new(PotentialEnergyConfig { p_max }))
    }
}

impl SubTaskConfig for PotentialEnergyConfig {
    fn objective(&self, chain: &Chain, _: &dyn KeyErrors) -> Result<Objective, ScenarioError> {
        Ok(Objective::new(PotentialEnergy {
            p_max: self.p_max,
            nominal: chain.nominal_parameters(),
        }))
    }
}

/// The measure: P_max − P(θ) with the nominal φ `nominal`.
#[derive(Debug, Clone, PartialEq)]
pub struct PotentialEnergy {
    pub p_max: f64,
    pub nominal: DVector<f64>,
}

impl Measure for PotentialEnergy {
    fn name(&self) -> &str {
        "potential-energy"
    }

    crate::measure_beta!(|self, chain, q| beta(chain, self.p_max, q));

    /// ∇P = G(θ), the gravity torque (one Newton–Euler pass), and ∇²Pθ̇ = Ġ (the same pass in
    /// dual numbers along θ̇).
    fn derivatives_into(
        &self,
        chain: &Chain,
        frames: &Frames<f64>,
        _: &[f64],
        qd: &[f64],
        out: &mut BetaDerivatives,
    ) -> bool {
        let mut along = PerJoint::new();
        chain.link_rotations_along_into(&frames.link_rotations, qd, &mut along);
        let mut g: PerJoint<Dual64> = qd.iter().map(|_| Dual64::from_re(0.0)).collect();
        chain.gravity_torque_at(&along, &self.nominal, &mut g);
        out.beta = self.p_max - potential_at(chain, frames);
        for (i, g) in g.iter().enumerate() {
            out.gradient[i] = -g.re;
            out.hessian_times_velocity[i] = -g.eps;
        }
        true
    }

    /// P_max minus the plant's potential energy (its masses and gravity, every body an arm
    /// joint moves).
    fn true_beta(&self, arm: &TrueArm, _: &Chain) -> f64 {
        self.p_max - arm.potential
    }
}

/// P(θ) = −Σ mᵢ g·p_cᵢ(θ) (= Σ mᵢ g₀ z_cᵢ for gravity (0, 0, −g₀)).
pub fn potential<T: RealField + Copy>(chain: &Chain, q: &[T]) -> T {
    let mut kin = Frames::empty();
    chain.frames_into(q, &mut kin);
    potential_at(chain, &kin)
}

/// P at the configuration whose joint frames are `kin` (a tick's own frames, not recomputed).
pub fn potential_at<T: RealField + Copy>(chain: &Chain, kin: &Frames<T>) -> T {
    let g = lift_vector::<T>(&chain.gravity());
    (0..chain.dof()).fold(T::zero(), |acc, i| {
        let link = chain.link_inertia(i);
        let com = kin.origins[i] + kin.rotations[i] * lift_vector::<T>(&link.com);
        acc - g.dot(&com) * lift(link.mass)
    })
}

pub fn beta<T: RealField + Copy>(chain: &Chain, p_max: f64, q: &[T]) -> T {
    lift::<T>(p_max) - potential(chain, q)
}
