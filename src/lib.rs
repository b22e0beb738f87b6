//! `generalist`: the umbrella of the workspace — it re-exports the crates below the
//! `experiment` layer (which records the build facts every run manifest reports). Its `tests/`
//! hold the end-to-end tests of the `generalist` command.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub use evo;
pub use morph;
pub use registry;
pub use runfmt;
pub use tasks;
