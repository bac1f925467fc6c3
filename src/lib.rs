//! mjharness: validates adaptive task-space controllers of kinematically redundant arms against a
//! high-fidelity MuJoCo plant.
//!
//! Layout: [`mujoco`] is the only module that touches the C API; [`robot`] is the controller's own
//! URDF-based model of the arm; [`plant`] says what a plant is, engine-free; [`sim`] joins plant
//! and controller through [`plant::Plant`] and [`control::Controller`].

pub mod campaign;
pub mod cli;
pub mod config;
pub mod control;
pub mod models;
pub mod mujoco;
pub mod plant;
pub mod record;
pub mod registry;
pub mod robot;
pub mod scenario;
pub mod sim;
pub mod trajectory;

/// The nalgebra mjharness is built with: its vectors and matrices are in the API (the
/// [`control::Controller`] trait, [`robot::Chain`]), so a user's crate may name them through this
/// re-export instead of a nalgebra dependency of the same version.
pub use nalgebra;
