//! `box2d`: a safe layer over the Box2D 2.4.1 shim: a world that owns its bodies and joints and hands out handles.
//!
//! [`World`] owns a Box2D world with everything in it; dropping it destroys them all. Bodies and
//! joints are addressed by [`BodyHandle`] and [`JointHandle`], plain indices checked by the shim
//! on every call, so a stale handle gives [`Error::BadHandle`], never a dangling pointer.
//! Contacts are reported through per-body *contact tags* ([`World::contacts`]) and the lidar
//! is one batched call ([`World::ray_cast_closest`]); both run inside the C++ shim.
//!
//! What this crate does not do: expose Box2D in general. It has the shapes, joint and queries a
//! BipedalWalker needs (two-sided edges, polygons, boxes, revolute motors), nothing more.
#![warn(missing_docs)]

use box2d_sys as ffi;
use std::ptr::NonNull;

/// The raw shim bindings, for benchmarks that measure this layer's overhead.
pub use box2d_sys as sys;

pub use ffi::{B2ShimBodyState as BodyState, B2ShimJointState as JointState, B2ShimRay as Ray};

/// What can go wrong talking to Box2D.
#[derive(Debug, thiserror::Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// Box2D could not allocate.
    #[error("Box2D ran out of memory while creating {0}")]
    OutOfMemory(&'static str),
    /// A handle that was never created in this world or whose body has been destroyed.
    #[error("{0} handle {1} is not alive in this world (destroyed, or from another world)")]
    BadHandle(&'static str, i32),
    /// A shape Box2D cannot take.
    #[error("invalid {what}: {reason}")]
    BadArgument {
        /// The shape or argument.
        what: &'static str,
        /// What is wrong with it and what is accepted.
        reason: String,
    },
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
    /// Density (kg/m²).
    pub density: f32,
    /// Coulomb friction coefficient.
    pub friction: f32,
    /// Restitution (bounciness).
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
    /// Initial maximum motor torque (N·m).
    pub max_motor_torque: f32,
    /// Angle limits on.
    pub enable_limit: bool,
    /// Lower angle limit (rad).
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

/// Whether Box2D's process-global contact registry has been initialised (it is, under a
/// `std::call_once`, before the first world exists). Safe to call from any thread.
pub fn contact_registry_ready() -> bool {
    // SAFETY: no arguments; the shim initialises the registry under std::call_once.
    unsafe { ffi::B2Shim_contact_registry_ready() }
}

/// A Box2D world that owns all its bodies and joints.
pub struct World {
    raw: NonNull<ffi::B2ShimWorld>,
}

// SAFETY: a `b2World` (with its allocators, listener and handle tables) is plain heap data
// without thread affinity, and `World` owns it exclusively, so moving it to another thread is
// sound. The only process globals Box2D 2.4.1 touches are (a) `b2Contact::s_registers`, which the
// shim fills once under `std::call_once` inside `World_create`, before any world can create a
// contact, and (b) the GJK/TOI statistics counters, written racily but never read by the engine.
// `World` is not `Sync`: its `&self` methods call into Box2D, which makes no promise about
// concurrent readers.
unsafe impl Send for World {}

fn check(code: i32, what: &'static str, handle: i32) -> Result<(), Error> {
    match code {
        c if c >= 0 => Ok(()),
        ffi::B2SHIM_BAD_HANDLE => Err(Error::BadHandle(what, handle)),
        ffi::B2SHIM_NO_MEMORY => Err(Error::OutOfMemory(what)),
        _ => Err(Error::BadArgument {
            what,
            reason: "Box2D rejected it".into(),
        }),
    }
}

impl World {
    /// An empty world with gravity `(gx, gy)` (pybox2d's default is (0, −10)).
    ///
    /// # Errors
    /// [`Error::OutOfMemory`] when the world cannot be allocated.
    pub fn new(gravity: [f32; 2]) -> Result<Self, Error> {
        // SAFETY: plain scalars in; returns an owned pointer or null.
        let raw = unsafe { ffi::World_create(gravity[0], gravity[1]) };
        NonNull::new(raw)
            .map(|raw| World { raw })
            .ok_or(Error::OutOfMemory("a world"))
    }

    fn ptr(&self) -> *const ffi::B2ShimWorld {
        self.raw.as_ptr()
    }

    fn mut_ptr(&mut self) -> *mut ffi::B2ShimWorld {
        self.raw.as_ptr()
    }

    /// Advance by `dt` seconds with the given solver iteration counts (`b2World::Step`).
    pub fn step(&mut self, dt: f32, velocity_iterations: i32, position_iterations: i32) {
        // SAFETY: `raw` is live and exclusively borrowed; the shim never calls back into Rust.
        unsafe { ffi::World_step(self.mut_ptr(), dt, velocity_iterations, position_iterations) }
    }

    /// Number of live bodies.
    pub fn body_count(&self) -> usize {
        // SAFETY: `raw` is live; read-only call.
        let n = unsafe { ffi::World_get_body_count(self.ptr()) };
        usize::try_from(n).unwrap_or(0)
    }

    /// Number of contacts in the contact manager (touching or only overlapping AABBs).
    pub fn contact_count(&self) -> usize {
        // SAFETY: `raw` is live; read-only call.
        let n = unsafe { ffi::World_get_contact_count(self.ptr()) };
        usize::try_from(n).unwrap_or(0)
    }

    /// A static body at the origin holding one two-sided edge from `a` to `b`.
    ///
    /// # Errors
    /// [`Error::BadArgument`] for non-finite points, [`Error::OutOfMemory`].
    pub fn create_static_edge(
        &mut self,
        a: [f32; 2],
        b: [f32; 2],
        material: &Material,
    ) -> Result<BodyHandle, Error> {
        if !a.iter().chain(&b).all(|v| v.is_finite()) {
            return Err(Error::BadArgument {
                what: "edge",
                reason: format!("end points {a:?} → {b:?} must be finite"),
            });
        }
        // SAFETY: `raw` is live and exclusively borrowed; scalars in.
        let h = unsafe {
            ffi::World_create_static_edge(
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
        check(h, "edge body", h)?;
        Ok(BodyHandle(h))
    }

    /// A dynamic body without fixtures at `position` and `angle`. `contact_tag` is OR-ed into
    /// [`Contacts`] when the body begins or ends a contact (0 = not reported).
    ///
    /// # Errors
    /// [`Error::BadArgument`] for a non-finite pose, [`Error::OutOfMemory`].
    pub fn create_dynamic_body(
        &mut self,
        position: [f32; 2],
        angle: f32,
        contact_tag: u32,
    ) -> Result<BodyHandle, Error> {
        if !(position[0].is_finite() && position[1].is_finite() && angle.is_finite()) {
            return Err(Error::BadArgument {
                what: "body pose",
                reason: format!("position {position:?} and angle {angle} must be finite"),
            });
        }
        // SAFETY: `raw` is live and exclusively borrowed; scalars in.
        let h = unsafe {
            ffi::World_create_dynamic_body(
                self.mut_ptr(),
                position[0],
                position[1],
                angle,
                contact_tag,
            )
        };
        check(h, "dynamic body", h)?;
        Ok(BodyHandle(h))
    }

    /// Attach a convex polygon (body-frame vertices, 3 to 8 of them).
    ///
    /// # Errors
    /// [`Error::BadArgument`] for a bad vertex count or non-finite vertices,
    /// [`Error::BadHandle`] for a dead body.
    pub fn create_polygon_fixture(
        &mut self,
        body: BodyHandle,
        vertices: &[[f32; 2]],
        material: &Material,
    ) -> Result<(), Error> {
        // SAFETY: no arguments.
        let max = unsafe { ffi::B2Shim_max_polygon_vertices() } as usize;
        if vertices.len() < 3 || vertices.len() > max {
            return Err(Error::BadArgument {
                what: "polygon",
                reason: format!("{} vertices; Box2D takes 3 to {max}", vertices.len()),
            });
        }
        let mut xy = [0.0_f32; 16];
        for (dst, v) in xy.chunks_exact_mut(2).zip(vertices) {
            dst.copy_from_slice(v);
        }
        // SAFETY: `raw` is live and exclusively borrowed; `xy` holds `2·len` floats, len ≤ 8.
        let code = unsafe {
            ffi::World_create_polygon_fixture(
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
        check(code, "polygon fixture", body.0).map_err(|e| match e {
            Error::BadArgument { what, .. } => Error::BadArgument {
                what,
                reason: format!("vertices {vertices:?} must be finite"),
            },
            e => e,
        })
    }

    /// Attach a centred box of half-extents `half` (`SetAsBox`).
    ///
    /// # Errors
    /// [`Error::BadArgument`] for non-positive or non-finite sizes, [`Error::BadHandle`].
    pub fn create_box_fixture(
        &mut self,
        body: BodyHandle,
        half: [f32; 2],
        material: &Material,
    ) -> Result<(), Error> {
        // SAFETY: `raw` is live and exclusively borrowed; scalars in.
        let code = unsafe {
            ffi::World_create_box_fixture(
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
        check(code, "box fixture", body.0).map_err(|e| match e {
            Error::BadArgument { what, .. } => Error::BadArgument {
                what,
                reason: format!("half extents {half:?} must be finite and > 0"),
            },
            e => e,
        })
    }

    /// Destroy a body and the joints attached to it; their handles go dead.
    ///
    /// # Errors
    /// [`Error::BadHandle`] when the body is already gone.
    pub fn destroy_body(&mut self, body: BodyHandle) -> Result<(), Error> {
        // SAFETY: `raw` is live and exclusively borrowed; the shim checks the handle.
        let code = unsafe { ffi::World_destroy_body(self.mut_ptr(), body.0) };
        check(code, "body", body.0)
    }

    /// A revolute joint between `a` and `b`.
    ///
    /// # Errors
    /// [`Error::BadHandle`] for a dead body or `a == b`, [`Error::OutOfMemory`].
    pub fn create_revolute_joint(
        &mut self,
        a: BodyHandle,
        b: BodyHandle,
        def: &RevoluteDef,
    ) -> Result<JointHandle, Error> {
        // SAFETY: `raw` is live and exclusively borrowed; the shim checks both handles.
        let h = unsafe {
            ffi::World_create_revolute_joint(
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
        check(
            h,
            "joint body",
            if h == ffi::B2SHIM_BAD_HANDLE { a.0 } else { h },
        )?;
        Ok(JointHandle(h))
    }

    /// `b2Body::ApplyForceToCenter`.
    ///
    /// # Errors
    /// [`Error::BadHandle`].
    pub fn apply_force_to_center(
        &mut self,
        body: BodyHandle,
        force: [f32; 2],
        wake: bool,
    ) -> Result<(), Error> {
        // SAFETY: `raw` is live and exclusively borrowed; the shim checks the handle.
        let code = unsafe {
            ffi::Body_apply_force_to_center(self.mut_ptr(), body.0, force[0], force[1], wake)
        };
        check(code, "body", body.0)
    }

    /// Position, angle and velocities of a body.
    ///
    /// # Errors
    /// [`Error::BadHandle`].
    pub fn body_state(&self, body: BodyHandle) -> Result<BodyState, Error> {
        let mut out = BodyState::default();
        // SAFETY: `raw` is live; `out` is a valid, writable POD; the shim checks the handle.
        let code = unsafe { ffi::Body_get_state(self.ptr(), body.0, &mut out) };
        check(code, "body", body.0)?;
        Ok(out)
    }

    /// Whether a body is awake.
    ///
    /// # Errors
    /// [`Error::BadHandle`].
    pub fn is_awake(&self, body: BodyHandle) -> Result<bool, Error> {
        // SAFETY: `raw` is live; read-only call; the shim checks the handle.
        let code = unsafe { ffi::Body_is_awake(self.ptr(), body.0) };
        check(code, "body", body.0)?;
        Ok(code == 1)
    }

    /// Angle and speed of a revolute joint.
    ///
    /// # Errors
    /// [`Error::BadHandle`].
    pub fn joint_state(&self, joint: JointHandle) -> Result<JointState, Error> {
        let mut out = JointState::default();
        // SAFETY: `raw` is live; `out` is a valid, writable POD; the shim checks the handle.
        let code = unsafe { ffi::RevoluteJoint_get_state(self.ptr(), joint.0, &mut out) };
        check(code, "joint", joint.0)?;
        Ok(out)
    }

    /// Set a motor's speed and maximum torque. Sleeping bodies are woken (Box2D 2.3's rule, as
    /// pybox2d runs it); awake bodies keep their sleep timers.
    ///
    /// # Errors
    /// [`Error::BadHandle`].
    pub fn set_motor(
        &mut self,
        joint: JointHandle,
        speed: f32,
        max_torque: f32,
    ) -> Result<(), Error> {
        // SAFETY: `raw` is live and exclusively borrowed; the shim checks the handle.
        let code =
            unsafe { ffi::RevoluteJoint_set_motor(self.mut_ptr(), joint.0, speed, max_torque) };
        check(code, "joint", joint.0)
    }

    /// The contact listener's flags.
    pub fn contacts(&self) -> Contacts {
        let mut out = ffi::B2ShimContacts::default();
        // SAFETY: `raw` is live; `out` is a valid, writable POD.
        unsafe { ffi::World_get_contacts(self.ptr(), &mut out) };
        Contacts {
            begun: out.begun,
            touching: out.touching,
        }
    }

    /// Zero the contact flags.
    pub fn clear_contacts(&mut self) {
        // SAFETY: `raw` is live and exclusively borrowed.
        unsafe { ffi::World_clear_contacts(self.mut_ptr()) }
    }

    /// Cast every ray of `rays`; `fractions[i]` becomes the fraction along ray `i` of the closest
    /// fixture whose category bits share a bit with `category_mask` (1 when nothing is hit,
    /// NaN for a non-finite or zero-length ray). Allocates nothing.
    ///
    /// # Panics
    /// When `rays` and `fractions` differ in length.
    pub fn ray_cast_closest(&self, rays: &[Ray], category_mask: u16, fractions: &mut [f32]) {
        assert_eq!(rays.len(), fractions.len(), "one fraction per ray");
        let n = i32::try_from(rays.len()).expect("fewer than 2^31 rays");
        // SAFETY: `raw` is live; `rays` and `fractions` hold `n` elements each; the shim
        // writes only `fractions[..n]`.
        unsafe {
            ffi::World_ray_cast_closest(
                self.ptr(),
                rays.as_ptr(),
                n,
                category_mask,
                fractions.as_mut_ptr(),
            )
        }
    }

    /// The raw shim world, for benchmarks that bypass this layer. The pointer stays owned by
    /// `self` and is valid while `self` lives.
    pub fn as_raw(&mut self) -> *mut ffi::B2ShimWorld {
        self.mut_ptr()
    }
}

impl Drop for World {
    fn drop(&mut self) {
        // SAFETY: `raw` came from `World_create`, is destroyed exactly once, here.
        unsafe { ffi::World_destroy(self.raw.as_ptr()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GROUND: Material = Material {
        density: 0.0,
        friction: 2.5,
        restitution: 0.0,
        category_bits: 1,
        mask_bits: 0xffff,
    };
    const BOX: Material = Material {
        density: 1.0,
        friction: 0.2,
        restitution: 0.0,
        category_bits: 0x20,
        mask_bits: 1,
    };

    fn box_on_edge() -> (World, BodyHandle) {
        let mut w = World::new([0.0, -10.0]).unwrap();
        w.create_static_edge([-5.0, 0.0], [5.0, 0.0], &GROUND)
            .unwrap();
        let b = w.create_dynamic_body([0.0, 2.0], 0.0, 4).unwrap();
        w.create_box_fixture(b, [0.5, 0.5], &BOX).unwrap();
        (w, b)
    }

    #[test]
    fn box_falls_and_rests_on_a_two_sided_edge_with_the_polygon_skin() {
        let (mut w, b) = box_on_edge();
        assert!(contact_registry_ready());
        for _ in 0..200 {
            w.step(1.0 / 50.0, 8, 3);
        }
        let s = w.body_state(b).unwrap();
        // Half-height 0.5 plus the 0.01 m polygon radius, within the linear slop.
        assert!((s.y - 0.51).abs() < 0.01, "rest height {}", s.y);
        let c = w.contacts();
        assert_eq!(c.begun, 4);
        assert_eq!(c.touching, 4);
        w.clear_contacts();
        assert_eq!(w.contacts(), Contacts::default());
    }

    #[test]
    fn rays_skip_filtered_categories_and_keep_the_closest_hit() {
        let (w, _) = box_on_edge();
        // Straight down through the box (category 0x20) to the edge (category 1) at y = 0.
        let rays = [
            Ray {
                x1: 0.0,
                y1: 4.0,
                x2: 0.0,
                y2: -4.0,
            },
            Ray {
                x1: 9.0,
                y1: 4.0,
                x2: 9.0,
                y2: 3.0,
            },
            Ray {
                x1: f32::NAN,
                y1: 0.0,
                x2: 0.0,
                y2: 0.0,
            },
        ];
        let mut f = [0.0; 3];
        w.ray_cast_closest(&rays, 1, &mut f);
        assert!((f[0] - 0.5).abs() < 1e-6, "{f:?}");
        assert_eq!(f[1], 1.0);
        assert!(f[2].is_nan());
        // Now accept the box's category: it is closer (top face at y = 2.5).
        w.ray_cast_closest(&rays[..1], 0x21, &mut f[..1]);
        assert!((f[0] - 1.5 / 8.0).abs() < 1e-5, "{f:?}");
    }

    #[test]
    fn destroyed_bodies_and_their_joints_give_bad_handle() {
        let (mut w, b) = box_on_edge();
        let c = w.create_dynamic_body([0.0, 3.0], 0.0, 0).unwrap();
        w.create_box_fixture(c, [0.1, 0.1], &BOX).unwrap();
        let def = RevoluteDef {
            local_anchor_a: [0.0, 0.5],
            local_anchor_b: [0.0, -0.5],
            reference_angle: 0.0,
            enable_motor: true,
            motor_speed: 1.0,
            max_motor_torque: 10.0,
            enable_limit: true,
            lower_angle: -0.5,
            upper_angle: 0.5,
            collide_connected: false,
        };
        let j = w.create_revolute_joint(b, c, &def).unwrap();
        assert!(w.joint_state(j).is_ok());
        assert_eq!(w.body_count(), 3);
        w.destroy_body(c).unwrap();
        assert_eq!(w.body_count(), 2);
        assert_eq!(w.joint_state(j), Err(Error::BadHandle("joint", j.0)));
        assert_eq!(w.destroy_body(c), Err(Error::BadHandle("body", c.0)));
        assert!(w.body_state(BodyHandle(99)).is_err());
        assert!(w.create_revolute_joint(b, b, &def).is_err());
        assert!(w.create_box_fixture(b, [0.0, 1.0], &BOX).is_err());
        assert!(w.create_polygon_fixture(b, &[[0.0, 0.0]; 9], &BOX).is_err());
        assert!(w.create_dynamic_body([f32::NAN, 0.0], 0.0, 0).is_err());
    }

    #[test]
    fn motors_drive_joints_and_set_motor_wakes_sleepers() {
        let (mut w, b) = box_on_edge();
        for _ in 0..200 {
            w.step(1.0 / 50.0, 8, 3);
        }
        assert!(!w.is_awake(b).unwrap(), "a resting box falls asleep");
        let arm = w.create_dynamic_body([0.0, 1.5], 0.0, 0).unwrap();
        w.create_box_fixture(arm, [0.5, 0.05], &BOX).unwrap();
        let def = RevoluteDef {
            local_anchor_a: [0.0, 0.5],
            local_anchor_b: [0.0, 0.0],
            reference_angle: 0.0,
            enable_motor: true,
            motor_speed: 0.0,
            max_motor_torque: 0.0,
            enable_limit: false,
            lower_angle: 0.0,
            upper_angle: 0.0,
            collide_connected: false,
        };
        let j = w.create_revolute_joint(b, arm, &def).unwrap();
        w.set_motor(j, 2.0, 100.0).unwrap();
        assert!(w.is_awake(b).unwrap());
        for _ in 0..10 {
            w.step(1.0 / 50.0, 8, 3);
        }
        let s = w.joint_state(j).unwrap();
        assert!((s.speed - 2.0).abs() < 0.1, "{s:?}");
        assert!(s.angle > 0.2, "{s:?}");
    }

    #[test]
    fn worlds_are_send_and_deterministic_across_threads() {
        fn run() -> f32 {
            let (mut w, b) = box_on_edge();
            w.apply_force_to_center(b, [30.0, 0.0], true).unwrap();
            for _ in 0..100 {
                w.step(1.0 / 50.0, 8, 3);
            }
            w.body_state(b).unwrap().x
        }
        let seq = run();
        let (a, b) = std::thread::scope(|s| {
            let a = s.spawn(run);
            let b = s.spawn(run);
            (a.join().unwrap(), b.join().unwrap())
        });
        assert_eq!(seq.to_bits(), a.to_bits());
        assert_eq!(seq.to_bits(), b.to_bits());
        assert!(seq > 0.0);
    }
}
