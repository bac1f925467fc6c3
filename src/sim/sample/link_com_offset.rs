//! `link_com_offset`: added to each arm-carried body's centre of mass (its own frame), m, one
//! draw per component.

use crate::mujoco::{Arm, Model};
use crate::scenario::{Draws, RandomizedQuantity};

pub struct LinkComOffset;

impl RandomizedQuantity for LinkComOffset {
    fn key(&self) -> &'static str {
        "link_com_offset"
    }

    fn perturb_model(
        &self,
        model: &mut Model,
        _: &Arm,
        bodies: &[usize],
        draws: &mut Draws<'_>,
    ) -> bool {
        let offsets = draws.take(3 * bodies.len());
        for (&b, d) in bodies.iter().zip(offsets.chunks_exact(3)) {
            for (x, d) in model.body_ipos_mut()[3 * b..3 * b + 3].iter_mut().zip(d) {
                *x += d;
            }
        }
        true
    }
}
