//! An offscreen view of a MuJoCo model, on the safe layer [`mujoco::visual`]: a
//! [`Scene`] and a [`RenderContext`] made on this thread's EGL context ([`GlContext`]), then
//! per frame [`Scene::update`], [`RenderContext::render`], [`RenderContext::read_pixels`]
//! (flipped: OpenGL rows come bottom-up) and the sky painted behind. No `unsafe` here.
//!
//! The view never touches the simulation it draws: each frame copies `qpos`/`qvel` of the given
//! state into a private `mjData` of the rendered model and runs `mj_forward` there, so the
//! caller's state (and its warning counters, which `mjv_updateScene` may write) stays as it was.
//! The rendered model may differ from the simulated one in render-only parts (colours, lights,
//! the offscreen size) but must have the same `nq` and `nv`.

use std::rc::Rc;
use std::sync::Arc;

use mujoco::visual::{
    Camera, CurrentGl, RenderContext, RenderFlag, Scene, Viewport, VisualOptions,
};
use mujoco::{Data, Model};

use crate::gl::GlContext;
use crate::Error;

/// Room for the body geoms plus MuJoCo's decorations; a full scene would only raise a warning
/// in the private state, but this is far above what the task bodies need (Ant: 14 geoms).
const MAX_GEOM: usize = 1000;

/// Largest view side: MuJoCo aborts the process when OpenGL cannot allocate the offscreen
/// buffer (4096² with 4× multisampling is already about half a gigabyte).
pub const MAX_VIEW_SIDE: u32 = 4096;

/// The background without the skybox: a vertical gradient from the top colour to the horizon
/// colour, painted where nothing was drawn (depth at the far plane).
pub const SKY: [[u8; 3]; 2] = [[110, 150, 200], [190, 210, 230]];

/// A camera that follows a body's subtree centre of mass (`mjCAMERA_TRACKING`, without
/// MuJoCo's smoothing: every frame is centred on the body).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackingCamera {
    /// The tracked body's id (its subtree's centre of mass is the look-at point).
    pub body: usize,
    /// Metres the look-at point lies above the tracked centre of mass (a standing walker's
    /// mass sits low in its height: looking higher centres the whole body).
    pub lift: f64,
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
    scene: Scene,
    context: RenderContext,
    option: VisualOptions,
    camera: Camera,
    lift: f64,
    scratch: Data,
    width: u32,
    height: u32,
    rgb: Vec<u8>,
    depth: Vec<f32>,
    background: Option<[[u8; 3]; 2]>,
    model: Arc<Model>,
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
        let gl: Rc<dyn CurrentGl> = GlContext::current()?;
        let scratch = Data::new(Arc::clone(&model))?;
        let option = VisualOptions::default();
        let mut scene = Scene::new(Arc::clone(&model), MAX_GEOM)?;
        scene.set_flag(RenderFlag::Shadow, effects.shadows);
        scene.set_flag(RenderFlag::Reflection, effects.reflections);
        scene.set_flag(RenderFlag::Skybox, effects.skybox);
        let context = RenderContext::new(Arc::clone(&model), gl)?;
        let lift = camera.lift;
        let camera = Camera::tracking(
            &model,
            camera.body,
            camera.distance,
            camera.azimuth,
            camera.elevation,
        )?;
        let (ow, oh) = context.offscreen_size();
        if ow < width || oh < height {
            return Err(Error::OffscreenTooSmall {
                width,
                height,
                off_width: i32::try_from(ow).unwrap_or(i32::MAX),
                off_height: i32::try_from(oh).unwrap_or(i32::MAX),
            });
        }
        Ok(MjView {
            scene,
            context,
            option,
            camera,
            lift,
            scratch,
            width,
            height,
            rgb: vec![0; 3 * width as usize * height as usize],
            depth: vec![0.0; width as usize * height as usize],
            background: (!effects.skybox).then_some(SKY),
            model,
        })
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
            body: self.camera.body(),
            lift: self.lift,
            distance: self.camera.distance(),
            azimuth: self.camera.azimuth(),
            elevation: self.camera.elevation(),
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
        let mut at =
            self.scratch
                .subtree_com(self.camera.body())
                .ok_or(mujoco::MjError::NoBody {
                    body: self.camera.body(),
                    nbody: self.model.nbody(),
                })?;
        at[2] += self.lift;
        self.camera.set_lookat(at);
        self.scene
            .update(&mut self.scratch, &self.option, &mut self.camera)?;
        let viewport = Viewport::new(self.width, self.height);
        self.context.render(viewport, &mut self.scene)?;
        let depth = self.background.is_some().then_some(&mut self.depth[..]);
        self.context
            .read_pixels(viewport, Some(&mut self.rgb), depth)?;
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
}

/// Extent of the model (`mjModel.stat.extent`), the size MuJoCo's default camera scales with.
pub fn model_extent(model: &Model) -> f64 {
    model.extent()
}
