//! Layer 0 (base): what a report did ([`Summary`]): runs read, files written, what was left out.

use std::path::PathBuf;

/// Something [`build`](crate::build) left out, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Skipped {
    /// The run directory, file or figure concerned.
    pub what: String,
    /// Why.
    pub reason: String,
}

/// What [`build`](crate::build) did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// Finished runs that were read.
    pub runs: usize,
    /// Number of configuration groups (runs that differ in their seed only).
    pub groups: usize,
    /// For a study directory: how far the study is.
    pub study: Option<StudyProgress>,
    /// Files written (report.md first, then the figures, PNG and SVG).
    pub written: Vec<PathBuf>,
    /// Runs, inputs and figures left out, with the reason.
    pub skipped: Vec<Skipped>,
}

/// How far a study is: its planned runs against those in the report.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StudyProgress {
    /// Runs in `study.json`.
    pub planned: usize,
    /// Planned runs finished, scored and in the report.
    pub reported: usize,
    /// Per planned group (`study.json`'s `group`): (group, planned, in the report).
    pub groups: Vec<(String, usize, usize)>,
}
