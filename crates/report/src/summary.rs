//! Layer 0 (base): what a report did ([`Summary`]): runs read, files written, what was left out.

use std::path::{Path, PathBuf};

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

/// At most this many left-out runs or files are named one by one in [`Summary::notes`].
const NAMED_SKIPS: usize = 20;

impl Summary {
    /// What a front end says after a report into `out`: what was left out (each, or their
    /// number when there are many: `report.md` lists them), how far a study is, and what was
    /// written.
    pub fn notes(&self, out: &Path) -> Vec<String> {
        let mut v: Vec<String> = if self.skipped.len() <= NAMED_SKIPS {
            self.skipped
                .iter()
                .map(|s| format!("note: {}: {}", s.what, s.reason))
                .collect()
        } else {
            vec![format!(
                "note: {} runs or files left out (listed in report.md)",
                self.skipped.len()
            )]
        };
        if let Some(p) = &self.study {
            v.push(format!(
                "study: {} of {} planned runs finished and in the report",
                p.reported, p.planned
            ));
        }
        v.push(format!(
            "{} finished runs in {} groups; {} files written; report at {}",
            self.runs,
            self.groups,
            self.written.len(),
            out.join("report.md").display()
        ));
        v
    }
}
