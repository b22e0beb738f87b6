//! Layer 4 (figures): the gallery's animations, each drawn by a [`FrameSource`] into a file this layer names.
//!
//! The report links no simulator, so it cannot draw a controller on a body itself: a
//! [`FrameSource`] does (the `render` crate's, through EGL and MuJoCo's or Gymnasium's look),
//! given a [`Clip`] — the task, the controller file, the bodies in panel order and the episode
//! to show — and the file to write. What is shown, in which order and size, and under which
//! file name is decided here and in [`crate::runs::gallery`]; how it is drawn is the source's.

use std::path::{Path, PathBuf};

use config::{Reset, TaskOptions};
use morph::Morphology;
use registry::Task;
use runfmt::ControllerFile;

use crate::error::{Error, FrameError};
use crate::options::GalleryOptions;
use crate::runs::gallery::Shot;

/// What the gallery asks a [`FrameSource`] to draw: one controller on a few bodies, one
/// labelled panel per body side by side, each body's episode stepped in lockstep.
#[derive(Clone, Copy, Debug)]
pub struct Clip<'a> {
    /// The task.
    pub task: Task,
    /// The run's fidelity switches (its manifest's).
    pub options: &'a TaskOptions,
    /// The controller (network layout, variant and weights) as the run wrote it.
    pub controller: &'a ControllerFile,
    /// The bodies, one panel each, in this order.
    pub bodies: &'a [Morphology],
    /// How each episode starts.
    pub reset: Reset,
    /// Steps of each episode shown.
    pub steps: usize,
    /// Frames per second.
    pub fps: f64,
    /// One panel's width and height (pixels).
    pub panel: (u32, u32),
    /// Label each panel with its body's parameters and running reward.
    pub labels: bool,
}

/// Whatever draws the gallery's clips: given a [`Clip`], write it to a picture or video file.
///
/// The `render` crate implements it (`render::Renderer`); a front end hands it to
/// [`gallery`](crate::gallery::gallery) or [`add_to_report`](crate::gallery::add_to_report). A
/// build without rendering passes none and its report has no gallery.
pub trait FrameSource {
    /// Draw `clip` into the file `path`, whose extension names the format (the gallery asks for
    /// `.gif`), and return each body's episode reward, in the order of `clip.bodies`.
    ///
    /// # Errors
    /// [`FrameError::DiskFull`] when the disk filled up, [`FrameError::Failed`] for anything
    /// else (no OpenGL context, a controller that does not fit its task), with the source's
    /// message.
    fn draw(&mut self, clip: &Clip<'_>, path: &Path) -> Result<Vec<f64>, FrameError>;
}

/// One animation of the gallery.
#[derive(Clone, Debug, PartialEq)]
pub struct GalleryItem {
    /// The task.
    pub task: Task,
    /// The run it shows, relative to the gallery's input directory.
    pub run: PathBuf,
    /// The cluster whose controller it shows.
    pub cluster: usize,
    /// The learning-set size of the run.
    pub set_size: usize,
    /// A body-set run's learning set in a few words (`None` on the paper's grid).
    pub learning: Option<String>,
    /// The file, relative to the gallery's output directory.
    pub file: PathBuf,
    /// The bodies, with whether the cluster owns them (was trained on them).
    pub bodies: Vec<(Morphology, bool)>,
    /// Rewards of the episodes shown (as long as [`GalleryOptions::steps`]).
    pub rewards: Vec<f64>,
}

/// The file a shot is drawn into, relative to the gallery directory: `TASK-cluster-K.gif`.
fn file_name(shot: &Shot) -> PathBuf {
    PathBuf::from(format!("{}-cluster-{}.gif", shot.task, shot.cluster))
}

/// Draw every shot with `frames` into `out`.
///
/// # Errors
/// `out` cannot be created; the source's error for a clip; a source that returns another
/// number of rewards than bodies.
pub(crate) fn draw(
    shots: &[Shot],
    out: &Path,
    opts: &GalleryOptions,
    frames: &mut dyn FrameSource,
) -> Result<Vec<GalleryItem>, Error> {
    let mut items = Vec::with_capacity(shots.len());
    for shot in shots {
        let bodies: Vec<Morphology> = shot.bodies.iter().map(|b| b.0).collect();
        let clip = Clip {
            task: shot.task,
            options: &shot.options,
            controller: &shot.controller,
            bodies: &bodies,
            reset: Reset::Reference,
            steps: opts.steps,
            fps: opts.fps,
            panel: opts.size,
            labels: true,
        };
        let file = file_name(shot);
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        let rewards = frames.draw(&clip, &out.join(&file))?;
        if rewards.len() != bodies.len() {
            return Err(FrameError::Failed(
                format!(
                    "the frame source returned {} rewards for the {} bodies of {}: a bug in \
                     the source, which must return one per body",
                    rewards.len(),
                    bodies.len(),
                    file.display()
                )
                .into(),
            )
            .into());
        }
        items.push(GalleryItem {
            task: shot.task,
            run: shot.run.clone(),
            cluster: shot.cluster,
            set_size: shot.set_size,
            learning: shot.learning.clone(),
            file,
            bodies: shot.bodies.clone(),
            rewards,
        });
    }
    Ok(items)
}
