//! `link_inertia_scale`: multiplies each arm-carried body's rotational inertia about its centre
//! of mass (a change of shape), one draw per body. Positive factors keep a valid body.

use crate::mujoco::{Arm, Model};
use crate::scenario::{DrawRule, Draws, RandomizedQuantity};

pub struct LinkInertiaScale;

impl RandomizedQuantity for LinkInertiaScale {
    fn key(&self) -> &'static str {
        "link_inertia_scale"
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
        for (&b, &f) in bodies.iter().zip(&factors) {
            for x in &mut model.body_inertia_mut()[3 * b..3 * b + 3] {
                *x *= f;
            }
        }
        true
    }
}
