//! `report`: statistics and figures computed from run directories alone.
//!
//! [`build`] scans a directory tree for finished runs (`docs/run-format.md`), groups them by
//! (task, algorithm, schedule, learning-set size) and writes `report.md` plus the paper's
//! figures (§5) as PNG and SVG. Every figure shows the paper's *fitness* = −reward (lower is
//! better). [`stats`] holds the tests behind the tables (Mann–Whitney U, Holm, Vargha–Delaney
//! Â12, numpy-style percentiles).
//!
//! Which runs feed what:
//! - the per-task figures and tables use the generalist runs of the *main* schedule
//!   (`incremental` when present, otherwise the schedule with the most runs);
//! - the baseline comparison uses the largest set size that has both baseline runs and main
//!   generalist runs;
//! - the schedule comparison uses [`ReportOptions::schedule_set_size`] (64) when at least two
//!   schedules have runs there, otherwise the largest set size where they do (said so in the
//!   report).

#![warn(missing_docs)]

mod error;
mod figures;
mod markdown;
mod plot;
pub mod run;
pub mod stats;

use std::collections::BTreeMap;
use std::fmt;
use std::fs;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use registry::Task;

pub use error::Error;
pub use run::{read_run, read_run_with, Run};

/// Which of the ensemble's three per-morphology scores the figures and tables use
/// (`eval/SET-scores.csv`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Score {
    /// The first cluster's controller alone.
    First,
    /// The controller owning the learning cell nearest to the morphology (the default).
    #[default]
    Nearest,
    /// The best controller of the ensemble (an upper bound).
    Best,
}

impl Score {
    /// The column name in `SET-scores.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Score::First => "first",
            Score::Nearest => "nearest",
            Score::Best => "best",
        }
    }

    /// This score's reward in a score row.
    pub fn of(self, row: &run::ScoreRow) -> f64 {
        match self {
            Score::First => row.first,
            Score::Nearest => row.nearest,
            Score::Best => row.best,
        }
    }
}

impl fmt::Display for Score {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Score {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "first" => Ok(Score::First),
            "nearest" => Ok(Score::Nearest),
            "best" => Ok(Score::Best),
            _ => Err(format!(
                "unknown score `{s}`: expected first, nearest or best"
            )),
        }
    }
}

/// How the heatmaps aggregate one cell over the runs of a group.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum HeatmapStat {
    /// The median over runs of the cell's fitness (the default).
    #[default]
    Median,
    /// The mean over runs.
    Mean,
}

impl HeatmapStat {
    /// Lower-case name, as printed in the report.
    pub fn name(self) -> &'static str {
        match self {
            HeatmapStat::Median => "median",
            HeatmapStat::Mean => "mean",
        }
    }
}

/// Options of [`build`].
#[derive(Clone, Debug, PartialEq)]
pub struct ReportOptions {
    /// Which ensemble score to use (default [`Score::Nearest`]).
    pub score: Score,
    /// Reward at which a morphology counts as handled well; `None` (the default) uses the
    /// task's paper threshold (the registry's), whatever the runs were trained to.
    pub handled: Option<f64>,
    /// Per-cell aggregation over runs in the heatmaps (default: median over runs).
    pub heatmap_stat: HeatmapStat,
    /// How many runs the fitness-trend figure shows (default 5, the lowest seeds).
    pub trend_runs: usize,
    /// Set size of the schedule comparison (default 64, the paper's).
    pub schedule_set_size: usize,
    /// Fail on a malformed run directory instead of skipping it with a note (default false).
    pub strict: bool,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            score: Score::Nearest,
            handled: None,
            heatmap_stat: HeatmapStat::Median,
            trend_runs: 5,
            schedule_set_size: 64,
            strict: false,
        }
    }
}

/// Something [`build`] left out, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Skipped {
    /// The run directory, file or figure concerned.
    pub what: String,
    /// Why.
    pub reason: String,
}

/// What [`build`] did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// Finished runs that were read.
    pub runs: usize,
    /// Number of (task, algorithm, schedule, set size) groups.
    pub groups: usize,
    /// Files written (report.md first, then the figures, PNG and SVG).
    pub written: Vec<PathBuf>,
    /// Runs, inputs and figures left out, with the reason.
    pub skipped: Vec<Skipped>,
}

/// The key runs are grouped by.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct GroupKey {
    /// The task.
    pub task: Task,
    /// `generalist` or `baseline`.
    pub algo: String,
    /// The schedule (`-` for the baseline, which has none).
    pub schedule: String,
    /// Learning-set size.
    pub set_size: usize,
}

/// The numbers one run contributes, for the chosen score and threshold.
#[derive(Clone, Debug)]
pub(crate) struct RunMetrics {
    pub run: Run,
    /// Mean fitness (−reward) on default, local, global.
    pub fitness: [Option<f64>; 3],
    /// Global morphologies with reward ≥ threshold.
    pub handled: Option<usize>,
    /// Global-set (i, j, fitness).
    pub global_cells: Vec<(usize, usize, f64)>,
    /// The threshold used.
    pub threshold: f64,
}

impl RunMetrics {
    fn new(run: Run, opts: &ReportOptions) -> Self {
        let threshold = opts
            .handled
            .unwrap_or_else(|| run.manifest.task.info().threshold);
        let mut fitness = [None; 3];
        for (k, f) in fitness.iter_mut().enumerate() {
            if let Some(rows) = &run.scores[k] {
                let v: Vec<f64> = rows.iter().map(|r| -opts.score.of(r)).collect();
                *f = stats::mean(&v);
            }
        }
        let global = run.scores[2].as_deref().unwrap_or(&[]);
        let handled = run.scores[2].as_ref().map(|rows| {
            rows.iter()
                .filter(|r| opts.score.of(r) >= threshold)
                .count()
        });
        let global_cells = global
            .iter()
            .map(|r| (r.i, r.j, -opts.score.of(r)))
            .collect();
        RunMetrics {
            run,
            fitness,
            handled,
            global_cells,
            threshold,
        }
    }
}

/// Scan `input` for run directories and write `report.md` and the figures into `out`.
///
/// A run directory is a directory with a `manifest.json`; runs whose status is not `"done"`
/// are skipped with a note, and so (unless [`ReportOptions::strict`]) are runs with malformed
/// files. A figure whose inputs are missing is skipped with a line in `report.md`.
///
/// # Errors
/// `input` is not a directory, `out` cannot be created or written, a figure cannot be drawn,
/// or — with `strict` — a run directory is malformed.
pub fn build(input: &Path, out: &Path, opts: &ReportOptions) -> Result<Summary, Error> {
    if !input.is_dir() {
        return Err(Error::NotADirectory(input.to_path_buf()));
    }
    fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut summary = Summary::default();
    let mut groups: BTreeMap<GroupKey, Vec<RunMetrics>> = BTreeMap::new();
    for dir in run::find_run_dirs(input)? {
        let shown = dir
            .strip_prefix(input)
            .ok()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(&dir)
            .display()
            .to_string();
        // A run is read once: its manifest first, the rest only when it is finished.
        let loaded = run::read_manifest(&dir).and_then(|m| {
            if m.status == runfmt::Status::Done {
                run::read_run_with(&dir, m).map(Ok)
            } else {
                Ok(Err(format!(
                    "status is \"{}\", not \"done\"",
                    m.status.name()
                )))
            }
        });
        let run = match loaded {
            Ok(Ok(run)) => run,
            Ok(Err(reason)) => {
                summary.skipped.push(Skipped {
                    what: shown,
                    reason,
                });
                continue;
            }
            Err(e) if !opts.strict => {
                summary.skipped.push(Skipped {
                    what: shown,
                    reason: e.to_string(),
                });
                continue;
            }
            Err(e) => return Err(e),
        };
        for n in &run.notes {
            summary.skipped.push(Skipped {
                what: shown.clone(),
                reason: n.clone(),
            });
        }
        let key = GroupKey {
            task: run.manifest.task,
            algo: run.manifest.algo.name().to_string(),
            schedule: if run.manifest.algo == evo::Algo::Baseline {
                "-".to_string()
            } else {
                run.schedule().to_string()
            },
            set_size: run.manifest.set_size,
        };
        summary.runs += 1;
        groups
            .entry(key)
            .or_default()
            .push(RunMetrics::new(run, opts));
    }
    for runs in groups.values_mut() {
        runs.sort_by(|a, b| {
            a.run
                .manifest
                .seed
                .cmp(&b.run.manifest.seed)
                .then_with(|| a.run.dir.cmp(&b.run.dir))
        });
    }
    summary.groups = groups.len();
    let report_path = out.join("report.md");
    let mut figure_files = Vec::new();
    let text = markdown::write(&groups, out, opts, &mut summary, &mut figure_files)?;
    fs::write(&report_path, text).map_err(|e| Error::io(&report_path, e))?;
    summary.written.push(report_path);
    summary.written.extend(figure_files);
    Ok(summary)
}
