//! `render`: renders frames — a controller's episodes on one or several bodies, headless — and writes them as GIF, animated PNG, MP4/WebM or numbered PNG frames.
//!
//! - [`render`] / [`render_to`]: the same controller (a [`tasks::Mlp`] and its parameters) on
//!   each body of a list, stepped in lockstep; one body gives a plain video, several give a
//!   **montage** (a grid of panels, each labelled with the body's parameters — units from the
//!   registry, digits at the grid's precision ([`body_label`]) — and its running reward in
//!   DejaVu Sans). Every panel is framed for the largest body of the montage, below the
//!   labels ([`label_band`]): the CartPole view zooms out for long poles, the MuJoCo camera
//!   stands back as far as the largest body needs. The physics runs at its own rate;
//!   [`RenderRequest::fps`] picks the steps that become frames. An episode that ends early keeps its last frame until the
//!   longest one ends.
//! - The MuJoCo tasks are drawn by MuJoCo itself, offscreen, through an EGL
//!   context on Mesa's surfaceless platform — no display, no window system ([`gl`],
//!   [`mjview`]). The bodies are compiled with a render look ([`morph::mjcf::RenderLook`]:
//!   offscreen size, floor, light, colours) that leaves the physics bit-for-bit unchanged; a
//!   camera tracks the torso; the MuJoCo calls go through the safe [`mujoco::visual`] layer,
//!   and the only `unsafe` left here is the EGL context in [`gl`], whose EGL calls go through
//!   the `khronos-egl` crate (the crate denies `unsafe_code` elsewhere); shadows, reflections
//!   and the skybox are off unless asked for.
//! - The 2-D tasks (CartPole, BipedalWalker) are drawn as Gymnasium's `render()` draws them,
//!   rasterised with tiny-skia ([`draw2d`]).
//! - Encoders ([`encode`]): `.gif`, `.png` (animated PNG), `.mp4` / `.webm` through an `ffmpeg`
//!   process on `PATH`, or a directory of numbered PNGs. The same input gives the same bytes.
//! - The report's frame source ([`Renderer`]): implements `report::gallery::FrameSource`, so
//!   that `generalist report` can hand it to the gallery, which chooses what to show.
//!
//! What this crate does not do: run evolution, choose runs, controllers or bodies (the report's
//! gallery does, `report::gallery`), write reports, open windows.
//!
//! ```no_run
//! use morph::Morphology;
//! use registry::Task;
//! use render::{encode, RenderRequest};
//! use tasks::{Mlp, NetworkVariant};
//!
//! let task = registry::ANT;
//! let mlp = Mlp::new(task.info().network, NetworkVariant::Reference);
//! let params = vec![0.0; mlp.n_params()];
//! let bodies = [Morphology::new(0.2, 0.4), Morphology::new(0.6, 0.8)];
//! let mut req = RenderRequest::new(task);
//! (req.width, req.height) = (320, 320);
//! let mut sink = encode::sink_for_path("ant.gif".as_ref())?;
//! let summary = render::render_to(&req, &mlp, &params, &bodies, sink.as_mut())?;
//! println!("{} frames, rewards {:?}", summary.frames, summary.episodes);
//! # Ok::<(), render::Error>(())
//! ```
//!
//! # System packages
//!
//! [`RENDER_PACKAGES`] lists what Debian needs at run time: `libegl1`, `libegl-mesa0` and
//! `libgl1-mesa-dri` (`libEGL.so.1` is loaded on the first render, which fails naming them when
//! it cannot be; nothing links it at build time). `ffmpeg` is optional: only `.mp4` / `.webm`
//! need it, and they say so when it is missing.
#![warn(missing_docs)]
#![deny(unsafe_code)]

mod clips;
pub mod draw2d;
pub mod encode;
mod episode;
mod error;
mod frame;
// The EGL context (through `khronos-egl`): the crate's only unsafe code (the platform display
// from a raw native-display pointer, and the promises that a context is current and a display
// may be shared between threads).
#[allow(unsafe_code)]
pub mod gl;
pub mod mjview;
pub mod quantize;
pub mod text;

pub use clips::Renderer;
pub use episode::{
    body_label, camera, default_fps, default_size, format_param, frame_count, frame_step, grid,
    label_band, panel_origin, param_decimals, render, render_to, step_seconds, with_render_look,
    RenderRequest, StopFlag, Summary, Viewer, MAX_BODIES, MAX_SIDE,
};
pub use error::Error;
pub use frame::Frame;
pub use mjview::Effects;

/// Debian packages rendering needs:
///
/// ```text
/// libegl1          run:   the EGL dispatch library (libglvnd), loaded on the first render
/// libegl-mesa0     run:   Mesa's EGL driver with the surfaceless platform
/// libgl1-mesa-dri  run:   Mesa's OpenGL drivers, llvmpipe software rendering among them
/// ```
///
/// Optional, for `.mp4` / `.webm` only: `ffmpeg`.
pub const RENDER_PACKAGES: [&str; 3] = ["libegl1", "libegl-mesa0", "libgl1-mesa-dri"];

/// Optional Debian packages: `ffmpeg` for `.mp4` and `.webm`.
pub const OPTIONAL_PACKAGES: [&str; 1] = ["ffmpeg"];
