//! `mujoco`: a safe, allocation-free layer over MuJoCo 2.2.2: models compiled from MJCF strings, one simulation state per worker.
//!
//! - [`Model`] owns a compiled `mjModel`. It is immutable after compilation, `Send + Sync`, and
//!   meant to be shared between threads in an [`Arc`].
//! - [`Data`] owns one `mjData` (the simulation state) and keeps its model alive. It is `Send`:
//!   make one per worker thread. Stepping, resetting and reading state allocate nothing.
//!
//! MuJoCo reports fatal errors through a global hook that must not return. This crate installs,
//! once per process, an error hook that prints the message to stderr and aborts, and a warning
//! hook that prints (rate-limited) to stderr — never to stdout, and no `MUJOCO_LOG.TXT`. The
//! safe API checks its inputs (buffer lengths, finite controls, non-empty XML, names without NUL)
//! so that no argument can reach such an error. Numerical trouble (NaN state, full contact
//! buffers) is not fatal in MuJoCo: it shows up in the per-state warning counters
//! ([`Data::warnings`]), which callers should check.
//!
//! What this crate does not do: rendering, model editing, file I/O, plugins (2.2.2 has none).
#![warn(missing_docs)]

use std::ffi::{c_char, c_int, CStr, CString};
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};

/// The raw bindings, for calls this crate does not wrap (and benchmarks against them).
pub use mujoco_sys as sys;

/// The MuJoCo version this crate is written for, as `mj_version()` reports it (2.2.2).
pub const VERSION: i32 = 222;

/// Name of the in-memory file the XML is loaded from.
const VFS_NAME: &CStr = c"model.xml";

/// Size of MuJoCo's error buffer for `mj_loadXML`.
const ERROR_LEN: usize = 1000;

/// How many MuJoCo warnings the hook prints before it only counts.
const WARNINGS_PRINTED: u64 = 20;

/// What can go wrong in this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MjError {
    /// The linked library is not the version of the header the bindings came from.
    #[error(
        "the MuJoCo library reports version {library} but the bindings were generated for {header}: \
         the header and the shared library come from different installs (reinstall \
         libmujoco-dev 2.2.2 or fix MUJOCO_DIR / LD_LIBRARY_PATH)"
    )]
    Version {
        /// `mj_version()` of the loaded library.
        library: i32,
        /// `mjVERSION_HEADER` of the header.
        header: i32,
    },
    /// The XML text is empty.
    #[error("the MJCF text is empty")]
    EmptyXml,
    /// The XML text cannot be handed to MuJoCo.
    #[error("the MJCF text cannot be loaded: {0}")]
    BadXml(String),
    /// MuJoCo's parser or compiler rejected the model; the text is MuJoCo's own message.
    #[error("MuJoCo rejected the model: {0}")]
    Compile(String),
    /// MuJoCo could not allocate something.
    #[error("MuJoCo could not allocate {0}")]
    Alloc(&'static str),
    /// A buffer has the wrong length for this model.
    #[error("{what} has {got} values but the model has {expected}")]
    Length {
        /// Which buffer.
        what: &'static str,
        /// Length the model needs.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A control value is NaN or infinite.
    #[error("control {index} is {value}: controls must be finite")]
    NonFiniteControl {
        /// Actuator index.
        index: usize,
        /// The offending value.
        value: f64,
    },
}

/// Kinds of MuJoCo warning counters (`mjtWarning`), in MuJoCo's order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Warning {
    /// Inertia too small or not positive-definite.
    Inertia = 0,
    /// The contact buffer (`nconmax`) is full; extra contacts were dropped.
    ContactFull = 1,
    /// The constraint buffer (`njmax`) is full; extra constraints were dropped.
    ConstraintFull = 2,
    /// The visual geom buffer is full (rendering only).
    VisualGeomFull = 3,
    /// NaN, Inf or huge value in qpos; MuJoCo reset the state.
    BadQpos = 4,
    /// NaN, Inf or huge value in qvel; MuJoCo reset the state.
    BadQvel = 5,
    /// NaN, Inf or huge value in qacc; MuJoCo reset the state.
    BadQacc = 6,
    /// NaN, Inf or huge value in ctrl.
    BadCtrl = 7,
}

/// Number of warning kinds (`mjNWARNING`).
pub const N_WARNINGS: usize = sys::mjtWarning::mjNWARNING as usize;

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
    fn raw(self) -> c_int {
        (match self {
            ObjType::Body => sys::mjtObj::mjOBJ_BODY,
            ObjType::Joint => sys::mjtObj::mjOBJ_JOINT,
            ObjType::Geom => sys::mjtObj::mjOBJ_GEOM,
            ObjType::Actuator => sys::mjtObj::mjOBJ_ACTUATOR,
        }) as c_int
    }
}

static WARNINGS_SEEN: AtomicU64 = AtomicU64::new(0);

/// Total MuJoCo warnings reported through the global hook by this process so far.
pub fn warnings_reported() -> u64 {
    WARNINGS_SEEN.load(Ordering::Relaxed)
}

/// Turn a C message into text (lossy), for the hooks.
///
/// # Safety
/// `msg` is null or a NUL-terminated string.
unsafe fn message(msg: *const c_char) -> String {
    if msg.is_null() {
        String::from("(no message)")
    } else {
        // SAFETY: the caller guarantees a NUL-terminated string.
        unsafe { CStr::from_ptr(msg) }
            .to_string_lossy()
            .into_owned()
    }
}

/// MuJoCo's fatal-error hook: MuJoCo cannot continue after it, so print and abort.
unsafe extern "C" fn on_error(msg: *const c_char) {
    // SAFETY: MuJoCo passes a NUL-terminated message.
    let text = unsafe { message(msg) };
    eprintln!("MuJoCo fatal error: {text}\n(aborting: MuJoCo cannot continue after an error)");
    std::process::abort();
}

/// MuJoCo's warning hook: count, print the first few to stderr.
unsafe extern "C" fn on_warning(msg: *const c_char) {
    let n = WARNINGS_SEEN.fetch_add(1, Ordering::Relaxed) + 1;
    if n <= WARNINGS_PRINTED {
        // SAFETY: MuJoCo passes a NUL-terminated message.
        let text = unsafe { message(msg) };
        let tail = if n == WARNINGS_PRINTED {
            " (further MuJoCo warnings are counted, not printed)"
        } else {
            ""
        };
        eprintln!("MuJoCo warning: {text}{tail}");
    }
}

/// Install the hooks and check the library version, once per process.
fn init() -> Result<(), MjError> {
    static INIT: OnceLock<Result<(), MjError>> = OnceLock::new();
    INIT.get_or_init(|| {
        // SAFETY: the hooks are process-global function pointers that MuJoCo reads when it
        // reports; this runs once (OnceLock) before any model is compiled by this crate, and
        // both handlers are thread-safe (stderr + an atomic). `addr_of_mut!` avoids making a
        // reference to the `static mut`.
        unsafe {
            *std::ptr::addr_of_mut!(sys::mju_user_error) = Some(on_error);
            *std::ptr::addr_of_mut!(sys::mju_user_warning) = Some(on_warning);
        }
        // SAFETY: mj_version has no arguments and returns a constant.
        let library = unsafe { sys::mj_version() };
        let header = sys::mjVERSION_HEADER as i32;
        if library != header || header != VERSION {
            return Err(MjError::Version { library, header });
        }
        Ok(())
    })
    .clone()
}

/// The linked library's version string, e.g. `"2.2.2"`.
pub fn version_string() -> String {
    // SAFETY: mj_versionString returns a pointer to a static NUL-terminated string.
    unsafe { CStr::from_ptr(sys::mj_versionString()) }
        .to_string_lossy()
        .into_owned()
}

/// A heap-allocated, initialised `mjVFS` (2 MB: never on the stack), freed on drop.
struct Vfs(NonNull<sys::mjVFS>);

impl Vfs {
    fn new() -> Result<Self, MjError> {
        let layout = std::alloc::Layout::new::<sys::mjVFS>();
        // SAFETY: the layout has a non-zero size; all-zero bytes are a valid mjVFS (plain ints,
        // chars and null pointers).
        let raw = unsafe { std::alloc::alloc_zeroed(layout) }.cast::<sys::mjVFS>();
        let ptr = NonNull::new(raw).ok_or(MjError::Alloc("a virtual file system"))?;
        // SAFETY: ptr points to a zeroed, properly aligned mjVFS that we own.
        unsafe { sys::mj_defaultVFS(ptr.as_ptr()) };
        Ok(Vfs(ptr))
    }
}

impl Drop for Vfs {
    fn drop(&mut self) {
        // SAFETY: the VFS was initialised by mj_defaultVFS; mj_deleteVFS frees the file buffers
        // MuJoCo allocated, then we free the struct with the layout it was allocated with.
        unsafe {
            sys::mj_deleteVFS(self.0.as_ptr());
            std::alloc::dealloc(
                self.0.as_ptr().cast(),
                std::alloc::Layout::new::<sys::mjVFS>(),
            );
        }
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

/// Convert a non-negative MuJoCo count to `usize`.
fn count(n: c_int) -> usize {
    usize::try_from(n).unwrap_or(0)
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
        let vfs = Vfs::new()?;
        // SAFETY: the VFS is initialised and empty; the name is NUL-terminated; size > 0 (checked
        // above, so mj_makeEmptyFileVFS cannot mju_error).
        let rc = unsafe { sys::mj_makeEmptyFileVFS(vfs.0.as_ptr(), VFS_NAME.as_ptr(), size) };
        if rc != 0 {
            return Err(MjError::Alloc("a virtual file"));
        }
        // SAFETY: the VFS is initialised and the name is NUL-terminated.
        let index = unsafe { sys::mj_findFileVFS(vfs.0.as_ptr(), VFS_NAME.as_ptr()) };
        let index = usize::try_from(index).map_err(|_| MjError::Alloc("a virtual file"))?;
        // SAFETY: index < nfile, so filedata[index] is a MuJoCo-allocated buffer of `size` bytes
        // (or null if that allocation failed, checked); the source has exactly `size` bytes and
        // the regions cannot overlap.
        unsafe {
            let dst = (*vfs.0.as_ptr()).filedata[index].cast::<u8>();
            if dst.is_null() {
                return Err(MjError::Alloc("a virtual file"));
            }
            std::ptr::copy_nonoverlapping(xml.as_ptr(), dst, xml.len());
        }
        let mut error = [0 as c_char; ERROR_LEN];
        // SAFETY: all pointers are valid for the call; the error buffer length is passed; the
        // VFS outlives the call and the model does not reference it afterwards.
        let raw = unsafe {
            sys::mj_loadXML(
                VFS_NAME.as_ptr(),
                vfs.0.as_ptr(),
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
    /// Actuator control ranges, 2 per actuator.
    pub fn actuator_ctrlrange(&self) -> &[f64] {
        self.slice(self.raw().actuator_ctrlrange, 2 * self.nu())
    }
    /// Actuator gears, 6 per actuator.
    pub fn actuator_gear(&self) -> &[f64] {
        self.slice(self.raw().actuator_gear, 6 * self.nu())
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

/// One simulation state (`mjData`) of a shared [`Model`].
pub struct Data {
    ptr: NonNull<sys::mjData>,
    model: Arc<Model>,
}

// SAFETY: `Data` owns its mjData exclusively and the Arc keeps the (Sync) model alive, so the
// pair can move to another thread; MuJoCo's simulation functions touch only the mjData passed to
// them and read the shared model. `Data` is deliberately not `Sync`: stepping needs `&mut self`
// anyway, and nothing is gained by sharing a state.
unsafe impl Send for Data {}

impl Drop for Data {
    fn drop(&mut self) {
        // SAFETY: the pointer came from mj_makeData and is deleted once, while the model is
        // still alive (self.model is dropped after this).
        unsafe { sys::mj_deleteData(self.ptr.as_ptr()) }
    }
}

impl std::fmt::Debug for Data {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Data")
            .field("time", &self.time())
            .field("qpos", &self.qpos())
            .field("qvel", &self.qvel())
            .finish()
    }
}

impl Data {
    /// A fresh state for `model` (MuJoCo's `mj_makeData`, which also resets it).
    ///
    /// # Errors
    /// [`MjError::Alloc`] when MuJoCo cannot allocate it.
    pub fn new(model: Arc<Model>) -> Result<Data, MjError> {
        // SAFETY: the model pointer is valid; mj_makeData only reads it.
        let raw = unsafe { sys::mj_makeData(model.as_ptr()) };
        let ptr = NonNull::new(raw).ok_or(MjError::Alloc("a simulation state (mjData)"))?;
        Ok(Data { ptr, model })
    }

    /// The model this state belongs to.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The raw pointers `(model, data)`, for benchmarks and FFI calls this crate does not wrap.
    pub fn as_raw(&mut self) -> (*const sys::mjModel, *mut sys::mjData) {
        (self.model.as_ptr(), self.ptr.as_ptr())
    }

    fn raw(&self) -> &sys::mjData {
        // SAFETY: the pointer is valid for self's lifetime; &self excludes writers.
        unsafe { self.ptr.as_ref() }
    }

    fn slice(&self, ptr: *const f64, n: usize) -> &[f64] {
        if n == 0 || ptr.is_null() {
            return &[];
        }
        // SAFETY: `ptr` is one of the state arrays in mjData's buffer, sized `n` by the model
        // (nq, nv, nu, nbody×3); &self guarantees no concurrent writer.
        unsafe { std::slice::from_raw_parts(ptr, n) }
    }

    fn slice_mut(&mut self, ptr: *mut f64, n: usize) -> &mut [f64] {
        if n == 0 || ptr.is_null() {
            return &mut [];
        }
        // SAFETY: as in `slice`; &mut self guarantees exclusive access, and the arrays are
        // disjoint regions of the buffer.
        unsafe { std::slice::from_raw_parts_mut(ptr, n) }
    }

    /// Reset to the model's reference state (`mj_resetData`: qpos = qpos0, zero velocities,
    /// controls, time and warning counters).
    pub fn reset(&mut self) {
        // SAFETY: valid model and data of that model.
        unsafe { sys::mj_resetData(self.model.as_ptr(), self.ptr.as_ptr()) }
    }

    /// Advance `n` time steps (`mj_step`).
    pub fn step(&mut self, n: usize) {
        let (m, d) = (self.model.as_ptr(), self.ptr.as_ptr());
        for _ in 0..n {
            // SAFETY: valid model and data of that model; mj_step reports numerical trouble
            // through warnings, not errors.
            unsafe { sys::mj_step(m, d) }
        }
    }

    /// Recompute derived quantities (positions, contacts, forces) without advancing time.
    pub fn forward(&mut self) {
        // SAFETY: valid model and data of that model.
        unsafe { sys::mj_forward(self.model.as_ptr(), self.ptr.as_ptr()) }
    }

    /// Compute `cacc`, `cfrc_int` and `cfrc_ext` (`mj_rnePostConstraint`).
    pub fn rne_post_constraint(&mut self) {
        // SAFETY: valid model and data of that model.
        unsafe { sys::mj_rnePostConstraint(self.model.as_ptr(), self.ptr.as_ptr()) }
    }

    /// Simulation time.
    pub fn time(&self) -> f64 {
        self.raw().time
    }

    /// Generalised positions (nq).
    pub fn qpos(&self) -> &[f64] {
        self.slice(self.raw().qpos, self.model.nq())
    }
    /// Generalised positions, writable (nq).
    pub fn qpos_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().qpos, self.model.nq());
        self.slice_mut(p, n)
    }
    /// Generalised velocities (nv).
    pub fn qvel(&self) -> &[f64] {
        self.slice(self.raw().qvel, self.model.nv())
    }
    /// Generalised velocities, writable (nv).
    pub fn qvel_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().qvel, self.model.nv());
        self.slice_mut(p, n)
    }
    /// Both state vectors, writable at once: `(qpos, qvel)`.
    pub fn state_mut(&mut self) -> (&mut [f64], &mut [f64]) {
        let (q, v) = (self.raw().qpos, self.raw().qvel);
        let (nq, nv) = (self.model.nq(), self.model.nv());
        if nq == 0 || nv == 0 {
            return (self.slice_mut(q, nq), &mut []);
        }
        // SAFETY: qpos (nq) and qvel (nv) are disjoint arrays of the mjData buffer; &mut self
        // gives exclusive access for the lifetime of both slices.
        unsafe {
            (
                std::slice::from_raw_parts_mut(q, nq),
                std::slice::from_raw_parts_mut(v, nv),
            )
        }
    }
    /// Controls (nu).
    pub fn ctrl(&self) -> &[f64] {
        self.slice(self.raw().ctrl, self.model.nu())
    }

    /// Set all controls. MuJoCo clamps them to the actuators' `ctrlrange` when the actuator is
    /// `ctrllimited`.
    ///
    /// # Errors
    /// [`MjError::Length`] unless `ctrl` has `nu` values; [`MjError::NonFiniteControl`] for a
    /// NaN or infinite value (nothing is written then).
    pub fn set_ctrl(&mut self, ctrl: &[f64]) -> Result<(), MjError> {
        let nu = self.model.nu();
        if ctrl.len() != nu {
            return Err(MjError::Length {
                what: "the control vector",
                expected: nu,
                got: ctrl.len(),
            });
        }
        if let Some((index, &value)) = ctrl.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(MjError::NonFiniteControl { index, value });
        }
        let p = self.raw().ctrl;
        self.slice_mut(p, nu).copy_from_slice(ctrl);
        Ok(())
    }

    /// Body frame positions in world coordinates, 3 per body (nbody×3).
    pub fn xpos(&self) -> &[f64] {
        self.slice(self.raw().xpos, 3 * self.model.nbody())
    }

    /// Body `id`'s frame position, or `None` for an out-of-range id.
    pub fn body_xpos(&self, id: usize) -> Option<[f64; 3]> {
        self.xpos()
            .get(3 * id..3 * id + 3)
            .map(|p| [p[0], p[1], p[2]])
    }

    /// External contact forces per body, 6 per body (valid after [`Data::rne_post_constraint`]).
    pub fn cfrc_ext(&self) -> &[f64] {
        self.slice(self.raw().cfrc_ext, 6 * self.model.nbody())
    }

    /// Number of active contacts.
    pub fn ncon(&self) -> usize {
        count(self.raw().ncon)
    }

    /// Number of active constraints.
    pub fn nefc(&self) -> usize {
        count(self.raw().nefc)
    }

    /// Peak stack use since the last reset, in numbers.
    pub fn maxuse_stack(&self) -> usize {
        count(self.raw().maxuse_stack)
    }

    /// How often each kind of warning fired since the last reset, indexed by [`Warning`].
    pub fn warnings(&self) -> [i32; N_WARNINGS] {
        let w = &self.raw().warning;
        std::array::from_fn(|i| w[i].number)
    }

    /// How often warning `kind` fired since the last reset.
    pub fn warning(&self, kind: Warning) -> i32 {
        self.raw().warning[kind as usize].number
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BALL: &str = r#"<mujoco><worldbody>
        <geom name="floor" type="plane" size="5 5 0.1"/>
        <body name="ball" pos="0 0 1"><freejoint name="free"/><geom type="sphere" size="0.1"/></body>
        </worldbody><actuator/></mujoco>"#;

    #[test]
    fn ball_falls_and_lands() {
        let m = Arc::new(Model::from_xml_str(BALL).unwrap());
        assert_eq!((m.nq(), m.nv(), m.nu(), m.nbody()), (7, 6, 0, 2));
        assert_eq!(m.body_id("ball"), Some(1));
        assert_eq!(m.body_id("nope"), None);
        assert_eq!(m.body_id("ba\0ll"), None);
        assert_eq!(m.name(ObjType::Body, 1).as_deref(), Some("ball"));
        assert_eq!(m.name(ObjType::Body, 99), None);
        let mut d = Data::new(m.clone()).unwrap();
        assert_eq!(d.qpos()[2], 1.0);
        d.step(500);
        assert!((d.time() - 500.0 * m.timestep()).abs() < 1e-12);
        let z = d.qpos()[2];
        assert!(
            (0.09..0.11).contains(&z),
            "ball rests on the floor, z = {z}"
        );
        // xpos is computed at the start of mj_step, so it lags qpos by one step.
        assert!((d.body_xpos(1).unwrap()[2] - z).abs() < 1e-9);
        assert_eq!(d.warnings(), [0; N_WARNINGS]);
        d.reset();
        assert_eq!(d.qpos()[2], 1.0);
        assert_eq!(d.time(), 0.0);
    }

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

    #[test]
    fn controls_are_checked() {
        let xml = BALL.replace(
            "<actuator/>",
            r#"<actuator><motor joint="free" gear="0 0 1 0 0 0" ctrllimited="true" ctrlrange="-1 1"/></actuator>"#,
        );
        let m = Arc::new(Model::from_xml_str(&xml).unwrap());
        let mut d = Data::new(m).unwrap();
        assert!(matches!(
            d.set_ctrl(&[]),
            Err(MjError::Length {
                expected: 1,
                got: 0,
                ..
            })
        ));
        assert!(matches!(
            d.set_ctrl(&[f64::NAN]),
            Err(MjError::NonFiniteControl { index: 0, .. })
        ));
        d.set_ctrl(&[0.5]).unwrap();
        assert_eq!(d.ctrl(), &[0.5]);
    }

    #[test]
    fn nan_state_shows_in_warning_counters() {
        let m = Arc::new(Model::from_xml_str(BALL).unwrap());
        let mut d = Data::new(m).unwrap();
        d.qvel_mut()[0] = f64::NAN;
        d.step(1);
        let w = d.warnings();
        assert!(w[Warning::BadQvel as usize] > 0, "{w:?}");
        assert!(warnings_reported() > 0);
    }

    #[test]
    fn model_and_data_cross_threads() {
        fn send<T: Send>() {}
        fn sync<T: Sync>() {}
        send::<Model>();
        sync::<Model>();
        send::<Data>();
        let m = Arc::new(Model::from_xml_str(BALL).unwrap());
        let run = |m: Arc<Model>| {
            let mut d = Data::new(m).unwrap();
            d.qvel_mut()[0] = 1.0;
            d.step(300);
            d.qpos().to_vec()
        };
        let seq = run(m.clone());
        let par = std::thread::scope(|s| {
            let h: Vec<_> = (0..2).map(|_| s.spawn(|| run(m.clone()))).collect();
            h.into_iter().map(|h| h.join().unwrap()).collect::<Vec<_>>()
        });
        assert!(par.iter().all(|p| *p == seq));
    }
}
