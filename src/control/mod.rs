//! The adaptive task-space tracking controller of Tatlicioglu et al. (2005), (19)–(36), with the
//! corrected Λ. It sees only the joint state, the time, the desired trajectory and its own URDF
//! model ([`crate::robot::Chain`]).

mod gains;
mod geometry;
pub mod subtask;
mod tracking;

pub use gains::{Gains, LambdaConvention, UdDotMethod};
pub use geometry::Geometry;
pub use subtask::{Objective, SubTask, SubTaskEvaluation};
pub use tracking::{ControlError, TickOutput, TrackingController, TrackingErrors};
