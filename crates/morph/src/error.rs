use thiserror::Error;

/// What can go wrong when describing a morphology or a morphology set.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A body parameter that no body can have (non-finite, zero, negative, absurdly large).
    #[error("impossible {task} morphology: {name} = {} ({reason})", crate::bodies::shown(*value))]
    BadParameter {
        /// Task name.
        task: &'static str,
        /// Parameter name, e.g. `upper leg`.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// Why it is rejected and what range is accepted.
        reason: String,
    },
    /// A body that does not fit its task's body space (see `registry::BodySpace`).
    #[error("{0}")]
    BadBody(String),
    /// A body set that cannot be made or read: the message names the file, line and column.
    #[error("{0}")]
    BadBodies(String),
    /// A learning-set size that is not a k×k square inside the global grid.
    #[error(
        "learning set size {0} is not supported: use a square k×k with k ≤ 18 \
         (the paper's sizes are 1, 16, 25, 49, 64)"
    )]
    BadSetSize(usize),
    /// An unknown set name.
    #[error("unknown morphology set `{0}`: expected default, learning, local or global")]
    UnknownSet(String),
    /// A render size no offscreen buffer can have (the message names the size and the bound).
    #[error("{0}")]
    BadRenderSize(String),
    /// Writing XML failed (should not happen with in-memory buffers).
    #[error("could not write MJCF: {0}")]
    Xml(String),
}
