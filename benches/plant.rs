//! Cost of the plant itself: one bare `mj_step` of `models/panda.xml`, the baseline every other
//! bench is reported against.

use std::path::Path;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use mjharness::mujoco::{Data, Model};

fn bench_mj_step(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/panda.xml");
    let model = Arc::new(Model::from_file(&path).expect("models/panda.xml loads"));
    let mut data = Data::new(model).expect("mjData allocates");
    // A moving arm at mid-range, torques zero: the frictionloss constraints are active.
    data.qpos_mut()
        .copy_from_slice(&[0.3, -0.2, 0.1, -1.8, 0.2, 1.6, 0.4]);
    data.qvel_mut().fill(0.5);
    let start_q = data.qpos().to_vec();
    let start_v = data.qvel().to_vec();
    c.bench_function("mj_step panda.xml", |b| {
        let mut n = 0u32;
        b.iter(|| {
            n += 1;
            if n == 2000 {
                // Keep the arm away from its joint limits, where extra constraint rows appear.
                data.reset();
                data.qpos_mut().copy_from_slice(&start_q);
                data.qvel_mut().copy_from_slice(&start_v);
                n = 0;
            }
            data.step().expect("the arm steps");
        })
    });
}

criterion_group!(benches, bench_mj_step);
criterion_main!(benches);
