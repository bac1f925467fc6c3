//! mjharness: validates adaptive task-space controllers of kinematically redundant arms against a
//! high-fidelity MuJoCo plant.
//!
//! Layout: [`mujoco`] is the only module that touches the C API; [`robot`] is the controller's own
//! URDF-based model of the arm; [`sim`] joins plant and controller through [`sim::Plant`].

pub mod cli;
pub mod control;
pub mod models;
pub mod mujoco;
pub mod record;
pub mod robot;
pub mod scenario;
pub mod sim;
pub mod trajectory;
