//! `box2d`: a safe layer over the Box2D shim of `box2d-sys`, on either of two Box2D builds: a
//! world that owns its bodies and joints and hands out handles.
//!
//! **Backends** ([`Backend`]): [`Backend::Pybox2d23`] is pybox2d's Box2D 2.3.0 core — the
//! physics gym, gymnasium and the paper ran, bit for bit — compiled from its source archive when
//! that was present at build time (`cargo xtask deps` fetches it); it is the default.
//! [`Backend::Debian241`] is the system Box2D 2.4.1, always built, whose joint solver differs.
//! [`World::new`] picks the backend at run time; the API is the same for both.
//!
//! [`World`] owns a Box2D world with everything in it; dropping it destroys them all. Bodies and
//! joints are addressed by [`BodyHandle`] and [`JointHandle`], plain indices checked by the shim
//! on every call, so a stale handle gives [`Error::BadHandle`], never a dangling pointer.
//! Contacts are reported through per-body *contact tags* ([`World::contacts`]) and the lidar
//! is one batched call ([`World::ray_cast_closest`]); both run inside the C++ shim.
//!
//! **Nothing here aborts.** Box2D 2.4.1 aborts the process on a failed assertion, so every
//! argument that reaches Box2D is checked first against the ranges in [`limits`] (sizes, areas,
//! convexity, finiteness), on both backends alike, and refused with [`Error::BadArgument`]
//! naming the argument and the accepted range. Box2D 2.3's assertions are C++ exceptions that
//! the shim catches: should one still fire, the call returns [`Error::Assertion`] and the world
//! refuses further work ([`Error::Poisoned`]).
//!
//! What this crate does not do: expose Box2D in general. It has the shapes, joint and queries a
//! BipedalWalker needs (two-sided edges, polygons, boxes, revolute motors), nothing more.
#![warn(missing_docs)]

use std::fmt;
use std::ptr::NonNull;

use box2d_sys as ffi;

/// The raw shim bindings, for benchmarks that measure this layer's overhead.
pub use box2d_sys as sys;

pub use ffi::{B2ShimBodyState as BodyState, B2ShimJointState as JointState, B2ShimRay as Ray};

/// Which Box2D build a [`World`] runs on (the name a configuration holds; see
/// [`BackendExt`] for what this build has).
pub use registry::Box2dBackend as Backend;

/// What this build knows of each [`Backend`]: whether it has it, its version, its raw table.
pub trait BackendExt: Sized {
    /// The backends this build has, the paper's first.
    fn available() -> &'static [Backend];
    /// Whether this build has this backend ([`Backend::Debian241`] always; the 2.3 one when
    /// its source archive was there at build time).
    fn is_available(&self) -> bool;
    /// The Box2D version, when built: e.g. `2.3.0 (pybox2d box2d-py 2.3.8 core)` or `2.4.1`.
    fn version(self) -> Option<String>;
    /// The raw function table of this backend, for benchmarks that bypass this layer.
    ///
    /// # Errors
    /// [`Error::BackendUnavailable`] when this build does not have it.
    fn sys_api(self) -> Result<&'static ffi::Api, Error>;
    /// Initialise this backend's process-global contact registry (once, under a
    /// `std::call_once`; [`World::new`] does it too) and report whether it is ready. Safe to
    /// call from any thread.
    ///
    /// # Errors
    /// [`Error::BackendUnavailable`].
    fn contact_registry_ready(self) -> Result<bool, Error>;
}

fn api(backend: Backend) -> Result<&'static ffi::Api, Error> {
    match backend {
        Backend::Pybox2d23 => ffi::PYBOX2D23.ok_or(Error::BackendUnavailable(backend)),
        Backend::Debian241 => Ok(&ffi::DEBIAN241),
    }
}

impl BackendExt for Backend {
    fn available() -> &'static [Backend] {
        if ffi::PYBOX2D23.is_some() {
            &Backend::ALL
        } else {
            &Backend::ALL[1..]
        }
    }

    fn is_available(&self) -> bool {
        api(*self).is_ok()
    }

    fn version(self) -> Option<String> {
        match self {
            Backend::Pybox2d23 => ffi::PYBOX2D_VERSION.map(str::to_string),
            Backend::Debian241 => Some(ffi::LIB_VERSION.to_string()),
        }
    }

    fn sys_api(self) -> Result<&'static ffi::Api, Error> {
        api(self)
    }

    fn contact_registry_ready(self) -> Result<bool, Error> {
        let api = api(self)?;
        // SAFETY: no arguments; the shim initialises the registry under std::call_once.
        Ok(unsafe { (api.contact_registry_ready)() })
    }
}

/// What can go wrong talking to Box2D.
#[derive(Debug, thiserror::Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// This build does not have the backend.
    #[error(
        "the `{0}` Box2D backend is not in this build: pybox2d's Box2D 2.3 source archive was \
         missing when box2d-sys was compiled. Run `cargo xtask deps` and rebuild, or choose the \
         `debian` backend (Box2D 2.4.1)"
    )]
    BackendUnavailable(Backend),
    /// Box2D could not allocate.
    #[error("Box2D ran out of memory while creating {0}")]
    OutOfMemory(&'static str),
    /// A handle that was never created in this world or whose body has been destroyed.
    #[error("{0} handle {1} is not alive in this world (destroyed, or from another world)")]
    BadHandle(&'static str, i32),
    /// An argument Box2D cannot take.
    #[error("invalid {what}: {reason}")]
    BadArgument {
        /// The argument.
        what: &'static str,
        /// Its value, what is wrong with it and what is accepted.
        reason: String,
    },
    /// A Box2D 2.3 assertion failed in this call; the world is unusable from now on.
    #[error(
        "Box2D ({backend}) assertion `{expression}` failed in {what}; this world is unusable \
         now: build a new one (the arguments passed this crate's checks, so this is worth \
         reporting)"
    )]
    Assertion {
        /// Backend.
        backend: Backend,
        /// The call.
        what: &'static str,
        /// The failed assertion's expression.
        expression: String,
    },
    /// An earlier assertion left the world unusable.
    #[error("this Box2D world is unusable since assertion `{0}` failed in it: build a new world")]
    Poisoned(String),
    /// An unexpected C++ exception was caught at the shim's boundary.
    #[error("Box2D threw an unexpected C++ exception in {0}")]
    Internal(&'static str),
}

/// The ranges every argument is checked against before it reaches Box2D (lengths in metres).
pub mod limits {
    /// Box2D's `b2_linearSlop` (both versions): the collision tolerance, and the smallest box
    /// half-extent and polygon edge accepted.
    pub const LINEAR_SLOP: f64 = 0.005;
    /// Largest |coordinate| of a position, vertex or anchor.
    pub const MAX_COORDINATE: f64 = 1.0e4;
    /// Largest box half-extent.
    pub const MAX_HALF_EXTENT: f64 = 1.0e3;
    /// Smallest polygon area: `LINEAR_SLOP²`. (Box2D asserts an area above `FLT_EPSILON`.)
    pub const MIN_POLYGON_AREA: f64 = LINEAR_SLOP * LINEAR_SLOP;
    /// Most polygon vertices, on both backends (2.4.1's `b2_maxPolygonVertices`).
    pub const MAX_POLYGON_VERTICES: usize = 8;
    /// Smallest sine of the turn at a polygon vertex: nearly collinear vertices are refused.
    pub const MIN_VERTEX_TURN: f64 = 1.0e-4;
    /// Largest `|centroid|² / (I_centroid / m)` of a polygon: a small polygon far from its body's
    /// origin would lose its rotational inertia to float round-off (2.4.1 asserts `I > 0`).
    pub const MAX_CENTROID_RATIO: f64 = 1.0e4;
    /// Largest density (kg/m²).
    pub const MAX_DENSITY: f64 = 1.0e6;
    /// Largest friction coefficient.
    pub const MAX_FRICTION: f64 = 1.0e3;
    /// Largest |angle| of a body, joint limit or reference angle (rad).
    pub const MAX_ANGLE: f64 = 1.0e3;
    /// Largest |force| component (N), |motor speed| (rad/s) and motor torque (N·m).
    pub const MAX_FORCE: f64 = 1.0e9;
    /// Largest step (s).
    pub const MAX_DT: f64 = 1.0;
    /// Largest solver iteration count per step.
    pub const MAX_ITERATIONS: i32 = 10_000;
}

use limits::*;

fn bad(what: &'static str, reason: String) -> Error {
    Error::BadArgument { what, reason }
}

/// `value` finite and in `[lo, hi]`.
fn in_range(what: &'static str, value: f32, lo: f64, hi: f64, unit: &str) -> Result<(), Error> {
    let v = value as f64;
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(bad(
            what,
            format!("{value} {unit}; accepted: a finite value in [{lo}, {hi}] {unit}"),
        ))
    }
}

fn coordinate(what: &'static str, p: [f32; 2]) -> Result<(), Error> {
    if p.iter()
        .all(|v| v.is_finite() && (*v as f64).abs() <= MAX_COORDINATE)
    {
        Ok(())
    } else {
        Err(bad(
            what,
            format!("{p:?} m; accepted: finite coordinates within ±{MAX_COORDINATE} m"),
        ))
    }
}

fn check_material(m: &Material) -> Result<(), Error> {
    in_range("fixture density", m.density, 0.0, MAX_DENSITY, "kg/m²")?;
    in_range("fixture friction", m.friction, 0.0, MAX_FRICTION, "")?;
    in_range("fixture restitution", m.restitution, 0.0, 1.0, "")
}

/// Convex, counter-clockwise or clockwise, no welded or collinear vertices, a sound area and a
/// centroid not too far from the body origin for its size (all in f64).
fn check_polygon(vertices: &[[f32; 2]]) -> Result<(), Error> {
    let n = vertices.len();
    if !(3..=MAX_POLYGON_VERTICES).contains(&n) {
        return Err(bad(
            "polygon",
            format!("{n} vertices; accepted: 3 to {MAX_POLYGON_VERTICES}"),
        ));
    }
    for v in vertices {
        coordinate("polygon vertex", *v)?;
    }
    let p: Vec<[f64; 2]> = vertices
        .iter()
        .map(|v| [v[0] as f64, v[1] as f64])
        .collect();
    for i in 0..n {
        for j in i + 1..n {
            let d = (p[i][0] - p[j][0]).hypot(p[i][1] - p[j][1]);
            if d < LINEAR_SLOP {
                return Err(bad(
                    "polygon",
                    format!(
                        "vertices {i} and {j} of {vertices:?} are {d:.3e} m apart; accepted: at \
                         least {LINEAR_SLOP} m (Box2D welds closer vertices)"
                    ),
                ));
            }
        }
    }
    let edge = |i: usize| {
        let (a, b) = (p[i], p[(i + 1) % n]);
        [b[0] - a[0], b[1] - a[1]]
    };
    let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
    let mut area2 = 0.0;
    for i in 0..n {
        area2 += cross(p[i], p[(i + 1) % n]);
    }
    let sign = area2.signum();
    let mut turning = 0.0;
    for i in 0..n {
        let (e0, e1) = (edge(i), edge((i + 1) % n));
        let (l0, l1) = (e0[0].hypot(e0[1]), e1[0].hypot(e1[1]));
        let sin = cross(e0, e1) / (l0 * l1) * sign;
        if sin < MIN_VERTEX_TURN {
            return Err(bad(
                "polygon",
                format!(
                    "{vertices:?} is not strictly convex at vertex {}; accepted: the corners of \
                     a convex polygon in order, either winding",
                    (i + 1) % n
                ),
            ));
        }
        // The turn at vertex i+1, in (0, π) for a strictly convex corner.
        turning += (cross(e0, e1) * sign).atan2(e0[0] * e1[0] + e0[1] * e1[1]);
    }
    if (turning - std::f64::consts::TAU).abs() > 1e-6 {
        return Err(bad(
            "polygon",
            format!("{vertices:?} winds around more than once; accepted: a simple convex polygon"),
        ));
    }
    let area = 0.5 * area2.abs();
    if area < MIN_POLYGON_AREA {
        return Err(bad(
            "polygon",
            format!("area {area:.3e} m²; accepted: at least {MIN_POLYGON_AREA} m²"),
        ));
    }
    // Centroid and polar second moment per unit mass, from triangles about vertex 0.
    let (mut c, mut j0, mut a_sum) = ([0.0, 0.0], 0.0, 0.0);
    let o = p[0];
    for i in 1..n - 1 {
        let e1 = [p[i][0] - o[0], p[i][1] - o[1]];
        let e2 = [p[i + 1][0] - o[0], p[i + 1][1] - o[1]];
        let d = cross(e1, e2);
        let a = 0.5 * d;
        a_sum += a;
        c[0] += a * (e1[0] + e2[0]) / 3.0;
        c[1] += a * (e1[1] + e2[1]) / 3.0;
        let ix = e1[0] * e1[0] + e2[0] * e1[0] + e2[0] * e2[0];
        let iy = e1[1] * e1[1] + e2[1] * e1[1] + e2[1] * e2[1];
        j0 += d / 12.0 * (ix + iy);
    }
    let cl = [c[0] / a_sum, c[1] / a_sum];
    // About the centroid, per unit mass.
    let radius2 = j0 / a_sum - (cl[0] * cl[0] + cl[1] * cl[1]);
    let centroid = [o[0] + cl[0], o[1] + cl[1]];
    let dist2 = centroid[0] * centroid[0] + centroid[1] * centroid[1];
    if !(radius2 > 0.0 && dist2 <= MAX_CENTROID_RATIO * radius2) {
        return Err(bad(
            "polygon",
            format!(
                "centroid {centroid:?} m is {:.3e} m from the body origin but the polygon's \
                 radius of gyration is {:.3e} m; accepted: a distance of at most {} radii \
                 (move the body instead)",
                dist2.sqrt(),
                radius2.max(0.0).sqrt(),
                MAX_CENTROID_RATIO.sqrt()
            ),
        ));
    }
    Ok(())
}

/// A body in a [`World`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BodyHandle(i32);

/// A revolute joint in a [`World`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct JointHandle(i32);

impl BodyHandle {
    /// The shim's body index (for calls through [`sys`]).
    pub fn index(self) -> i32 {
        self.0
    }
}

impl JointHandle {
    /// The shim's joint index (for calls through [`sys`]).
    pub fn index(self) -> i32 {
        self.0
    }
}

/// Collision filter and material of a fixture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Density (kg/m²), in `[0, MAX_DENSITY]`.
    pub density: f32,
    /// Coulomb friction coefficient, in `[0, MAX_FRICTION]`.
    pub friction: f32,
    /// Restitution (bounciness), in `[0, 1]`.
    pub restitution: f32,
    /// Collision category bits.
    pub category_bits: u16,
    /// Categories this fixture collides with.
    pub mask_bits: u16,
}

/// A revolute joint definition (`b2RevoluteJointDef`), anchors in the bodies' local frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RevoluteDef {
    /// Anchor on body A.
    pub local_anchor_a: [f32; 2],
    /// Anchor on body B.
    pub local_anchor_b: [f32; 2],
    /// Body B's angle minus body A's angle at which the joint angle reads 0 (rad). Box2D's
    /// C++ default is 0; pybox2d (and so gym) sets it to the bodies' angle difference at
    /// creation.
    pub reference_angle: f32,
    /// Motor on.
    pub enable_motor: bool,
    /// Initial motor speed (rad/s).
    pub motor_speed: f32,
    /// Initial maximum motor torque (N·m), ≥ 0.
    pub max_motor_torque: f32,
    /// Angle limits on.
    pub enable_limit: bool,
    /// Lower angle limit (rad), ≤ `upper_angle`.
    pub lower_angle: f32,
    /// Upper angle limit (rad).
    pub upper_angle: f32,
    /// Let the two bodies collide.
    pub collide_connected: bool,
}

/// The contact listener's flags, as the OR of the bodies' contact tags (see
/// [`World::create_dynamic_body`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Contacts {
    /// Tags that had a `BeginContact` since the last [`World::clear_contacts`] (sticky).
    pub begun: u32,
    /// Tags set by `BeginContact` and cleared by `EndContact`: a flag, not a count, as in
    /// gym's `ContactDetector`.
    pub touching: u32,
}

/// A Box2D world that owns all its bodies and joints.
pub struct World {
    raw: NonNull<ffi::B2ShimWorld>,
    api: &'static ffi::Api,
    backend: Backend,
}

// SAFETY: a `b2World` (with its allocators, listener and handle tables) is plain heap data
// without thread affinity, and `World` owns it exclusively, so moving it to another thread is
// sound. The only process globals either Box2D build touches are (a) `b2Contact::s_registers`,
// which the shim fills once per backend under `std::call_once` inside `World_create`, before any
// world of that backend can create a contact, and (b) the GJK/TOI statistics counters, written
// racily but never read by the engine. The two backends share no globals (the 2.3 copy lives in
// its own C++ namespace). `World` is not `Sync`: its `&self` methods call into Box2D, which
// makes no promise about concurrent readers.
unsafe impl Send for World {}

impl fmt::Debug for World {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("World")
            .field("backend", &self.backend)
            .field("bodies", &self.body_count())
            .finish()
    }
}

impl World {
    /// An empty world on `backend` with gravity `(gx, gy)` (pybox2d's default is (0, −10)).
    ///
    /// # Errors
    /// [`Error::BackendUnavailable`] when this build lacks `backend`, [`Error::BadArgument`]
    /// for a non-finite or absurd gravity, [`Error::OutOfMemory`].
    pub fn new(backend: Backend, gravity: [f32; 2]) -> Result<Self, Error> {
        let api = api(backend)?;
        for g in gravity {
            in_range("gravity", g, -MAX_FORCE, MAX_FORCE, "m/s²")?;
        }
        // SAFETY: plain scalars in; returns an owned pointer or null.
        let raw = unsafe { (api.World_create)(gravity[0], gravity[1]) };
        NonNull::new(raw)
            .map(|raw| World { raw, api, backend })
            .ok_or(Error::OutOfMemory("a world"))
    }

    /// The backend this world runs on.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    fn ptr(&self) -> *const ffi::B2ShimWorld {
        self.raw.as_ptr()
    }

    fn mut_ptr(&mut self) -> *mut ffi::B2ShimWorld {
        self.raw.as_ptr()
    }

    /// The failed assertion that made this world unusable, if any.
    pub fn poisoned(&self) -> Option<String> {
        let mut buf = [0 as std::os::raw::c_char; 256];
        // SAFETY: `raw` is live; `buf` holds 256 writable chars and the shim writes at most
        // that many, NUL-terminated.
        let yes = unsafe { (self.api.World_is_poisoned)(self.ptr(), buf.as_mut_ptr(), 256) };
        yes.then(|| {
            // SAFETY: the shim NUL-terminated `buf` within its 256 chars.
            unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) }
                .to_string_lossy()
                .into_owned()
        })
    }

    /// Map a shim status to a result.
    fn check(&self, code: i32, what: &'static str, handle: i32) -> Result<(), Error> {
        match code {
            c if c >= 0 => Ok(()),
            ffi::B2SHIM_BAD_HANDLE => Err(Error::BadHandle(what, handle)),
            ffi::B2SHIM_NO_MEMORY => Err(Error::OutOfMemory(what)),
            ffi::B2SHIM_BAD_ARGUMENT => Err(bad(what, "Box2D's shim refused it".into())),
            ffi::B2SHIM_ASSERTION => Err(Error::Assertion {
                backend: self.backend,
                what,
                expression: self.poisoned().unwrap_or_default(),
            }),
            ffi::B2SHIM_POISONED => Err(Error::Poisoned(self.poisoned().unwrap_or_default())),
            _ => Err(Error::Internal(what)),
        }
    }

    /// Advance by `dt` seconds with the given solver iteration counts (`b2World::Step`).
    ///
    /// # Errors
    /// [`Error::BadArgument`] for `dt` outside `(0, MAX_DT]` or iterations outside
    /// `1..=MAX_ITERATIONS`; [`Error::Assertion`] / [`Error::Poisoned`] (2.3).
    pub fn step(
        &mut self,
        dt: f32,
        velocity_iterations: i32,
        position_iterations: i32,
    ) -> Result<(), Error> {
        if !(dt > 0.0 && (dt as f64) <= MAX_DT) {
            return Err(bad(
                "time step",
                format!("{dt} s; accepted: (0, {MAX_DT}] s"),
            ));
        }
        for it in [velocity_iterations, position_iterations] {
            if !(1..=MAX_ITERATIONS).contains(&it) {
                return Err(bad(
                    "solver iterations",
                    format!("{it}; accepted: 1 to {MAX_ITERATIONS}"),
                ));
            }
        }
        // SAFETY: `raw` is live and exclusively borrowed; the shim never calls back into Rust.
        let code = unsafe {
            (self.api.World_step)(self.mut_ptr(), dt, velocity_iterations, position_iterations)
        };
        self.check(code, "step", 0)
    }

    /// Number of live bodies.
    pub fn body_count(&self) -> usize {
        // SAFETY: `raw` is live; read-only call.
        let n = unsafe { (self.api.World_get_body_count)(self.ptr()) };
        usize::try_from(n).unwrap_or(0)
    }

    /// Number of contacts in the contact manager (touching or only overlapping AABBs).
    pub fn contact_count(&self) -> usize {
        // SAFETY: `raw` is live; read-only call.
        let n = unsafe { (self.api.World_get_contact_count)(self.ptr()) };
        usize::try_from(n).unwrap_or(0)
    }

    /// A static body at the origin holding one two-sided edge from `a` to `b`.
    ///
    /// # Errors
    /// [`Error::BadArgument`] for end points that are non-finite, beyond `MAX_COORDINATE` or
    /// closer than `LINEAR_SLOP`, or a bad material; [`Error::OutOfMemory`].
    pub fn create_static_edge(
        &mut self,
        a: [f32; 2],
        b: [f32; 2],
        material: &Material,
    ) -> Result<BodyHandle, Error> {
        coordinate("edge end point", a)?;
        coordinate("edge end point", b)?;
        let len =
            ((b[0] as f64 - a[0] as f64).powi(2) + (b[1] as f64 - a[1] as f64).powi(2)).sqrt();
        if len < LINEAR_SLOP {
            return Err(bad(
                "edge",
                format!("{a:?} → {b:?} is {len:.3e} m long; accepted: at least {LINEAR_SLOP} m"),
            ));
        }
        check_material(material)?;
        // SAFETY: `raw` is live and exclusively borrowed; scalars in.
        let h = unsafe {
            (self.api.World_create_static_edge)(
                self.mut_ptr(),
                a[0],
                a[1],
                b[0],
                b[1],
                material.friction,
                material.category_bits,
                material.mask_bits,
            )
        };
        self.check(h, "edge body", h)?;
        Ok(BodyHandle(h))
    }

    /// A dynamic body without fixtures at `position` and `angle`. `contact_tag` is OR-ed into
    /// [`Contacts`] when the body begins or ends a contact (0 = not reported).
    ///
    /// # Errors
    /// [`Error::BadArgument`] for a non-finite or out-of-range pose, [`Error::OutOfMemory`].
    pub fn create_dynamic_body(
        &mut self,
        position: [f32; 2],
        angle: f32,
        contact_tag: u32,
    ) -> Result<BodyHandle, Error> {
        coordinate("body position", position)?;
        in_range("body angle", angle, -MAX_ANGLE, MAX_ANGLE, "rad")?;
        // SAFETY: `raw` is live and exclusively borrowed; scalars in.
        let h = unsafe {
            (self.api.World_create_dynamic_body)(
                self.mut_ptr(),
                position[0],
                position[1],
                angle,
                contact_tag,
            )
        };
        self.check(h, "dynamic body", h)?;
        Ok(BodyHandle(h))
    }

    /// Attach a convex polygon: 3 to `MAX_POLYGON_VERTICES` body-frame vertices in order
    /// (either winding), strictly convex, edges of at least `LINEAR_SLOP`, area at least
    /// `MIN_POLYGON_AREA`, centroid within `√MAX_CENTROID_RATIO` radii of gyration of the body
    /// origin.
    ///
    /// # Errors
    /// [`Error::BadArgument`] naming what is wrong, [`Error::BadHandle`] for a dead body.
    pub fn create_polygon_fixture(
        &mut self,
        body: BodyHandle,
        vertices: &[[f32; 2]],
        material: &Material,
    ) -> Result<(), Error> {
        check_polygon(vertices)?;
        check_material(material)?;
        let mut xy = [0.0_f32; 2 * MAX_POLYGON_VERTICES];
        for (dst, v) in xy.chunks_exact_mut(2).zip(vertices) {
            dst.copy_from_slice(v);
        }
        // SAFETY: `raw` is live and exclusively borrowed; `xy` holds `2·len` floats with
        // len ≤ MAX_POLYGON_VERTICES (checked above), which is ≤ either backend's maximum.
        let code = unsafe {
            (self.api.World_create_polygon_fixture)(
                self.mut_ptr(),
                body.0,
                xy.as_ptr(),
                vertices.len() as i32,
                material.density,
                material.friction,
                material.restitution,
                material.category_bits,
                material.mask_bits,
            )
        };
        self.check(code, "polygon fixture", body.0)
    }

    /// Attach a centred box of half-extents `half` (`SetAsBox`), each in
    /// `[LINEAR_SLOP, MAX_HALF_EXTENT]`.
    ///
    /// # Errors
    /// [`Error::BadArgument`] for sizes out of range or a bad material, [`Error::BadHandle`].
    pub fn create_box_fixture(
        &mut self,
        body: BodyHandle,
        half: [f32; 2],
        material: &Material,
    ) -> Result<(), Error> {
        for h in half {
            in_range("box half-extent", h, LINEAR_SLOP, MAX_HALF_EXTENT, "m")?;
        }
        check_material(material)?;
        // SAFETY: `raw` is live and exclusively borrowed; scalars in.
        let code = unsafe {
            (self.api.World_create_box_fixture)(
                self.mut_ptr(),
                body.0,
                half[0],
                half[1],
                material.density,
                material.friction,
                material.restitution,
                material.category_bits,
                material.mask_bits,
            )
        };
        self.check(code, "box fixture", body.0)
    }

    /// Destroy a body and the joints attached to it; their handles go dead.
    ///
    /// # Errors
    /// [`Error::BadHandle`] when the body is already gone.
    pub fn destroy_body(&mut self, body: BodyHandle) -> Result<(), Error> {
        // SAFETY: `raw` is live and exclusively borrowed; the shim checks the handle.
        let code = unsafe { (self.api.World_destroy_body)(self.mut_ptr(), body.0) };
        self.check(code, "body", body.0)
    }

    /// A revolute joint between `a` and `b`.
    ///
    /// # Errors
    /// [`Error::BadHandle`] for a dead body or `a == b`; [`Error::BadArgument`] for anchors,
    /// angles, speed or torque out of range, or `lower_angle > upper_angle`;
    /// [`Error::OutOfMemory`].
    pub fn create_revolute_joint(
        &mut self,
        a: BodyHandle,
        b: BodyHandle,
        def: &RevoluteDef,
    ) -> Result<JointHandle, Error> {
        coordinate("joint anchor", def.local_anchor_a)?;
        coordinate("joint anchor", def.local_anchor_b)?;
        for (what, v) in [
            ("joint reference angle", def.reference_angle),
            ("joint lower angle", def.lower_angle),
            ("joint upper angle", def.upper_angle),
        ] {
            in_range(what, v, -MAX_ANGLE, MAX_ANGLE, "rad")?;
        }
        if def.lower_angle > def.upper_angle {
            return Err(bad(
                "joint limits",
                format!(
                    "lower {} > upper {} rad; accepted: lower ≤ upper",
                    def.lower_angle, def.upper_angle
                ),
            ));
        }
        in_range(
            "motor speed",
            def.motor_speed,
            -MAX_FORCE,
            MAX_FORCE,
            "rad/s",
        )?;
        in_range("motor torque", def.max_motor_torque, 0.0, MAX_FORCE, "N·m")?;
        // SAFETY: `raw` is live and exclusively borrowed; the shim checks both handles.
        let h = unsafe {
            (self.api.World_create_revolute_joint)(
                self.mut_ptr(),
                a.0,
                b.0,
                def.local_anchor_a[0],
                def.local_anchor_a[1],
                def.local_anchor_b[0],
                def.local_anchor_b[1],
                def.reference_angle,
                def.enable_motor,
                def.motor_speed,
                def.max_motor_torque,
                def.enable_limit,
                def.lower_angle,
                def.upper_angle,
                def.collide_connected,
            )
        };
        self.check(
            h,
            "joint body",
            if h == ffi::B2SHIM_BAD_HANDLE { a.0 } else { h },
        )?;
        Ok(JointHandle(h))
    }

    /// `b2Body::ApplyForceToCenter`.
    ///
    /// # Errors
    /// [`Error::BadArgument`] for a non-finite or absurd force, [`Error::BadHandle`].
    pub fn apply_force_to_center(
        &mut self,
        body: BodyHandle,
        force: [f32; 2],
        wake: bool,
    ) -> Result<(), Error> {
        for f in force {
            in_range("force", f, -MAX_FORCE, MAX_FORCE, "N")?;
        }
        // SAFETY: `raw` is live and exclusively borrowed; the shim checks the handle.
        let code = unsafe {
            (self.api.Body_apply_force_to_center)(self.mut_ptr(), body.0, force[0], force[1], wake)
        };
        self.check(code, "body", body.0)
    }

    /// Position, angle and velocities of a body.
    ///
    /// # Errors
    /// [`Error::BadHandle`].
    pub fn body_state(&self, body: BodyHandle) -> Result<BodyState, Error> {
        let mut out = BodyState::default();
        // SAFETY: `raw` is live; `out` is a valid, writable POD; the shim checks the handle.
        let code = unsafe { (self.api.Body_get_state)(self.ptr(), body.0, &mut out) };
        self.check(code, "body", body.0)?;
        Ok(out)
    }

    /// Whether a body is awake.
    ///
    /// # Errors
    /// [`Error::BadHandle`].
    pub fn is_awake(&self, body: BodyHandle) -> Result<bool, Error> {
        // SAFETY: `raw` is live; read-only call; the shim checks the handle.
        let code = unsafe { (self.api.Body_is_awake)(self.ptr(), body.0) };
        self.check(code, "body", body.0)?;
        Ok(code == 1)
    }

    /// Angle and speed of a revolute joint.
    ///
    /// # Errors
    /// [`Error::BadHandle`].
    pub fn joint_state(&self, joint: JointHandle) -> Result<JointState, Error> {
        let mut out = JointState::default();
        // SAFETY: `raw` is live; `out` is a valid, writable POD; the shim checks the handle.
        let code = unsafe { (self.api.RevoluteJoint_get_state)(self.ptr(), joint.0, &mut out) };
        self.check(code, "joint", joint.0)?;
        Ok(out)
    }

    /// Set a motor's speed and maximum torque. Sleeping bodies are woken (Box2D 2.3's rule, as
    /// pybox2d runs it); awake bodies keep their sleep timers.
    ///
    /// # Errors
    /// [`Error::BadArgument`] for a non-finite or absurd speed or a negative torque,
    /// [`Error::BadHandle`].
    pub fn set_motor(
        &mut self,
        joint: JointHandle,
        speed: f32,
        max_torque: f32,
    ) -> Result<(), Error> {
        in_range("motor speed", speed, -MAX_FORCE, MAX_FORCE, "rad/s")?;
        in_range("motor torque", max_torque, 0.0, MAX_FORCE, "N·m")?;
        // SAFETY: `raw` is live and exclusively borrowed; the shim checks the handle.
        let code = unsafe {
            (self.api.RevoluteJoint_set_motor)(self.mut_ptr(), joint.0, speed, max_torque)
        };
        self.check(code, "joint", joint.0)
    }

    /// The contact listener's flags.
    pub fn contacts(&self) -> Contacts {
        let mut out = ffi::B2ShimContacts::default();
        // SAFETY: `raw` is live; `out` is a valid, writable POD. The call cannot fail on a
        // live world, so its status is not needed.
        unsafe { (self.api.World_get_contacts)(self.ptr(), &mut out) };
        Contacts {
            begun: out.begun,
            touching: out.touching,
        }
    }

    /// Zero the contact flags.
    pub fn clear_contacts(&mut self) {
        // SAFETY: `raw` is live and exclusively borrowed; cannot fail on a live world.
        unsafe { (self.api.World_clear_contacts)(self.mut_ptr()) };
    }

    /// Cast every ray of `rays`; `fractions[i]` becomes the fraction along ray `i` of the closest
    /// fixture whose category bits share a bit with `category_mask` (1 when nothing is hit,
    /// NaN for a non-finite, zero-length or out-of-range ray). Allocates nothing.
    ///
    /// # Errors
    /// [`Error::BadArgument`] when `rays` and `fractions` differ in length;
    /// [`Error::Assertion`] / [`Error::Poisoned`] (2.3).
    pub fn ray_cast_closest(
        &self,
        rays: &[Ray],
        category_mask: u16,
        fractions: &mut [f32],
    ) -> Result<(), Error> {
        if rays.len() != fractions.len() {
            return Err(bad(
                "ray cast",
                format!(
                    "{} rays but {} fractions; accepted: one fraction per ray",
                    rays.len(),
                    fractions.len()
                ),
            ));
        }
        let n = i32::try_from(rays.len())
            .map_err(|_| bad("ray cast", format!("{} rays; accepted: < 2^31", rays.len())))?;
        // SAFETY: `raw` is live; `rays` and `fractions` hold `n` elements each; the shim
        // writes only `fractions[..n]`.
        let code = unsafe {
            (self.api.World_ray_cast_closest)(
                self.ptr(),
                rays.as_ptr(),
                n,
                category_mask,
                fractions.as_mut_ptr(),
            )
        };
        self.check(code, "ray cast", 0)
    }

    /// The raw shim world and its backend's function table, for benchmarks that bypass this
    /// layer. The pointer stays owned by `self` and is valid while `self` lives.
    pub fn as_raw(&mut self) -> (*mut ffi::B2ShimWorld, &'static ffi::Api) {
        (self.mut_ptr(), self.api)
    }
}

impl Drop for World {
    fn drop(&mut self) {
        // SAFETY: `raw` came from this table's `World_create` and is destroyed exactly once,
        // here (the shim leaks a poisoned world rather than running Box2D's destructors).
        unsafe { (self.api.World_destroy)(self.raw.as_ptr()) }
    }
}

mod test_support;
#[doc(hidden)]
pub use test_support::pybox2d_or_skip;

#[cfg(test)]
mod tests;
