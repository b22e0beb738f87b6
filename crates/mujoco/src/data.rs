//! One simulation state (`mjData`): stepping, resetting, reading and writing the state,
//! the warning counters.

use std::ptr::NonNull;
use std::sync::Arc;

use crate::{count, sys, MjError, Model};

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

    /// Centres of mass of the body subtrees in world coordinates, 3 per body (nbody×3; valid
    /// after [`Data::forward`] or a step).
    pub fn subtree_coms(&self) -> &[f64] {
        self.slice(self.raw().subtree_com, 3 * self.model.nbody())
    }

    /// The centre of mass of body `id`'s subtree, or `None` for an out-of-range id.
    pub fn subtree_com(&self, id: usize) -> Option<[f64; 3]> {
        self.subtree_coms()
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
    use crate::tests::BALL;
    use crate::{warnings_reported, ObjType};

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
