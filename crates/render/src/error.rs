//! What can go wrong while rendering, each with what to do about it.

use std::path::PathBuf;

/// Errors of this crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// No OpenGL context could be made (EGL missing or refusing).
    #[error(
        "cannot create a headless OpenGL context: {0}. MuJoCo bodies are drawn through EGL with \
         Mesa's software renderer (Debian: `apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri`)"
    )]
    Gl(String),
    /// A request parameter is out of range (size, fps, body count, …).
    #[error("invalid render request: {what} {reason}")]
    Request {
        /// The parameter.
        what: &'static str,
        /// Why it cannot be used.
        reason: String,
    },
    /// The model's offscreen buffer is smaller than the requested picture.
    #[error(
        "the MuJoCo model's offscreen buffer is {off_width}×{off_height} but {width}×{height} was \
         requested: compile the body with the render look (`morph::mjcf::RenderLook`) of that size \
         or larger, which sets `<visual><global offwidth offheight>`"
    )]
    OffscreenTooSmall {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// The model's `offwidth`.
        off_width: i32,
        /// The model's `offheight`.
        off_height: i32,
    },
    /// The simulation state does not belong to a model of the renderer's shape.
    #[error("the simulation state has (nq, nv) = {got:?} but the rendered model has {expected:?}")]
    StateShape {
        /// The rendered model's `(nq, nv)`.
        expected: (usize, usize),
        /// The state's.
        got: (usize, usize),
    },
    /// The request's stop flag was raised (a signal): the output was not written, and its
    /// partial file removed.
    #[error("stopped by a signal before the end: nothing was written")]
    Interrupted,
    /// A task error (bad body, bad controller, simulator trouble).
    #[error(transparent)]
    Task(#[from] tasks::Error),
    /// A body description error.
    #[error(transparent)]
    Morph(#[from] morph::Error),
    /// MuJoCo refused something.
    #[error(transparent)]
    Mujoco(#[from] mujoco::MjError),
    /// The output file's extension names no format this crate writes.
    #[error(
        "cannot tell the video format of {0}: use .gif, .png (animated PNG), .mp4 or .webm, or a \
         path ending in `/` for a directory of numbered PNG frames"
    )]
    UnknownFormat(PathBuf),
    /// `ffmpeg` is needed for this format but is not on `PATH`.
    #[error(
        "writing {0} needs the `ffmpeg` program, which is not on PATH: install it (Debian: \
         `apt-get install ffmpeg`) or write a .gif or .png instead"
    )]
    FfmpegMissing(PathBuf),
    /// `ffmpeg` ran but failed.
    #[error("ffmpeg failed writing {path}: {message}")]
    Ffmpeg {
        /// The output file.
        path: PathBuf,
        /// Its exit status and the end of its stderr.
        message: String,
    },
    /// An encoder rejected the frames.
    #[error("cannot encode {format}: {message}")]
    Encode {
        /// Which format.
        format: &'static str,
        /// The encoder's message.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

impl Error {
    pub(crate) fn request(what: &'static str, reason: impl Into<String>) -> Error {
        Error::Request {
            what,
            reason: reason.into(),
        }
    }
}

impl Error {
    /// Whether the error is a full disk: an I/O error of that kind, or an encoder's error that
    /// carries one (the GIF and PNG encoders wrap the I/O error in their own, keeping its text,
    /// `os error 28` being ENOSPC).
    pub fn is_disk_full(&self) -> bool {
        match self {
            Error::Io { source, .. } => source.kind() == std::io::ErrorKind::StorageFull,
            Error::Encode { message, .. } => message.contains("(os error 28)"),
            _ => false,
        }
    }
}
