//! Layer 6 (entry): `report`, statistics, figures, tidy tables and the gallery computed from run directories alone, the gallery's frames drawn by a source passed in.
//!
//! [`build`] scans a directory tree for finished runs (`docs/run-format.md`), groups them by
//! their whole configuration without the seed, read into its typed normal form
//! ([`config::ExperimentConfig`]: defaults filled in, other tasks' options dropped), so that
//! runs of different configurations are never pooled and a run whose configuration this build
//! cannot read is left out with the reason, never merged; it finds the paper's comparisons among the groups from their configurations
//! (`runs::groups`: the set-size series, the baseline against the proposed method at equal
//! evaluations, the training schedules at a fixed budget) and writes `report.md`, the paper's
//! figures (§5) as PNG and SVG, each with its data as CSV, and the tidy tables `runs.csv` and
//! `scores.csv`. Every figure shows the paper's *fitness* = −reward (lower is better). [`stats`]
//! holds the tests and intervals behind the tables (Mann–Whitney U, Holm, Vargha–Delaney Â12,
//! numpy-style percentiles, percentile-bootstrap intervals). [`compare`] sets two run sets
//! side by side (`generalist report --compare A B`). [`gallery`] chooses the runs, controllers
//! and bodies the report's animations show, names their files and writes their section of
//! `report.md`; the pictures themselves come from a [`gallery::FrameSource`] the front end
//! passes in (the `render` crate's), since this crate links no simulator.
//!
//! A report is made in three steps, one layer each: `analysis` computes every number it
//! states (comparisons, tests, medians, the claims checked against the runs), `document::files`
//! writes the figures and tables from those numbers, `document::render` writes `report.md` from
//! the numbers and the files' links alone.
//!
//! The modules are layers, lowest first; each uses only its own layer (without a circle) and
//! the layers below (`tests/layers.rs` checks it):
//! 0. base: `error`, `run` (one run directory read), [`stats`], `options` ([`ReportOptions`]),
//!    `summary` ([`Summary`]);
//! 1. runs: `runs::metrics`, `runs::bodies` (each run's numbers for the chosen score), `runs::load`
//!    (the runs under a directory), `runs::groups` (runs pooled into groups, the paper's
//!    comparisons found among them), `runs::gallery` (the runs, controllers and bodies the
//!    gallery shows);
//! 2. tables: `tables::tidy` (the tidy tables and their CSV), `tables::bodies` (the body sets as
//!    data);
//! 3. analysis: `analysis::samples` (summaries and tests), [`verdict`], `analysis::bodysets`,
//!    `analysis::sections` (every number the report states, as data);
//! 4. figures: `figures::plot` (drawing), `figures::draw` (each figure with its CSV),
//!    `figures::gallery` (the gallery's animations, drawn by a [`gallery::FrameSource`]);
//! 5. document: `document::files` (the files written), `document::render` (`report.md`),
//!    `document::gallery` (its gallery section);
//! 6. entry: this file ([`build`]), [`compare`] and [`gallery`] ([`gallery::add_to_report`]).
//!
//! A study directory (one with `study.json`) can be reported at any moment: the report holds
//! the runs that are finished and scored, and says how many of the planned runs that is.
//!
//! Body sets beyond the paper's grid (`eval/bodies-NAME-scores.csv`: a run learned on a body
//! set, or any run scored with `generalist evaluate --bodies/--lattice/--sample`) are in the
//! report too (`analysis::bodysets`): per task and set the groups scored on it, tests between them,
//! marginal plots per parameter and a 2-D slice as a heatmap ([`SliceSpec`]); `scores.csv`
//! carries every parameter column of the sets' spaces, `body-sets.csv` a row per run × set.
//! A set is its name and its bodies: groups are compared only on the sets both were scored on.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod analysis;
pub mod compare;
mod document;
mod error;
mod figures;
pub mod gallery;
mod options;
pub mod run;
mod runs;
pub mod stats;
mod summary;
mod tables;

use std::fs;
use std::path::Path;

use crate::document::{files, render};
use crate::runs::groups;
use crate::runs::load::{load_runs, progress};

pub use analysis::verdict;
pub use error::Error;
pub use options::{HeatmapStat, ReportOptions, Score, SliceSpec};
pub use run::{read_run, read_run_with, Run};
pub use summary::{Skipped, StudyProgress, Summary};

/// Scan `input` for run directories and write `report.md`, the figures and the tables into
/// `out`.
///
/// A run directory is a directory with a `manifest.json`; runs whose status is not `"done"`
/// are skipped with a note, and so (unless [`ReportOptions::strict`]) are runs with malformed
/// files. In a study directory (`study.json`) a planned run counts only once it is scored on
/// every set the plan names. A figure whose inputs are missing is skipped with a line in
/// `report.md`.
///
/// # Errors
/// `input` is not a directory, `out` cannot be created or written, a figure cannot be drawn,
/// a `study.json` is malformed, or — with `strict` — a run directory is malformed.
pub fn build(input: &Path, out: &Path, opts: &ReportOptions) -> Result<Summary, Error> {
    if !input.is_dir() {
        return Err(Error::NotADirectory(input.to_path_buf()));
    }
    fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut summary = Summary::default();
    let plan = if input.join(runfmt::paths::STUDY).is_file() {
        Some(runfmt::StudyPlan::<runfmt::ConfigDoc>::read(input)?)
    } else {
        None
    };
    let runs = load_runs(input, opts, plan.as_ref(), &mut summary)?;
    if let Some(plan) = &plan {
        summary.study = Some(progress(plan, &runs));
    }
    summary.runs = runs.len();
    let groups = groups::group(runs);
    summary.groups = groups.len();
    // The numbers first, then the files drawn from them, then the text that names both.
    let analysis = analysis::sections::analyse(&groups, opts);
    let written = files::write(&groups, &analysis, out, opts, &mut summary)?;
    let text = render::report(&analysis, &written, opts, &summary);
    let report_path = out.join("report.md");
    runfmt::atomic::write_atomic(&report_path, text.as_bytes()).map_err(|e| Error::Table {
        path: report_path.clone(),
        message: e.to_string(),
    })?;
    summary.written.insert(0, report_path);
    Ok(summary)
}
