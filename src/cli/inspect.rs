//! `mjharness inspect --urdf F.urdf --q ... [--qd ...] [--v ...] [--a ...] [--json]`: the
//! controller's model at one state, with the URDF's nominal φ.

use std::process::ExitCode;

use nalgebra::{DMatrix, DVector};
use serde_json::{Value, json};

use super::CommandResult;
use crate::models::BUILTIN_PANDA;
use crate::robot::parameters::{PARAMETER_NAMES, PARAMS_PER_JOINT};
use crate::robot::quaternion::quaternion_from_rotation;
use crate::robot::smallest_singular_value;

#[derive(clap::Args)]
pub(super) struct Args {
    /// The controller's model: a URDF file, or `builtin:panda`.
    #[arg(long, default_value = BUILTIN_PANDA)]
    urdf: String,
    /// The URDF tip link (default: the single leaf).
    #[arg(long)]
    tip: Option<String>,
    /// Lock a joint off the chain (a finger, another branch) at VALUE (m or rad) instead of its
    /// default (0, or its lower limit when 0 is out of range); repeatable.
    #[arg(long = "lock", value_name = "NAME=VALUE", value_parser = super::parse_lock)]
    locks: Vec<(String, f64)>,
    /// Joint angles θ, rad (comma-separated, one per joint).
    #[arg(
        long,
        value_delimiter = ',',
        num_args = 1,
        allow_hyphen_values = true,
        required = true
    )]
    q: Vec<f64>,
    /// Joint velocities θ̇, rad/s (default zero).
    #[arg(long, value_delimiter = ',', num_args = 1, allow_hyphen_values = true)]
    qd: Option<Vec<f64>>,
    /// Reference velocity v of Y(θ, θ̇, v, a) (default θ̇).
    #[arg(long, value_delimiter = ',', num_args = 1, allow_hyphen_values = true)]
    v: Option<Vec<f64>>,
    /// Reference acceleration a of Y(θ, θ̇, v, a) (default zero).
    #[arg(long, value_delimiter = ',', num_args = 1, allow_hyphen_values = true)]
    a: Option<Vec<f64>>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

fn rows(m: &DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| json!((0..m.ncols()).map(|j| m[(i, j)]).collect::<Vec<f64>>()))
            .collect(),
    )
}

pub(super) fn run(args: &Args) -> CommandResult {
    let chain = super::load_chain(&args.urdf, args.tip.as_deref(), &args.locks)?;
    let n = chain.dof();
    let sized = |name: &str, v: &Option<Vec<f64>>, default: &[f64]| -> Result<Vec<f64>, String> {
        let v = v.clone().unwrap_or_else(|| default.to_vec());
        if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
            Err(format!(
                "--{name} has the non-finite value {bad}; every value must be finite"
            ))
        } else if v.len() == n {
            Ok(v)
        } else {
            Err(format!(
                "--{name} has {} values; {} has {n} joints",
                v.len(),
                chain.source()
            ))
        }
    };
    let zeros = vec![0.0; n];
    let q = sized("q", &Some(args.q.clone()), &zeros)?;
    let qd = sized("qd", &args.qd, &zeros)?;
    let v = sized("v", &args.v, &qd)?;
    let a = sized("a", &args.a, &zeros)?;

    let phi = chain.nominal_parameters();
    let kin = chain.kinematics(&q);
    let quat = quaternion_from_rotation(&kin.tip_rotation);
    let jacobian = DMatrix::from_iterator(6, n, kin.jacobian.iter().copied());
    let sigma = smallest_singular_value(&kin.jacobian);
    let mass = chain.mass_matrix(&q, &phi);
    let coriolis = chain.coriolis_matrix(&q, &qd, &phi);
    let gravity = chain.gravity_torque(&q, &phi);
    let regressor = chain.regressor(&q, &qd, &v, &a);
    let torque = &regressor * &phi;

    if args.json {
        let out = json!({
            "urdf": chain.source(),
            "tip": chain.tip_link(),
            "joints": chain.joints().iter().map(|j| j.name.clone()).collect::<Vec<_>>(),
            "locked": chain.locked_joints().iter().map(|j| json!({
                "joint": j.name, "type": j.kind, "value": j.value, "reason": j.reason.to_string(),
            })).collect::<Vec<_>>(),
            "merged": chain.merged_links().iter().map(|m| json!({
                "link": m.link, "into": m.into, "mass": m.mass, "on_chain": m.on_chain,
            })).collect::<Vec<_>>(),
            "q": q, "qd": qd, "v": v, "a": a,
            "p": kin.tip_position.as_slice(),
            "quat_wxyz": quat.as_slice(),
            "rotation": rows(&DMatrix::from_iterator(3, 3, kin.tip_rotation.iter().copied())),
            "jacobian": rows(&jacobian),
            "sigma_min": sigma,
            "mass_matrix": rows(&mass),
            "coriolis": rows(&coriolis),
            "gravity": gravity.as_slice(),
            "regressor": rows(&regressor),
            "phi": phi.as_slice(),
            "phi_names": (0..n).flat_map(|i| PARAMETER_NAMES.iter().map(move |p| format!("{}.{p}", i + 1))).collect::<Vec<_>>(),
            "torque": torque.as_slice(),
        });
        say!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(ExitCode::SUCCESS);
    }

    let vector = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.6}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    say!(
        "{} → {} ({n} joints), nominal φ",
        chain.source(),
        chain.tip_link()
    );
    for line in super::reduction_lines(&chain) {
        say!("{line}");
    }
    say!(
        "θ = [{}]\nθ̇ = [{}]\nv = [{}]\na = [{}]",
        vector(&q),
        vector(&qd),
        vector(&v),
        vector(&a)
    );
    say!("\np = [{}] m", vector(kin.tip_position.as_slice()));
    say!("q (w, x, y, z) = [{}]", vector(quat.as_slice()));
    say!("σ_min(J) = {sigma:.6}");
    say!("\nJ = [J_p; J_ω]{jacobian:.5}");
    say!("M(θ){mass:.5}");
    say!("V_m(θ, θ̇){coriolis:.5}");
    say!("G(θ) = [{}]", vector(gravity.as_slice()));
    say!("Y(θ, θ̇, v, a) φ = [{}]", vector(torque.as_slice()));
    say!(
        "\nY ({n} × {}), one block of {PARAMS_PER_JOINT} columns per joint ({}):",
        regressor.ncols(),
        PARAMETER_NAMES.join(", ")
    );
    for i in 0..n {
        let block = regressor
            .columns(PARAMS_PER_JOINT * i, PARAMS_PER_JOINT)
            .into_owned();
        let phi_block = DVector::from_column_slice(
            &phi.as_slice()[PARAMS_PER_JOINT * i..PARAMS_PER_JOINT * (i + 1)],
        );
        say!(
            "joint {} block, φ = [{}]{block:.5}",
            i + 1,
            vector(phi_block.as_slice())
        );
    }
    Ok(ExitCode::SUCCESS)
}
