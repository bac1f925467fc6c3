//! MuJoCo's integrators by name: a leaf, which `engine.rs` (their codes on each engine) and
//! `model.rs` (setting one on a model) both see.

/// Numerical integrators of MuJoCo; which ones this build's engine has is
/// [`Integrator::all`] (2.2.2: Euler, RK4, implicit; 4.x adds implicitfast).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    Euler,
    Rk4,
    Implicit,
    ImplicitFast,
}

impl Integrator {
    /// The name, as MJCF's `integrator` attribute spells it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Euler => "Euler",
            Self::Rk4 => "RK4",
            Self::Implicit => "implicit",
            Self::ImplicitFast => "implicitfast",
        }
    }
}
