//! Models embedded in the binary, so the default job needs no files on disk.

/// How scenarios and the command line name the embedded Panda plant.
pub const BUILTIN_PANDA: &str = "builtin:panda";

/// `models/panda.xml`: the MuJoCo plant.
pub const PANDA_MJCF: &str = include_str!("../models/panda.xml");

/// `models/panda.urdf`: the controller's description of the same arm.
pub const PANDA_URDF: &str = include_str!("../models/panda.urdf");
