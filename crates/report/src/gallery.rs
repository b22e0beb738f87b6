//! Layer 6 (entry): the report's gallery — each cluster's controller on a few of its bodies and an unseen one — drawn by a [`FrameSource`] the front end passes in.
//!
//! For the largest learning set of each task's set-size series, each cluster's controller on
//! a few of the bodies it owns and on an unseen one, as a short animated montage
//! (`gallery/TASK-cluster-K.gif`), and a `## Gallery` section of `report.md` linking them.
//!
//! Which run: among the finished generalist runs that stop at the threshold with no episode
//! budget (the paper's set-size series), those of the largest set size; of those the lowest
//! seed. Which bodies: up to three of the cluster's own learning cells (its first, middle and
//! last in grid order) and the global grid's far corner (17, 17), which no learning set
//! reaches.
//!
//! The report links no simulator, so the pictures come from outside: a [`FrameSource`] (the
//! `render` crate's `render::Renderer`) draws each [`Clip`] this module asks for. The choice of
//! runs, controllers and bodies, the panels' order and size, the file names and the section's
//! text are this crate's (layers `runs::gallery`, `figures::gallery`, `document::gallery`);
//! a front end without rendering (`generalist report --no-gallery`, a build without the `render`
//! feature) calls nothing here and its report has no gallery section.
//!
//! ```no_run
//! use std::path::Path;
//! use report::gallery::{self, Clip, FrameError, FrameSource, GalleryOptions};
//!
//! /// A source that draws nothing and says so.
//! struct NoPictures;
//! impl FrameSource for NoPictures {
//!     fn draw(&mut self, _: &Clip<'_>, _: &Path) -> Result<Vec<f64>, FrameError> {
//!         Err(FrameError::Failed("no renderer in this build".into()))
//!     }
//! }
//!
//! let skipped = gallery::add_to_report(
//!     Path::new("runs"),
//!     Path::new("runs/report"),
//!     &GalleryOptions::default(),
//!     &mut NoPictures,
//! )?;
//! assert!(skipped.is_some());
//! # Ok::<(), report::Error>(())
//! ```

use std::path::Path;

use crate::error::Error;

pub use crate::error::FrameError;
pub use crate::figures::gallery::{Clip, FrameSource, GalleryItem};
pub use crate::options::GalleryOptions;

/// The gallery's directory inside the report, as `report.md` links it.
pub const DIR: &str = "gallery";

/// Draw the gallery of the runs under `input` into `out` (`TASK-cluster-K.gif`) with `frames`.
///
/// # Errors
/// A file that cannot be read or written, a chosen run's damaged ensemble, the source's error.
pub fn gallery(
    input: &Path,
    out: &Path,
    opts: &GalleryOptions,
    frames: &mut dyn FrameSource,
) -> Result<Vec<GalleryItem>, Error> {
    let shots = crate::runs::gallery::shots(input, opts)?;
    crate::figures::gallery::draw(&shots, out, opts, frames)
}

/// Draw the gallery of the runs under `input` into `REPORT/gallery/` with `frames` and append
/// its section to `REPORT/report.md` (which [`build`](crate::build) wrote). When the gallery
/// cannot be made (a machine without EGL, a damaged run file) the section says why instead and
/// the reason is returned: the report stands without it.
///
/// # Errors
/// When `report.md` cannot be read or written, or the disk is full (the report would not be
/// whole).
pub fn add_to_report(
    input: &Path,
    report: &Path,
    opts: &GalleryOptions,
    frames: &mut dyn FrameSource,
) -> Result<Option<Error>, Error> {
    let (text, skipped) = match gallery(input, &report.join(DIR), opts, frames) {
        Ok(items) => (
            crate::document::gallery::section(&items, DIR, opts.steps),
            None,
        ),
        // A full disk is not a machine that cannot render: the report is not whole.
        Err(e) if e.is_disk_full() => return Err(e),
        Err(e) => (crate::document::gallery::not_rendered(&e), Some(e)),
    };
    let path = report.join("report.md");
    let mut md = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    md.push('\n');
    md.push_str(&text);
    runfmt::atomic::write_atomic(&path, md.as_bytes())?;
    Ok(skipped)
}

/// The gallery as a Markdown section (`## Gallery`), `prefix` being the gallery directory
/// relative to the report and `steps` the episode length shown.
pub fn markdown(items: &[GalleryItem], prefix: &str, steps: usize) -> String {
    crate::document::gallery::section(items, prefix, steps)
}
