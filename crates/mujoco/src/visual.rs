//! Offscreen pictures of a model: MuJoCo's abstract scene (`mjv_*`) and its OpenGL renderer
//! (`mjr_*`), behind a safe API.
//!
//! The pieces, in the order a frame uses them:
//!
//! - [`Scene`] (`mjvScene`): the geoms, lights and camera of one picture, made for one model.
//!   [`Scene::update`] fills it from a state ([`Data`]) seen through a [`Camera`] with
//!   [`VisualOptions`] (`mjv_updateScene`; plain CPU work, no OpenGL).
//! - [`RenderContext`] (`mjrContext`): the model's meshes, textures and an offscreen
//!   framebuffer uploaded to the OpenGL context current on this thread. [`RenderContext::render`]
//!   draws a scene into the offscreen buffer (`mjr_render`), [`RenderContext::read_pixels`]
//!   copies it out (`mjr_readPixels`, rows bottom-up as OpenGL stores them).
//!
//! This crate makes no OpenGL context itself (that needs a window system or EGL, which the
//! simulation never does): the caller hands one in as a [`CurrentGl`] handle, an `unsafe`
//! trait whose implementor promises that its context is current on the thread for as long as
//! the handle lives. Everything else is checked: a scene, a GPU context and a state must come
//! from the same [`Model`] (the same `Arc`), a tracked body must exist, a viewport must lie in
//! the offscreen buffer, and pixel buffers must have the viewport's size.

use std::ffi::c_int;
use std::rc::Rc;
use std::sync::{Arc, Mutex, PoisonError};

use crate::{count, sys, Data, MjError, Model};

/// `mjr_makeContext` loads the OpenGL entry points into process-global tables (MuJoCo's
/// GLAD): one at a time.
static MAKE_CONTEXT: Mutex<()> = Mutex::new(());

/// A handle on an OpenGL context that is current on this thread.
///
/// A [`RenderContext`] keeps one for its whole life, and frees its OpenGL objects before it
/// lets go of it.
///
/// # Safety
///
/// An implementor guarantees that, from the creation of a value until it is dropped:
///
/// - one and the same OpenGL context (compatibility profile, version 1.5 or later, with
///   framebuffer objects — what MuJoCo 2.2's renderer needs) is current on every thread where
///   the value can be reached; in practice the type is `!Send`, made current on the thread that
///   creates it and never released or switched before the value is dropped;
/// - nothing else changes that context's pixel-store state (`GL_PACK_ALIGNMENT`, set to 1 by
///   `mjr_makeContext`): [`RenderContext::read_pixels`] sizes its buffers on it.
///
/// MuJoCo calls OpenGL through the context that is current when it runs; with another context
/// current its object names would be wrong and a read could write past the caller's buffer.
pub unsafe trait CurrentGl {}

/// Where a picture lies in the offscreen buffer, in pixels from its bottom-left corner
/// (OpenGL's convention; `mjrRect`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Viewport {
    /// First column.
    pub left: u32,
    /// First row, counted from the bottom.
    pub bottom: u32,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Viewport {
    /// A `width × height` viewport in the bottom-left corner.
    pub fn new(width: u32, height: u32) -> Viewport {
        Viewport {
            left: 0,
            bottom: 0,
            width,
            height,
        }
    }

    /// Number of pixels.
    pub fn pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }
}

/// The expensive renderer switches of a [`Scene`] this crate exposes (`mjtRndFlag`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RenderFlag {
    /// Shadow maps from the lights (`mjRND_SHADOW`).
    Shadow,
    /// Reflective materials re-draw the scene mirrored (`mjRND_REFLECTION`).
    Reflection,
    /// The skybox texture (`mjRND_SKYBOX`).
    Skybox,
    /// Fog (`mjRND_FOG`).
    Fog,
}

impl RenderFlag {
    fn index(self) -> usize {
        (match self {
            RenderFlag::Shadow => sys::mjtRndFlag::mjRND_SHADOW,
            RenderFlag::Reflection => sys::mjtRndFlag::mjRND_REFLECTION,
            RenderFlag::Skybox => sys::mjtRndFlag::mjRND_SKYBOX,
            RenderFlag::Fog => sys::mjtRndFlag::mjRND_FOG,
        }) as usize
    }
}

/// A heap value of a plain C struct, all bytes zero.
///
/// # Safety
/// All-zero bytes must be a valid `T`: true of MuJoCo's plain structs (`mjvScene`,
/// `mjrContext`, `mjvOption`, `mjvPerturb`), which hold integers, floats, fixed arrays of them
/// and raw pointers (null when zero).
unsafe fn zeroed<T>() -> Box<T> {
    // SAFETY: the caller guarantees that all-zero bytes are a valid T.
    Box::new(unsafe { std::mem::zeroed() })
}

/// What is drawn (`mjvOption`: which geom groups, frames, labels): MuJoCo's defaults, which
/// show every body and no decorations.
pub struct VisualOptions {
    raw: Box<sys::mjvOption>,
}

impl Default for VisualOptions {
    fn default() -> VisualOptions {
        // SAFETY: mjvOption holds integers and fixed arrays of bytes only.
        let mut raw = unsafe { zeroed::<sys::mjvOption>() };
        // SAFETY: a valid, exclusively borrowed mjvOption; mjv_defaultOption only writes it.
        unsafe { sys::mjv_defaultOption(&mut *raw) };
        VisualOptions { raw }
    }
}

impl std::fmt::Debug for VisualOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VisualOptions").finish_non_exhaustive()
    }
}

/// A camera that follows a body (`mjCAMERA_TRACKING`): it looks at [`Camera::lookat`] from
/// `distance` metres, at `azimuth` and `elevation` degrees.
///
/// MuJoCo moves the look-at point of a tracking camera only part of the way towards the body's
/// subtree centre of mass at each [`Scene::update`] (a low-pass filter); set it on the body
/// before each update ([`Camera::set_lookat`], [`Data::subtree_com`]) for pictures that depend
/// on their state alone.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    raw: sys::mjvCamera,
}

impl Camera {
    /// A camera tracking body `body` of `model`, starting from MuJoCo's free-camera defaults
    /// (`mjv_defaultFreeCamera`: the look-at point at the model's centre) with the distance
    /// and angles replaced by the ones given.
    ///
    /// # Errors
    /// [`MjError::NoBody`] unless `body < model.nbody()`; [`MjError::Argument`] for a distance
    /// that is not positive and finite or angles that are not finite.
    pub fn tracking(
        model: &Model,
        body: usize,
        distance: f64,
        azimuth: f64,
        elevation: f64,
    ) -> Result<Camera, MjError> {
        let nbody = model.nbody();
        let id = c_int::try_from(body)
            .ok()
            .filter(|_| body < nbody)
            .ok_or(MjError::NoBody { body, nbody })?;
        if !(distance.is_finite() && distance > 0.0) {
            return Err(MjError::Argument(format!(
                "camera distance {distance} must be positive and finite"
            )));
        }
        if !(azimuth.is_finite() && elevation.is_finite()) {
            return Err(MjError::Argument(format!(
                "camera azimuth {azimuth} and elevation {elevation} must be finite"
            )));
        }
        let mut raw = sys::mjvCamera {
            type_: sys::mjtCamera::mjCAMERA_TRACKING as c_int,
            fixedcamid: -1,
            trackbodyid: id,
            lookat: [0.0; 3],
            distance,
            azimuth,
            elevation,
        };
        // SAFETY: a valid model and an exclusively borrowed camera; mjv_defaultFreeCamera only
        // reads the model's statistics and visual defaults and writes the camera.
        unsafe { sys::mjv_defaultFreeCamera(model.as_ptr(), &mut raw) };
        raw.type_ = sys::mjtCamera::mjCAMERA_TRACKING as c_int;
        raw.fixedcamid = -1;
        raw.trackbodyid = id;
        raw.distance = distance;
        raw.azimuth = azimuth;
        raw.elevation = elevation;
        Ok(Camera { raw })
    }

    /// The tracked body.
    pub fn body(&self) -> usize {
        count(self.raw.trackbodyid)
    }

    /// Distance from the look-at point (m).
    pub fn distance(&self) -> f64 {
        self.raw.distance
    }

    /// Azimuth (degrees; 90 looks along +y).
    pub fn azimuth(&self) -> f64 {
        self.raw.azimuth
    }

    /// Elevation (degrees; negative looks down).
    pub fn elevation(&self) -> f64 {
        self.raw.elevation
    }

    /// The point looked at (world coordinates).
    pub fn lookat(&self) -> [f64; 3] {
        self.raw.lookat
    }

    /// Move the point looked at.
    pub fn set_lookat(&mut self, at: [f64; 3]) {
        self.raw.lookat = at;
    }
}

/// The abstract scene of one picture (`mjvScene`), made for one model: room for `max_geom`
/// geoms, the lights, the camera, the renderer switches ([`RenderFlag`]).
pub struct Scene {
    raw: Box<sys::mjvScene>,
    perturb: Box<sys::mjvPerturb>,
    model: Arc<Model>,
}

impl std::fmt::Debug for Scene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scene")
            .field("max_geom", &self.raw.maxgeom)
            .field("ngeom", &self.raw.ngeom)
            .finish_non_exhaustive()
    }
}

impl Scene {
    /// A scene of `model` with room for `max_geom` geoms (the model's own plus decorations; a
    /// full scene drops the rest and counts a [`crate::Warning::VisualGeomFull`] in the
    /// state it was updated from).
    ///
    /// # Errors
    /// [`MjError::Argument`] unless `1 <= max_geom <= i32::MAX`.
    pub fn new(model: Arc<Model>, max_geom: usize) -> Result<Scene, MjError> {
        let max = c_int::try_from(max_geom)
            .ok()
            .filter(|&n| n >= 1)
            .ok_or_else(|| {
                MjError::Argument(format!(
                    "a scene needs room for 1 to {} geoms, not {max_geom}",
                    c_int::MAX
                ))
            })?;
        // SAFETY: mjvScene and mjvPerturb hold integers, floats, fixed arrays of them and raw
        // pointers (null here).
        let (mut raw, mut perturb) =
            unsafe { (zeroed::<sys::mjvScene>(), zeroed::<sys::mjvPerturb>()) };
        // SAFETY: valid, exclusively borrowed structs; the model pointer is valid for the
        // call. mjv_makeScene allocates the scene's buffers for this model (freed once, by
        // mjv_freeScene in Drop) and reports an allocation failure through MuJoCo's error
        // hook, which aborts.
        unsafe {
            sys::mjv_defaultPerturb(&mut *perturb);
            sys::mjv_defaultScene(&mut *raw);
            sys::mjv_makeScene(model.as_ptr(), &mut *raw, max);
        }
        Ok(Scene {
            raw,
            perturb,
            model,
        })
    }

    /// The model this scene was made for.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Turn a renderer switch on or off.
    pub fn set_flag(&mut self, flag: RenderFlag, on: bool) {
        self.raw.flags[flag.index()] = u8::from(on);
    }

    /// Whether a renderer switch is on.
    pub fn flag(&self, flag: RenderFlag) -> bool {
        self.raw.flags[flag.index()] != 0
    }

    /// Geoms in the scene after the last update.
    pub fn ngeom(&self) -> usize {
        count(self.raw.ngeom)
    }

    /// Fill the scene from `data` seen through `camera`, with every category of geom
    /// (`mjv_updateScene` with `mjCAT_ALL`). The camera's look-at point moves towards its
    /// body (see [`Camera`]); MuJoCo may count warnings in `data` (a full scene).
    ///
    /// # Errors
    /// [`MjError::OtherModel`] unless `data` belongs to this scene's model (the same `Arc`);
    /// [`MjError::NoBody`] when the camera tracks a body the model does not have.
    pub fn update(
        &mut self,
        data: &mut Data,
        options: &VisualOptions,
        camera: &mut Camera,
    ) -> Result<(), MjError> {
        if !Arc::ptr_eq(data.model(), &self.model) {
            return Err(MjError::OtherModel("the simulation state"));
        }
        let nbody = self.model.nbody();
        if camera.raw.trackbodyid < 0 || camera.body() >= nbody {
            return Err(MjError::NoBody {
                body: camera.body(),
                nbody,
            });
        }
        let (m, d) = data.as_raw();
        // SAFETY: `d` is a state of `m`, the model this scene's buffers were made for (checked
        // above); options, perturbation, camera and scene are valid and exclusively borrowed
        // for the call; the tracked body is in range (checked above). mjv_updateScene reads
        // the model and state, writes the scene, the camera and the state's warning counters.
        unsafe {
            sys::mjv_updateScene(
                m,
                d,
                &*options.raw,
                &*self.perturb,
                &mut camera.raw,
                sys::mjtCatBit::mjCAT_ALL as c_int,
                &mut *self.raw,
            );
        }
        Ok(())
    }
}

impl Drop for Scene {
    fn drop(&mut self) {
        // SAFETY: the buffers were allocated by mjv_makeScene in `new` and are freed exactly
        // once, here; mjv_freeScene touches no OpenGL state.
        unsafe { sys::mjv_freeScene(&mut *self.raw) }
    }
}

/// A model uploaded to the OpenGL context current on this thread (`mjrContext`): its meshes,
/// textures, fonts and an offscreen framebuffer of the model's
/// `<visual><global offwidth offheight>`, which is selected for drawing.
///
/// Not `Send`: it owns OpenGL objects of this thread's context, and holds the [`CurrentGl`]
/// handle until it has freed them.
pub struct RenderContext {
    raw: Box<sys::mjrContext>,
    model: Arc<Model>,
    // Dropped after `Drop::drop` has freed the OpenGL objects with the context still current.
    _gl: Rc<dyn CurrentGl>,
}

impl std::fmt::Debug for RenderContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RenderContext")
            .field("offscreen", &self.offscreen_size())
            .finish_non_exhaustive()
    }
}

impl RenderContext {
    /// Upload `model` to the OpenGL context `gl` stands for (`mjr_makeContext` with the
    /// smallest font, then `mjr_setBuffer(mjFB_OFFSCREEN)`).
    ///
    /// OpenGL failures inside MuJoCo (an offscreen buffer larger than the driver allows, an
    /// OpenGL older than 1.5) go through MuJoCo's error hook, which aborts the process: keep
    /// the model's offscreen size within what the driver supports (4096² is safe on Mesa).
    ///
    /// # Errors
    /// [`MjError::NoOffscreen`] when MuJoCo made no offscreen framebuffer (a model with a zero
    /// offscreen size).
    pub fn new(model: Arc<Model>, gl: Rc<dyn CurrentGl>) -> Result<RenderContext, MjError> {
        // SAFETY: mjrContext holds integers, floats, fixed arrays of them and raw pointers
        // (null here).
        let mut raw = unsafe { zeroed::<sys::mjrContext>() };
        {
            // A poisoned lock only means another thread panicked while holding it; the GL
            // tables it guards are still consistent.
            let _one = MAKE_CONTEXT.lock().unwrap_or_else(PoisonError::into_inner);
            // SAFETY: `gl` guarantees an OpenGL context current on this thread (the CurrentGl
            // contract), which is what mjr_makeContext needs; the struct is valid, defaulted
            // first and exclusively borrowed; the model pointer is valid for the call. The
            // lock serialises the process-global entry-point tables mjr_makeContext fills.
            // Its OpenGL objects are freed once, by mjr_freeContext in Drop, while `gl` is
            // still held.
            unsafe {
                sys::mjr_defaultContext(&mut *raw);
                sys::mjr_makeContext(
                    model.as_ptr(),
                    &mut *raw,
                    sys::mjtFontScale::mjFONTSCALE_50 as c_int,
                );
            }
        }
        let mut ctx = RenderContext {
            raw,
            model,
            _gl: gl,
        };
        if ctx.raw.offFBO == 0 {
            return Err(MjError::NoOffscreen);
        }
        // SAFETY: a context made above with an offscreen framebuffer (checked), on this
        // thread's current OpenGL context.
        unsafe { sys::mjr_setBuffer(sys::mjtFramebuffer::mjFB_OFFSCREEN as c_int, &mut *ctx.raw) };
        Ok(ctx)
    }

    /// The model uploaded.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Width and height of the offscreen buffer (the model's `offwidth`, `offheight`).
    pub fn offscreen_size(&self) -> (u32, u32) {
        let dim = |n: c_int| u32::try_from(n).unwrap_or(0);
        (dim(self.raw.offWidth), dim(self.raw.offHeight))
    }

    fn rect(&self, viewport: Viewport) -> Result<sys::mjrRect, MjError> {
        let (ow, oh) = self.offscreen_size();
        let fits = |start: u32, len: u32, max: u32| {
            len > 0 && u64::from(start) + u64::from(len) <= u64::from(max)
        };
        if !fits(viewport.left, viewport.width, ow) || !fits(viewport.bottom, viewport.height, oh) {
            return Err(MjError::Viewport {
                viewport: (
                    viewport.left,
                    viewport.bottom,
                    viewport.width,
                    viewport.height,
                ),
                offscreen: (ow, oh),
            });
        }
        // In range: every value is at most the offscreen size, itself a C int.
        let int = |v: u32| c_int::try_from(v).unwrap_or(c_int::MAX);
        Ok(sys::mjrRect {
            left: int(viewport.left),
            bottom: int(viewport.bottom),
            width: int(viewport.width),
            height: int(viewport.height),
        })
    }

    /// Draw `scene` into `viewport` of the offscreen buffer (`mjr_setBuffer(mjFB_OFFSCREEN)`,
    /// then `mjr_render`).
    ///
    /// # Errors
    /// [`MjError::OtherModel`] unless the scene was made for this context's model (the same
    /// `Arc`); [`MjError::Viewport`] unless the viewport lies in the offscreen buffer.
    pub fn render(&mut self, viewport: Viewport, scene: &mut Scene) -> Result<(), MjError> {
        if !Arc::ptr_eq(&scene.model, &self.model) {
            return Err(MjError::OtherModel("the scene"));
        }
        let rect = self.rect(viewport)?;
        // SAFETY: this thread's OpenGL context is current (held by `_gl`, the CurrentGl
        // contract) and is the one the context's objects belong to; the context has an
        // offscreen buffer (checked in `new`) that holds the viewport (checked above); the
        // scene was made and filled for the model whose meshes and textures the context holds.
        unsafe {
            sys::mjr_setBuffer(sys::mjtFramebuffer::mjFB_OFFSCREEN as c_int, &mut *self.raw);
            sys::mjr_render(rect, &mut *scene.raw, &*self.raw);
        }
        Ok(())
    }

    /// Copy `viewport` of the offscreen buffer out: colours into `rgb` (3 bytes a pixel),
    /// depths into `depth` (one float a pixel, 1 at the far plane), either or both; rows
    /// bottom-up, as OpenGL stores them (`mjr_readPixels`).
    ///
    /// # Errors
    /// [`MjError::Viewport`] unless the viewport lies in the offscreen buffer;
    /// [`MjError::Length`] unless each buffer given holds exactly the viewport's pixels.
    pub fn read_pixels(
        &self,
        viewport: Viewport,
        rgb: Option<&mut [u8]>,
        depth: Option<&mut [f32]>,
    ) -> Result<(), MjError> {
        let rect = self.rect(viewport)?;
        let n = viewport.pixels();
        if let Some(rgb) = &rgb {
            if rgb.len() != 3 * n {
                return Err(MjError::Length {
                    what: "the colour buffer (3 bytes a pixel)",
                    expected: 3 * n,
                    got: rgb.len(),
                });
            }
        }
        if let Some(depth) = &depth {
            if depth.len() != n {
                return Err(MjError::Length {
                    what: "the depth buffer (one float a pixel)",
                    expected: n,
                    got: depth.len(),
                });
            }
        }
        let rgb = rgb.map_or(std::ptr::null_mut(), <[u8]>::as_mut_ptr);
        let depth = depth.map_or(std::ptr::null_mut(), <[f32]>::as_mut_ptr);
        // SAFETY: this thread's OpenGL context is current and its pack alignment is 1 (set by
        // mjr_makeContext, the CurrentGl contract), so glReadPixels writes exactly
        // width·height·3 bytes of RGB and width·height floats of depth, which is what the
        // buffers hold (checked above), or nothing through a null pointer; the viewport lies
        // in the offscreen buffer (checked above).
        unsafe { sys::mjr_readPixels(rgb, depth, rect, &*self.raw) };
        Ok(())
    }
}

impl Drop for RenderContext {
    fn drop(&mut self) {
        // SAFETY: the OpenGL objects were made by mjr_makeContext in `new` and are freed
        // exactly once, here, while this thread's context is still current (`_gl` is dropped
        // after this function returns).
        unsafe { sys::mjr_freeContext(&mut *self.raw) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::BALL;

    fn ball() -> Arc<Model> {
        Arc::new(Model::from_xml_str(BALL).unwrap())
    }

    #[test]
    fn the_scene_holds_the_model_geoms_after_an_update() {
        let m = ball();
        let mut scene = Scene::new(m.clone(), 100).unwrap();
        assert_eq!(scene.ngeom(), 0);
        let mut cam = Camera::tracking(&m, 1, 3.0, 90.0, -20.0).unwrap();
        let mut data = Data::new(m.clone()).unwrap();
        data.forward();
        cam.set_lookat(data.subtree_com(1).unwrap());
        scene
            .update(&mut data, &VisualOptions::default(), &mut cam)
            .unwrap();
        // The floor and the ball.
        assert_eq!(scene.ngeom(), 2);
        // Starting on the body, the tracking camera stays there.
        assert_eq!(cam.lookat(), data.subtree_com(1).unwrap());
        assert_eq!((cam.body(), cam.distance()), (1, 3.0));
        assert_eq!((cam.azimuth(), cam.elevation()), (90.0, -20.0));
    }

    #[test]
    fn a_full_scene_counts_a_warning_in_the_state() {
        let m = ball();
        let mut scene = Scene::new(m.clone(), 1).unwrap();
        let mut cam = Camera::tracking(&m, 1, 3.0, 90.0, -20.0).unwrap();
        let mut data = Data::new(m.clone()).unwrap();
        scene
            .update(&mut data, &VisualOptions::default(), &mut cam)
            .unwrap();
        assert_eq!(scene.ngeom(), 1);
        assert!(data.warning(crate::Warning::VisualGeomFull) > 0);
    }

    #[test]
    fn flags_switch() {
        let mut scene = Scene::new(ball(), 10).unwrap();
        for flag in [
            RenderFlag::Shadow,
            RenderFlag::Reflection,
            RenderFlag::Skybox,
            RenderFlag::Fog,
        ] {
            scene.set_flag(flag, false);
            assert!(!scene.flag(flag));
            scene.set_flag(flag, true);
            assert!(scene.flag(flag));
        }
    }

    #[test]
    fn pieces_of_different_models_do_not_mix() {
        let (a, b) = (ball(), ball());
        let mut scene = Scene::new(a.clone(), 10).unwrap();
        let mut cam = Camera::tracking(&a, 1, 3.0, 90.0, -20.0).unwrap();
        let mut other = Data::new(b).unwrap();
        assert_eq!(
            scene.update(&mut other, &VisualOptions::default(), &mut cam),
            Err(MjError::OtherModel("the simulation state"))
        );
        let err = scene
            .update(&mut other, &VisualOptions::default(), &mut cam)
            .unwrap_err();
        assert!(err.to_string().contains("another model"), "{err}");
    }

    #[test]
    fn bad_arguments_are_errors() {
        let m = ball();
        assert_eq!(
            Camera::tracking(&m, 2, 3.0, 0.0, 0.0).unwrap_err(),
            MjError::NoBody { body: 2, nbody: 2 }
        );
        assert!(matches!(
            Camera::tracking(&m, 1, 0.0, 0.0, 0.0),
            Err(MjError::Argument(_))
        ));
        assert!(matches!(
            Camera::tracking(&m, 1, 1.0, f64::NAN, 0.0),
            Err(MjError::Argument(_))
        ));
        assert!(matches!(
            Scene::new(m.clone(), 0),
            Err(MjError::Argument(_))
        ));
        assert!(matches!(
            Scene::new(m, usize::MAX),
            Err(MjError::Argument(_))
        ));
    }
}
