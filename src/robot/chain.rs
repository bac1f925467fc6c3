//! `Chain`: the controller's serial-chain model of the arm, built from a URDF (see `urdf.rs`).

use nalgebra::{DVector, Matrix3, Vector3};

use super::parameters::{self, RigidInertia};

/// One revolute joint of the chain and the link it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    pub name: String,
    /// The link this joint moves (its URDF child).
    pub link: String,
    /// Rotation of this joint's frame at θ = 0 in the previous joint's frame (the root link's for
    /// the first joint); fixed joints in between are folded in.
    pub origin_rotation: Matrix3<f64>,
    /// Origin of this joint's frame in the previous joint's frame.
    pub origin_translation: Vector3<f64>,
    /// Unit rotation axis in this joint's frame.
    pub axis: Vector3<f64>,
    /// Position limits, rad (±∞ for a continuous joint).
    pub lower: f64,
    pub upper: f64,
    /// Velocity limit, rad/s (∞ when the URDF gives none).
    pub velocity_limit: f64,
    /// Effort limit, N·m (∞ when the URDF gives none).
    pub effort_limit: f64,
    /// Nominal viscous friction (URDF `<dynamics damping>`), N·m·s/rad.
    pub damping: f64,
}

/// Why a joint off the chain is locked where it is.
#[derive(Debug, Clone, PartialEq)]
pub enum LockReason {
    /// The caller gave the value.
    Given,
    /// 0, the default, within the joint's range.
    Zero,
    /// The joint's lower limit, because 0 is outside its range.
    LowerLimit,
    /// From its `<mimic>` of the named joint.
    Mimic(String),
}

impl std::fmt::Display for LockReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Given => write!(f, "given"),
            Self::Zero => write!(f, "default 0"),
            Self::LowerLimit => write!(f, "lower limit (0 is out of range)"),
            Self::Mimic(master) => write!(f, "mimics {master}"),
        }
    }
}

/// A movable joint off the chain (a finger, another branch), held at one value.
#[derive(Debug, Clone, PartialEq)]
pub struct LockedJoint {
    pub name: String,
    /// "revolute", "continuous" or "prismatic".
    pub kind: &'static str,
    /// m or rad.
    pub value: f64,
    pub reason: LockReason,
}

/// A link whose inertia is merged into a chain link (or into the fixed root).
#[derive(Debug, Clone, PartialEq)]
pub struct MergedLink {
    pub link: String,
    /// The chain link it rides on (the root link when it rides on the fixed base).
    pub into: String,
    pub mass: f64,
    /// Whether it lies on the path to the tip (attached by a fixed joint) rather than in a
    /// branch off it.
    pub on_chain: bool,
}

/// A fixed-base serial chain of revolute joints from a root link to a tip frame, with the nominal
/// inertias of its links.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    pub(super) source: String,
    pub(super) root_link: String,
    pub(super) tip_link: String,
    pub(super) joints: Vec<ChainJoint>,
    /// Tip frame in the last joint's frame (fixed joints after it, then any tool offset).
    pub(super) tip_rotation: Matrix3<f64>,
    pub(super) tip_translation: Vector3<f64>,
    /// Nominal inertia of the body each joint moves (fixed children merged), in its joint frame.
    pub(super) link_inertias: Vec<RigidInertia>,
    /// Nominal rotor inertia per joint (URDF has no field for it: zero unless set).
    pub(super) nominal_armature: Vec<f64>,
    /// Gravity in the root frame, m/s².
    pub(super) gravity: Vector3<f64>,
    /// Movable joints off the chain, locked.
    pub(super) locked: Vec<LockedJoint>,
    /// Links rigidly attached to chain links (or to the root), merged into them.
    pub(super) merged: Vec<MergedLink>,
}

impl Chain {
    /// Number of joints n.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    pub fn joints(&self) -> &[ChainJoint] {
        &self.joints
    }

    /// The file (or label) the chain was read from.
    pub fn source(&self) -> &str {
        &self.source
    }

    pub fn root_link(&self) -> &str {
        &self.root_link
    }

    pub fn tip_link(&self) -> &str {
        &self.tip_link
    }

    /// The movable joints off the chain and the values they are locked at.
    pub fn locked_joints(&self) -> &[LockedJoint] {
        &self.locked
    }

    /// The links whose inertia is merged into a chain link (fixed children, locked branches).
    pub fn merged_links(&self) -> &[MergedLink] {
        &self.merged
    }

    /// Gravity acceleration in the root frame (default (0, 0, −9.81)).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    pub fn set_gravity(&mut self, gravity: Vector3<f64>) {
        self.gravity = gravity;
    }

    /// Places the root in another frame (the plant's world): the root's pose there is
    /// (`rotation`, `translation`), folded into the first joint's origin. Gravity stays as it is,
    /// now in that frame.
    pub fn place_base(&mut self, rotation: &Matrix3<f64>, translation: &Vector3<f64>) {
        if let Some(first) = self.joints.first_mut() {
            first.origin_translation = translation + rotation * first.origin_translation;
            first.origin_rotation = rotation * first.origin_rotation;
        }
    }

    /// Appends a fixed tool transform (rotation, translation in the current tip frame).
    pub fn append_tool_offset(&mut self, rotation: Matrix3<f64>, translation: Vector3<f64>) {
        self.tip_translation += self.tip_rotation * translation;
        self.tip_rotation *= rotation;
    }

    /// Nominal inertia of the body joint `i` moves, in its joint frame.
    pub fn link_inertia(&self, i: usize) -> &RigidInertia {
        &self.link_inertias[i]
    }

    /// Sets the nominal rotor inertia (armature) of each joint, kg·m².
    pub fn set_nominal_armature(&mut self, armature: &[f64]) {
        self.nominal_armature.copy_from_slice(armature);
    }

    /// The URDF's nominal φ (layout in [`parameters`]).
    pub fn nominal_parameters(&self) -> DVector<f64> {
        let damping: Vec<f64> = self.joints.iter().map(|j| j.damping).collect();
        parameters::assemble(&self.link_inertias, &damping, &self.nominal_armature)
    }

    /// Number of entries of φ.
    pub fn parameter_count(&self) -> usize {
        parameters::PARAMS_PER_JOINT * self.dof()
    }

    /// Replaces the joints' position limits ([lower, upper] per joint, rad).
    pub fn set_position_limits(&mut self, limits: &[[f64; 2]]) {
        for (joint, &[lower, upper]) in self.joints.iter_mut().zip(limits) {
            joint.lower = lower;
            joint.upper = upper;
        }
    }

    /// Position limits as (lower, upper) per joint.
    pub fn position_limits(&self) -> Vec<(f64, f64)> {
        self.joints.iter().map(|j| (j.lower, j.upper)).collect()
    }
}
