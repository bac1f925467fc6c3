//! Cost of each stage of the harness, reported beside a bare `mj_step` of `models/panda.xml`
//! measured in the same run. After criterion's own output, a table states each median as a
//! ratio to the `mj_step` median.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion};
use mjharness::mujoco::{Data, Model};
use mjharness::robot::{Chain, chain_from_urdf_file, null_space_projector, pseudo_inverse};
use nalgebra::DMatrix;

const GROUP: &str = "stages";
const BASELINE: &str = "mj_step";
/// A generic, well-conditioned state of the arm.
const Q: [f64; 7] = [0.3, -0.2, 0.1, -1.8, 0.2, 1.6, 0.4];
const QD: [f64; 7] = [0.5, -0.4, 0.3, 0.6, -0.5, 0.4, 0.7];
const A: [f64; 7] = [1.0, -2.0, 1.5, 0.5, -1.0, 2.0, -0.5];

fn crate_file(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

fn chain() -> Chain {
    chain_from_urdf_file(&crate_file("models/panda.urdf"), None).expect("models/panda.urdf")
}

fn bench_mj_step(group: &mut BenchmarkGroup<'_, WallTime>) {
    let model = Arc::new(Model::from_file(&crate_file("models/panda.xml")).expect("panda.xml"));
    let mut data = Data::new(model).expect("mjData");
    let restart = |data: &mut Data| {
        data.reset();
        data.qpos_mut().copy_from_slice(&Q);
        data.qvel_mut().copy_from_slice(&QD);
    };
    restart(&mut data);
    let mut steps = 0u32;
    group.bench_function(BASELINE, |b| {
        b.iter(|| {
            // Restart every 2000 steps, before the falling arm reaches its joint limits (where
            // extra constraint rows would change the cost).
            steps += 1;
            if steps == 2000 {
                restart(&mut data);
                steps = 0;
            }
            data.step().expect("the arm steps");
        })
    });
}

fn bench_robot_model(group: &mut BenchmarkGroup<'_, WallTime>) {
    let chain = chain();
    let phi = chain.nominal_parameters();
    group.bench_function("fk_jacobian", |b| {
        b.iter(|| chain.kinematics(black_box(&Q)))
    });
    let jacobian = chain.kinematics(&Q).jacobian;
    group.bench_function("pinv_projector", |b| {
        b.iter(|| {
            let pinv = pseudo_inverse(black_box(&jacobian)).expect("regular");
            null_space_projector(&jacobian, &pinv)
        })
    });
    let mut y = DMatrix::zeros(7, chain.parameter_count());
    group.bench_function("regressor", |b| {
        b.iter(|| chain.regressor_into(black_box(&Q), &QD, &QD, &A, &mut y))
    });
    group.bench_function("mass_matrix", |b| {
        b.iter(|| chain.mass_matrix(black_box(&Q), &phi))
    });
}

/// Median of one bench from criterion's saved estimates, ns.
fn median_ns(target: &Path, name: &str) -> Option<f64> {
    let file = target
        .join("criterion")
        .join(GROUP)
        .join(name)
        .join("new/estimates.json");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(file).ok()?).ok()?;
    json["median"]["point_estimate"].as_f64()
}

fn print_ratios(names: &[&str]) {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| crate_file("target"));
    let Some(baseline) = median_ns(&target, BASELINE) else {
        eprintln!(
            "no {BASELINE} estimate under {}; ratios not printed",
            target.display()
        );
        return;
    };
    println!("\n{:<18} {:>12} {:>10}", "stage", "median", "÷ mj_step");
    for name in names {
        if let Some(ns) = median_ns(&target, name) {
            println!("{name:<18} {:>9.3} µs {:>9.3}x", ns / 1000.0, ns / baseline);
        }
    }
}

fn main() {
    let mut criterion = Criterion::default().configure_from_args();
    {
        let mut group = criterion.benchmark_group(GROUP);
        bench_mj_step(&mut group);
        bench_robot_model(&mut group);
        group.finish();
    }
    criterion.final_summary();
    print_ratios(&[
        BASELINE,
        "fk_jacobian",
        "pinv_projector",
        "regressor",
        "mass_matrix",
    ]);
}
