//! `box2d-sys`: raw C-ABI bindings to a small C++ shim (`csrc/shim.cpp`) over the system Box2D
//! 2.4.1, exposing only what a BipedalWalker needs.
//!
//! The shim follows wrapped2d's frontend: functions are named `Type_verb_noun` and take the
//! world first; Box2D def structs are flattened into scalar arguments; bodies and joints are
//! integer handles (indices into tables the shim world owns); the contact listener and the
//! ray-cast callback live in C++ and write into the POD structs below, so no callback and no
//! C++ exception ever crosses the FFI boundary.
//!
//! Every function is `unsafe` to call: `world` must be a live pointer from [`World_create`]
//! that is not used from two threads at once, and out-pointers must be valid for writes. Bad
//! handles are checked by the shim and reported as [`B2SHIM_BAD_HANDLE`]. The safe layer is the
//! `generalist-box2d` crate.
//!
//! Linking: `build.rs` finds Box2D through `BOX2D_DIR` or pkg-config `box2d >= 2.4`
//! (Debian: `apt-get install libbox2d-dev pkg-config`).
#![allow(non_camel_case_types, non_snake_case)]
#![warn(missing_docs)]

use std::os::raw::c_int;

/// Version of the Box2D package this crate was built against, as pkg-config reports it
/// (`unknown (BOX2D_DIR)` when located through `BOX2D_DIR`).
pub const LIB_VERSION: &str = env!("BOX2D_SYS_LIB_VERSION");

/// Success.
pub const B2SHIM_OK: i32 = 0;
/// A body or joint handle that was never created or has been destroyed.
pub const B2SHIM_BAD_HANDLE: i32 = -1;
/// An argument Box2D cannot take (vertex count, non-finite or non-positive size).
pub const B2SHIM_BAD_ARGUMENT: i32 = -2;
/// The C++ side ran out of memory.
pub const B2SHIM_NO_MEMORY: i32 = -3;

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

extern "C" {
    /// `b2_maxPolygonVertices` of the linked Box2D (8 in 2.4.1).
    pub fn B2Shim_max_polygon_vertices() -> i32;
    /// Initialise Box2D's global contact registry (once, under `std::call_once`) and report
    /// whether the throw-away world used for it made a contact.
    pub fn B2Shim_contact_registry_ready() -> bool;

    /// A new world with gravity (gx, gy); null when out of memory. Initialises the contact
    /// registry first.
    pub fn World_create(gx: f32, gy: f32) -> *mut B2ShimWorld;
    /// Destroy a world and everything in it.
    pub fn World_destroy(world: *mut B2ShimWorld);
    /// `b2World::Step`.
    pub fn World_step(
        world: *mut B2ShimWorld,
        dt: f32,
        velocity_iterations: i32,
        position_iterations: i32,
    );
    /// Number of live bodies.
    pub fn World_get_body_count(world: *const B2ShimWorld) -> i32;
    /// Number of contacts (touching or not) in the contact manager.
    pub fn World_get_contact_count(world: *const B2ShimWorld) -> i32;
    /// A static body with one two-sided edge fixture; returns a body handle or a status < 0.
    pub fn World_create_static_edge(
        world: *mut B2ShimWorld,
        x1: f32,
        y1: f32,
        x2: f32,
        y2: f32,
        friction: f32,
        category: u16,
        mask: u16,
    ) -> i32;
    /// A dynamic body without fixtures; returns a body handle or a status < 0.
    pub fn World_create_dynamic_body(
        world: *mut B2ShimWorld,
        x: f32,
        y: f32,
        angle: f32,
        contact_tag: u32,
    ) -> i32;
    /// A convex polygon fixture from `n` interleaved body-frame vertices.
    pub fn World_create_polygon_fixture(
        world: *mut B2ShimWorld,
        body: i32,
        xy: *const f32,
        n: i32,
        density: f32,
        friction: f32,
        restitution: f32,
        category: u16,
        mask: u16,
    ) -> i32;
    /// A centred box fixture (`SetAsBox(hx, hy)`).
    pub fn World_create_box_fixture(
        world: *mut B2ShimWorld,
        body: i32,
        hx: f32,
        hy: f32,
        density: f32,
        friction: f32,
        restitution: f32,
        category: u16,
        mask: u16,
    ) -> i32;
    /// Destroy a body and its joints.
    pub fn World_destroy_body(world: *mut B2ShimWorld, body: i32) -> i32;
    /// A revolute joint; returns a joint handle or a status < 0.
    pub fn World_create_revolute_joint(
        world: *mut B2ShimWorld,
        body_a: i32,
        body_b: i32,
        anchor_ax: f32,
        anchor_ay: f32,
        anchor_bx: f32,
        anchor_by: f32,
        reference_angle: f32,
        enable_motor: bool,
        motor_speed: f32,
        max_motor_torque: f32,
        enable_limit: bool,
        lower_angle: f32,
        upper_angle: f32,
        collide_connected: bool,
    ) -> i32;
    /// `b2Body::ApplyForceToCenter`.
    pub fn Body_apply_force_to_center(
        world: *mut B2ShimWorld,
        body: i32,
        fx: f32,
        fy: f32,
        wake: bool,
    ) -> i32;
    /// Write a body's state into `out`.
    pub fn Body_get_state(world: *const B2ShimWorld, body: i32, out: *mut B2ShimBodyState) -> i32;
    /// 1 when awake, 0 when asleep, or a status < 0.
    pub fn Body_is_awake(world: *const B2ShimWorld, body: i32) -> i32;
    /// Write a revolute joint's state into `out`.
    pub fn RevoluteJoint_get_state(
        world: *const B2ShimWorld,
        joint: i32,
        out: *mut B2ShimJointState,
    ) -> i32;
    /// Set motor speed and maximum torque, waking the two bodies only if they sleep (the
    /// Box2D 2.3 rule).
    pub fn RevoluteJoint_set_motor(
        world: *mut B2ShimWorld,
        joint: i32,
        speed: f32,
        max_torque: f32,
    ) -> i32;
    /// Copy the contact flags into `out`.
    pub fn World_get_contacts(world: *const B2ShimWorld, out: *mut B2ShimContacts);
    /// Zero the contact flags.
    pub fn World_clear_contacts(world: *mut B2ShimWorld);
    /// Cast `n` rays; `fractions[i]` gets the closest hit among fixtures with
    /// `categoryBits & category_mask != 0`, 1 for no hit, NaN for a non-finite ray.
    pub fn World_ray_cast_closest(
        world: *const B2ShimWorld,
        rays: *const B2ShimRay,
        n: c_int,
        category_mask: u16,
        fractions: *mut f32,
    );
}
