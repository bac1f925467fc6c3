//! The closed loop: plant and controller meet only here, through the [`Plant`] trait.

pub mod model_check;
pub mod plant;

pub use plant::{Plant, PlantError, SaturatedJoints};
