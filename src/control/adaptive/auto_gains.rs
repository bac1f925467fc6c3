//! `[controller] gains = "auto"`: K_r, K₁ = K₂ and Γ of the adaptive law derived from what the
//! controller knows — the URDF's nominal model at the start configuration (nominal armature
//! included), the control period and the desired motion — so that the sampled-data check holds
//! with margin on arms the shipped Panda gains were not tuned for.
//!
//! Three loops, each placed relative to the one inside it. The figure bound is
//! [`SAMPLED_DATA_TARGET`] (a quarter of the forward-Euler limit: each tick then halves the
//! fastest mode), or less above 1 kHz: no mode is made faster than [`MAX_INNER_RATE`], so a
//! faster rate buys a finer hold, not stiffer gains.
//!
//! 1. **K_r** (29): with the regressor term cancelling the rest, the nominal arm's filtered error
//!    obeys M̂ ṙ = −K_r r. K_r = c·diag(M̂(θ₀)) makes every joint equally fast up to the coupling
//!    of M̂, and c puts the fastest mode, dt·λ_max(M̂⁻¹K_r), at the bound.
//! 2. **K₁ = K₂ = k** (32): the task error decays at k, which the inner loop must outrun:
//!    k = λ_min(J M̂⁻¹K_r J⁺)/[`SEPARATION`] (the inner modes the task sees), at most
//!    [`MAX_TASK_RATE`] or twice the trajectory's own rate when that is faster. A k below twice
//!    the trajectory's rate cannot follow it: refused, saying what would help.
//! 3. **Γ** (30): with Y frozen, the adaptation acts on r like a spring,
//!    M̂ r̈ + K_r ṙ + Y Γ Yᵀ r ≈ 0, and while r follows it quasi-statically a parameter error of
//!    kind κ decays at Γ_κ times its *reach* (the mean of Σᵢ Yᵢⱼ²/K_r,ᵢ). Y is evaluated along a
//!    kinematic roll-out of u_d from θ₀, which is where the trajectory's speed enters.
//!    - Γ_κ ∝ the mean square of the kind's nominal parameters: with φ̂(0) = 0 every parameter
//!      error then holds an equal share of V(0).
//!    - The common factor is the largest at which every mode of the frozen loop keeps a damping
//!      ratio of [`MIN_DAMPING_RATIO`] and its second-order figure stays within the bound.
//!    - Viscous friction is raised, where needed, to converge at least at the trajectory's rate.
//!      Its column is u_d itself, small at arm speeds, so the equal share alone leaves it slow
//!      (0.08 1/s on the Panda's circle), and an unadapted viscous torque does not fade while
//!      the arm keeps moving: it left the default circle's final window at 0.53 mm and 2.4e-3, a
//!      FAIL. Raising inertia or armature the same way did not help (docs/own-robot.md).
//!    - If the raised Γ breaks the frozen loop's bounds, all of Γ is scaled down until it holds.

use nalgebra::{Complex, DMatrix, DVector, Rotation3, UnitQuaternion, Vector6};
use serde::Serialize;
use std::fmt;

use super::gains::GammaByKind;
use crate::control::Geometry;
use crate::control::sampled_data::{
    SAMPLED_DATA_LIMIT, ZERO_MODE, first_order_figure, second_order_state, worst_mode_figure,
};
use crate::robot::Chain;
use crate::robot::eigen::complex_eigenvalues;
use crate::robot::parameters::PARAMS_PER_JOINT;
use crate::trajectory::Trajectory;

/// The sampled-data figure dt·λ_max(M̂⁻¹K_r) the gains are placed at.
pub const SAMPLED_DATA_TARGET: f64 = SAMPLED_DATA_LIMIT / 4.0;
/// The fastest inner mode λ_max(M̂⁻¹K_r), 1/s: the target figure at 1 kHz.
pub const MAX_INNER_RATE: f64 = 500.0;
/// λ_min(M̂⁻¹K_r) / k: how much faster the slowest inner mode is than the task loop.
pub const SEPARATION: f64 = 5.0;
/// The task loop's rate k, 1/s, unless the trajectory is faster: the shipped Panda's K₁ = K₂.
pub const MAX_TASK_RATE: f64 = 10.0;
/// The least damping ratio of the frozen adaptive loop's modes.
pub const MIN_DAMPING_RATIO: f64 = 0.05;
/// Roll-out step, s, and the most samples it takes: the roll-out covers the first
/// `ROLLOUT_STEP · ROLLOUT_SAMPLES` = 20 s of a longer run (a few periods of any shipped task),
/// its forward-Euler step stable (at most half of 1/k).
const ROLLOUT_STEP: f64 = 0.005;
const ROLLOUT_SAMPLES: usize = 4000;
/// A kind whose reach is below this fraction of the most reached kind's counts as unexcited
/// (a hold leaves θ̇ and θ̈ at zero, and with them the viscous and armature columns).
const UNEXCITED: f64 = 1e-4;

/// The derived gains and the figures they were placed by.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AutoGains {
    /// K₁ = K₂ = k·I, 1/s.
    pub k: f64,
    pub kr: Vec<f64>,
    pub gamma: GammaByKind,
    /// dt·λ_max(M̂⁻¹K_r) at the start.
    pub sampled_data_figure: f64,
    /// The slowest inner mode the task sees, λ_min(J M̂⁻¹K_r J⁺), 1/s.
    pub inner_slowest: f64,
    /// The fastest inner mode, λ_max(M̂⁻¹K_r), 1/s.
    pub inner_fastest: f64,
    /// The trajectory's rate max‖ẍ_d‖/max‖ẋ_d‖ (position and rotation, the larger), 1/s.
    pub trajectory_rate: f64,
    /// λ_max(K_r⁻¹ mean(Y Γ Yᵀ)), 1/s: the fastest rate at which the adaptation takes up a
    /// torque error while r follows it quasi-statically.
    pub adaptation_rate: f64,
    /// Γ_viscous times the viscous columns' reach, 1/s: how fast the viscous estimate converges
    /// (near 0 when the motion leaves it unexcited).
    pub viscous_rate: f64,
}

/// Why no gains could be derived.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AutoGainsError {
    #[error("the nominal mass matrix at the start is not positive definite")]
    MassMatrix,
    #[error(
        "the trajectory moves at {trajectory_rate:.3} 1/s, but the task loop can only be made \
         {k:.3} 1/s fast (it must be at least twice the trajectory's): with K_r ∝ diag(M̂) the \
         slowest inner mode the task sees is {inner_slowest:.3} 1/s when the fastest is \
         {inner_fastest:.1} 1/s{}; give the rotor inertia the real arm has ([controller] \
         nominal_armature: an MJCF without armature models an arm with bare links), slow the \
         trajectory, or give [controller.gains]",
        if *rate_bound { " (the most this control rate allows: raise [controller] rate)" } else { "" }
    )]
    TooSlow {
        k: f64,
        trajectory_rate: f64,
        inner_slowest: f64,
        inner_fastest: f64,
        /// The fastest mode is held below [`MAX_INNER_RATE`] by the control rate.
        rate_bound: bool,
    },
    #[error(
        "with K_r ∝ diag(M̂) an inner mode the task sees does not decay: λ_min of J M̂⁻¹K_r J⁺ \
         is {0:.3e} (a mode that grows, or stands, at the start); give [controller.gains]"
    )]
    InnerNotDecaying(f64),
    #[error("the roll-out of the trajectory met a singular Jacobian at t = {0:.3} s")]
    Singular(f64),
    #[error(
        "the nominal model gives a loop matrix with a non-finite entry (check the URDF's \
         inertias and [controller] nominal_armature)"
    )]
    NonFinite,
    #[error(
        "no adaptation gain keeps the frozen adaptive loop damped (damping ≥ {MIN_DAMPING_RATIO}) \
         within the sampled-data bound at this rate, down to e⁻³⁰ times the nominal Γ: give \
         [controller.gains]"
    )]
    NoAdaptation,
}

/// The gains for `chain` (nominal armature included) starting at `q0`, ticking every `dt`, to
/// follow `trajectory` for `horizon` seconds.
pub fn derive(
    chain: &Chain,
    q0: &[f64],
    dt: f64,
    trajectory: &Trajectory,
    horizon: f64,
) -> Result<AutoGains, AutoGainsError> {
    let n = chain.dof();
    let nominal = chain.nominal_parameters();
    let mass = chain.mass_matrix(q0, &nominal);
    let cholesky = mass.clone().cholesky().ok_or(AutoGainsError::MassMatrix)?;
    let figure_bound = SAMPLED_DATA_TARGET.min(MAX_INNER_RATE * dt);

    // 1. K_r = c·diag(M̂), its fastest mode at the figure bound.
    let diagonal = DMatrix::from_diagonal(&mass.diagonal());
    let fastest = figure_bound / dt;
    let scale = fastest / rate_bounds(&cholesky.solve(&diagonal))?.1;
    let kr: Vec<f64> = mass.diagonal().iter().map(|m| scale * m).collect();
    let gain = DMatrix::from_diagonal(&DVector::from_vec(kr.clone()));

    // 2. k below the inner loop as the task sees it: a task-velocity error v = J r decays by
    //    v̇ = −J M̂⁻¹K_r J⁺ v; self-motion modes do not delay the task.
    let geometry =
        Geometry::at(chain, q0, &vec![0.0; n]).map_err(|_| AutoGainsError::Singular(0.0))?;
    let task_inner = &geometry.kin.jacobian * cholesky.solve(&gain) * &geometry.pinv;
    let inner_slowest = rate_bounds(&DMatrix::from_iterator(6, 6, task_inner.iter().copied()))?.0;
    // A mode that does not decay has no rate: the task loop cannot be placed below it.
    if inner_slowest <= 0.0 {
        return Err(AutoGainsError::InnerNotDecaying(inner_slowest));
    }
    let trajectory_rate = trajectory_rate(trajectory, horizon);
    let k = (inner_slowest / SEPARATION).min(MAX_TASK_RATE.max(2.0 * trajectory_rate));
    if k < 2.0 * trajectory_rate {
        return Err(AutoGainsError::TooSlow {
            k,
            trajectory_rate,
            inner_slowest,
            inner_fastest: fastest,
            rate_bound: fastest < MAX_INNER_RATE * (1.0 - 1e-9),
        });
    }

    // 3. Γ: each parameter an equal share of V(0), as large as the frozen loop allows; viscous
    //    friction at least as fast as the motion.
    let motion = roll_out(chain, q0, trajectory, horizon, k)?;
    let excitation = excitation(chain, &motion, &kr);
    let acceptable = |gamma: [f64; 5]| {
        let stiffness = excitation.spring(gamma);
        second_order_state(&mass, &gain, &stiffness).is_some_and(|a| {
            complex_eigenvalues(&a).is_some_and(|modes| {
                least_damping(modes.as_slice()) >= MIN_DAMPING_RATIO
                    // K_r alone puts the fastest mode on the bound: rounding may not fail it.
                    && worst_mode_figure(modes.as_slice(), dt) <= figure_bound * (1.0 + 1e-9)
            })
        })
    };
    let scaled = |gamma: [f64; 5], f: f64| gamma.map(|g| g * f);
    let factor = largest_factor(|f| acceptable(scaled(excitation.nominal, f)))
        .ok_or(AutoGainsError::NoAdaptation)?;
    let mut gamma = scaled(excitation.nominal, factor);
    let most_reached = excitation.reach.iter().copied().fold(0.0, f64::max);
    let viscous_reach = excitation.reach[VISCOUS];
    if viscous_reach > UNEXCITED * most_reached {
        gamma[VISCOUS] = gamma[VISCOUS].max(trajectory_rate / viscous_reach);
    }
    if !acceptable(gamma) {
        gamma = scaled(
            gamma,
            largest_factor(|f| f <= 1.0 && acceptable(scaled(gamma, f)))
                .ok_or(AutoGainsError::NoAdaptation)?,
        );
    }
    let spring = excitation.spring(gamma);
    let kr_cholesky = gain.clone().cholesky().ok_or(AutoGainsError::MassMatrix)?;
    Ok(AutoGains {
        k,
        sampled_data_figure: first_order_figure(&mass, &gain, dt),
        kr,
        gamma: by_kind(gamma),
        inner_slowest,
        inner_fastest: fastest,
        trajectory_rate,
        adaptation_rate: rate_bounds(&kr_cholesky.solve(&spring))?.1,
        viscous_rate: gamma[VISCOUS] * viscous_reach,
    })
}

/// The largest f in [e⁻³⁰, e³⁰) for which `acceptable` holds, by bisection in log f (it holds
/// below some f and fails above); `None` when it fails already at e⁻³⁰ (no adaptation the
/// loop accepts: refused, not a Γ of e⁻³⁰).
fn largest_factor(acceptable: impl Fn(f64) -> bool) -> Option<f64> {
    let (mut low, mut high) = (-30.0_f64, 30.0_f64);
    if !acceptable(low.exp()) {
        return None;
    }
    for _ in 0..80 {
        let mid = 0.5 * (low + high);
        if acceptable(mid.exp()) {
            low = mid;
        } else {
            high = mid;
        }
    }
    Some(low.exp())
}

/// The smallest damping ratio −Re λ/|λ| over `modes` (a loop's eigenvalues; 1 for none),
/// leaving out the zero modes as the sampled-data check does (|λ| at most [`ZERO_MODE`] of the
/// fastest): an unexcited direction's eigenvalue is rounding noise, its "damping" arbitrary.
fn least_damping(modes: &[Complex<f64>]) -> f64 {
    let fastest = modes.iter().map(|l| l.norm()).fold(0.0, f64::max);
    modes
        .iter()
        .filter(|l| l.norm() > ZERO_MODE * fastest)
        .map(|l| -l.re / l.norm())
        .fold(1.0, f64::min)
}

/// The smallest and largest real part of the eigenvalues of `a` (M̂⁻¹S with S symmetric
/// positive semi-definite has them real and non-negative).
fn rate_bounds(a: &DMatrix<f64>) -> Result<(f64, f64), AutoGainsError> {
    let modes = complex_eigenvalues(a).ok_or(AutoGainsError::NonFinite)?;
    let re = modes.iter().map(|l| l.re);
    Ok((
        re.clone().fold(f64::INFINITY, f64::min),
        re.fold(0.0, f64::max),
    ))
}

/// max‖ẍ_d‖/max‖ẋ_d‖ over the horizon, for position and rotation; 0 for a trajectory at rest.
fn trajectory_rate(trajectory: &Trajectory, horizon: f64) -> f64 {
    let samples = ((horizon / ROLLOUT_STEP).ceil() as usize).clamp(1, ROLLOUT_SAMPLES);
    let mut peak = [0.0_f64; 4];
    for i in 0..=samples {
        let d = trajectory.sample(horizon * i as f64 / samples as f64);
        for (p, value) in peak.iter_mut().zip([
            d.velocity.norm(),
            d.acceleration.norm(),
            d.angular_velocity.norm(),
            d.angular_acceleration.norm(),
        ]) {
            *p = p.max(value);
        }
    }
    let ratio = |speed: f64, acceleration: f64| {
        if speed > 0.0 {
            acceleration / speed
        } else {
            0.0
        }
    };
    ratio(peak[0], peak[1]).max(ratio(peak[2], peak[3]))
}

/// (θ, θ̇, θ̈) along the desired motion: θ̇ = J⁺(ẋ_d + k e) from θ₀, as u_d (32) asks.
struct Motion {
    states: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)>,
}

fn roll_out(
    chain: &Chain,
    q0: &[f64],
    trajectory: &Trajectory,
    horizon: f64,
    k: f64,
) -> Result<Motion, AutoGainsError> {
    let n = chain.dof();
    let step_bound = ROLLOUT_STEP.min(0.5 / k);
    let horizon = horizon.min(step_bound * ROLLOUT_SAMPLES as f64);
    let samples = ((horizon / step_bound).ceil() as usize).clamp(1, ROLLOUT_SAMPLES);
    let step = horizon / samples as f64;
    let mut q = q0.to_vec();
    let mut previous: Option<Vec<f64>> = None;
    let mut states = Vec::with_capacity(samples);
    let zero = vec![0.0; n];
    for i in 0..samples {
        let t = i as f64 * step;
        let geometry = Geometry::at(chain, &q, &zero).map_err(|_| AutoGainsError::Singular(t))?;
        let d = trajectory.sample(t);
        let kin = &geometry.kin;
        let relative = d.rotation * kin.tip_rotation.transpose();
        let e_r = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(relative))
            .scaled_axis();
        let mut x_dot = Vector6::zeros();
        x_dot
            .fixed_rows_mut::<3>(0)
            .copy_from(&(d.velocity + (d.position - kin.tip_position) * k));
        x_dot
            .fixed_rows_mut::<3>(3)
            .copy_from(&(d.angular_velocity + e_r * k));
        let qd: Vec<f64> = (&geometry.pinv * x_dot).iter().copied().collect();
        let qdd = match &previous {
            Some(p) => qd.iter().zip(p).map(|(a, b)| (a - b) / step).collect(),
            None => zero.clone(),
        };
        for (angle, rate) in q.iter_mut().zip(&qd) {
            *angle += rate * step;
        }
        states.push((q.clone(), qd.clone(), qdd));
        previous = Some(qd);
    }
    Ok(Motion { states })
}

/// The kinds of a joint's block of φ (the layout of `robot::parameters`), in the order of
/// [`GammaByKind`]'s fields.
const KINDS: [std::ops::Range<usize>; 5] = [0..1, 1..4, 4..10, 10..11, 11..12];
const VISCOUS: usize = 3;

/// What each kind of parameter brings to the adaptation along the motion.
struct Excitation {
    /// Per kind, mean(Y_κ Y_κᵀ) over the motion (Y_κ: the kind's columns of Y(θ, θ̇, θ̇, θ̈)):
    /// the spring mean(Y Γ Yᵀ) is Σ_κ Γ_κ times these, so each Γ tried costs five n×n sums.
    springs: [DMatrix<f64>; 5],
    /// The mean square of the kind's nominal parameters (at least [`NOMINAL_FLOOR`]).
    nominal: [f64; 5],
    /// The kind's mean of Σᵢ Yᵢⱼ²/K_r,ᵢ over its parameters j and the motion: Γ times it is
    /// the rate at which that kind's parameter error decays while r follows it quasi-statically.
    reach: [f64; 5],
}

/// A kind whose nominal parameters are all zero is scaled as if their RMS were 1e-2.
const NOMINAL_FLOOR: f64 = 1e-4;

fn excitation(chain: &Chain, motion: &Motion, kr: &[f64]) -> Excitation {
    let n = chain.dof();
    let samples = motion.states.len().max(1) as f64;
    let mut springs: [DMatrix<f64>; 5] = std::array::from_fn(|_| DMatrix::zeros(n, n));
    let mut weighted = [0.0; 5];
    for (q, qd, qdd) in &motion.states {
        let y = chain.regressor(q, qd, qd, qdd);
        for (k, kind) in KINDS.iter().enumerate() {
            for joint in 0..n {
                for c in kind.clone() {
                    let column = y.column(PARAMS_PER_JOINT * joint + c);
                    springs[k].ger(1.0, &column, &column, 1.0);
                    weighted[k] += column.iter().zip(kr).map(|(v, g)| v * v / g).sum::<f64>();
                }
            }
        }
    }
    let phi = chain.nominal_parameters();
    let mut nominal = [0.0; 5];
    let mut reach = [0.0; 5];
    for (k, kind) in KINDS.iter().enumerate() {
        let count = (n * kind.len()) as f64;
        let sum: f64 = (0..n)
            .flat_map(|joint| kind.clone().map(move |c| PARAMS_PER_JOINT * joint + c))
            .map(|j| phi[j].powi(2))
            .sum();
        nominal[k] = (sum / count).max(NOMINAL_FLOOR);
        reach[k] = weighted[k] / (count * samples);
        springs[k] /= samples;
    }
    Excitation {
        springs,
        nominal,
        reach,
    }
}

impl Excitation {
    /// mean(Y Γ Yᵀ) along the motion: the spring the adaptation puts on r.
    fn spring(&self, gamma: [f64; 5]) -> DMatrix<f64> {
        let n = self.springs[0].nrows();
        self.springs
            .iter()
            .zip(gamma)
            .fold(DMatrix::zeros(n, n), |sum, (s, g)| sum + s * g)
    }
}

fn by_kind(values: [f64; 5]) -> GammaByKind {
    GammaByKind {
        mass: values[0],
        first_moment: values[1],
        inertia: values[2],
        viscous: values[3],
        armature: values[4],
    }
}

impl fmt::Display for AutoGains {
    /// The figures the gains were placed by, in one line (`tune` and the run's text).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "k1 = k2 = {:.4} 1/s; inner modes the task sees from {:.2} 1/s (λ_min of J M̂⁻¹K_r J⁺), \
             fastest {:.2} 1/s (dt·λ_max(M̂⁻¹K_r) = {:.3}); trajectory {:.3} 1/s; adaptation up to \
             {:.2} 1/s, viscous {:.3} 1/s",
            self.k,
            self.inner_slowest,
            self.inner_fastest,
            self.sampled_data_figure,
            self.trajectory_rate,
            self.adaptation_rate,
            self.viscous_rate
        )
    }
}

impl AutoGains {
    /// The gains themselves, in one line (`tune` prints them exactly).
    pub fn gains_line(&self) -> String {
        let kr: Vec<String> = self.kr.iter().map(|k| format!("{k:.4}")).collect();
        let g = &self.gamma;
        format!(
            "kr = [{}]; Γ: mass {:.4}, first_moment {:.4}, inertia {:.4}, viscous {:.4}, armature {:.4}",
            kr.join(", "),
            g.mass,
            g.first_moment,
            g.inertia,
            g.viscous,
            g.armature
        )
    }
}
