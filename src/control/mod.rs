//! The adaptive task-space tracking controller of Tatlicioglu et al. (2005), (19)–(36), with the
//! corrected Λ. It sees only the joint state, the time, the desired trajectory and its own URDF
//! model ([`crate::robot::Chain`]).

mod gains;
mod tracking;

pub use gains::{Gains, LambdaConvention, UdDotMethod};
pub use tracking::{ControlError, NullSpaceInput, TickOutput, TrackingController, TrackingErrors};
