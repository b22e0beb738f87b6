//! `config`: what a run is told to do, as data — the typed experiment configuration validated
//! once ([`ExperimentConfig`]), the overrides every front end lays over it ([`Overrides`],
//! refused where they mean nothing for the run: [`meaning`]),
//! learning body sets ([`bodies`]), study plans ([`study`]) and every task's fidelity
//! switches ([`options`]) — with no
//! simulator linked, so that whoever only reads runs (the report, the run-file readers) needs
//! neither MuJoCo nor Box2D.
//!
//! Whether this build can *run* a configuration (a Box2D backend compiled in, say) is the
//! `experiment` crate's check, made where the simulators are.
#![warn(missing_docs)]

pub mod bodies;
mod error;
#[cfg(feature = "clap")]
pub mod flags;
pub mod meaning;
pub mod nearest;
pub mod options;
pub mod resolved;
pub mod run_files;
pub mod study;

pub use bodies::{BodyFlags, BodySource, NamedBodies};
pub use error::Error;
pub use nearest::NearestMetric;
pub use options::{Reset, TaskOptions};
pub use resolved::{ExperimentConfig, Overrides, ResetPolicy};
