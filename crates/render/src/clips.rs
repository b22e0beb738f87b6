//! The report's frame source: [`Renderer`] draws the clips `report::gallery` asks for.
//!
//! The report chooses the runs, controllers and bodies, the panels' order and size and the
//! file names (it links no simulator); this module only turns one [`Clip`] into a
//! [`RenderRequest`] and renders it with [`render_to`] into the file named.

use std::path::Path;

use report::gallery::{Clip, FrameError, FrameSource};
use tasks::{Mlp, NetworkVariant};

use crate::{encode, render_to, Error, RenderRequest};

/// Draws the report gallery's clips headless (EGL for the MuJoCo tasks, tiny-skia for the 2-D
/// ones): a [`FrameSource`] for `report::gallery::add_to_report`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Renderer;

impl Renderer {
    /// Render `clip` into `path` (its format from the extension, [`encode::sink_for_path`]),
    /// returning each body's episode reward.
    ///
    /// # Errors
    /// A controller whose network variant is unknown or whose weights do not fit the task, no
    /// OpenGL context, a request out of range ([`RenderRequest`]'s limits), a file that cannot
    /// be written.
    pub fn render_clip(&self, clip: &Clip<'_>, path: &Path) -> Result<Vec<f64>, Error> {
        let ctrl = clip.controller;
        let variant: NetworkVariant = ctrl
            .variant
            .parse()
            .map_err(|e: String| Error::request("controller", e))?;
        let mlp = Mlp::new(ctrl.layout, variant);
        let mut req = RenderRequest::new(clip.task);
        req.options = clip.options.clone();
        req.reset = clip.reset;
        req.max_steps = clip.steps;
        req.fps = clip.fps;
        (req.width, req.height) = clip.panel;
        req.labels = clip.labels;
        let mut sink = encode::sink_for_path(path)?;
        let s = render_to(&req, &mlp, &ctrl.params, clip.bodies, sink.as_mut())?;
        Ok(s.episodes.iter().map(|e| e.reward).collect())
    }
}

impl FrameSource for Renderer {
    fn draw(&mut self, clip: &Clip<'_>, path: &Path) -> Result<Vec<f64>, FrameError> {
        self.render_clip(clip, path).map_err(|e| {
            if e.is_disk_full() {
                FrameError::DiskFull(Box::new(e))
            } else {
                FrameError::Failed(Box::new(e))
            }
        })
    }
}
