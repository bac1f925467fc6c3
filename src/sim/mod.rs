//! The closed loop: plant and controller meet only here, through the [`Plant`] trait, plus what
//! only the harness may know (the plant's true parameters, for the Lyapunov probe).

pub mod friction;
mod initial;
mod measurement;
pub mod metrics;
pub mod model_check;
pub mod plant;
mod run;
mod truth;

pub use plant::{Plant, PlantError, SaturatedJoints};
pub use run::{
    CriterionResult, Event, LOW_SIGMA, Observer, Run, RunEnd, RunReport, SetupError, TickSample,
    evaluate,
};
