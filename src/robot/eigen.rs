//! Eigen-solves with an iteration cap. nalgebra's convenience methods (`complex_eigenvalues`,
//! `symmetric_eigenvalues`, `svd`) iterate until convergence with no limit, which a NaN never
//! reaches: the set-up of a run, or a tick, would hang. These answer `None` instead, so that
//! the caller refuses the input and says why.

use nalgebra::{Complex, DMatrix, DVector, Matrix3, Matrix6, Schur, SymmetricEigen};

/// The most QR sweeps an eigen-solve may take: far beyond what a finite 14×14 loop matrix
/// needs (tens), short of a hang.
pub const MAX_ITERATIONS: usize = 10_000;

/// The eigenvalues of `a` (real Schur form), or `None` if `a` holds a non-finite entry or the
/// iteration does not converge.
pub fn complex_eigenvalues(a: &DMatrix<f64>) -> Option<DVector<Complex<f64>>> {
    if !a.iter().all(|x| x.is_finite()) {
        return None;
    }
    Schur::try_new(a.clone(), f64::EPSILON, MAX_ITERATIONS).map(|s| s.complex_eigenvalues())
}

/// The eigen-decomposition of the symmetric 3×3 `m`, or `None` (as [`complex_eigenvalues`]).
pub fn symmetric_eigen3(m: Matrix3<f64>) -> Option<SymmetricEigen<f64, nalgebra::U3>> {
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    SymmetricEigen::try_new(m, f64::EPSILON, MAX_ITERATIONS)
}

/// The smallest eigenvalue of the symmetric 6×6 `a` (its lower triangle is read), or `None` if
/// `a` holds a non-finite entry. Householder reduction to a tridiagonal T (Golub & Van Loan,
/// *Matrix Computations*, 4th ed., Algorithm 8.3.1), then the root of det(T − λI) from below:
/// Newton's method on the LDLᵀ pivots of T − xI, whose signs also count the eigenvalues below x
/// (§8.4.1) and so keep a bracket. It starts at zero (λ_min ≥ 0 for the Gram matrices it
/// serves). From the left of the smallest root, Newton's step never passes it (all roots are
/// real); a step that shrank by less than a quarter (a multiple root) is tried doubled, and a
/// bisection of the bracket takes over where neither helps. It stops at a step or a bracket of
/// 4ε‖A‖, the accuracy the reduction itself allows, and bisects only after [`NEWTON_STEPS`]. nalgebra's `symmetric_eigenvalues` finds all six by QR
/// sweeps, where σ_min needs one (`tests/it/robot_properties.rs` checks the two agree).
pub fn smallest_symmetric_eigenvalue6(a: &Matrix6<f64>) -> Option<f64> {
    if !a.iter().all(|x| x.is_finite()) {
        return None;
    }
    let (diagonal, off_diagonal) = tridiagonal6(a);
    let mut lower = f64::INFINITY;
    let mut upper = f64::NEG_INFINITY;
    for (i, &d) in diagonal.iter().enumerate() {
        let radius = if i > 0 {
            off_diagonal[i - 1].abs()
        } else {
            0.0
        } + off_diagonal.get(i).map_or(0.0, |e| e.abs());
        lower = lower.min(d - radius);
        upper = upper.max(d + radius);
    }
    // Every eigenvalue lies in [lower, upper] (Gershgorin).
    let norm = lower.abs().max(upper.abs());
    let width = 4.0 * f64::EPSILON * norm;
    let floor = f64::MIN_POSITIVE.max(f64::EPSILON * f64::EPSILON * norm);
    // From Gershgorin's far bound six roots look like one; from zero the first step lands near
    // λ_min.
    let mut x = 0.0_f64.clamp(lower, upper);
    let mut newton_point = None;
    let mut last_increment = f64::INFINITY;
    for step in 0..NEWTON_STEPS + BISECTION_STEPS {
        if upper - lower <= width {
            break;
        }
        let newton = step < NEWTON_STEPS;
        let (below, log_derivative) = pivots(&diagonal, &off_diagonal, x, floor);
        let candidate = if below == 0 {
            lower = x;
            // −det/det' = 1/Σ 1/(λᵢ − x) ∈ (0, λ_min − x] for x below every λᵢ.
            let increment = -1.0 / log_derivative;
            let point = x + increment;
            if newton && (increment <= width || point >= upper) {
                // Converged; or λ_min ∈ [x, upper) and Newton puts it at upper or beyond:
                // upper, to rounding.
                return Some(point.min(upper));
            }
            // Steps that shrink slowly (by half for a double root) are tried doubled.
            let slow = increment > 0.25 * last_increment;
            last_increment = increment;
            newton_point = Some(point);
            if slow { x + 2.0 * increment } else { point }
        } else {
            upper = x;
            newton_point.take().unwrap_or(f64::NAN)
        };
        x = if newton && candidate > lower && candidate < upper {
            candidate
        } else {
            0.5 * (lower + upper)
        };
    }
    Some(0.5 * (lower + upper))
}

/// Newton steps before [`smallest_symmetric_eigenvalue6`] bisects only: a simple root takes a
/// handful, a double one about as many as bisection.
const NEWTON_STEPS: usize = 64;
/// Halvings that take Gershgorin's interval to 4ε‖A‖, with room.
const BISECTION_STEPS: usize = 64;

/// The LDLᵀ pivots qᵢ of T − xI for the tridiagonal (d, e): how many are negative (by Sylvester's
/// law of inertia, how many eigenvalues lie below x; a pivot nearer zero than `floor` counts as
/// −floor), and Σ qᵢ′/qᵢ = det′/det, with qᵢ′ = −1 + e²ᵢ₋₁ qᵢ₋₁′/q²ᵢ₋₁ the pivots' derivatives
/// in x.
fn pivots(d: &[f64; 6], e: &[f64; 5], x: f64, floor: f64) -> (usize, f64) {
    let mut below = 0;
    let (mut pivot, mut derivative) = (1.0, 0.0);
    let mut log_derivative = 0.0;
    for (i, &diagonal) in d.iter().enumerate() {
        let (coupling, coupling_derivative) = match i.checked_sub(1) {
            Some(k) => {
                let e2 = e[k] * e[k];
                (e2 / pivot, e2 * derivative / (pivot * pivot))
            }
            None => (0.0, 0.0),
        };
        pivot = diagonal - x - coupling;
        derivative = -1.0 + coupling_derivative;
        if pivot.abs() < floor {
            pivot = -floor;
        }
        if pivot < 0.0 {
            below += 1;
        }
        log_derivative += derivative / pivot;
    }
    (below, log_derivative)
}

/// The diagonal and off-diagonal of QᵀAQ, tridiagonal, by five Householder reflections of the
/// symmetric `a`'s trailing blocks.
fn tridiagonal6(a: &Matrix6<f64>) -> ([f64; 6], [f64; 5]) {
    let mut m = *a;
    let mut diagonal = [0.0; 6];
    let mut off_diagonal = [0.0; 5];
    for k in 0..5 {
        diagonal[k] = m[(k, k)];
        // The reflector maps x = m[k+1.., k] onto −sign(x₀)‖x‖e₁.
        let norm = (k + 1..6)
            .map(|r| m[(r, k)] * m[(r, k)])
            .sum::<f64>()
            .sqrt();
        if norm == 0.0 {
            continue;
        }
        let alpha = if m[(k + 1, k)] > 0.0 { -norm } else { norm };
        off_diagonal[k] = alpha;
        let mut v = [0.0; 6];
        for r in k + 1..6 {
            v[r] = m[(r, k)];
        }
        v[k + 1] -= alpha;
        let v_norm_sq: f64 = v[k + 1..].iter().map(|x| x * x).sum();
        if v_norm_sq == 0.0 {
            continue;
        }
        let beta = 2.0 / v_norm_sq;
        // p = β B v and w = p − ½β(pᵀv)v for the trailing block B; B −= v wᵀ + w vᵀ.
        let mut p = [0.0; 6];
        for r in k + 1..6 {
            p[r] = beta
                * (k + 1..6)
                    .map(|c| m[(r.max(c), r.min(c))] * v[c])
                    .sum::<f64>();
        }
        let pv: f64 = (k + 1..6).map(|r| p[r] * v[r]).sum();
        let mut w = [0.0; 6];
        for r in k + 1..6 {
            w[r] = p[r] - 0.5 * beta * pv * v[r];
        }
        for c in k + 1..6 {
            for r in c..6 {
                m[(r, c)] -= v[r] * w[c] + w[r] * v[c];
            }
        }
    }
    diagonal[5] = m[(5, 5)];
    (diagonal, off_diagonal)
}
