//! mjharness: validates adaptive task-space controllers of kinematically redundant arms against a
//! high-fidelity MuJoCo plant.
//!
//! Without the default `harness` feature only the controller side builds — [`config`],
//! [`robot`], [`trajectory`], [`control`] and [`plant`] — with neither libmujoco nor Rerun, for a
//! robot's own control loop.
//!
//! Layout: `mujoco` is the only module that touches the C API; [`robot`] is the controller's own
//! URDF-based model of the arm; [`plant`] says what a plant is, engine-free; [`sim`] joins plant
//! and controller through [`plant::Plant`] and [`control::Controller`].

#[cfg(feature = "harness")]
pub mod campaign;
#[cfg(feature = "harness")]
pub mod cli;
pub mod config;
pub mod control;
#[cfg(feature = "harness")]
pub mod models;
#[cfg(feature = "harness")]
pub mod mujoco;
pub mod plant;
#[cfg(feature = "harness")]
pub mod record;
#[cfg(feature = "harness")]
pub mod registry;
pub mod robot;
#[cfg(feature = "harness")]
pub mod scenario;
#[cfg(feature = "harness")]
pub mod sim;
pub mod trajectory;

/// The nalgebra mjharness is built with: its vectors and matrices are in the API (the
/// [`control::Controller`] trait, [`robot::Chain`]), so a user's crate may name them through this
/// re-export instead of a nalgebra dependency of the same version.
pub use nalgebra;
