//! `Data`: the simulation state of one `Model`, with guarded engine calls and divergence checks.

use std::ffi::{c_char, c_int};
use std::ptr::NonNull;
use std::sync::Arc;

use super::arm::EndEffector;
use super::error::{DivergenceReason, MujocoError};
use super::ffi;
use super::handlers::{self, ERROR_BUFFER_LEN};
use super::model::Model;

/// MuJoCo's own divergence checks; each one resets the simulation to t = 0 when it fires.
const DIVERGENCE_WARNINGS: [(ffi::mjtWarning, &str); 3] = [
    (ffi::mjtWarning::mjWARN_BADQPOS, "mjWARN_BADQPOS"),
    (ffi::mjtWarning::mjWARN_BADQVEL, "mjWARN_BADQVEL"),
    (ffi::mjtWarning::mjWARN_BADQACC, "mjWARN_BADQACC"),
];

/// The state of a simulation of `model`. Holds an `Arc` of its model, so it cannot outlive it.
///
/// After an engine error or a divergence the `Data` is *poisoned*: every engine call returns
/// [`MujocoError::NeedsReset`] until [`Data::reset`] is called.
pub struct Data {
    raw: NonNull<ffi::mjData>,
    model: Arc<Model>,
    poisoned: bool,
    /// `mj_step1` has run at the current state (see [`Data::begin_step`]): the time and the
    /// divergence counts from before it, for the `mj_step2` that completes the step. Anything
    /// that moves the state or the model's constants clears it.
    begun_step: Option<(f64, [c_int; DIVERGENCE_WARNINGS.len()])>,
}

// SAFETY: an `mjData` is owned memory used only through `&mut self` (or read through `&self`);
// MuJoCo keeps no thread-affine state in it, and the error guard's jump target is thread-local.
// It is deliberately not `Sync`.
unsafe impl Send for Data {}

impl Drop for Data {
    fn drop(&mut self) {
        // SAFETY: `raw` came from `mj_makeData` and is freed exactly once, before the model.
        unsafe { ffi::mj_deleteData(self.raw.as_ptr()) }
    }
}

type EngineFn = unsafe extern "C" fn(*const ffi::mjModel, *mut ffi::mjData);

impl Data {
    /// Allocates the state of `model`, at its reference configuration (`qpos0`).
    pub fn new(model: Arc<Model>) -> Result<Self, MujocoError> {
        handlers::install();
        let mut err = [0 as c_char; ERROR_BUFFER_LEN];
        let mut raw: *mut ffi::mjData = std::ptr::null_mut();
        // SAFETY: valid model, out-pointer and buffer of the given size.
        let status = unsafe {
            ffi::mjh_guard_make_data(
                model.as_ptr(),
                &mut raw,
                err.as_mut_ptr(),
                ERROR_BUFFER_LEN as c_int,
            )
        };
        match NonNull::new(raw) {
            Some(raw) if status == 0 => Ok(Self {
                raw,
                model,
                poisoned: false,
                begun_step: None,
            }),
            _ => Err(MujocoError::Engine {
                call: "mj_makeData",
                source_name: model.source_name().to_string(),
                time: 0.0,
                message: handlers::message_from_buffer(&err),
            }),
        }
    }

    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The model to change in place, when this data is its only holder.
    pub fn model_mut(&mut self) -> Option<&mut Model> {
        Arc::get_mut(&mut self.model)
    }

    fn raw(&self) -> &ffi::mjData {
        // SAFETY: valid for the lifetime of `self`.
        unsafe { self.raw.as_ref() }
    }

    /// Simulation time, s.
    pub fn time(&self) -> f64 {
        self.raw().time
    }

    /// Whether an earlier error left this `Data` needing [`Data::reset`].
    pub fn needs_reset(&self) -> bool {
        self.poisoned
    }

    /// Resets to the model's reference state at t = 0 and clears the poisoned flag.
    pub fn reset(&mut self) {
        // SAFETY: `mj_resetData` only writes the arrays of `raw` and never raises an error.
        unsafe { ffi::mj_resetData(self.model.as_ptr(), self.raw.as_ptr()) };
        self.poisoned = false;
        self.begun_step = None;
    }

    /// Welds a rigid payload to `body` (mass kg, centre of mass and principal moments about it in
    /// the body frame, principal axes along the body's): the body's inertia becomes the combined
    /// one and MuJoCo's derived constants are recomputed ([`Data::recompute_constants`], which
    /// keeps the state). Needs sole ownership of the model (the plant's own).
    pub fn attach_payload(
        &mut self,
        body: usize,
        mass: f64,
        com: [f64; 3],
        inertia: [f64; 3],
    ) -> Result<(), MujocoError> {
        use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
        self.check_usable()?;
        let nb = self.model.nbody();
        let model = Arc::get_mut(&mut self.model).ok_or_else(|| {
            MujocoError::InvalidArgument(
                "the model is shared; a payload needs the plant's own model".into(),
            )
        })?;
        if body == 0 || body >= nb {
            return Err(MujocoError::InvalidArgument(format!(
                "body {body} cannot carry a payload"
            )));
        }
        let m0 = model.body_mass()[body];
        let c0 = Vector3::from_row_slice(&model.body_ipos()[3 * body..3 * body + 3]);
        let q0 = &model.body_iquat()[4 * body..4 * body + 4];
        let r0 = UnitQuaternion::from_quaternion(Quaternion::new(q0[0], q0[1], q0[2], q0[3]))
            .to_rotation_matrix();
        let i0 = r0.matrix()
            * Matrix3::from_diagonal(&Vector3::from_row_slice(
                &model.body_inertia()[3 * body..3 * body + 3],
            ))
            * r0.matrix().transpose();
        let (c1, i1) = (
            Vector3::from(com),
            Matrix3::from_diagonal(&Vector3::from(inertia)),
        );
        let total = m0 + mass;
        let c = (c0 * m0 + c1 * mass) / total;
        let shift = |i: Matrix3<f64>, m: f64, p: Vector3<f64>| {
            let d = p - c;
            i + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * m
        };
        let combined = shift(i0, m0, c0) + shift(i1, mass, c1);
        let eigen = crate::robot::eigen::symmetric_eigen3(combined).ok_or_else(|| {
            MujocoError::InvalidArgument(format!(
                "the payload ({mass} kg at {com:?}, moments {inertia:?}) gives the body no \
                 finite inertia"
            ))
        })?;
        let mut axes = eigen.eigenvectors;
        if axes.determinant() < 0.0 {
            axes.column_mut(2).neg_mut();
        }
        let quat = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(axes));
        let raw = model.raw_mut();
        // SAFETY: `body` < nbody, and each array has the per-body width documented in mjmodel.h.
        unsafe {
            *raw.body_mass.add(body) = total;
            for k in 0..3 {
                *raw.body_ipos.add(3 * body + k) = c[k];
                *raw.body_inertia.add(3 * body + k) = eigen.eigenvalues[k];
            }
            let q = [quat.w, quat.i, quat.j, quat.k];
            for (k, value) in q.iter().enumerate() {
                *raw.body_iquat.add(4 * body + k) = *value;
            }
        }
        self.recompute_constants()
    }

    /// `mj_setConst`: MuJoCo's derived constants (subtree masses, inverse weights, …) recomputed
    /// after the model's inertias changed. `mj_setConst` computes them at the reference
    /// configuration and leaves the state there: the whole state (every joint's position and
    /// velocity, the activations, the clock) is put back and the derived quantities recomputed
    /// from it (`mj_forward`). Needs sole ownership of the model (the plant's own).
    pub fn recompute_constants(&mut self) -> Result<(), MujocoError> {
        self.check_usable()?;
        let state = (
            self.qpos().to_vec(),
            self.qvel().to_vec(),
            self.act().to_vec(),
            self.time(),
        );
        self.set_constants()?;
        let (qpos, qvel, act, time) = state;
        self.qpos_mut().copy_from_slice(&qpos);
        self.qvel_mut().copy_from_slice(&qvel);
        self.act_mut().copy_from_slice(&act);
        // SAFETY: a plain field of the valid, exclusively borrowed data.
        unsafe { self.raw.as_mut().time = time };
        self.forward()
    }

    /// `mj_setConst` itself, leaving the state at the reference configuration.
    fn set_constants(&mut self) -> Result<(), MujocoError> {
        self.begun_step = None;
        let model = Arc::get_mut(&mut self.model).ok_or_else(|| {
            MujocoError::InvalidArgument(
                "the model is shared; recomputing its constants needs the plant's own model".into(),
            )
        })?;
        let raw = model.raw_mut();
        let mut err = [0 as c_char; ERROR_BUFFER_LEN];
        // SAFETY: valid, exclusively borrowed model and data; buffer of the given size.
        let status = unsafe {
            ffi::mjh_guard_set_const(
                raw,
                self.raw.as_ptr(),
                err.as_mut_ptr(),
                ERROR_BUFFER_LEN as c_int,
            )
        };
        self.finish_call("mj_setConst", status, &err)
    }

    /// One physics step, checked for engine errors and divergence: `mj_step`, or `mj_step2` when
    /// [`Data::begin_step`] already ran its first half at this state.
    pub fn step(&mut self) -> Result<(), MujocoError> {
        match self.begun_step.take() {
            Some((before, warnings_before)) => {
                self.call("mj_step2", ffi::mj_step2)?;
                self.check_divergence(before, warnings_before)
            }
            None => {
                let before = self.time();
                let warnings_before = self.divergence_counts();
                self.call("mj_step", ffi::mj_step)?;
                self.check_divergence(before, warnings_before)
            }
        }
    }

    /// Runs the first half of the next step now (`mj_step1`: positions and velocities, so the
    /// frames, sites and Jacobians are those of the current state), where splitting changes
    /// nothing: with the Euler and implicit integrators `mj_step1` + `mj_step2` is `mj_step`
    /// (same stages, same order), and controls and applied forces set in between act in
    /// `mj_step2`. With any other integrator (RK4, whose split falls back to Euler, or one this
    /// layer does not know) it runs `mj_kinematics` instead. Either way the world poses are
    /// current afterwards; the work of `mj_step1` is not repeated by the next [`Data::step`].
    pub fn begin_step(&mut self) -> Result<(), MujocoError> {
        use super::integrator::Integrator;
        if self.begun_step.is_some() {
            return Ok(());
        }
        let exact_split = matches!(
            self.model.integrator(),
            Some(Integrator::Euler | Integrator::Implicit | Integrator::ImplicitFast)
        );
        if !exact_split {
            return self.frame_kinematics();
        }
        let before = (self.time(), self.divergence_counts());
        self.call("mj_step1", ffi::mj_step1)?;
        self.begun_step = Some(before);
        Ok(())
    }

    /// M x into `out` by MuJoCo's own sparse mass matrix (`mj_mulM`; nv entries each), when
    /// [`Data::begin_step`] has run `mj_step1` at the current state and so left `qM` current;
    /// `false` (and `out` untouched) otherwise. Allocates nothing.
    pub fn mass_matrix_times(&self, x: &[f64], out: &mut [f64]) -> bool {
        let nv = self.model.nv();
        assert!(x.len() == nv && out.len() == nv, "M x needs nv entries");
        if self.begun_step.is_none() {
            return false;
        }
        // SAFETY: both slices have nv entries; `qM` was computed by `mj_step1` at this state
        // (`begun_step` is cleared by every change of the state or the model).
        unsafe {
            ffi::mj_mulM(
                self.model.as_ptr(),
                self.raw.as_ptr(),
                out.as_mut_ptr(),
                x.as_ptr(),
            )
        };
        true
    }

    /// `mj_forward`: positions to accelerations, without integrating.
    pub fn forward(&mut self) -> Result<(), MujocoError> {
        self.call("mj_forward", ffi::mj_forward)
    }

    /// `mj_inverse`: the generalised forces (`qfrc_inverse`) that produce the current `qacc`.
    pub fn inverse(&mut self) -> Result<(), MujocoError> {
        self.call("mj_inverse", ffi::mj_inverse)
    }

    /// `mj_kinematics` alone: the world poses of bodies, sites and geoms at the current `qpos`.
    fn frame_kinematics(&mut self) -> Result<(), MujocoError> {
        self.call("mj_kinematics", ffi::mj_kinematics)
    }

    /// `mj_kinematics` then `mj_comPos`: frames and the quantities `mj_jacSite` needs.
    pub fn kinematics(&mut self) -> Result<(), MujocoError> {
        self.call("mj_kinematics", ffi::mj_kinematics)?;
        self.call("mj_comPos", ffi::mj_comPos)
    }

    /// Potential and kinetic energy (J) of the current state, recomputed with `mj_forward`.
    /// MuJoCo 2.2.2 computes energy only when the model enables it
    /// ([`Model::set_energy_enabled`]).
    pub fn energy(&mut self) -> Result<(f64, f64), MujocoError> {
        if !self.model.energy_enabled() {
            return Err(MujocoError::InvalidArgument(format!(
                "energy is not computed for {}: enable it on the model first",
                self.model.source_name()
            )));
        }
        self.forward()?;
        let [potential, kinetic] = self.raw().energy;
        Ok((potential, kinetic))
    }

    /// Recursive Newton–Euler (`mj_rne`): M·qacc + c(q, q̇) with `with_acceleration`, else the
    /// bias force c(q, q̇) (Coriolis, centrifugal and gravity). Excludes passive forces.
    pub fn rne(&mut self, with_acceleration: bool) -> Result<Vec<f64>, MujocoError> {
        self.check_usable()?;
        let mut out = vec![0.0; self.model.nv()];
        let mut err = [0 as c_char; ERROR_BUFFER_LEN];
        // SAFETY: valid model and data; `out` has nv entries as mj_rne requires.
        let status = unsafe {
            ffi::mjh_guard_rne(
                self.model.as_ptr(),
                self.raw.as_ptr(),
                c_int::from(with_acceleration),
                out.as_mut_ptr(),
                err.as_mut_ptr(),
                ERROR_BUFFER_LEN as c_int,
            )
        };
        self.finish_call("mj_rne", status, &err)?;
        Ok(out)
    }

    /// The dense nv×nv joint-space inertia matrix (row-major, armature included), from the sparse
    /// `qM` computed by the last `forward`.
    pub fn full_mass_matrix(&self) -> Vec<f64> {
        let nv = self.model.nv();
        let mut out = vec![0.0; nv * nv];
        // SAFETY: `out` has nv² entries; the data belongs to the model and was forwarded.
        unsafe {
            super::engine::full_mass_matrix(self.model.as_ptr(), self.raw(), out.as_mut_ptr())
        };
        out
    }

    /// Translational and rotational Jacobians of a site (each 3×nv, row-major), world frame.
    /// Needs `kinematics` (or `forward`) at the current `qpos` first.
    pub fn site_jacobian(&self, site: usize) -> Result<(Vec<f64>, Vec<f64>), MujocoError> {
        let id = self.site_id(site)?;
        let nv = self.model.nv();
        let (mut jacp, mut jacr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
        // SAFETY: valid site id; each output has 3·nv entries. `mj_jacSite` allocates nothing.
        unsafe {
            ffi::mj_jacSite(
                self.model.as_ptr(),
                self.raw.as_ptr(),
                jacp.as_mut_ptr(),
                jacr.as_mut_ptr(),
                id,
            )
        };
        Ok((jacp, jacr))
    }

    /// World position of a site, from the last kinematics pass.
    pub fn site_position(&self, site: usize) -> Result<[f64; 3], MujocoError> {
        let id = self.site_id(site)? as usize;
        let all = self.array(self.raw().site_xpos, 3 * self.model.nsite());
        Ok([all[3 * id], all[3 * id + 1], all[3 * id + 2]])
    }

    /// World rotation matrix of a site (row-major), from the last kinematics pass.
    pub fn site_rotation(&self, site: usize) -> Result<[f64; 9], MujocoError> {
        let id = self.site_id(site)? as usize;
        let all = self.array(self.raw().site_xmat, 9 * self.model.nsite());
        let mut out = [0.0; 9];
        out.copy_from_slice(&all[9 * id..9 * id + 9]);
        Ok(out)
    }

    /// World position and rotation (row-major 3×3) of an end-effector frame, from the last
    /// kinematics pass.
    pub fn frame_pose(&self, frame: &EndEffector) -> Result<([f64; 3], [f64; 9]), MujocoError> {
        match *frame {
            EndEffector::Site(s) => Ok((self.site_position(s)?, self.site_rotation(s)?)),
            EndEffector::Body(b) => self.body_pose(b),
        }
    }

    /// Translational and rotational Jacobians (each 3×nv, row-major, world frame) of an
    /// end-effector frame: `mj_jacSite`, or `mj_jacBody` at a body's origin. Needs `kinematics`.
    pub fn frame_jacobian(&self, frame: &EndEffector) -> Result<(Vec<f64>, Vec<f64>), MujocoError> {
        match *frame {
            EndEffector::Site(s) => self.site_jacobian(s),
            EndEffector::Body(b) => {
                let nb = self.model.nbody();
                if b >= nb {
                    return Err(MujocoError::InvalidArgument(format!(
                        "body {b} out of range (model has {nb})"
                    )));
                }
                let nv = self.model.nv();
                let (mut jacp, mut jacr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
                // SAFETY: valid body id; each output has 3·nv entries; allocates nothing.
                unsafe {
                    ffi::mj_jacBody(
                        self.model.as_ptr(),
                        self.raw.as_ptr(),
                        jacp.as_mut_ptr(),
                        jacr.as_mut_ptr(),
                        b as c_int,
                    )
                };
                Ok((jacp, jacr))
            }
        }
    }

    /// Resets to keyframe `key` (`mj_resetDataKeyframe`: time, qpos, qvel, act, ctrl) and clears
    /// the poisoned flag.
    pub fn reset_to_keyframe(&mut self, key: usize) -> Result<(), MujocoError> {
        let nkey = self.model.nkey();
        let Ok(id) = c_int::try_from(key) else {
            return Err(MujocoError::InvalidArgument(format!(
                "keyframe {key} out of range"
            )));
        };
        if key >= nkey {
            return Err(MujocoError::InvalidArgument(format!(
                "keyframe {key} out of range (model has {nkey})"
            )));
        }
        // SAFETY: the key id is in range, so MuJoCo raises no error; it only writes `raw`'s arrays.
        unsafe { ffi::mj_resetDataKeyframe(self.model.as_ptr(), self.raw.as_ptr(), id) };
        self.poisoned = false;
        self.begun_step = None;
        self.forward()
    }

    /// Actuator moments as a dense nactuator × nv matrix (row-major), from the last `forward`.
    pub fn actuator_moment(&self) -> Vec<f64> {
        // SAFETY: the data belongs to the model; `forward` filled the moments.
        unsafe { super::engine::actuator_moments(self.model.raw(), self.raw()) }
    }

    /// World position and rotation (row-major 3×3) of a body frame, from the last kinematics pass.
    pub fn body_pose(&self, body: usize) -> Result<([f64; 3], [f64; 9]), MujocoError> {
        let nb = self.model.nbody();
        if body >= nb {
            return Err(MujocoError::InvalidArgument(format!(
                "body {body} out of range (model has {nb})"
            )));
        }
        let xpos = self.array(self.raw().xpos, 3 * nb);
        let xmat = self.array(self.raw().xmat, 9 * nb);
        let mut rotation = [0.0; 9];
        rotation.copy_from_slice(&xmat[9 * body..9 * body + 9]);
        Ok((
            [xpos[3 * body], xpos[3 * body + 1], xpos[3 * body + 2]],
            rotation,
        ))
    }

    /// A joint's anchor point and unit axis in the world frame, from the last kinematics pass.
    pub fn joint_axis(&self, joint: usize) -> Result<([f64; 3], [f64; 3]), MujocoError> {
        let n = self.model.njnt();
        if joint >= n {
            return Err(MujocoError::InvalidArgument(format!(
                "joint {joint} out of range (model has {n})"
            )));
        }
        let anchor = self.array(self.raw().xanchor, 3 * n);
        let axis = self.array(self.raw().xaxis, 3 * n);
        let pick = |v: &[f64]| [v[3 * joint], v[3 * joint + 1], v[3 * joint + 2]];
        Ok((pick(anchor), pick(axis)))
    }

    /// A body's centre of mass and the rotation (row-major) of its principal inertia frame in
    /// the world, from the last kinematics pass.
    pub fn body_inertia_frame(&self, body: usize) -> Result<([f64; 3], [f64; 9]), MujocoError> {
        let nb = self.model.nbody();
        if body >= nb {
            return Err(MujocoError::InvalidArgument(format!(
                "body {body} out of range (model has {nb})"
            )));
        }
        let xipos = self.array(self.raw().xipos, 3 * nb);
        let ximat = self.array(self.raw().ximat, 9 * nb);
        let mut rotation = [0.0; 9];
        rotation.copy_from_slice(&ximat[9 * body..9 * body + 9]);
        Ok((
            [xipos[3 * body], xipos[3 * body + 1], xipos[3 * body + 2]],
            rotation,
        ))
    }

    pub fn qpos(&self) -> &[f64] {
        self.array(self.raw().qpos, self.model.nq())
    }
    pub fn qvel(&self) -> &[f64] {
        self.array(self.raw().qvel, self.model.nv())
    }
    /// The actuators' activations.
    pub fn act(&self) -> &[f64] {
        self.array(self.raw().act, self.model.na())
    }
    pub fn act_mut(&mut self) -> &mut [f64] {
        self.begun_step = None;
        let (ptr, n) = (self.raw().act, self.model.na());
        self.array_mut(ptr, n)
    }
    pub fn qacc(&self) -> &[f64] {
        self.array(self.raw().qacc, self.model.nv())
    }
    pub fn ctrl(&self) -> &[f64] {
        self.array(self.raw().ctrl, self.model.nu())
    }
    /// Actuator `a`'s force (its first output on 4.x), as the last forward computed it.
    pub fn actuator_force_of(&self, a: usize) -> f64 {
        let rows = super::engine::outputs(self.model.raw());
        self.array(self.raw().actuator_force, rows)[super::engine::output_row(self.model.raw(), a)]
    }
    pub fn qfrc_applied(&self) -> &[f64] {
        self.array(self.raw().qfrc_applied, self.model.nv())
    }
    pub fn qfrc_actuator(&self) -> &[f64] {
        self.array(self.raw().qfrc_actuator, self.model.nv())
    }
    pub fn qfrc_passive(&self) -> &[f64] {
        self.array(self.raw().qfrc_passive, self.model.nv())
    }
    pub fn qfrc_constraint(&self) -> &[f64] {
        self.array(self.raw().qfrc_constraint, self.model.nv())
    }
    pub fn qfrc_inverse(&self) -> &[f64] {
        self.array(self.raw().qfrc_inverse, self.model.nv())
    }
    pub fn qpos_mut(&mut self) -> &mut [f64] {
        self.begun_step = None;
        let (ptr, n) = (self.raw().qpos, self.model.nq());
        self.array_mut(ptr, n)
    }
    pub fn qvel_mut(&mut self) -> &mut [f64] {
        self.begun_step = None;
        let (ptr, n) = (self.raw().qvel, self.model.nv());
        self.array_mut(ptr, n)
    }
    pub fn qacc_mut(&mut self) -> &mut [f64] {
        let (ptr, n) = (self.raw().qacc, self.model.nv());
        self.array_mut(ptr, n)
    }
    pub fn ctrl_mut(&mut self) -> &mut [f64] {
        let (ptr, n) = (self.raw().ctrl, self.model.nu());
        self.array_mut(ptr, n)
    }
    /// Cartesian force and torque (world frame, at the body's centre of mass) applied to each body,
    /// 6 per body.
    pub fn xfrc_applied_mut(&mut self) -> &mut [f64] {
        let (ptr, n) = (self.raw().xfrc_applied, 6 * self.model.nbody());
        self.array_mut(ptr, n)
    }

    pub fn qfrc_applied_mut(&mut self) -> &mut [f64] {
        let (ptr, n) = (self.raw().qfrc_applied, self.model.nv());
        self.array_mut(ptr, n)
    }

    fn site_id(&self, site: usize) -> Result<c_int, MujocoError> {
        if site >= self.model.nsite() {
            return Err(MujocoError::InvalidArgument(format!(
                "site {site} out of range (model has {})",
                self.model.nsite()
            )));
        }
        Ok(site as c_int)
    }

    fn check_usable(&self) -> Result<(), MujocoError> {
        if self.poisoned {
            Err(MujocoError::NeedsReset)
        } else {
            Ok(())
        }
    }

    /// Runs one engine function under the error guard.
    fn call(&mut self, name: &'static str, f: EngineFn) -> Result<(), MujocoError> {
        self.check_usable()?;
        let mut err = [0 as c_char; ERROR_BUFFER_LEN];
        // SAFETY: valid model and data; `f` is a MuJoCo entry point of this exact signature,
        // called through the guard so an engine error returns here instead of exiting.
        let status = unsafe {
            ffi::mjh_guard(
                Some(f),
                self.model.as_ptr(),
                self.raw.as_ptr(),
                err.as_mut_ptr(),
                ERROR_BUFFER_LEN as c_int,
            )
        };
        self.finish_call(name, status, &err)
    }

    fn finish_call(
        &mut self,
        call: &'static str,
        status: c_int,
        err: &[c_char],
    ) -> Result<(), MujocoError> {
        if status == 0 {
            return Ok(());
        }
        self.poisoned = true;
        Err(MujocoError::Engine {
            call,
            source_name: self.model.source_name().to_string(),
            time: self.time(),
            message: handlers::message_from_buffer(err),
        })
    }

    fn divergence_counts(&self) -> [c_int; DIVERGENCE_WARNINGS.len()] {
        DIVERGENCE_WARNINGS.map(|(w, _)| self.raw().warning[w as usize].number)
    }

    /// After a step from `before`: MuJoCo's own checks did not fire (they would have reset the
    /// state to t = 0), the clock advanced by one timestep, and the joint state is finite.
    fn check_divergence(
        &mut self,
        before: f64,
        warnings_before: [c_int; DIVERGENCE_WARNINGS.len()],
    ) -> Result<(), MujocoError> {
        let warnings_after = self.divergence_counts();
        let reason = if let Some(i) =
            (0..DIVERGENCE_WARNINGS.len()).find(|&i| warnings_after[i] != warnings_before[i])
        {
            let (kind, name) = DIVERGENCE_WARNINGS[i];
            Some(DivergenceReason::EngineCheck {
                warning: name,
                detail: self.raw().warning[kind as usize].lastinfo,
            })
        } else if let Some(index) = self
            .qpos()
            .iter()
            .chain(self.qvel())
            .position(|x| !x.is_finite())
        {
            Some(DivergenceReason::NonFiniteState { index })
        } else {
            let expected = before + self.model.timestep();
            let now = self.time();
            ((now - expected).abs() > 1e-9 * expected.abs().max(1.0)).then_some(
                DivergenceReason::ClockJump {
                    from: before,
                    to: now,
                },
            )
        };
        match reason {
            None => Ok(()),
            Some(reason) => {
                self.poisoned = true;
                Err(MujocoError::Diverged {
                    time: before,
                    reason,
                })
            }
        }
    }

    fn array<T>(&self, ptr: *const T, len: usize) -> &[T] {
        if len == 0 || ptr.is_null() {
            return &[];
        }
        // SAFETY: MuJoCo allocates each data array with the length documented in mjdata.h,
        // which the callers pass; the memory lives as long as `self`.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }

    fn array_mut<T>(&mut self, ptr: *mut T, len: usize) -> &mut [T] {
        if len == 0 || ptr.is_null() {
            return &mut [];
        }
        // SAFETY: as in `array`, with exclusive access through `&mut self`.
        unsafe { std::slice::from_raw_parts_mut(ptr, len) }
    }
}
