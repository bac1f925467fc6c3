//! `Model`: an owned, compiled `mjModel`.

use std::ffi::{CStr, CString, c_char, c_int};
use std::path::Path;
use std::ptr::NonNull;
use std::sync::Mutex;

use super::error::MujocoError;
use super::ffi;
use super::handlers::{self, ERROR_BUFFER_LEN};

/// MuJoCo 2.2.2's XML loader is not re-entrant; loads are serialised.
static LOAD_LOCK: Mutex<()> = Mutex::new(());

/// A compiled MuJoCo model. Freed with `mj_deleteModel` on drop.
pub struct Model {
    raw: NonNull<ffi::mjModel>,
    source_name: String,
}

// SAFETY: an `mjModel` is a plain block of memory that MuJoCo only reads during simulation; the
// only mutation offered (`*_mut` accessors) takes `&mut self`, so shared access is read-only.
unsafe impl Send for Model {}
unsafe impl Sync for Model {}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: `raw` came from `mj_loadXML` and is freed exactly once.
        unsafe { ffi::mj_deleteModel(self.raw.as_ptr()) }
    }
}

/// The kinds of named MuJoCo objects the harness looks up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectKind {
    Body,
    Joint,
    Actuator,
    Site,
}

/// The geom shapes the harness draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeomShape {
    Plane,
    Sphere,
    Capsule,
    Cylinder,
    Box,
    /// Anything else (meshes, height fields, ellipsoids), not drawn.
    Other,
}

impl GeomShape {
    pub fn of(raw: i32) -> Self {
        use ffi::mjtGeom::*;
        match raw {
            x if x == mjGEOM_PLANE as i32 => Self::Plane,
            x if x == mjGEOM_SPHERE as i32 => Self::Sphere,
            x if x == mjGEOM_CAPSULE as i32 => Self::Capsule,
            x if x == mjGEOM_CYLINDER as i32 => Self::Cylinder,
            x if x == mjGEOM_BOX as i32 => Self::Box,
            _ => Self::Other,
        }
    }
}

impl ObjectKind {
    fn raw(self) -> c_int {
        (match self {
            Self::Body => ffi::mjtObj::mjOBJ_BODY,
            Self::Joint => ffi::mjtObj::mjOBJ_JOINT,
            Self::Actuator => ffi::mjtObj::mjOBJ_ACTUATOR,
            Self::Site => ffi::mjtObj::mjOBJ_SITE,
        }) as c_int
    }
}

/// Numerical integrators of MuJoCo 2.2.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    Euler,
    Rk4,
    Implicit,
}

impl Integrator {
    pub fn name(self) -> &'static str {
        match self {
            Self::Euler => "Euler",
            Self::Rk4 => "RK4",
            Self::Implicit => "implicit",
        }
    }
}

impl Model {
    /// Loads and compiles an MJCF file.
    pub fn from_file(path: &Path) -> Result<Self, MujocoError> {
        let source_name = path.display().to_string();
        if !path.is_file() {
            return Err(MujocoError::Load {
                source_name,
                message: if path.is_dir() {
                    "is a folder, not an MJCF file".into()
                } else {
                    "no such file".into()
                },
            });
        }
        let c_path =
            CString::new(path.as_os_str().as_encoded_bytes()).map_err(|_| MujocoError::Load {
                source_name: source_name.clone(),
                message: "the path contains a NUL byte".into(),
            })?;
        load(&c_path, std::ptr::null(), source_name)
    }

    /// Loads and compiles MJCF text held in memory (e.g. the model embedded in the binary), through
    /// MuJoCo's virtual file system. `name` is used in messages and as the virtual file name; the
    /// model must not include other files.
    pub fn from_xml_str(name: &str, xml: &str) -> Result<Self, MujocoError> {
        let load_error = |message: &str| MujocoError::Load {
            source_name: name.to_string(),
            message: message.to_string(),
        };
        let file_name: String = Path::new(name)
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .filter(|f| !f.is_empty())
            .unwrap_or_else(|| "model.xml".into());
        let c_name = CString::new(file_name).map_err(|_| load_error("name contains a NUL"))?;
        let size = c_int::try_from(xml.len()).map_err(|_| load_error("model text too large"))?;
        handlers::install();
        let vfs = Vfs::new();
        // SAFETY: `vfs` is a valid, default-initialised mjVFS; the new slot's buffer has `size`
        // bytes, into which exactly `size` bytes are copied.
        unsafe {
            match ffi::mj_makeEmptyFileVFS(vfs.0, c_name.as_ptr(), size) {
                0 => {}
                1 => return Err(load_error("MuJoCo's virtual file system is full")),
                _ => return Err(load_error("duplicate virtual file name")),
            }
            let slot = usize::try_from((*vfs.0).nfile - 1).expect("a file was just added");
            std::ptr::copy_nonoverlapping(
                xml.as_ptr(),
                (*vfs.0).filedata[slot].cast::<u8>(),
                xml.len(),
            );
        }
        load(&c_name, vfs.0, name.to_string())
    }

    /// The file (or label) the model was loaded from, for messages.
    pub fn source_name(&self) -> &str {
        &self.source_name
    }

    pub(crate) fn raw(&self) -> &ffi::mjModel {
        // SAFETY: `raw` is valid for the lifetime of `self`.
        unsafe { self.raw.as_ref() }
    }

    pub(crate) fn as_ptr(&self) -> *const ffi::mjModel {
        self.raw.as_ptr()
    }

    pub(crate) fn raw_mut(&mut self) -> &mut ffi::mjModel {
        // SAFETY: `&mut self` gives exclusive access.
        unsafe { self.raw.as_mut() }
    }

    pub fn nq(&self) -> usize {
        count(self.raw().nq)
    }
    pub fn nv(&self) -> usize {
        count(self.raw().nv)
    }
    pub fn nu(&self) -> usize {
        count(self.raw().nu)
    }
    pub fn njnt(&self) -> usize {
        count(self.raw().njnt)
    }
    /// Number of bodies, including the world body 0.
    pub fn nbody(&self) -> usize {
        count(self.raw().nbody)
    }
    pub fn ngeom(&self) -> usize {
        count(self.raw().ngeom)
    }
    pub fn nsite(&self) -> usize {
        count(self.raw().nsite)
    }

    pub fn timestep(&self) -> f64 {
        self.raw().opt.timestep
    }

    pub fn set_timestep(&mut self, timestep: f64) {
        self.raw_mut().opt.timestep = timestep;
    }

    /// The integrator, or `None` for a value MuJoCo 2.2.2 does not define.
    pub fn integrator(&self) -> Option<Integrator> {
        let raw = self.raw().opt.integrator;
        [Integrator::Euler, Integrator::Rk4, Integrator::Implicit]
            .into_iter()
            .find(|i| {
                raw == match i {
                    Integrator::Euler => ffi::mjtIntegrator::mjINT_EULER,
                    Integrator::Rk4 => ffi::mjtIntegrator::mjINT_RK4,
                    Integrator::Implicit => ffi::mjtIntegrator::mjINT_IMPLICIT,
                } as c_int
            })
    }

    pub fn set_integrator(&mut self, integrator: Integrator) {
        self.raw_mut().opt.integrator = match integrator {
            Integrator::Euler => ffi::mjtIntegrator::mjINT_EULER,
            Integrator::Rk4 => ffi::mjtIntegrator::mjINT_RK4,
            Integrator::Implicit => ffi::mjtIntegrator::mjINT_IMPLICIT,
        } as c_int;
    }

    /// Whether `mj_forward` computes potential and kinetic energy (`mjENBL_ENERGY`).
    pub fn energy_enabled(&self) -> bool {
        self.raw().opt.enableflags & ffi::mjtEnableBit::mjENBL_ENERGY as c_int != 0
    }

    pub fn set_energy_enabled(&mut self, enabled: bool) {
        let bit = ffi::mjtEnableBit::mjENBL_ENERGY as c_int;
        let flags = &mut self.raw_mut().opt.enableflags;
        *flags = if enabled { *flags | bit } else { *flags & !bit };
    }

    /// Gravity vector of the world, m/s².
    pub fn gravity(&self) -> [f64; 3] {
        self.raw().opt.gravity
    }

    /// Id of a named object, if it exists.
    pub fn id(&self, kind: ObjectKind, name: &str) -> Option<usize> {
        let c_name = CString::new(name).ok()?;
        // SAFETY: valid model and NUL-terminated name.
        let id = unsafe { ffi::mj_name2id(self.as_ptr(), kind.raw(), c_name.as_ptr()) };
        usize::try_from(id).ok()
    }

    /// Name of an object (empty when unnamed).
    pub fn name(&self, kind: ObjectKind, id: usize) -> String {
        let Ok(id) = c_int::try_from(id) else {
            return String::new();
        };
        // SAFETY: valid model; MuJoCo returns NULL for unnamed objects or ids out of range.
        let ptr: *const c_char = unsafe { ffi::mj_id2name(self.as_ptr(), kind.raw(), id) };
        if ptr.is_null() {
            String::new()
        } else {
            // SAFETY: a non-NULL result points into the model's NUL-terminated name buffer.
            unsafe { CStr::from_ptr(ptr) }
                .to_string_lossy()
                .into_owned()
        }
    }

    // Per-object arrays of the model, as slices. Lengths follow `mjmodel.h`.

    pub fn body_mass(&self) -> &[f64] {
        self.array(self.raw().body_mass, self.nbody())
    }
    pub fn body_parentid(&self) -> &[i32] {
        self.array(self.raw().body_parentid, self.nbody())
    }
    /// Centre of mass in the body frame, 3 per body.
    pub fn body_ipos(&self) -> &[f64] {
        self.array(self.raw().body_ipos, 3 * self.nbody())
    }
    /// Orientation of the principal inertia frame in the body frame (w, x, y, z), 4 per body.
    pub fn body_iquat(&self) -> &[f64] {
        self.array(self.raw().body_iquat, 4 * self.nbody())
    }
    /// Principal moments of inertia about the centre of mass, 3 per body.
    pub fn body_inertia(&self) -> &[f64] {
        self.array(self.raw().body_inertia, 3 * self.nbody())
    }
    pub fn jnt_type(&self) -> &[i32] {
        self.array(self.raw().jnt_type, self.njnt())
    }
    pub fn jnt_bodyid(&self) -> &[i32] {
        self.array(self.raw().jnt_bodyid, self.njnt())
    }
    pub fn jnt_qposadr(&self) -> &[i32] {
        self.array(self.raw().jnt_qposadr, self.njnt())
    }
    pub fn jnt_dofadr(&self) -> &[i32] {
        self.array(self.raw().jnt_dofadr, self.njnt())
    }
    /// Joint axis in the body frame, 3 per joint.
    pub fn jnt_axis(&self) -> &[f64] {
        self.array(self.raw().jnt_axis, 3 * self.njnt())
    }
    pub fn jnt_limited(&self) -> &[u8] {
        self.array(self.raw().jnt_limited, self.njnt())
    }
    /// Joint range (min, max), 2 per joint, in radians for hinges.
    pub fn jnt_range(&self) -> &[f64] {
        self.array(self.raw().jnt_range, 2 * self.njnt())
    }
    pub fn dof_armature(&self) -> &[f64] {
        self.array(self.raw().dof_armature, self.nv())
    }
    pub fn dof_damping(&self) -> &[f64] {
        self.array(self.raw().dof_damping, self.nv())
    }
    pub fn dof_frictionloss(&self) -> &[f64] {
        self.array(self.raw().dof_frictionloss, self.nv())
    }
    pub fn dof_armature_mut(&mut self) -> &mut [f64] {
        let (ptr, n) = (self.raw().dof_armature, self.nv());
        self.array_mut(ptr, n)
    }
    pub fn dof_damping_mut(&mut self) -> &mut [f64] {
        let (ptr, n) = (self.raw().dof_damping, self.nv());
        self.array_mut(ptr, n)
    }
    pub fn dof_frictionloss_mut(&mut self) -> &mut [f64] {
        let (ptr, n) = (self.raw().dof_frictionloss, self.nv());
        self.array_mut(ptr, n)
    }
    pub fn actuator_trntype(&self) -> &[i32] {
        self.array(self.raw().actuator_trntype, self.nu())
    }
    pub fn actuator_dyntype(&self) -> &[i32] {
        self.array(self.raw().actuator_dyntype, self.nu())
    }
    pub fn actuator_gaintype(&self) -> &[i32] {
        self.array(self.raw().actuator_gaintype, self.nu())
    }
    pub fn actuator_biastype(&self) -> &[i32] {
        self.array(self.raw().actuator_biastype, self.nu())
    }
    /// Transmission target ids, 2 per actuator.
    pub fn actuator_trnid(&self) -> &[i32] {
        self.array(self.raw().actuator_trnid, 2 * self.nu())
    }
    /// Transmission gear, 6 per actuator (a joint transmission uses the first).
    pub fn actuator_gear(&self) -> &[f64] {
        self.array(self.raw().actuator_gear, 6 * self.nu())
    }
    /// Actuator gain parameters, `mjNGAIN` per actuator.
    pub fn actuator_gainprm(&self) -> &[f64] {
        self.array(
            self.raw().actuator_gainprm,
            ffi::mjNGAIN as usize * self.nu(),
        )
    }
    pub fn actuator_ctrllimited(&self) -> &[u8] {
        self.array(self.raw().actuator_ctrllimited, self.nu())
    }
    pub fn actuator_forcelimited(&self) -> &[u8] {
        self.array(self.raw().actuator_forcelimited, self.nu())
    }
    pub fn actuator_ctrlrange(&self) -> &[f64] {
        self.array(self.raw().actuator_ctrlrange, 2 * self.nu())
    }
    pub fn actuator_forcerange(&self) -> &[f64] {
        self.array(self.raw().actuator_forcerange, 2 * self.nu())
    }
    /// Geom type (`mjtGeom`), one per geom.
    pub fn geom_type(&self) -> &[i32] {
        self.array(self.raw().geom_type, self.ngeom())
    }
    pub fn geom_bodyid(&self) -> &[i32] {
        self.array(self.raw().geom_bodyid, self.ngeom())
    }
    /// Geom size parameters, 3 per geom (meaning by type, see MuJoCo's documentation).
    pub fn geom_size(&self) -> &[f64] {
        self.array(self.raw().geom_size, 3 * self.ngeom())
    }
    /// Geom position in its body frame, 3 per geom.
    pub fn geom_pos(&self) -> &[f64] {
        self.array(self.raw().geom_pos, 3 * self.ngeom())
    }
    /// Geom orientation in its body frame (w, x, y, z), 4 per geom.
    pub fn geom_quat(&self) -> &[f64] {
        self.array(self.raw().geom_quat, 4 * self.ngeom())
    }
    /// Geom colour (r, g, b, a), 4 per geom.
    pub fn geom_rgba(&self) -> &[f32] {
        self.array(self.raw().geom_rgba, 4 * self.ngeom())
    }
    /// Site position in its body frame, 3 per site.
    pub fn site_pos(&self) -> &[f64] {
        self.array(self.raw().site_pos, 3 * self.nsite())
    }
    /// Site orientation in its body frame (w, x, y, z), 4 per site.
    pub fn site_quat(&self) -> &[f64] {
        self.array(self.raw().site_quat, 4 * self.nsite())
    }
    pub fn site_bodyid(&self) -> &[i32] {
        self.array(self.raw().site_bodyid, self.nsite())
    }

    fn array<T>(&self, ptr: *const T, len: usize) -> &[T] {
        if len == 0 || ptr.is_null() {
            return &[];
        }
        // SAFETY: MuJoCo allocates each model array with the length documented in mjmodel.h,
        // which the callers pass; the memory lives as long as `self`.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }

    fn array_mut<T>(&mut self, ptr: *mut T, len: usize) -> &mut [T] {
        if len == 0 || ptr.is_null() {
            return &mut [];
        }
        // SAFETY: as in `array`, and `&mut self` makes the access exclusive.
        unsafe { std::slice::from_raw_parts_mut(ptr, len) }
    }
}

fn count(n: c_int) -> usize {
    usize::try_from(n).unwrap_or(0)
}

fn load(file: &CStr, vfs: *const ffi::mjVFS, source_name: String) -> Result<Model, MujocoError> {
    handlers::install();
    let mut err = [0 as c_char; ERROR_BUFFER_LEN];
    let mut raw: *mut ffi::mjModel = std::ptr::null_mut();
    let guard = LOAD_LOCK
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    // SAFETY: `file` is NUL-terminated, `vfs` is NULL or a valid mjVFS, `err` has the size given.
    let status = unsafe {
        ffi::mjh_guard_load_xml(
            file.as_ptr(),
            vfs,
            &mut raw,
            err.as_mut_ptr(),
            ERROR_BUFFER_LEN as c_int,
        )
    };
    drop(guard);
    match NonNull::new(raw) {
        Some(raw) if status == 0 => Ok(Model { raw, source_name }),
        _ => {
            let mut message = handlers::message_from_buffer(&err);
            if message.is_empty() {
                message = "MuJoCo rejected the model without a message".into();
            }
            Err(MujocoError::Load {
                source_name,
                message,
            })
        }
    }
}

/// An `mjVFS` on the heap (it is about 2 MB), freed with `mj_deleteVFS`.
struct Vfs(*mut ffi::mjVFS);

impl Vfs {
    fn new() -> Self {
        let vfs = Box::into_raw(Box::<ffi::mjVFS>::new_uninit()).cast::<ffi::mjVFS>();
        // SAFETY: `mj_defaultVFS` initialises the whole struct it is given.
        unsafe { ffi::mj_defaultVFS(vfs) };
        Self(vfs)
    }
}

impl Drop for Vfs {
    fn drop(&mut self) {
        // SAFETY: frees the file buffers MuJoCo allocated, then the box allocated in `new`.
        unsafe {
            ffi::mj_deleteVFS(self.0);
            drop(Box::from_raw(self.0));
        }
    }
}
