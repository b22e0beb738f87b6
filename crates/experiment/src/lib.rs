//! `experiment`: experiments as a library — the resolved configuration validated once, the
//! parallel evaluator, the evolve driver with checkpoints, signals and a lock, scoring of saved
//! ensembles, single rollouts, and study plans run idempotently, several runs at a time.
//!
//! The `generalist` command and `cargo xtask` are thin front ends over this crate; a
//! researcher's own program can use it directly (see `examples/own_learning_set.rs`):
//!
//! ```no_run
//! use experiment::{evolve, ExperimentConfig, EvolveOptions, Outcome};
//!
//! let mut cfg = ExperimentConfig::for_task(registry::CARTPOLE);
//! cfg.set_size = 9;
//! cfg.run.seed = 4;
//! let out = std::path::Path::new("runs/c9");
//! match evolve::start(cfg, out, &EvolveOptions::default(), &mut |_| {})? {
//!     Outcome::Done(summary) => println!("{} clusters", summary.clusters),
//!     other => println!("stopped early: {other:?}"),
//! }
//! # Ok::<(), experiment::Error>(())
//! ```
//!
//! Files are written through the `runfmt` crate (`docs/run-format.md`).
#![warn(missing_docs)]

/// Body sets as learning sets (the `config` crate's, re-exported).
pub use ::config::bodies;
/// The resolved configuration (the `config` crate's, re-exported).
pub mod config {
    pub use ::config::resolved::*;
}
mod error;
pub mod evaluator;
pub mod evolve;
#[cfg(feature = "clap")]
pub mod flags;
mod lock;
#[cfg(feature = "progress")]
pub mod progress;
pub mod rollout;
pub mod run_dir;
pub mod score;
pub mod signals;
pub mod slurm;
pub mod study;

pub use ::config::{ExperimentConfig, Overrides, ResetPolicy};
pub use error::Error;
pub use evaluator::{compile_models, pool, ParallelEvaluator};
pub use evolve::{EvolveOptions, Outcome};
pub use lock::RunLock;
pub use run_dir::{Holds, RunDir};
pub use signals::{Ending, Interrupt, EXIT_RESUME};

/// Versions of everything that produces a run, for its manifest: the package version, the
/// source tree's `git describe --always --abbrev=12` with `-dirty` when a tracked file differs
/// from it (`build.rs` runs again on every edit to a tracked file, so the mark is never stale),
/// the compiler and the cargo profile.
pub fn versions() -> runfmt::Versions {
    let sims = tasks::simulator_versions();
    runfmt::Versions {
        generalist: env!("CARGO_PKG_VERSION").into(),
        git: env!("GENERALIST_GIT").into(),
        rustc: env!("GENERALIST_RUSTC").into(),
        profile: env!("GENERALIST_PROFILE").into(),
        mujoco: sims.mujoco,
        box2d: sims.box2d,
    }
}

/// Check that this build can run `config`: [`ExperimentConfig::validate`], and the simulators
/// it asks for are in this build (the Biped's Box2D backend).
///
/// # Errors
/// [`Error::Config`] naming what is missing and how to get it.
pub fn check_runnable(config: &ExperimentConfig) -> Result<(), Error> {
    use box2d::BackendExt;
    config.validate()?;
    let b = config.options.biped.box2d;
    if config.task == registry::BIPED && !b.is_available() {
        return Err(Error::Config {
            origin: "the configuration".into(),
            message: format!(
                "options.biped.box2d is `{}`, which this build does not have (its sources were \
                 missing when it was built: run `cargo xtask deps` and rebuild), or choose `{}`",
                b.name(),
                box2d::Backend::available()[0].name()
            ),
        });
    }
    Ok(())
}
