//! What a plant is, independent of any engine: the [`Plant`] trait the closed loop drives, its
//! errors and saturation report, and the friction laws a scenario may apply to the plant only.
//! `crate::mujoco` implements the trait; `crate::sim` drives it; neither imports the other.

pub mod friction;
mod traits;

pub use traits::{Plant, PlantError, SaturatedJoints};
