//! Shared helpers of the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::Arc;

use mjharness::models::PANDA_MJCF;
use mjharness::mujoco::Model;

/// Path of a file under the crate root.
pub fn crate_path(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// The Panda plant loaded from `models/panda.xml`.
pub fn panda_model() -> Arc<Model> {
    Arc::new(Model::from_file(&crate_path("models/panda.xml")).expect("models/panda.xml loads"))
}

/// The embedded Panda with its MJCF text edited by `edit` before loading.
pub fn panda_model_edited(edit: impl Fn(String) -> String) -> Model {
    Model::from_xml_str("edited-panda.xml", &edit(PANDA_MJCF.to_string()))
        .expect("edited panda loads")
}

/// Deterministic pseudo-random numbers in [lo, hi) (a small LCG: tests need repeatability, not
/// statistical quality).
pub struct Lcg(u64);

impl Lcg {
    pub fn new(seed: u64) -> Self {
        Self(
            seed.wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407),
        )
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let unit = (self.0 >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * unit
    }
}

/// A random configuration strictly inside the joint ranges of `model`.
pub fn random_configuration(model: &Model, rng: &mut Lcg) -> Vec<f64> {
    (0..model.njnt())
        .map(|j| {
            let r = &model.jnt_range()[2 * j..2 * j + 2];
            let margin = 0.02 * (r[1] - r[0]);
            rng.uniform(r[0] + margin, r[1] - margin)
        })
        .collect()
}
