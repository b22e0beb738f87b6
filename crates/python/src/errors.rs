//! Rust errors as the package's exceptions (`generalist/errors.py`): every one a
//! `generalist.Error` and the built-in a Gymnasium user expects — `ArgumentError` (a
//! `ValueError`) for what the caller gave wrong, `BodyError` for a body, the file errors
//! (`FileFormatError`, `MissingFileError` a `FileNotFoundError`, `FileAccessError` an
//! `OSError`), `RunDirError` and `RunLockedError` for runs, `SimulationError` for episodes that
//! could not run. Each keeps the Rust error's message, in Python's words: the library speaks to
//! the command line (`--threads`, `--out`), and a flag becomes the argument it is here.

use pyo3::PyErr;

pyo3::import_exception!(generalist.errors, ArgumentError);
pyo3::import_exception!(generalist.errors, ArgumentTypeError);
pyo3::import_exception!(generalist.errors, BodyError);
pyo3::import_exception!(generalist.errors, FileFormatError);
pyo3::import_exception!(generalist.errors, MissingFileError);
pyo3::import_exception!(generalist.errors, FileAccessError);
pyo3::import_exception!(generalist.errors, RunDirError);
pyo3::import_exception!(generalist.errors, RunLockedError);
pyo3::import_exception!(generalist.errors, SimulationError);
pyo3::import_exception!(generalist.errors, ResetNeededError);

/// `message` with each command-line flag as the Python argument it is: `--resume` is
/// `resume=True`, `--max-steps` is `max_steps`, `--out` is `out`.
pub(crate) fn python_words(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(at) = rest.find("--") {
        let (before, flag) = rest.split_at(at);
        out.push_str(before);
        let starts_word = before
            .chars()
            .next_back()
            .is_none_or(|c| !c.is_alphanumeric() && c != '-');
        let name_len = flag[2..]
            .find(|c: char| !(c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-'))
            .unwrap_or(flag.len() - 2);
        let name = flag[2..2 + name_len].trim_end_matches('-');
        if !starts_word || name.is_empty() || !name.starts_with(|c: char| c.is_ascii_lowercase()) {
            out.push_str("--");
            rest = &flag[2..];
            continue;
        }
        match name {
            "resume" => out.push_str("resume=True"),
            _ => out.push_str(&name.replace('-', "_")),
        }
        rest = &flag[2 + name.len()..];
    }
    out.push_str(rest);
    out
}

/// An `ArgumentError` (a `ValueError`) with `e`'s message.
pub(crate) fn value(e: impl std::fmt::Display) -> PyErr {
    ArgumentError::new_err(python_words(&e.to_string()))
}

/// A `BodyError` (a `ValueError`) with `e`'s message.
pub(crate) fn body(e: impl std::fmt::Display) -> PyErr {
    BodyError::new_err(python_words(&e.to_string()))
}

/// A files error: missing files are `MissingFileError`, failed reads and writes
/// `FileAccessError`, malformed contents `FileFormatError`.
pub(crate) fn files(e: runfmt::Error) -> PyErr {
    let m = python_words(&e.to_string());
    match &e {
        runfmt::Error::Missing { .. } => MissingFileError::new_err(m),
        runfmt::Error::Io { .. } => FileAccessError::new_err(m),
        _ => FileFormatError::new_err(m),
    }
}

/// An experiment error, by kind.
pub(crate) fn experiment(e: experiment::Error) -> PyErr {
    let m = python_words(&e.to_string());
    match e {
        experiment::Error::Files(f) => files(f),
        experiment::Error::Io { .. } => FileAccessError::new_err(m),
        // Another process holds the run: nothing the arguments can fix.
        experiment::Error::Locked { .. } => RunLockedError::new_err(m),
        experiment::Error::RunDir { .. } => RunDirError::new_err(m),
        // Episodes that could not run: the run is kept resumable.
        experiment::Error::Episodes { .. } => SimulationError::new_err(m),
        experiment::Error::Task(t) => task(t),
        experiment::Error::Morph(b) => morph(b),
        _ => ArgumentError::new_err(m),
    }
}

/// A morphology error: a body or a body set (`BodyError`), else what was given (`ArgumentError`).
pub(crate) fn morph(e: morph::Error) -> PyErr {
    match e {
        morph::Error::BadParameter { .. }
        | morph::Error::BadBody(_)
        | morph::Error::BadBodies(_) => body(e),
        other => value(other),
    }
}

/// A task error: a body (`BodyError`), a model the simulator refused (`SimulationError`), or
/// what was given (a buffer, draws: `ArgumentError`).
pub(crate) fn task(e: tasks::Error) -> PyErr {
    match e {
        tasks::Error::Morph(m) => morph(m),
        tasks::Error::Model { .. } | tasks::Error::State { .. } => {
            SimulationError::new_err(python_words(&e.to_string()))
        }
        other => value(other),
    }
}

/// A run that the report would leave out (`read_run`'s strict reading), by kind: a file that
/// cannot be read is a `FileAccessError`, anything malformed (a file, a configuration out of
/// its bounds, a cell outside the learning set) a `FileFormatError`.
pub(crate) fn run(e: report::Error) -> PyErr {
    match e {
        report::Error::Files(f) => files(f),
        report::Error::Run(config::Error::Files(f)) => files(f),
        report::Error::Io { .. } => FileAccessError::new_err(python_words(&e.to_string())),
        other => FileFormatError::new_err(python_words(&other.to_string())),
    }
}
