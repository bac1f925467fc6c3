//! Models embedded in the binary, so the default job needs no files on disk, and loading a model
//! from either source.

use std::path::{Path, PathBuf};

use crate::mujoco::{Model, MujocoError};
use crate::robot::{Chain, RobotModelError, chain_from_urdf_file, chain_from_urdf_str};

/// How scenarios and the command line name the embedded Panda plant.
pub const BUILTIN_PANDA: &str = "builtin:panda";

/// `models/panda.xml`: the MuJoCo plant.
pub const PANDA_MJCF: &str = include_str!("../models/panda.xml");

/// `models/panda.urdf`: the controller's description of the same arm.
pub const PANDA_URDF: &str = include_str!("../models/panda.urdf");

/// Where a model comes from: a file, or the model embedded in the binary.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub enum ModelSource {
    Builtin,
    File(PathBuf),
}

impl ModelSource {
    /// [`BUILTIN_PANDA`], or a path resolved against `base`; another `builtin:` name is an
    /// error listing the built-ins.
    pub fn from_spec(spec: &str, base: &Path) -> Result<Self, String> {
        if spec == BUILTIN_PANDA {
            Ok(Self::Builtin)
        } else if spec.starts_with("builtin:") {
            Err(format!(
                "{spec:?} is not a built-in model; the built-ins are: {BUILTIN_PANDA}"
            ))
        } else if spec.is_empty() {
            Err("needs a model: a file path or builtin:panda".into())
        } else {
            Ok(Self::File(base.join(spec)))
        }
    }

    /// The plant's MJCF.
    pub fn load_mjcf(&self) -> Result<Model, MujocoError> {
        match self {
            Self::Builtin => Model::from_xml_str(BUILTIN_PANDA, PANDA_MJCF),
            Self::File(path) => Model::from_file(path),
        }
    }

    /// The controller's URDF chain, to `tip` (default: the single leaf).
    pub fn load_urdf(&self, tip: Option<&str>) -> Result<Chain, RobotModelError> {
        match self {
            Self::Builtin => chain_from_urdf_str(BUILTIN_PANDA, PANDA_URDF, tip),
            Self::File(path) => chain_from_urdf_file(path, tip),
        }
    }
}
