//! What can go wrong reading or checking a configuration.

/// A configuration that cannot be read or is invalid. Every message says what to do.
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
    /// A value given for a flag or an option that does not read as one (the message says
    /// what it should look like).
    #[error("{0}")]
    Syntax(String),
    /// A body set could not be formed.
    #[error(transparent)]
    Morph(#[from] morph::Error),
    /// A run file could not be read (see [`crate::run_files`]).
    #[error(transparent)]
    Files(#[from] runfmt::Error),
}
