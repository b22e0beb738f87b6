//! The compiled model (`mjModel`): compiling MJCF text, sizes, parameter arrays, names.

use std::ffi::{c_char, c_int, CStr, CString};
use std::ptr::NonNull;

use crate::error::init;
use crate::vfs::Vfs;
use crate::{count, sys, MjError};

/// Name of the in-memory file the XML is loaded from.
const VFS_NAME: &CStr = c"model.xml";

/// Size of MuJoCo's error buffer for `mj_loadXML`.
const ERROR_LEN: usize = 1000;

/// Kinds of named MuJoCo objects this crate looks up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ObjType {
    /// A body.
    Body,
    /// A joint.
    Joint,
    /// A geom.
    Geom,
    /// An actuator.
    Actuator,
}

impl ObjType {
    pub(crate) fn raw(self) -> c_int {
        (match self {
            ObjType::Body => sys::mjtObj::mjOBJ_BODY,
            ObjType::Joint => sys::mjtObj::mjOBJ_JOINT,
            ObjType::Geom => sys::mjtObj::mjOBJ_GEOM,
            ObjType::Actuator => sys::mjtObj::mjOBJ_ACTUATOR,
        }) as c_int
    }
}

/// A compiled MuJoCo model (`mjModel`), read-only after compilation.
pub struct Model {
    ptr: NonNull<sys::mjModel>,
    compile_warning: Option<String>,
}

// SAFETY: `Model` owns its mjModel exclusively (no other handle to the pointer exists) and the
// safe API never mutates it after compilation, so moving it to another thread is sound; MuJoCo
// keeps no thread-affine state in mjModel.
unsafe impl Send for Model {}
// SAFETY: every `&Model` method only reads the mjModel, and MuJoCo's simulation functions take
// `const mjModel*` — MuJoCo's own threading model is one shared model with one mjData per
// thread (tested bit-identical to sequential in native.md §5).
unsafe impl Sync for Model {}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: the pointer came from mj_loadXML and is deleted exactly once, here; every
        // `Data` holds an `Arc<Model>`, so no state outlives its model.
        unsafe { sys::mj_deleteModel(self.ptr.as_ptr()) }
    }
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("nq", &self.nq())
            .field("nv", &self.nv())
            .field("nu", &self.nu())
            .field("nbody", &self.nbody())
            .field("timestep", &self.timestep())
            .finish()
    }
}

impl Model {
    /// Parse and compile an MJCF document held in memory.
    ///
    /// The text goes through a short-lived heap-allocated virtual file system, so nothing is
    /// read from or written to disk (the model must not reference external files).
    ///
    /// # Errors
    /// [`MjError::EmptyXml`] / [`MjError::BadXml`] for text MuJoCo cannot take,
    /// [`MjError::Compile`] with MuJoCo's message when it rejects the model, and
    /// [`MjError::Version`] when the library does not match the header.
    pub fn from_xml_str(xml: &str) -> Result<Model, MjError> {
        init()?;
        if xml.trim().is_empty() {
            return Err(MjError::EmptyXml);
        }
        if xml.as_bytes().contains(&0) {
            return Err(MjError::BadXml("it contains a NUL byte".into()));
        }
        let size = c_int::try_from(xml.len())
            .map_err(|_| MjError::BadXml(format!("{} bytes is too long", xml.len())))?;
        let vfs = Vfs::holding(VFS_NAME, xml.as_bytes(), size)?;
        let mut error = [0 as c_char; ERROR_LEN];
        // SAFETY: all pointers are valid for the call; the error buffer length is passed; the
        // VFS outlives the call and the model does not reference it afterwards.
        let raw = unsafe {
            sys::mj_loadXML(
                VFS_NAME.as_ptr(),
                vfs.as_ptr(),
                error.as_mut_ptr(),
                ERROR_LEN as c_int,
            )
        };
        // SAFETY: MuJoCo writes a NUL-terminated string into the zeroed buffer (and never past
        // its length); the last byte stays 0.
        let text = unsafe { CStr::from_ptr(error.as_ptr()) }
            .to_string_lossy()
            .trim()
            .to_string();
        match NonNull::new(raw) {
            None => Err(MjError::Compile(if text.is_empty() {
                "no message".into()
            } else {
                text
            })),
            Some(ptr) => Ok(Model {
                ptr,
                compile_warning: (!text.is_empty()).then_some(text),
            }),
        }
    }

    /// The compiler's warning text, if it compiled the model but complained.
    pub fn compile_warning(&self) -> Option<&str> {
        self.compile_warning.as_deref()
    }

    fn raw(&self) -> &sys::mjModel {
        // SAFETY: the pointer is valid for the Model's lifetime and never mutated.
        unsafe { self.ptr.as_ref() }
    }

    /// The raw model pointer, for benchmarks and FFI calls this crate does not wrap. Reading
    /// through it is fine; writing through it breaks the `Sync` guarantee.
    pub fn as_ptr(&self) -> *const sys::mjModel {
        self.ptr.as_ptr()
    }

    /// A model array of `n` numbers.
    fn slice<T>(&self, ptr: *const T, n: usize) -> &[T] {
        if n == 0 || ptr.is_null() {
            return &[];
        }
        // SAFETY: `ptr` is one of the model's arrays, which MuJoCo sizes to `n` elements; it
        // lives as long as `self` and is never written after compilation.
        unsafe { std::slice::from_raw_parts(ptr, n) }
    }

    /// Number of generalised coordinates.
    pub fn nq(&self) -> usize {
        count(self.raw().nq)
    }
    /// Number of degrees of freedom.
    pub fn nv(&self) -> usize {
        count(self.raw().nv)
    }
    /// Number of actuators (controls).
    pub fn nu(&self) -> usize {
        count(self.raw().nu)
    }
    /// Number of bodies, the world body included.
    pub fn nbody(&self) -> usize {
        count(self.raw().nbody)
    }
    /// Number of joints.
    pub fn njnt(&self) -> usize {
        count(self.raw().njnt)
    }
    /// Number of geoms.
    pub fn ngeom(&self) -> usize {
        count(self.raw().ngeom)
    }
    /// Constraint buffer size (`njmax`).
    pub fn njmax(&self) -> usize {
        count(self.raw().njmax)
    }
    /// Contact buffer size (`nconmax`).
    pub fn nconmax(&self) -> usize {
        count(self.raw().nconmax)
    }
    /// Stack size in numbers (`nstack`).
    pub fn nstack(&self) -> usize {
        count(self.raw().nstack)
    }
    /// Simulation time step.
    pub fn timestep(&self) -> f64 {
        self.raw().opt.timestep
    }
    /// Integrator (`mjtIntegrator`: 0 Euler, 1 RK4).
    pub fn integrator(&self) -> i32 {
        self.raw().opt.integrator
    }
    /// Reference configuration `qpos0` (nq).
    pub fn qpos0(&self) -> &[f64] {
        self.slice(self.raw().qpos0, self.nq())
    }
    /// Body masses (nbody).
    pub fn body_mass(&self) -> &[f64] {
        self.slice(self.raw().body_mass, self.nbody())
    }
    /// Body positions relative to the parent, 3 per body (nbody×3).
    pub fn body_pos(&self) -> &[f64] {
        self.slice(self.raw().body_pos, 3 * self.nbody())
    }
    /// Body orientations relative to the parent, 4 per body (nbody×4).
    pub fn body_quat(&self) -> &[f64] {
        self.slice(self.raw().body_quat, 4 * self.nbody())
    }
    /// Body inertias (principal, 3 per body).
    pub fn body_inertia(&self) -> &[f64] {
        self.slice(self.raw().body_inertia, 3 * self.nbody())
    }
    /// Geom sizes, 3 per geom.
    pub fn geom_size(&self) -> &[f64] {
        self.slice(self.raw().geom_size, 3 * self.ngeom())
    }
    /// Geom positions in the body frame, 3 per geom.
    pub fn geom_pos(&self) -> &[f64] {
        self.slice(self.raw().geom_pos, 3 * self.ngeom())
    }
    /// Geom friction (sliding, torsional, rolling), 3 per geom.
    pub fn geom_friction(&self) -> &[f64] {
        self.slice(self.raw().geom_friction, 3 * self.ngeom())
    }
    /// Joint positions in the body frame, 3 per joint.
    pub fn jnt_pos(&self) -> &[f64] {
        self.slice(self.raw().jnt_pos, 3 * self.njnt())
    }
    /// Joint ranges, 2 per joint.
    pub fn jnt_range(&self) -> &[f64] {
        self.slice(self.raw().jnt_range, 2 * self.njnt())
    }
    /// Body centres of mass in the body frame, 3 per body (nbody×3).
    pub fn body_ipos(&self) -> &[f64] {
        self.slice(self.raw().body_ipos, 3 * self.nbody())
    }
    /// Body inertial-frame orientations, 4 per body (nbody×4).
    pub fn body_iquat(&self) -> &[f64] {
        self.slice(self.raw().body_iquat, 4 * self.nbody())
    }
    /// Geom orientations in the body frame, 4 per geom.
    pub fn geom_quat(&self) -> &[f64] {
        self.slice(self.raw().geom_quat, 4 * self.ngeom())
    }
    /// Geom contact margins, 1 per geom.
    pub fn geom_margin(&self) -> &[f64] {
        self.slice(self.raw().geom_margin, self.ngeom())
    }
    /// Geom contact solver references (`solref`), 2 per geom.
    pub fn geom_solref(&self) -> &[f64] {
        self.slice(self.raw().geom_solref, 2 * self.ngeom())
    }
    /// Geom contact solver impedances (`solimp`), 5 per geom.
    pub fn geom_solimp(&self) -> &[f64] {
        self.slice(self.raw().geom_solimp, 5 * self.ngeom())
    }
    /// Geom contact dimensionalities (`condim`), 1 per geom.
    pub fn geom_condim(&self) -> &[i32] {
        self.slice(self.raw().geom_condim, self.ngeom())
    }
    /// Geom contact types (`contype` bit masks), 1 per geom.
    pub fn geom_contype(&self) -> &[i32] {
        self.slice(self.raw().geom_contype, self.ngeom())
    }
    /// Geom contact affinities (`conaffinity` bit masks), 1 per geom.
    pub fn geom_conaffinity(&self) -> &[i32] {
        self.slice(self.raw().geom_conaffinity, self.ngeom())
    }
    /// Joint axes in the body frame, 3 per joint.
    pub fn jnt_axis(&self) -> &[f64] {
        self.slice(self.raw().jnt_axis, 3 * self.njnt())
    }
    /// Joint limit flags, 1 per joint (1 when limited).
    pub fn jnt_limited(&self) -> &[u8] {
        self.slice(self.raw().jnt_limited, self.njnt())
    }
    /// Degree-of-freedom armatures, 1 per dof (nv).
    pub fn dof_armature(&self) -> &[f64] {
        self.slice(self.raw().dof_armature, self.nv())
    }
    /// Degree-of-freedom damping, 1 per dof (nv).
    pub fn dof_damping(&self) -> &[f64] {
        self.slice(self.raw().dof_damping, self.nv())
    }
    /// Joint stiffnesses (the springs towards `qpos_spring`), 1 per joint.
    pub fn jnt_stiffness(&self) -> &[f64] {
        self.slice(self.raw().jnt_stiffness, self.njnt())
    }
    /// Joint-limit solver references (`solreflimit`), 2 per joint.
    pub fn jnt_solref(&self) -> &[f64] {
        self.slice(self.raw().jnt_solref, 2 * self.njnt())
    }
    /// Joint-limit solver impedances (`solimplimit`), 5 per joint.
    pub fn jnt_solimp(&self) -> &[f64] {
        self.slice(self.raw().jnt_solimp, 5 * self.njnt())
    }
    /// Gravity (`opt.gravity`).
    pub fn gravity(&self) -> [f64; 3] {
        self.raw().opt.gravity
    }
    /// Actuator control ranges, 2 per actuator.
    pub fn actuator_ctrlrange(&self) -> &[f64] {
        self.slice(self.raw().actuator_ctrlrange, 2 * self.nu())
    }
    /// Actuator gears, 6 per actuator.
    pub fn actuator_gear(&self) -> &[f64] {
        self.slice(self.raw().actuator_gear, 6 * self.nu())
    }
    /// The model's size (`mjModel.stat.extent`, computed by the compiler in `qpos0`): what
    /// MuJoCo scales its default camera distance, clipping planes and fog with.
    pub fn extent(&self) -> f64 {
        self.raw().stat.extent
    }
    /// The centre of the model's bounding box in `qpos0` (`mjModel.stat.center`).
    pub fn center(&self) -> [f64; 3] {
        self.raw().stat.center
    }
    /// Vertical field of view of the free and tracking cameras, degrees
    /// (`<visual><global fovy>`, MuJoCo's default 45).
    pub fn fovy(&self) -> f32 {
        self.raw().vis.global.fovy
    }
    /// Sum of all body masses.
    pub fn total_mass(&self) -> f64 {
        self.body_mass().iter().sum()
    }

    /// The id of the named object, or `None` if the model has no such object.
    pub fn id(&self, kind: ObjType, name: &str) -> Option<usize> {
        let name = CString::new(name).ok()?;
        // SAFETY: the model is valid and the name is NUL-terminated.
        let id = unsafe { sys::mj_name2id(self.as_ptr(), kind.raw(), name.as_ptr()) };
        usize::try_from(id).ok()
    }

    /// The id of the named body.
    pub fn body_id(&self, name: &str) -> Option<usize> {
        self.id(ObjType::Body, name)
    }

    /// The id of the named joint.
    pub fn joint_id(&self, name: &str) -> Option<usize> {
        self.id(ObjType::Joint, name)
    }

    /// The name of object `id`, if it has one.
    pub fn name(&self, kind: ObjType, id: usize) -> Option<String> {
        let id = c_int::try_from(id).ok()?;
        // SAFETY: the model is valid; mj_id2name bounds-checks the id and returns null for
        // out-of-range ids or unnamed objects, else a pointer into the model's name buffer.
        let p = unsafe { sys::mj_id2name(self.as_ptr(), kind.raw(), id) };
        if p.is_null() {
            None
        } else {
            // SAFETY: p is a NUL-terminated string inside the model, alive while self is.
            Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
        }
    }

    /// The address of joint `id`'s first coordinate in `qpos`.
    pub fn jnt_qposadr(&self, id: usize) -> Option<usize> {
        self.slice(self.raw().jnt_qposadr, self.njnt())
            .get(id)
            .map(|&a| count(a))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_xml_returns_mujocos_message() {
        assert_eq!(Model::from_xml_str("").unwrap_err(), MjError::EmptyXml);
        assert_eq!(Model::from_xml_str("  \n").unwrap_err(), MjError::EmptyXml);
        assert!(matches!(
            Model::from_xml_str("<mujoco>\0</mujoco>"),
            Err(MjError::BadXml(_))
        ));
        match Model::from_xml_str("<mujoco><worldbody><geom type=\"sphere\"/></worldbody>") {
            Err(MjError::Compile(msg)) => assert!(msg.contains("XML"), "{msg}"),
            other => panic!("{other:?}"),
        }
        match Model::from_xml_str("<mujoco><bogus/></mujoco>") {
            Err(MjError::Compile(msg)) => assert!(msg.contains("bogus"), "{msg}"),
            other => panic!("{other:?}"),
        }
    }
}
