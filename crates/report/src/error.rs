//! Layer 0 (base): the crate's [`Error`](enum@Error): what could not be read, written or drawn.

use std::path::PathBuf;

use thiserror::Error;

/// What can go wrong while reading run directories or writing the report.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    /// A file or directory could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A JSON file did not parse or lacks a required field.
    #[error("{path}: malformed JSON: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's message (it carries line and column).
        source: serde_json::Error,
    },
    /// A CSV file has a bad header or a malformed row.
    #[error("{path}:{line}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line number (the header is line 1).
        line: usize,
        /// What is wrong with the line.
        message: String,
    },
    /// The manifest names something this crate does not understand.
    #[error("{path}: {message}")]
    Manifest {
        /// The manifest file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A run file could not be read.
    #[error(transparent)]
    Files(#[from] runfmt::Error),
    /// A run's stored configuration or ensemble is out of bounds (the one strict reader,
    /// `config::run_files`).
    #[error(transparent)]
    Run(#[from] config::Error),
    /// The input path is not a directory.
    #[error("{0}: not a directory")]
    NotADirectory(PathBuf),
    /// A table could not be written as CSV.
    #[error("cannot write {path}: {message}")]
    Table {
        /// The CSV file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Drawing a figure failed.
    #[error("cannot draw {path}: {message}")]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
    /// The gallery's frame source drew no clip.
    #[error(transparent)]
    Frames(#[from] FrameError),
}

/// Why a frame source (the gallery's painter, `report::gallery::FrameSource`) drew no clip.
///
/// The source's own error is kept whole, with its message (which says what to do: install
/// EGL, say); the kind tells the gallery whether the report can stand without the clip.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum FrameError {
    /// The disk filled up while the clip was written: the report is not whole, and `generalist
    /// report` must fail rather than leave it out (free space, or write the report elsewhere).
    #[error("{0}")]
    DiskFull(Box<dyn std::error::Error + Send + Sync>),
    /// Anything else: no OpenGL context on this machine, a controller that does not fit its
    /// task, a clip the source cannot draw. The report stands without the gallery and says why.
    #[error("{0}")]
    Failed(Box<dyn std::error::Error + Send + Sync>),
}

impl Error {
    /// Whether the error is a full disk: an I/O error of that kind, or a frame source's
    /// [`FrameError::DiskFull`].
    pub fn is_disk_full(&self) -> bool {
        match self {
            Error::Io { source, .. } => source.kind() == std::io::ErrorKind::StorageFull,
            Error::Files(runfmt::Error::Io { source, .. }) => {
                source.kind() == std::io::ErrorKind::StorageFull
            }
            Error::Frames(FrameError::DiskFull(_)) => true,
            _ => false,
        }
    }

    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}
