//! `generalist`: the umbrella of the workspace — it records the build facts (git revision,
//! toolchain, profile) that every run manifest reports and re-exports the crates below the
//! `experiment` layer. Its `tests/` hold the end-to-end tests of the `generalist` command.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub use evo;
pub use morph;
pub use registry;
pub use runfmt;
pub use tasks;

/// Facts about this build, recorded by `build.rs`.
pub mod build_info {
    /// Package version.
    pub const VERSION: &str = env!("CARGO_PKG_VERSION");
    /// `git describe --always --dirty` of the source tree, or `unknown`.
    pub const GIT: &str = env!("GENERALIST_GIT");
    /// `rustc --version` of the compiler.
    pub const RUSTC: &str = env!("GENERALIST_RUSTC");
    /// Cargo profile (`debug` or `release`).
    pub const PROFILE: &str = env!("GENERALIST_PROFILE");
}
