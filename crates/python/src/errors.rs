//! Rust errors as Python exceptions: `OSError` (or `FileNotFoundError`) for files, `ValueError`
//! for everything the caller gave wrong, each with the Rust error's message.

use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::PyErr;

/// A `ValueError` with `e`'s message.
pub(crate) fn value(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A files error: missing files are `FileNotFoundError`, failed reads and writes `OSError`,
/// malformed contents `ValueError`.
pub(crate) fn files(e: runfmt::Error) -> PyErr {
    match &e {
        runfmt::Error::Missing { .. } => PyFileNotFoundError::new_err(e.to_string()),
        runfmt::Error::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// An experiment error, by kind.
pub(crate) fn experiment(e: experiment::Error) -> PyErr {
    match e {
        experiment::Error::Files(f) => files(f),
        experiment::Error::Io { .. } => PyOSError::new_err(e.to_string()),
        // Another process holds the run: nothing the arguments can fix.
        experiment::Error::Locked { .. } => PyRuntimeError::new_err(e.to_string()),
        // Episodes that could not run: the run is kept resumable.
        experiment::Error::Episodes { .. } => PyRuntimeError::new_err(e.to_string()),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// A task error: all of them are about what was given (a body, a buffer, draws).
pub(crate) fn task(e: tasks::Error) -> PyErr {
    value(e)
}

/// A run that the report would leave out (`read_run`'s strict reading), by kind.
pub(crate) fn run(e: report::Error) -> PyErr {
    match e {
        report::Error::Files(f) => files(f),
        report::Error::Run(config::Error::Files(f)) => files(f),
        report::Error::Io { .. } => PyOSError::new_err(e.to_string()),
        other => PyValueError::new_err(other.to_string()),
    }
}
