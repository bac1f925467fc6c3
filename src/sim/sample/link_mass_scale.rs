//! `link_mass_scale`: multiplies each arm-carried body's mass and its rotational inertia (a
//! denser body of the same shape), one draw per body.

use crate::mujoco::{Arm, Model};
use crate::scenario::{DrawRule, Draws, RandomizedQuantity};

pub struct LinkMassScale;

impl RandomizedQuantity for LinkMassScale {
    fn key(&self) -> &'static str {
        "link_mass_scale"
    }

    fn rule(&self) -> DrawRule {
        DrawRule::Factor
    }

    fn perturb_model(
        &self,
        model: &mut Model,
        _: &Arm,
        bodies: &[usize],
        draws: &mut Draws<'_>,
    ) -> bool {
        let factors = draws.take(bodies.len());
        for (&b, &s) in bodies.iter().zip(&factors) {
            model.body_mass_mut()[b] *= s;
            for x in &mut model.body_inertia_mut()[3 * b..3 * b + 3] {
                *x *= s;
            }
        }
        true
    }
}
