//! `box2d-sys`: raw C-ABI bindings to a small C++ shim (`csrc/shim.cpp`) exposing what a
//! BipedalWalker needs, over two Box2D builds:
//!
//! - **pybox2d's Box2D 2.3.0** ([`PYBOX2D23`], symbols `b2s23_*`): the C++ core of the
//!   `box2d-py` 2.3.8 package — the physics gym, gymnasium and the paper ran — compiled by
//!   `build.rs` from its source archive inside a C++ namespace of its own. Present when the
//!   archive was found at build time (`cargo xtask deps` fetches it); then the cfg `box2d23` is
//!   set. Its `b2Assert` throws, and the shim turns that into [`B2SHIM_ASSERTION`].
//! - **Debian's Box2D 2.4.1** ([`DEBIAN241`], symbols `b2s241_*`), the system `libbox2d`.
//!   Its assertions abort the process: callers must validate arguments first.
//!
//! Both shims are one C++ source compiled twice and have identical C signatures, gathered in an
//! [`Api`] table of function pointers, so the backend can be chosen at run time.
//!
//! The shim follows wrapped2d's frontend: functions are named `Type_verb_noun` and take the
//! world first; Box2D def structs are flattened into scalar arguments; bodies and joints are
//! integer handles (indices into tables the shim world owns); the contact listener and the
//! ray-cast callback live in C++ and write into the POD structs below, so no callback and no
//! C++ exception ever crosses the FFI boundary.
//!
//! Every function is `unsafe` to call: `world` must be a live pointer from the same table's
//! `World_create` that is not used from two threads at once, and pointers must be valid for the
//! lengths stated. Bad handles are checked by the shim and reported as [`B2SHIM_BAD_HANDLE`].
//! The safe layer is the `generalist-box2d` crate.
//!
//! Licences: this crate is MIT OR Apache-2.0. The Box2D 2.3 sources it compiles are not part of
//! it; they come from the archive under the zlib licence, a copy of which `build.rs` places next
//! to the built library (`OUT_DIR/box2d-2.3-LICENSE.txt`). Debian's Box2D is zlib-licensed too.
#![allow(non_camel_case_types, non_snake_case)]
#![warn(missing_docs)]

/// Version of the system Box2D this crate was built against, as pkg-config reports it
/// (`unknown (BOX2D_DIR)` when located through `BOX2D_DIR`).
pub const LIB_VERSION: &str = env!("BOX2D_SYS_LIB_VERSION");

/// Version of the pybox2d Box2D core compiled in (e.g. `2.3.0 (pybox2d box2d-py 2.3.8 core)`),
/// or `None` when the archive was missing at build time.
#[cfg(box2d23)]
pub const PYBOX2D_VERSION: Option<&str> = Some(env!("BOX2D_SYS_PYBOX2D_VERSION"));
/// Version of the pybox2d Box2D core compiled in, or `None` when the archive was missing at
/// build time (as in this build: run `cargo xtask deps` and rebuild).
#[cfg(not(box2d23))]
pub const PYBOX2D_VERSION: Option<&str> = None;

/// Success.
pub const B2SHIM_OK: i32 = 0;
/// A body or joint handle that was never created or has been destroyed.
pub const B2SHIM_BAD_HANDLE: i32 = -1;
/// An argument the shim refuses (vertex count, non-finite or non-positive size).
pub const B2SHIM_BAD_ARGUMENT: i32 = -2;
/// The C++ side ran out of memory.
pub const B2SHIM_NO_MEMORY: i32 = -3;
/// A Box2D assertion failed during this call (2.3 only); the world is now poisoned.
pub const B2SHIM_ASSERTION: i32 = -4;
/// An earlier assertion poisoned this world; the call did nothing.
pub const B2SHIM_POISONED: i32 = -5;
/// Some other C++ exception was caught at the boundary.
pub const B2SHIM_INTERNAL: i32 = -6;

/// Opaque shim world: a `b2World`, its contact listener and the handle tables.
#[repr(C)]
pub struct B2ShimWorld {
    _private: [u8; 0],
    _not_send_sync: core::marker::PhantomData<(*mut u8, core::marker::PhantomPinned)>,
}

/// Contact flags written by the shim's contact listener from the bodies' contact tags.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct B2ShimContacts {
    /// Tags of bodies that had any `BeginContact` since the last clear (sticky).
    pub begun: u32,
    /// Tags set by `BeginContact` and cleared by `EndContact` (a flag, not a count).
    pub touching: u32,
}

/// A body's world-frame position, angle and velocities.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct B2ShimBodyState {
    /// Origin x (m).
    pub x: f32,
    /// Origin y (m).
    pub y: f32,
    /// Angle (rad).
    pub angle: f32,
    /// Linear velocity x (m/s).
    pub vx: f32,
    /// Linear velocity y (m/s).
    pub vy: f32,
    /// Angular velocity (rad/s).
    pub omega: f32,
}

/// A revolute joint's angle and speed.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct B2ShimJointState {
    /// Joint angle (rad), `b2RevoluteJoint::GetJointAngle`.
    pub angle: f32,
    /// Joint speed (rad/s), `b2RevoluteJoint::GetJointSpeed`.
    pub speed: f32,
}

/// A ray segment.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct B2ShimRay {
    /// Start x.
    pub x1: f32,
    /// Start y.
    pub y1: f32,
    /// End x.
    pub x2: f32,
    /// End y.
    pub y2: f32,
}

/// Declares the shim's functions once and generates, from that one list, the [`Api`] table and
/// one `extern "C"` module per backend whose link names carry the backend's prefix.
macro_rules! shim_api {
    ($(
        $(#[$doc:meta])*
        fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty;
    )*) => {
        /// The shim's functions for one backend. Both backends' tables have the same entries
        /// and C signatures; see the field docs for what each does.
        #[derive(Clone, Copy, Debug)]
        pub struct Api {
            $(
                $(#[$doc])*
                pub $name: unsafe extern "C" fn($($ty),*) -> $ret,
            )*
        }

        shim_api!(@module debian241, "b2s241_", DEBIAN241_TABLE, $( $name($($arg: $ty),*) -> $ret; )*);
        #[cfg(box2d23)]
        shim_api!(@module pybox2d23, "b2s23_", PYBOX2D23_TABLE, $( $name($($arg: $ty),*) -> $ret; )*);
    };
    (@module $module:ident, $prefix:literal, $table:ident, $( $name:ident($($arg:ident: $ty:ty),*) -> $ret:ty; )*) => {
        #[doc = concat!("Raw declarations of the `", $prefix, "*` symbols.")]
        pub mod $module {
            use super::*;
            extern "C" {
                $(
                    #[doc = concat!("See [`Api::", stringify!($name), "`].")]
                    #[link_name = concat!($prefix, stringify!($name))]
                    pub fn $name($($arg: $ty),*) -> $ret;
                )*
            }
            pub(crate) const TABLE: Api = Api { $( $name, )* };
        }
        const $table: Api = $module::TABLE;
    };
}

shim_api! {
    /// `b2_maxPolygonVertices` of this Box2D (8 in 2.4.1, 16 in pybox2d's 2.3.0).
    fn max_polygon_vertices() -> i32;
    /// Write `b2_version` (2.4.1 reports 2.4.0: upstream never bumped it).
    fn version(major: *mut i32, minor: *mut i32, revision: *mut i32) -> ();
    /// Initialise Box2D's global contact registry (once, under `std::call_once`) and report
    /// whether the throw-away world used for it made a contact.
    fn contact_registry_ready() -> bool;
    /// A new world with gravity (gx, gy); null when out of memory. Initialises the contact
    /// registry first.
    fn World_create(gx: f32, gy: f32) -> *mut B2ShimWorld;
    /// Destroy a world and everything in it (a poisoned world is leaked instead).
    fn World_destroy(world: *mut B2ShimWorld) -> ();
    /// Whether an assertion poisoned the world; copies the failed expression, NUL-terminated,
    /// into `buf[..len]`.
    fn World_is_poisoned(world: *const B2ShimWorld, buf: *mut std::os::raw::c_char, len: i32) -> bool;
    /// `b2World::Step`.
    fn World_step(world: *mut B2ShimWorld, dt: f32, velocity_iterations: i32, position_iterations: i32) -> i32;
    /// Number of live bodies.
    fn World_get_body_count(world: *const B2ShimWorld) -> i32;
    /// Number of contacts (touching or not) in the contact manager.
    fn World_get_contact_count(world: *const B2ShimWorld) -> i32;
    /// A static body with one two-sided edge fixture; returns a body handle or a status < 0.
    fn World_create_static_edge(world: *mut B2ShimWorld, x1: f32, y1: f32, x2: f32, y2: f32, friction: f32, category: u16, mask: u16) -> i32;
    /// A dynamic body without fixtures; returns a body handle or a status < 0.
    fn World_create_dynamic_body(world: *mut B2ShimWorld, x: f32, y: f32, angle: f32, contact_tag: u32) -> i32;
    /// A convex polygon fixture from `n` interleaved body-frame vertices (`xy` holds `2·n`).
    fn World_create_polygon_fixture(world: *mut B2ShimWorld, body: i32, xy: *const f32, n: i32, density: f32, friction: f32, restitution: f32, category: u16, mask: u16) -> i32;
    /// A centred box fixture (`SetAsBox(hx, hy)`).
    fn World_create_box_fixture(world: *mut B2ShimWorld, body: i32, hx: f32, hy: f32, density: f32, friction: f32, restitution: f32, category: u16, mask: u16) -> i32;
    /// Destroy a body and its joints.
    fn World_destroy_body(world: *mut B2ShimWorld, body: i32) -> i32;
    /// A revolute joint; returns a joint handle or a status < 0.
    fn World_create_revolute_joint(world: *mut B2ShimWorld, body_a: i32, body_b: i32, anchor_ax: f32, anchor_ay: f32, anchor_bx: f32, anchor_by: f32, reference_angle: f32, enable_motor: bool, motor_speed: f32, max_motor_torque: f32, enable_limit: bool, lower_angle: f32, upper_angle: f32, collide_connected: bool) -> i32;
    /// `b2Body::ApplyForceToCenter`.
    fn Body_apply_force_to_center(world: *mut B2ShimWorld, body: i32, fx: f32, fy: f32, wake: bool) -> i32;
    /// Write a body's state into `out`.
    fn Body_get_state(world: *const B2ShimWorld, body: i32, out: *mut B2ShimBodyState) -> i32;
    /// 1 when awake, 0 when asleep, or a status < 0.
    fn Body_is_awake(world: *const B2ShimWorld, body: i32) -> i32;
    /// Write a revolute joint's state into `out`.
    fn RevoluteJoint_get_state(world: *const B2ShimWorld, joint: i32, out: *mut B2ShimJointState) -> i32;
    /// Set motor speed and maximum torque, waking the two bodies only if they sleep (the
    /// Box2D 2.3 rule, which the 2.3 build gets from 2.3's own setters).
    fn RevoluteJoint_set_motor(world: *mut B2ShimWorld, joint: i32, speed: f32, max_torque: f32) -> i32;
    /// Copy the contact flags into `out`.
    fn World_get_contacts(world: *const B2ShimWorld, out: *mut B2ShimContacts) -> i32;
    /// Zero the contact flags.
    fn World_clear_contacts(world: *mut B2ShimWorld) -> i32;
    /// Cast `n` rays; `fractions[i]` gets the closest hit among fixtures with
    /// `categoryBits & category_mask != 0`, 1 for no hit, NaN for a non-finite, zero-length or
    /// out-of-range (beyond 1e5 m) ray.
    fn World_ray_cast_closest(world: *const B2ShimWorld, rays: *const B2ShimRay, n: i32, category_mask: u16, fractions: *mut f32) -> i32;
}

/// The Debian Box2D 2.4.1 shim (`b2s241_*`).
pub static DEBIAN241: Api = DEBIAN241_TABLE;

/// The pybox2d Box2D 2.3.0 shim (`b2s23_*`), when it was built.
#[cfg(box2d23)]
pub static PYBOX2D23: Option<&Api> = Some(&PYBOX2D23_TABLE);
/// The pybox2d Box2D 2.3.0 shim (`b2s23_*`), when it was built; this build has none (its
/// source archive was missing: run `cargo xtask deps` and rebuild).
#[cfg(not(box2d23))]
pub static PYBOX2D23: Option<&Api> = None;
