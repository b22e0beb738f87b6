//! A safe offscreen view of a MuJoCo model: `mjv_makeScene` → `mjr_makeContext` →
//! `mjr_setBuffer(mjFB_OFFSCREEN)`, then per frame `mjv_updateScene`, `mjr_render`,
//! `mjr_readPixels` (flipped: OpenGL rows come bottom-up).
//!
//! The view never touches the simulation it draws: each frame copies `qpos`/`qvel` of the given
//! state into a private `mjData` of the rendered model and runs `mj_forward` there, so the
//! caller's state (and its warning counters, which `mjv_updateScene` may write) stays as it was.
//! The rendered model may differ from the simulated one in render-only parts (colours, lights,
//! the offscreen size) but must have the same `nq` and `nv`.

use std::ptr::NonNull;
use std::rc::Rc;
use std::sync::{Arc, Mutex};

use mujoco::sys::{self, mjrContext, mjrRect, mjvCamera, mjvOption, mjvPerturb, mjvScene};
use mujoco::{Data, Model};

use crate::gl::GlContext;
use crate::Error;

/// Room for the body geoms plus MuJoCo's decorations; a full scene would only raise a warning
/// in the private state, but this is far above what the task bodies need (Ant: 14 geoms).
const MAX_GEOM: i32 = 1000;

/// Largest view side: MuJoCo aborts the process when OpenGL cannot allocate the offscreen
/// buffer (4096² with 4× multisampling is already about half a gigabyte).
pub const MAX_VIEW_SIDE: u32 = 4096;

/// `mjr_makeContext` loads OpenGL entry points into process-global tables: one at a time.
static MAKE_CONTEXT: Mutex<()> = Mutex::new(());

/// The background without the skybox: a vertical gradient from the top colour to the horizon
/// colour, painted where nothing was drawn (depth at the far plane).
pub const SKY: [[u8; 3]; 2] = [[110, 150, 200], [190, 210, 230]];

/// A camera that follows a body's subtree centre of mass (`mjCAMERA_TRACKING`, without
/// MuJoCo's smoothing: every frame is centred on the body).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackingCamera {
    /// The tracked body's id (its subtree's centre of mass is the look-at point).
    pub body: usize,
    /// Distance from the look-at point (m).
    pub distance: f64,
    /// Azimuth (degrees; 90 looks along +y, so +x runs to the right).
    pub azimuth: f64,
    /// Elevation (degrees; negative looks down).
    pub elevation: f64,
}

/// The expensive OpenGL effects, all off by default: each multiplies the cost of a frame in a
/// software renderer (BENCHMARKS.md, "Rendering"). The render look
/// ([`morph::mjcf::RenderLook`]) gives them something to draw: a shadow-casting light, a
/// slightly reflective floor, a gradient skybox.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Effects {
    /// Shadow maps from the lights.
    pub shadows: bool,
    /// Reflective materials (the floor re-draws the scene mirrored).
    pub reflections: bool,
    /// The skybox texture (when off, the background is the fog colour with fog on).
    pub skybox: bool,
}

/// An offscreen MuJoCo view of one model, `width × height` pixels. Not `Send`: it owns OpenGL
/// objects of this thread's context.
pub struct MjView {
    scene: NonNull<mjvScene>,
    context: NonNull<mjrContext>,
    option: Box<mjvOption>,
    perturb: Box<mjvPerturb>,
    camera: mjvCamera,
    tracked: usize,
    scratch: Data,
    width: u32,
    height: u32,
    rgb: Vec<u8>,
    depth: Vec<f32>,
    background: Option<[[u8; 3]; 2]>,
    model: Arc<Model>,
    // Dropped last: the GL objects above are freed while the context is still current.
    _gl: Rc<GlContext>,
}

impl std::fmt::Debug for MjView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MjView")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("camera", &self.camera_settings())
            .finish_non_exhaustive()
    }
}

/// A zeroed heap value of a plain C struct.
///
/// # Safety
/// All-zero bytes must be a valid `T`: true of MuJoCo's plain structs (mjvScene, mjrContext,
/// mjvOption, mjvPerturb hold integers, floats, fixed arrays and raw pointers only).
unsafe fn zeroed_box<T>() -> Box<T> {
    // SAFETY: the caller guarantees that all-zero bytes are a valid T.
    unsafe { Box::new(std::mem::zeroed()) }
}

impl MjView {
    /// A view of `model` (which must carry `<visual><global offwidth offheight>` at least
    /// `width × height`), seen through `camera`, with `effects`.
    ///
    /// # Errors
    /// [`Error::Gl`] without an OpenGL context; [`Error::Request`] for a zero size or an
    /// out-of-range body; [`Error::OffscreenTooSmall`] when the model's offscreen buffer is
    /// smaller than the picture.
    pub fn new(
        model: Arc<Model>,
        width: u32,
        height: u32,
        camera: TrackingCamera,
        effects: Effects,
    ) -> Result<MjView, Error> {
        let max = MAX_VIEW_SIDE;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(Error::request(
                "size",
                format!("{width}×{height} must be between 1×1 and {max}×{max}"),
            ));
        }
        if camera.body >= model.nbody() {
            return Err(Error::request(
                "camera body",
                format!("{} is not below nbody = {}", camera.body, model.nbody()),
            ));
        }
        let gl = GlContext::current()?;
        let scratch = Data::new(Arc::clone(&model))?;
        let m = model.as_ptr();

        // SAFETY: both are plain C structs of integers, floats and arrays of them.
        let (mut option, mut perturb) =
            unsafe { (zeroed_box::<mjvOption>(), zeroed_box::<mjvPerturb>()) };
        // SAFETY: valid out pointers to zeroed structs.
        unsafe {
            sys::mjv_defaultOption(&mut *option);
            sys::mjv_defaultPerturb(&mut *perturb);
        }

        // SAFETY: a plain C struct of integers, floats, arrays and raw pointers (null here).
        let scene = NonNull::from(Box::leak(unsafe { zeroed_box::<mjvScene>() }));
        // SAFETY: `scene` is a valid zeroed mjvScene; mjv_makeScene allocates its buffers for
        // this model (freed by mjv_freeScene in Drop).
        unsafe {
            sys::mjv_defaultScene(scene.as_ptr());
            sys::mjv_makeScene(m, scene.as_ptr(), MAX_GEOM);
            let flags = &mut (*scene.as_ptr()).flags;
            flags[sys::mjtRndFlag::mjRND_SHADOW as usize] = u8::from(effects.shadows);
            flags[sys::mjtRndFlag::mjRND_REFLECTION as usize] = u8::from(effects.reflections);
            flags[sys::mjtRndFlag::mjRND_SKYBOX as usize] = u8::from(effects.skybox);
        }

        // SAFETY: a plain C struct of integers, floats, arrays and raw pointers (null here).
        let context = NonNull::from(Box::leak(unsafe { zeroed_box::<mjrContext>() }));
        {
            // A poisoned lock only means another thread panicked while holding it; the GL
            // tables it guards are still consistent.
            let _one = MAKE_CONTEXT
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            // SAFETY: this thread has a current OpenGL context (`gl`), which is what
            // mjr_makeContext needs; the context struct is valid and defaulted first.
            unsafe {
                sys::mjr_defaultContext(context.as_ptr());
                sys::mjr_makeContext(
                    m,
                    context.as_ptr(),
                    sys::mjtFontScale::mjFONTSCALE_50 as i32,
                );
                sys::mjr_setBuffer(sys::mjtFramebuffer::mjFB_OFFSCREEN as i32, context.as_ptr());
            }
        }

        let mut camera_raw = mjvCamera {
            type_: sys::mjtCamera::mjCAMERA_TRACKING as i32,
            fixedcamid: -1,
            trackbodyid: camera.body as i32,
            lookat: [0.0; 3],
            distance: camera.distance,
            azimuth: camera.azimuth,
            elevation: camera.elevation,
        };
        // SAFETY: a valid model and camera; mjv_defaultFreeCamera only reads the model's stats,
        // and every field it sets is overwritten below except the look-at point.
        unsafe { sys::mjv_defaultFreeCamera(m, &mut camera_raw) };
        camera_raw.type_ = sys::mjtCamera::mjCAMERA_TRACKING as i32;
        camera_raw.trackbodyid = camera.body as i32;
        camera_raw.distance = camera.distance;
        camera_raw.azimuth = camera.azimuth;
        camera_raw.elevation = camera.elevation;

        let view = MjView {
            scene,
            context,
            option,
            perturb,
            camera: camera_raw,
            tracked: camera.body,
            scratch,
            width,
            height,
            rgb: vec![0; 3 * width as usize * height as usize],
            depth: vec![0.0; width as usize * height as usize],
            background: (!effects.skybox).then_some(SKY),
            model,
            _gl: gl,
        };
        // SAFETY: mjr_makeContext filled in the offscreen size.
        let (ow, oh) = unsafe {
            let c = view.context.as_ref();
            (c.offWidth, c.offHeight)
        };
        if i64::from(ow) < i64::from(width) || i64::from(oh) < i64::from(height) {
            return Err(Error::OffscreenTooSmall {
                width,
                height,
                off_width: ow,
                off_height: oh,
            });
        }
        Ok(view)
    }

    /// Picture width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Picture height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The rendered model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Paint `Some([top, bottom])` as a vertical gradient where nothing was drawn (the default
    /// [`SKY`] without the skybox), or leave MuJoCo's black (`None`).
    pub fn set_background(&mut self, gradient: Option<[[u8; 3]; 2]>) {
        self.background = gradient;
    }

    /// The camera as set (the look-at point follows the tracked body).
    pub fn camera_settings(&self) -> TrackingCamera {
        TrackingCamera {
            body: self.tracked,
            distance: self.camera.distance,
            azimuth: self.camera.azimuth,
            elevation: self.camera.elevation,
        }
    }

    /// Draw `state` into `rgba` (`width × height × 4` bytes, rows top-down, alpha 255).
    ///
    /// # Errors
    /// [`Error::StateShape`] when `state` does not fit the rendered model;
    /// [`Error::Request`] when `rgba` has the wrong length.
    pub fn render(&mut self, state: &Data, rgba: &mut [u8]) -> Result<(), Error> {
        let (w, h) = (self.width as usize, self.height as usize);
        if rgba.len() != 4 * w * h {
            return Err(Error::request(
                "pixel buffer",
                format!("has {} bytes, {w}×{h} RGBA needs {}", rgba.len(), 4 * w * h),
            ));
        }
        let expected = (self.model.nq(), self.model.nv());
        let got = (state.qpos().len(), state.qvel().len());
        if expected != got {
            return Err(Error::StateShape { expected, got });
        }
        let (qpos, qvel) = self.scratch.state_mut();
        qpos.copy_from_slice(state.qpos());
        qvel.copy_from_slice(state.qvel());
        self.scratch.forward();
        // MuJoCo's tracking camera moves its look-at point only part of the way towards the
        // body each update (a low-pass filter), so the picture would depend on the frames drawn
        // before. Starting every update on the body makes it exact: each frame is a function of
        // its state alone, whatever the frame rate.
        self.camera.lookat = self.subtree_com();
        let (m, d) = self.scratch.as_raw();
        let viewport = mjrRect {
            left: 0,
            bottom: 0,
            width: self.width as i32,
            height: self.height as i32,
        };
        // SAFETY: model and private data belong together; option, perturbation, camera and
        // scene are initialised and owned by self; this thread's GL context is current (held by
        // `_gl`) and the offscreen buffer is at least `viewport` (checked in `new`); `rgb` holds
        // exactly width·height·3 bytes and `depth` width·height floats, what mjr_readPixels
        // writes for the viewport.
        unsafe {
            sys::mjv_updateScene(
                m,
                d,
                &*self.option,
                &*self.perturb,
                &mut self.camera,
                sys::mjtCatBit::mjCAT_ALL as i32,
                self.scene.as_ptr(),
            );
            sys::mjr_setBuffer(
                sys::mjtFramebuffer::mjFB_OFFSCREEN as i32,
                self.context.as_ptr(),
            );
            sys::mjr_render(viewport, self.scene.as_ptr(), self.context.as_ptr());
            let depth = if self.background.is_some() {
                self.depth.as_mut_ptr()
            } else {
                std::ptr::null_mut()
            };
            sys::mjr_readPixels(
                self.rgb.as_mut_ptr(),
                depth,
                viewport,
                self.context.as_ptr(),
            );
        }
        for (y, row) in rgba.chunks_exact_mut(4 * w).enumerate() {
            let src_row = h - 1 - y;
            let src = &self.rgb[3 * w * src_row..3 * w * (src_row + 1)];
            for (dst, px) in row.chunks_exact_mut(4).zip(src.chunks_exact(3)) {
                dst[..3].copy_from_slice(px);
                dst[3] = 255;
            }
            if let Some([top, bottom]) = self.background {
                let t = y as f32 / (h.max(2) - 1) as f32;
                let sky: [u8; 3] = std::array::from_fn(|c| {
                    (f32::from(top[c]) * (1.0 - t) + f32::from(bottom[c]) * t).round() as u8
                });
                let depth = &self.depth[w * src_row..w * (src_row + 1)];
                for (dst, &z) in row.chunks_exact_mut(4).zip(depth) {
                    if z >= 1.0 {
                        dst[..3].copy_from_slice(&sky);
                    }
                }
            }
        }
        Ok(())
    }

    /// The tracked body's subtree centre of mass in the private state.
    fn subtree_com(&mut self) -> [f64; 3] {
        let nbody = self.model.nbody();
        let (_, d) = self.scratch.as_raw();
        // SAFETY: subtree_com holds 3·nbody numbers, valid after mj_forward; `tracked < nbody`
        // was checked in `new`.
        unsafe {
            let p = (*d).subtree_com;
            debug_assert!(self.tracked < nbody);
            [
                *p.add(3 * self.tracked),
                *p.add(3 * self.tracked + 1),
                *p.add(3 * self.tracked + 2),
            ]
        }
    }
}

impl Drop for MjView {
    fn drop(&mut self) {
        // SAFETY: both structs were leaked from Boxes in `new` and are freed exactly once here:
        // first MuJoCo's buffers (the GL objects while this thread's context is still current,
        // `_gl` is dropped after this), then the boxes.
        unsafe {
            sys::mjr_freeContext(self.context.as_ptr());
            sys::mjv_freeScene(self.scene.as_ptr());
            drop(Box::from_raw(self.context.as_ptr()));
            drop(Box::from_raw(self.scene.as_ptr()));
        }
    }
}

/// Extent of the model (`mjModel.stat.extent`), the size MuJoCo's default camera scales with.
pub fn model_extent(model: &Model) -> f64 {
    // SAFETY: the model pointer is valid for the borrow and only read.
    unsafe { (*model.as_ptr()).stat.extent }
}
