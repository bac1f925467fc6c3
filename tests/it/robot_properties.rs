//! Exact properties of the controller's model: the skew property (3), the Moore–Penrose and
//! projector identities (17)–(18), quaternion identities (7)–(12), and linearity in φ (4).

use crate::common::{Lcg, max_abs_diff, panda_chain, panda_model, random_configuration};
use mjharness::robot::quaternion::{
    QuaternionTracker, b_matrix, quaternion_from_rotation, rotation_from_quaternion,
};
use mjharness::robot::{Chain, null_space_projector, pseudo_inverse, smallest_singular_value};
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3, Vector4};
use num_dual::Dual64;

fn random_state(chain: &Chain, rng: &mut Lcg) -> (Vec<f64>, Vec<f64>) {
    let q = random_configuration(&panda_model(), rng);
    let qd = (0..chain.dof()).map(|_| rng.uniform(-2.0, 2.0)).collect();
    (q, qd)
}

/// θ + ε θ̇ as dual numbers: derivatives along the motion are time derivatives.
fn along(q: &[f64], qd: &[f64]) -> Vec<Dual64> {
    q.iter().zip(qd).map(|(&x, &v)| Dual64::new(x, v)).collect()
}

/// A physically plausible random φ (positive masses, inertias about the origin from a random
/// body), random viscous and armature terms.
fn random_parameters(chain: &Chain, rng: &mut Lcg) -> DVector<f64> {
    let links: Vec<_> = (0..chain.dof())
        .map(|_| {
            let r = Rotation3::from_euler_angles(
                rng.uniform(-3.0, 3.0),
                rng.uniform(-1.5, 1.5),
                rng.uniform(-3.0, 3.0),
            );
            let principal = Vector3::new(
                rng.uniform(0.01, 0.1),
                rng.uniform(0.01, 0.1),
                rng.uniform(0.01, 0.1),
            );
            mjharness::robot::RigidInertia {
                mass: rng.uniform(0.5, 5.0),
                com: Vector3::new(
                    rng.uniform(-0.1, 0.1),
                    rng.uniform(-0.1, 0.1),
                    rng.uniform(-0.1, 0.1),
                ),
                inertia_com: r.matrix()
                    * Matrix3::from_diagonal(&principal)
                    * r.matrix().transpose(),
            }
        })
        .collect();
    let viscous: Vec<f64> = (0..chain.dof()).map(|_| rng.uniform(0.0, 2.0)).collect();
    let armature: Vec<f64> = (0..chain.dof()).map(|_| rng.uniform(0.0, 0.2)).collect();
    mjharness::robot::parameters::assemble(&links, &viscous, &armature)
}

#[test]
fn m_dot_minus_two_v_m_is_skew_symmetric() {
    let chain = panda_chain();
    let mut rng = Lcg::new(10);
    for _ in 0..100 {
        let (q, qd) = random_state(&chain, &mut rng);
        let phi = random_parameters(&chain, &mut rng);
        let m_dot = chain.mass_matrix(&along(&q, &qd), &phi).map(|x| x.eps);
        let v_m = chain.coriolis_matrix(&q, &qd, &phi);
        let s = &m_dot - &v_m * 2.0;
        let asymmetry = (&s + s.transpose()).norm() / m_dot.norm().max(1e-9);
        assert!(
            asymmetry <= 1e-12,
            "Ṁ − 2V_m is not skew: ‖S + Sᵀ‖/‖Ṁ‖ = {asymmetry}"
        );
        let x = DVector::from_fn(7, |_, _| rng.uniform(-1.0, 1.0));
        let quadratic = (x.transpose() * &s * &x)[(0, 0)];
        assert!(quadratic.abs() <= 1e-12 * m_dot.norm());
    }
}

#[test]
fn the_regressor_is_linear_in_phi_and_agrees_with_newton_euler() {
    let chain = panda_chain();
    let mut rng = Lcg::new(11);
    for _ in 0..100 {
        let (q, qd) = random_state(&chain, &mut rng);
        let v: Vec<f64> = (0..7).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let a: Vec<f64> = (0..7).map(|_| rng.uniform(-5.0, 5.0)).collect();
        let y = chain.regressor(&q, &qd, &v, &a);
        let (phi1, phi2) = (
            random_parameters(&chain, &mut rng),
            random_parameters(&chain, &mut rng),
        );
        let direct1 = chain.inverse_dynamics(&q, &qd, &v, &a, &phi1);
        let direct2 = chain.inverse_dynamics(&q, &qd, &v, &a, &phi2);
        let tol = 1e-10 * direct1.amax().max(direct2.amax()).max(1.0);
        assert!(max_abs_diff((&y * &phi1).as_slice(), direct1.as_slice()) <= tol);
        let combined = chain.inverse_dynamics(&q, &qd, &v, &a, &(&phi1 * 2.0 - &phi2 * 0.5));
        let expected = &direct1 * 2.0 - &direct2 * 0.5;
        assert!(max_abs_diff(combined.as_slice(), expected.as_slice()) <= 4.0 * tol);
        // And its pieces: M a + V_m v + G + F_d θ̇.
        let m = chain.mass_matrix(&q, &phi1);
        let pieces = &m * DVector::from_column_slice(&a)
            + chain.coriolis_times(&q, &qd, &v, &phi1)
            + chain.gravity_torque(&q, &phi1)
            + DVector::from_fn(7, |i, _| phi1[12 * i + 10] * qd[i]);
        assert!(max_abs_diff(pieces.as_slice(), direct1.as_slice()) <= tol);
    }
}

/// The adaptive tick's Y φ̂ and Yᵀ r by Niemeyer–Slotine recursion equal the products with the
/// explicit 7 × 84 regressor, and so do τ and the update φ̂̇ = Γ Yᵀ r, to 1e-12 relative.
#[test]
fn recursive_regressor_products_equal_the_explicit_regressor() {
    let chain = panda_chain();
    let mut rng = Lcg::new(12);
    let (mut torque, mut ytr) = (DVector::zeros(7), DVector::zeros(84));
    for _ in 0..200 {
        let (q, qd) = random_state(&chain, &mut rng);
        let v: Vec<f64> = (0..7).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let a: Vec<f64> = (0..7).map(|_| rng.uniform(-5.0, 5.0)).collect();
        let r: Vec<f64> = (0..7).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let phi = random_parameters(&chain, &mut rng);
        let gamma = DVector::from_fn(84, |_, _| rng.uniform(0.1, 200.0));
        chain.regressor_products(&q, &qd, &v, &a, &phi, &r, &mut torque, &mut ytr);
        let y = chain.regressor(&q, &qd, &v, &a);
        let explicit_torque = &y * &phi;
        let explicit_ytr = y.tr_mul(&DVector::from_column_slice(&r));
        let relative = |x: &DVector<f64>, y: &DVector<f64>| (x - y).amax() / y.amax().max(1e-300);
        assert!(relative(&torque, &explicit_torque) <= 1e-12);
        assert!(relative(&ytr, &explicit_ytr) <= 1e-12);
        let (update, explicit_update) = (
            ytr.component_mul(&gamma),
            explicit_ytr.component_mul(&gamma),
        );
        assert!(relative(&update, &explicit_update) <= 1e-12);
    }
}

#[test]
fn the_kinetic_energy_and_its_gradient_match_the_mass_matrix() {
    // T = ½xᵀM(θ)x and ∂T/∂θ by the O(n) recursions against the composite-rigid-body M and
    // central differences of it, with random inertias (so no symmetry of the Panda's hides an
    // error).
    let chain = panda_chain();
    let mut rng = Lcg::new(31);
    let h = 1e-6;
    for _ in 0..20 {
        let (q, x) = random_state(&chain, &mut rng);
        let phi = random_parameters(&chain, &mut rng);
        let mut gradient = vec![0.0; 7];
        chain.kinetic_energy_gradient_into(&q, &x, &phi, &mut gradient);
        let x_vec = DVector::from_column_slice(&x);
        let energy = |q: &[f64]| 0.5 * x_vec.dot(&(chain.mass_matrix(q, &phi) * &x_vec));
        let recursive = chain.kinetic_energy(&q, &x, &phi);
        assert!(
            (recursive - energy(&q)).abs() <= 1e-12 * energy(&q).abs(),
            "T = {recursive} by the recursion, {} by ½xᵀMx",
            energy(&q)
        );
        let differences: Vec<f64> = (0..7)
            .map(|i| {
                let (mut up, mut down) = (q.clone(), q.clone());
                up[i] += h;
                down[i] -= h;
                (energy(&up) - energy(&down)) / (2.0 * h)
            })
            .collect();
        let scale = differences.iter().fold(1.0_f64, |a, b| a.max(b.abs()));
        let err = max_abs_diff(&gradient, &differences) / scale;
        assert!(
            err < 1e-7,
            "relative error {err}: {gradient:?} vs {differences:?}"
        );
    }
}

#[test]
fn the_analytic_jacobian_derivative_matches_dual_numbers() {
    let chain = panda_chain();
    let mut rng = Lcg::new(12);
    for _ in 0..100 {
        let (q, qd) = random_state(&chain, &mut rng);
        let exact = chain.kinematics(&along(&q, &qd)).jacobian.map(|x| x.eps);
        let analytic = chain.kinematics(&q).jacobian_derivative(&qd);
        assert!(
            (&analytic - &exact).amax() <= 1e-12,
            "J̇ deviates by {}",
            (&analytic - &exact).amax()
        );
    }
}

#[test]
fn pseudo_inverse_and_projector_identities_hold() {
    let chain = panda_chain();
    let mut rng = Lcg::new(13);
    for _ in 0..200 {
        let (q, _) = random_state(&chain, &mut rng);
        let j = chain.kinematics(&q).jacobian;
        let Ok(pinv) = pseudo_inverse(&j) else {
            continue;
        };
        let n = null_space_projector(&j, &pinv);
        let jd = DMatrix::from_iterator(6, 7, j.iter().copied());
        let pd = DMatrix::from_iterator(7, 6, pinv.iter().copied());
        let tol = 1e-12 * (1.0 + pd.norm().powi(2));
        assert!((&jd * &pd * &jd - &jd).amax() <= tol, "J J⁺ J = J");
        assert!(
            (&pd * &jd * &pd - &pd).amax() <= tol * pd.norm(),
            "J⁺ J J⁺ = J⁺"
        );
        let jp = &jd * &pd;
        assert!((&jp - jp.transpose()).amax() <= tol, "(J J⁺)ᵀ = J J⁺");
        assert!(
            (&jp - DMatrix::identity(6, 6)).amax() <= tol,
            "J J⁺ = I (full row rank)"
        );
        assert_eq!(
            n,
            n.transpose(),
            "N exactly symmetric: each pair formed once"
        );
        assert!((&n * &n - &n).amax() <= tol, "N idempotent");
        assert!((&jd * &n).amax() <= tol, "J N = 0");
        // σ_min against nalgebra's SVD, an independent computation.
        let svd_min = jd.clone().svd(false, false).singular_values.min();
        assert!((smallest_singular_value(&j) - svd_min).abs() <= 1e-12);
    }
}

#[test]
fn a_singular_jacobian_is_detected() {
    let chain = panda_chain();
    // All joints at zero: the axes of joints 1, 3 and 5 lie on one vertical line, so three columns
    // of J coincide and J loses rank (Remark 1 fails).
    // λ_min(JJᵀ) is then rounding, ~1e-16 ‖JJᵀ‖, so σ_min(J) comes out near 1e-8, not 0.
    let j = chain.kinematics(&[0.0; 7]).jacobian;
    assert!(smallest_singular_value(&j) < 1e-7);
    assert!(pseudo_inverse(&j).is_err());
    // Slightly away from it, J⁺ exists again.
    let j = chain
        .kinematics(&[0.0, 0.3, 0.0, -1.5, 0.0, 1.5, 0.0])
        .jacobian;
    assert!(smallest_singular_value(&j) > 0.01);
    assert!(pseudo_inverse(&j).is_ok());
}

#[test]
fn quaternion_identities_hold() {
    let mut rng = Lcg::new(14);
    for _ in 0..1000 {
        let r = Rotation3::from_euler_angles(
            rng.uniform(-3.1, 3.1),
            rng.uniform(-1.5, 1.5),
            rng.uniform(-3.1, 3.1),
        );
        let q = quaternion_from_rotation(r.matrix());
        assert!((q.norm() - 1.0).abs() <= 1e-14, "‖q‖ = 1 (24)");
        assert!(
            (rotation_from_quaternion(&q) - r.matrix()).amax() <= 1e-14,
            "R(q) of (7)"
        );
        let b = b_matrix(&q);
        assert!(
            (b.transpose() * b * 4.0 - Matrix3::identity()).amax() <= 1e-14,
            "(2B)ᵀ(2B) = I₃ (12)"
        );
        // q̇ = B(q)ω (10): compare with the derivative of q(exp(ω^× t) R) at t = 0.
        let w = Vector3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        );
        let h = 1e-6;
        let ahead = quaternion_from_rotation(&(Rotation3::new(w * h).matrix() * r.matrix()));
        let behind = quaternion_from_rotation(&(Rotation3::new(-w * h).matrix() * r.matrix()));
        let fd = (ahead - behind) / (2.0 * h);
        assert!((fd - b * w).amax() <= 1e-8, "q̇ = B(q)ω");
    }
}

#[test]
fn the_quaternion_tracker_keeps_the_signal_continuous() {
    let mut tracker = QuaternionTracker::starting_near(Vector4::new(0.0, 0.0, 0.0, -1.0));
    // A rotation about z through π: q₀ changes sign, Shepperd's q₀ ≥ 0 convention flips it back.
    let mut previous: Option<Vector4<f64>> = None;
    for k in 0..=400 {
        let angle = 2.0 * std::f64::consts::PI * f64::from(k) / 400.0 + 3.0;
        let q = tracker.track(quaternion_from_rotation(
            Rotation3::from_axis_angle(&Vector3::z_axis(), angle).matrix(),
        ));
        if let Some(p) = previous {
            assert!((q - p).norm() < 0.05, "jump at step {k}");
        }
        previous = Some(q);
    }
}

/// The sampled-data figures take eigenvalues of matrices built from user input: a NaN gain (or
/// inertia) must give an answer, the refusing ∞, at once, not an eigen-solve that never
/// converges. Run on a thread of its own so that a hang fails the test instead of blocking it.
#[test]
fn a_non_finite_loop_matrix_is_refused_not_iterated_forever() {
    use mjharness::control::sampled_data::{first_order_figure, second_order_figure};
    let (sender, receiver) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mass = nalgebra::DMatrix::<f64>::identity(7, 7);
        let mut gain = nalgebra::DMatrix::<f64>::identity(7, 7) * 40.0;
        gain[(2, 3)] = f64::NAN;
        let figures = (
            first_order_figure(&mass, &gain, 1e-3),
            second_order_figure(&mass, &gain, &gain, 1e-3),
        );
        let _ = sender.send(figures);
    });
    let (first, second) = receiver
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("the eigen-solve answered");
    assert_eq!((first, second), (f64::INFINITY, f64::INFINITY));
}

/// The inertial-only pass M(θ)a at given link rotations (`Chain::mass_times_at`, which the
/// impact-force derivatives run in dual numbers) equals the composite-rigid-body M times a, with
/// random inertias.
#[test]
fn the_inertial_pass_at_given_link_rotations_is_the_mass_matrix_times_a() {
    let chain = panda_chain();
    let mut rng = Lcg::new(77);
    for _ in 0..50 {
        let (q, a) = random_state(&chain, &mut rng);
        let phi = random_parameters(&chain, &mut rng);
        let mut rotations = mjharness::robot::PerJoint::new();
        chain.link_rotations_into(&q, &mut rotations);
        let mut ours = vec![0.0; 7];
        chain.mass_times_at(&rotations, &a, &phi, &mut ours);
        let explicit = chain.mass_matrix(&q, &phi) * DVector::from_column_slice(&a);
        let scale = explicit.amax();
        assert!(max_abs_diff(&ours, explicit.as_slice()) <= 1e-12 * scale);
    }
}

/// The frames at θ + εθ̇ built in closed form from the frames at θ (`Chain::frames_along_into`,
/// which the sub-tasks' derivatives run on) are the frames that dual-number evaluation of the
/// forward kinematics gives: real parts to the bit, ε parts (the time derivatives) to 1e-12.
/// The link rotations alone (`Chain::link_rotations_along_into`) are those of the frames.
#[test]
fn the_frames_along_the_velocity_are_the_dual_number_frames() {
    let chain = panda_chain();
    let mut rng = Lcg::new(91);
    let entries = |m: &Matrix3<Dual64>| m.iter().copied().collect::<Vec<_>>();
    let vector = |v: &Vector3<Dual64>| v.iter().copied().collect::<Vec<_>>();
    for _ in 0..50 {
        let (q, qd) = random_state(&chain, &mut rng);
        let dual = chain.frames(&along(&q, &qd));
        let mut closed_form = mjharness::robot::Frames::empty();
        chain.frames_along_into(&chain.frames(&q), &qd, &mut closed_form);
        let mut pairs: Vec<(Vec<Dual64>, Vec<Dual64>)> = Vec::new();
        for i in 0..chain.dof() {
            pairs.push((
                entries(&closed_form.link_rotations[i]),
                entries(&dual.link_rotations[i]),
            ));
            pairs.push((
                entries(&closed_form.rotations[i]),
                entries(&dual.rotations[i]),
            ));
            pairs.push((vector(&closed_form.origins[i]), vector(&dual.origins[i])));
            pairs.push((vector(&closed_form.axes[i]), vector(&dual.axes[i])));
        }
        pairs.push((
            vector(&closed_form.tip_position),
            vector(&dual.tip_position),
        ));
        pairs.push((
            entries(&closed_form.tip_rotation),
            entries(&dual.tip_rotation),
        ));
        for (ours, theirs) in &pairs {
            for (a, b) in ours.iter().zip(theirs) {
                assert_eq!(a.re, b.re, "real parts are the frames at θ");
                assert!((a.eps - b.eps).abs() <= 1e-12, "{} vs {}", a.eps, b.eps);
            }
        }
        let mut links = mjharness::robot::PerJoint::new();
        chain.link_rotations_along_into(&chain.frames(&q).link_rotations, &qd, &mut links);
        for (ours, frame) in links.iter().zip(&closed_form.link_rotations) {
            assert_eq!(entries(ours), entries(frame));
        }
    }
}

/// The smallest eigenvalue from the tridiagonal reduction (which σ_min uses) is the smallest of
/// nalgebra's QR eigenvalues, to the accuracy either can claim (a few ε‖A‖), on Gram matrices
/// of random Jacobians near and at rank loss, on indefinite symmetric matrices, on rotated
/// spectra whose smallest eigenvalue is double, triple or nearly double, and on matrices already
/// diagonal or a multiple of I.
#[test]
fn the_smallest_eigenvalue_from_the_tridiagonal_is_the_qr_eigen_solves() {
    use mjharness::robot::eigen::smallest_symmetric_eigenvalue6;
    use nalgebra::{Matrix6, Matrix6xX};
    let mut rng = Lcg::new(57);
    let mut cases: Vec<Matrix6<f64>> = Vec::new();
    for k in 0..300 {
        let mut j = Matrix6xX::from_fn(7, |_, _| rng.uniform(-1.0, 1.0));
        match k % 4 {
            // A row shrunk towards rank loss, down to exactly singular.
            1 => j.row_mut(k % 6).scale_mut(10f64.powi(-(k as i32 % 9))),
            2 => j.row_mut(3).fill(0.0),
            3 => {
                let r = j.row(0).into_owned();
                j.row_mut(5).copy_from(&(r * 2.0));
            }
            _ => {}
        }
        cases.push(&j * j.transpose());
        let s = Matrix6::from_fn(|_, _| rng.uniform(-5.0, 5.0));
        cases.push(s + s.transpose());
        let q = (s + s.transpose()).symmetric_eigen().eigenvectors;
        let low = rng.uniform(0.0, 1.0);
        let spectrum = match k % 3 {
            0 => [low, low, 2.0, 3.0, 4.0, 5.0],
            1 => [low, low, low, 2.0, 3.0, 4.0],
            _ => [low, low * (1.0 + 1e-9), 1.5, 3.0, 4.0, 5.0],
        };
        cases.push(q * Matrix6::from_diagonal(&nalgebra::Vector6::from(spectrum)) * q.transpose());
    }
    cases.push(Matrix6::identity() * 3.0);
    cases.push(Matrix6::from_diagonal(&nalgebra::Vector6::new(
        4.0, -2.0, 1e-9, 7.0, 0.0, 3.0,
    )));
    cases.push(Matrix6::zeros());
    for a in &cases {
        let qr = a.symmetric_eigenvalues().min();
        let ours = smallest_symmetric_eigenvalue6(a).expect("a finite matrix");
        let bound = 8.0 * f64::EPSILON * a.amax().max(f64::MIN_POSITIVE) * 6.0;
        assert!(
            (ours - qr).abs() <= bound,
            "λ_min {ours} against {qr} (bound {bound})"
        );
    }
    let mut bad = Matrix6::identity();
    bad[(2, 4)] = f64::NAN;
    assert_eq!(smallest_symmetric_eigenvalue6(&bad), None);
}
