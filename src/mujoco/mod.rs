//! The only module that touches MuJoCo's C API: bindings, safe `Model`/`Data` with RAII, the
//! process-wide error/warning handlers, and the [`MujocoPlant`] implementation of
//! [`crate::plant::Plant`].

mod arm;
mod data;
mod error;
mod ffi;
mod handlers;
mod info;
mod model;
mod plant;

pub use arm::{Arm, EndEffector, EndEffectorName, actuator_name, joint_name};
pub use data::Data;
pub use error::{DivergenceReason, MujocoError};
pub use info::ModelSummary;
pub use model::{GeomShape, Integrator, Model, ObjectKind};
pub use plant::{ActuatorMode, MujocoPlant, PlantOptions};

/// The MuJoCo library version linked at run time, e.g. "2.2.2".
pub fn version() -> String {
    // SAFETY: `mj_version` reads a constant.
    let v = unsafe { ffi::mj_version() };
    format!("{}.{}.{}", v / 100, (v / 10) % 10, v % 10)
}
