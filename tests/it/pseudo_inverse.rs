//! Choosing the pseudo-inverse on evidence: J J⁺ = I and the growth of ‖J⁺‖ near a singular pose,
//! for the Cholesky solve of JJᵀ the controller uses, a QR factorisation of Jᵀ and an SVD.

use crate::common::panda_chain;
use mjharness::robot::{Jacobian, pseudo_inverse, smallest_singular_value};
use nalgebra::DMatrix;

fn dense<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::Storage<f64, R, C>>(
    m: &nalgebra::Matrix<f64, R, C, S>,
) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |r, c| m[(r, c)])
}

/// J⁺ = Q R⁻ᵀ from Jᵀ = QR: the condition number of J, not its square.
fn qr_pseudo_inverse(j: &Jacobian<f64>) -> DMatrix<f64> {
    let qr = dense(&j.transpose()).qr();
    let r = qr.r();
    let q = qr.q();
    let r_inv_t = r.transpose().try_inverse().expect("full rank");
    q * r_inv_t
}

fn svd_pseudo_inverse(j: &Jacobian<f64>) -> DMatrix<f64> {
    dense(j).svd(true, true).pseudo_inverse(0.0).expect("svd")
}

/// ‖J X − I‖_max.
fn right_inverse_error(j: &Jacobian<f64>, x: &DMatrix<f64>) -> f64 {
    let product = dense(j) * x;
    (product - DMatrix::<f64>::identity(6, 6)).amax()
}

/// A singular configuration found by descending σ_min(J) from a regular one, coordinate by
/// coordinate with shrinking steps (the singular set has codimension 2, so a descent reaches it).
fn singular_configuration(chain: &mjharness::robot::Chain) -> Vec<f64> {
    let sigma = |q: &[f64]| smallest_singular_value(&chain.kinematics(q).jacobian);
    let mut q = vec![0.3, -0.4, 0.2, -2.0, 0.4, 1.2, 0.5];
    let mut step = 0.2;
    while step > 1e-12 {
        let mut improved = false;
        for i in 0..q.len() {
            for sign in [1.0, -1.0] {
                let mut trial = q.clone();
                trial[i] += sign * step;
                if sigma(&trial) < sigma(&q) {
                    q = trial;
                    improved = true;
                }
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    q
}

#[test]
fn cholesky_holds_j_pinv_to_1e10_wherever_it_accepts_j_and_well_below_remark_1s_delta() {
    let chain = panda_chain();
    println!(
        "{:>10} {:>10} {:>12} {:>12} {:>12} {:>12}",
        "distance", "σ_min", "Cholesky", "QR", "SVD", "‖J⁺‖"
    );
    let singular = singular_configuration(&chain);
    let regular = [0.3, -0.4, 0.2, -2.0, 0.4, 1.2, 0.5];
    let mut rows = Vec::new();
    for k in 0..=20 {
        // From the regular pose towards the singular one, distance shrinking by √10 a row.
        let s = 10f64.powf(-(k as f64) / 2.0);
        let q: Vec<f64> = singular
            .iter()
            .zip(&regular)
            .map(|(a, b)| a + s * (b - a))
            .collect();
        let j = chain.kinematics(&q).jacobian;
        let sigma = smallest_singular_value(&j);
        let cholesky = pseudo_inverse(&j).map(|p| right_inverse_error(&j, &dense(&p)));
        let qr = right_inverse_error(&j, &qr_pseudo_inverse(&j));
        let svd = right_inverse_error(&j, &svd_pseudo_inverse(&j));
        let norm = svd_pseudo_inverse(&j).norm();
        println!(
            "{s:>10.3e} {sigma:>10.3e} {:>12} {qr:>12.3e} {svd:>12.3e} {norm:>12.3e}",
            cholesky.map_or_else(|_| "singular".to_string(), |e| format!("{e:.3e}"))
        );
        rows.push((sigma, cholesky.ok(), qr, svd, norm));
    }
    // Wherever the Cholesky solve accepts J it holds J J⁺ = I to 1e-10; it accepts J well below
    // Remark 1's default δ = 0.02 (down to σ ≈ 1e-3) and refuses it before the error grows.
    for &(sigma, cholesky, _, _, _) in &rows {
        if let Some(c) = cholesky {
            assert!(c <= 1e-10, "σ = {sigma:e}: Cholesky {c:e}");
        }
    }
    let accepted_down_to = rows
        .iter()
        .filter(|r| r.1.is_some())
        .map(|r| r.0)
        .fold(f64::INFINITY, f64::min);
    assert!(
        accepted_down_to < 0.02 / 10.0,
        "accepted down to σ = {accepted_down_to:e}"
    );
    // QR and SVD hold to 1e-10 much closer to the singularity: the difference is κ against κ².
    for &(sigma, _, qr, svd, _) in rows.iter().filter(|r| r.0 >= 1e-6) {
        assert!(
            qr <= 1e-9 && svd <= 1e-9,
            "σ = {sigma:e}: QR {qr:e}, SVD {svd:e}"
        );
    }
    // ‖J⁺‖ grows like 1/σ_min (so u_d does, and J̇⁺ like 1/σ²).
    for pair in rows.windows(2).filter(|w| w[1].0 > 1e-6) {
        let growth = (pair[1].4 / pair[0].4) / (pair[0].0 / pair[1].0);
        assert!((0.5..2.0).contains(&growth), "‖J⁺‖σ changes by {growth}");
    }
}
