use std::path::PathBuf;

/// What can go wrong running an experiment. Every message says what to do.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A configuration (file, flags or their combination) is invalid.
    #[error("{origin} {message}")]
    Config {
        /// Where the configuration came from (a file name, "the command line").
        origin: String,
        /// What is wrong and what is accepted.
        message: String,
    },
    /// A value given for a flag or an option that does not read as one.
    #[error("{0}")]
    Syntax(String),
    /// A run file could not be read or written.
    #[error(transparent)]
    Files(#[from] runfmt::Error),
    /// A task could not be built or run.
    #[error(transparent)]
    Task(#[from] tasks::Error),
    /// The optimiser refused its state or settings.
    #[error(transparent)]
    Evo(#[from] evo::Error),
    /// A morphology set could not be formed.
    #[error(transparent)]
    Morph(#[from] morph::Error),
    /// Another process holds the run directory.
    #[error("{dir} is in use by process {pid}, which holds its lock (another evolve, resume or evaluate of this run): wait for it to finish or stop it first")]
    Locked {
        /// The run directory.
        dir: PathBuf,
        /// The holder's process id, as it wrote it (`?` if unreadable).
        pid: String,
    },
    /// A run directory cannot take what was asked.
    #[error("{dir} {message}")]
    RunDir {
        /// The run directory.
        dir: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// Episodes could not run (not unstable: the environment failed).
    #[error("{failed} episodes could not run (first: {first}); the run is kept resumable")]
    Episodes {
        /// How many.
        failed: u64,
        /// The first error.
        first: String,
    },
    /// A thread pool or a file system call failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
}

impl Error {
    pub(crate) fn run_dir(dir: &std::path::Path, message: impl Into<String>) -> Self {
        Error::RunDir {
            dir: dir.to_path_buf(),
            message: message.into(),
        }
    }

    pub(crate) fn io(what: impl Into<String>, source: std::io::Error) -> Self {
        Error::Io {
            what: what.into(),
            source,
        }
    }
}

impl From<config::Error> for Error {
    fn from(e: config::Error) -> Self {
        match e {
            config::Error::Config { origin, message } => Error::Config { origin, message },
            config::Error::Morph(e) => Error::Morph(e),
            config::Error::Syntax(m) => Error::Syntax(m),
            config::Error::Files(e) => Error::Files(e),
            other => Error::Config {
                origin: "the configuration".into(),
                message: other.to_string(),
            },
        }
    }
}
