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
}

impl Error {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}
