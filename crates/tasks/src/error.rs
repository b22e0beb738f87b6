use thiserror::Error;

/// What can go wrong building or running a task.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    /// The registry names a task no environment implements.
    #[error("no environment implements task `{0}` (add it to tasks::ENVIRONMENTS)")]
    NoEnvironment(&'static str),
    /// The morphology cannot be built.
    #[error(transparent)]
    Morph(#[from] morph::Error),
    /// The simulator rejected the generated model.
    #[error("{task}: the simulator rejected the model for {morph}: {message}")]
    Model {
        /// Task name.
        task: &'static str,
        /// The morphology, printed.
        morph: String,
        /// The simulator's own message.
        message: String,
    },
    /// The simulator could not make a state for the model.
    #[error("{task}: could not allocate a simulator state: {message}")]
    State {
        /// Task name.
        task: &'static str,
        /// What failed.
        message: String,
    },
    /// A caller buffer (observation or action) has the wrong length.
    #[error("{task}: the {what} has {got} values but the task uses {expected}")]
    BufferLength {
        /// Task name.
        task: &'static str,
        /// `observation` or `action`.
        what: &'static str,
        /// Length the task uses.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A controller parameter vector does not fit the network.
    #[error(
        "the controller has {got} parameters but a {layout:?} network needs {expected}: \
         is it from another task?"
    )]
    ParamLength {
        /// `[inputs, hidden, outputs]`.
        layout: [usize; 3],
        /// Parameters the network needs.
        expected: usize,
        /// Parameters given.
        got: usize,
    },
    /// The random draws given to [`crate::Env::reset_from`] are not the ones gym's `reset` makes.
    #[error("{task}: the start draws do not fit gym's reset: {message}")]
    Draws {
        /// Task name.
        task: &'static str,
        /// What is wrong with them.
        message: String,
    },
}

impl From<evo::mlp::ParamLength> for Error {
    fn from(e: evo::mlp::ParamLength) -> Self {
        Error::ParamLength {
            layout: e.layout,
            expected: e.expected,
            got: e.got,
        }
    }
}
