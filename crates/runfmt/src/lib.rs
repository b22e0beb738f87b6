//! `runfmt`: the run directory's files — manifest, ensemble, controllers, per-generation log,
//! evaluations, checkpoint and study plan — each a type with its reader and writer, a format
//! version and errors that name the file; every write is atomic and durable, in one place
//! ([`atomic`]).
//!
//! `docs/run-format.md` describes the files. The `experiment` crate writes them; `report`,
//! `xtask` and the command line read them through these types. The crate depends on no
//! simulator.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod atomic;
mod bodies;
pub mod checkpoint;
mod ensemble;
mod error;
pub mod float;
mod json;
mod manifest;
pub mod paths;
mod study;
mod tables;

pub use bodies::{
    body_set_names, read_body_scores, read_body_scores_at, BodyScoreRow, BodyScores, BodySetAbout,
    SCORE_COLUMNS,
};
pub use checkpoint::Checkpoint;
pub use ensemble::{ClusterEntry, ClustersFile, ControllerFile, Ensemble};
pub use error::Error;
pub use json::{canonical, canonical_value, config_hash, config_hash_value, MAX_JSON_BYTES};
pub use manifest::{
    ConfigDoc, EndReason, Failure, Interruption, Manifest, RunStop, Status, Summary, Versions,
};
pub use study::{PlannedBodies, PlannedGroup, PlannedRun, StudyPlan};
pub use tables::{
    read_csv, read_generations, read_set_csv, to_csv, write_csv, write_set_csv, write_table,
    EvalRow, Field, GenerationRow, GenerationsLog, ScoreRow,
};

/// Version of the run-directory format this build writes and reads. Format 1 (JSON
/// checkpoints, `morph_i`/`morph_j` columns) was written before the typed schema.
pub const FORMAT: u32 = 2;

/// A grid cell `(i, j)`: indices along parameter 1 and parameter 2; `[i, j]` in JSON.
pub type Cell = (usize, usize);
