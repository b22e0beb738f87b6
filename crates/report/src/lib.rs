//! `report`: statistics, figures and tidy tables computed from run directories alone.
//!
//! [`build`] scans a directory tree for finished runs (`docs/run-format.md`), groups them by
//! their whole configuration without the seed, read into its typed normal form
//! ([`config::ExperimentConfig`]: defaults filled in, other tasks' options dropped), so that
//! runs of different configurations are never pooled and a run whose configuration this build
//! cannot read is left out with the reason, never merged; it finds the paper's comparisons among the groups from their configurations
//! ([`groups`]: the set-size series, the baseline against the proposed method at equal
//! evaluations, the training schedules at a fixed budget) and writes `report.md`, the paper's
//! figures (§5) as PNG and SVG, each with its data as CSV, and the tidy tables `runs.csv` and
//! `scores.csv`. Every figure shows the paper's *fitness* = −reward (lower is better). [`stats`]
//! holds the tests and intervals behind the tables (Mann–Whitney U, Holm, Vargha–Delaney Â12,
//! numpy-style percentiles, percentile-bootstrap intervals). [`compare`] sets two run sets
//! side by side (`generalist report --compare A B`).
//!
//! A report is made in three steps, one module each: `analysis` computes every number it
//! states (comparisons, tests, medians, the claims checked against the runs), `files` writes
//! the figures and tables from those numbers, `render` writes `report.md` from the numbers and
//! the files' links alone.
//!
//! A study directory (one with `study.json`) can be reported at any moment: the report holds
//! the runs that are finished and scored, and says how many of the planned runs that is.
//!
//! Body sets beyond the paper's grid (`eval/bodies-NAME-scores.csv`: a run learned on a body
//! set, or any run scored with `generalist evaluate --bodies/--lattice/--sample`) are in the
//! report too (the `bodysets` module): per task and set the groups scored on it, tests between them,
//! marginal plots per parameter and a 2-D slice as a heatmap ([`SliceSpec`]); `scores.csv`
//! carries every parameter column of the sets' spaces, `body-sets.csv` a row per run × set.
//! A set is its name and its bodies: groups are compared only on the sets both were scored on.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod analysis;
mod bodysets;
pub mod compare;
mod error;
mod figures;
mod files;
mod groups;
mod plot;
mod render;
pub mod run;
pub mod stats;
mod tidy;
pub mod verdict;

use std::collections::BTreeMap;
use std::fmt;
use std::fs;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use config::ExperimentConfig;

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

    /// This score's reward in a body-set score row.
    pub fn of_body(self, row: &runfmt::BodyScoreRow) -> f64 {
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

/// The 2-D slice of a body set the report draws as a heatmap (`generalist report --slice
/// X,Y[@P=V,…]`): parameter X on the x axis, Y on the y axis (registry column names, with or
/// without the unit), the parameters named after `@` held at their values and every other
/// parameter at the set's most common value. It applies to the body sets whose space has X and
/// Y; the others keep the default slice.
#[derive(Clone, Debug, PartialEq)]
pub struct SliceSpec {
    /// The parameter on the x axis.
    pub x: String,
    /// The parameter on the y axis.
    pub y: String,
    /// Parameters held at a value of one's choosing.
    pub held: Vec<(String, f64)>,
}

impl FromStr for SliceSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let expected = || {
            format!(
                "`{s}`: expected X,Y or X,Y@P=V,Q=W (parameter columns, e.g. \
                 front_left_lower_leg,back_right_lower_leg@front_right_lower_leg=0.4)"
            )
        };
        let (axes, held) = match s.split_once('@') {
            Some((a, h)) => (a, Some(h)),
            None => (s, None),
        };
        let axes: Vec<&str> = axes.split(',').map(str::trim).collect();
        let [x, y] = axes[..] else {
            return Err(expected());
        };
        if x.is_empty() || y.is_empty() || x == y {
            return Err(expected());
        }
        let held = match held {
            None => Vec::new(),
            Some(h) => h
                .split(',')
                .map(|kv| {
                    let (k, v) = kv.split_once('=').ok_or_else(expected)?;
                    let v: f64 = v.trim().parse().map_err(|_| expected())?;
                    if k.trim().is_empty() || !v.is_finite() {
                        return Err(expected());
                    }
                    Ok((k.trim().to_string(), v))
                })
                .collect::<Result<_, _>>()?,
        };
        Ok(SliceSpec {
            x: x.to_string(),
            y: y.to_string(),
            held,
        })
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
    /// How many runs the fitness-trend figure shows (default 3, the lowest seeds).
    pub trend_runs: usize,
    /// Fail on a malformed run directory instead of skipping it with a note (default false).
    pub strict: bool,
    /// The slice of body sets of more than two varying parameters drawn as a heatmap
    /// (default: chosen per set, see `docs/fidelity.md`).
    pub slice: Option<SliceSpec>,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            score: Score::Nearest,
            handled: None,
            heatmap_stat: HeatmapStat::Median,
            trend_runs: 3,
            strict: false,
            slice: None,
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

/// The numbers one run contributes, for the chosen score and threshold.
#[derive(Clone, Debug)]
pub(crate) struct RunMetrics {
    /// The run directory relative to the report's input (its id in the tables).
    pub id: String,
    pub run: Run,
    /// Mean fitness (−reward) on default, local, global, over the morphologies whose score
    /// is finite.
    pub fitness: [Option<f64>; 3],
    /// Morphologies per set whose score was not finite (an unstable episode scores −∞):
    /// left out of `fitness`, counted here and reported apart.
    pub left_out: [usize; 3],
    /// Global morphologies with reward ≥ threshold.
    pub handled: Option<usize>,
    /// Global-set (i, j, fitness).
    pub global_cells: Vec<(usize, usize, f64)>,
    /// The level a morphology counts as handled well at.
    pub threshold: f64,
    /// The run's configuration in its normal form without `run.seed`
    /// ([`config::ExperimentConfig::seedless`]): what runs are pooled by.
    pub seedless: serde_json::Value,
    /// The body sets it was scored on, by name.
    pub body_sets: Vec<bodysets::BodySetMetrics>,
    /// Its learning bodies, for a run learned on a body set.
    pub learning: Option<config::bodies::LearningBodies>,
}

impl RunMetrics {
    fn new(
        id: String,
        run: Run,
        config: &ExperimentConfig,
        seedless: serde_json::Value,
        opts: &ReportOptions,
    ) -> Self {
        let threshold = opts
            .handled
            .unwrap_or_else(|| run.manifest.task.info().threshold);
        let mut fitness = [None; 3];
        let mut left_out = [0; 3];
        for k in 0..3 {
            if let Some(rows) = &run.scores[k] {
                let v: Vec<f64> = rows.iter().map(|r| -opts.score.of(r)).collect();
                let finite: Vec<f64> = v.iter().copied().filter(|f| f.is_finite()).collect();
                left_out[k] = v.len() - finite.len();
                fitness[k] = stats::mean(&finite);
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
            .filter(|c| c.2.is_finite())
            .collect();
        let body_sets = run
            .body_sets
            .iter()
            .map(|s| bodysets::BodySetMetrics::new(run.manifest.task, s, opts.score, threshold))
            .collect();
        RunMetrics {
            id,
            run,
            fitness,
            left_out,
            handled,
            global_cells,
            threshold,
            seedless,
            body_sets,
            learning: config.bodies.clone(),
        }
    }
}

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
    let analysis = analysis::analyse(&groups, opts);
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

/// `dir` relative to `input`, as the tables name runs.
pub(crate) fn run_id(input: &Path, dir: &Path) -> String {
    dir.strip_prefix(input)
        .ok()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(dir)
        .display()
        .to_string()
}

/// Every finished run under `input`, with the chosen score and level.
pub(crate) fn load_runs(
    input: &Path,
    opts: &ReportOptions,
    plan: Option<&runfmt::StudyPlan<runfmt::ConfigDoc>>,
    summary: &mut Summary,
) -> Result<Vec<RunMetrics>, Error> {
    type Planned<'a> = (
        &'a [morph::SetKind],
        &'a [String],
        Result<ExperimentConfig, String>,
    );
    let planned: BTreeMap<PathBuf, Planned<'_>> = plan
        .map(|p| {
            p.runs
                .iter()
                .map(|r| {
                    let config =
                        run::normal_form(&r.config, &format!("run {} of the plan", r.index));
                    (
                        input.join(&r.dir),
                        (r.evaluate.as_slice(), r.evaluate_bodies.as_slice(), config),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    let mut out = Vec::new();
    for dir in run::find_run_dirs(input)? {
        let shown = run_id(input, &dir);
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
        // Runs are pooled by their configuration's normal form: one that this build cannot
        // read is never merged into a group, it is left out with the reason.
        let config = match run::normal_form(&run.manifest.config, "the configuration")
            .and_then(|c| c.seedless().map(|s| (c, s)).map_err(|e| e.to_string()))
        {
            Ok(c) => c,
            Err(e) => {
                let reason = format!(
                    "its configuration cannot be read by this build, so it is pooled with no \
                     group: {e}"
                );
                if opts.strict {
                    return Err(Error::Manifest {
                        path: dir.join(runfmt::paths::MANIFEST),
                        message: reason,
                    });
                }
                summary.skipped.push(Skipped {
                    what: shown,
                    reason,
                });
                continue;
            }
        };
        if let Some((sets, bodies, planned)) = planned.get(&dir) {
            let differs = match planned {
                Ok(p) => (*p != config.0).then(|| {
                    "holds a run of another configuration than the plan's slot (copied in from \
                     elsewhere?): left out"
                        .to_string()
                }),
                Err(e) => Some(format!(
                    "the plan's configuration of this slot cannot be read by this build: {e}; \
                     left out"
                )),
            };
            if let Some(reason) = differs {
                summary.skipped.push(Skipped {
                    what: shown,
                    reason,
                });
                continue;
            }
            let mut missing: Vec<String> = sets
                .iter()
                .filter(|s| !dir.join(config.0.scores_file(**s)).is_file())
                .map(|s| {
                    if config.0.bodies.is_some() {
                        format!("bodies-{s}")
                    } else {
                        s.to_string()
                    }
                })
                .collect();
            missing.extend(
                bodies
                    .iter()
                    .filter(|b| !dir.join(runfmt::paths::body_scores(b, false)).is_file())
                    .map(|b| format!("bodies-{b}")),
            );
            if !missing.is_empty() {
                summary.skipped.push(Skipped {
                    what: shown,
                    reason: format!("evolved, not yet scored on {}", missing.join(", ")),
                });
                continue;
            }
        }
        for n in &run.notes {
            summary.skipped.push(Skipped {
                what: shown.clone(),
                reason: n.clone(),
            });
        }
        out.push(RunMetrics::new(shown, run, &config.0, config.1, opts));
    }
    Ok(out)
}

fn progress(plan: &runfmt::StudyPlan<runfmt::ConfigDoc>, runs: &[RunMetrics]) -> StudyProgress {
    let done: std::collections::HashSet<&str> = runs.iter().map(|r| r.id.as_str()).collect();
    let mut p = StudyProgress {
        planned: plan.runs.len(),
        ..StudyProgress::default()
    };
    for r in &plan.runs {
        let id = run_id(Path::new(""), Path::new(&r.dir));
        let inside = done.contains(id.as_str());
        p.reported += usize::from(inside);
        match p.groups.last_mut() {
            Some((g, n, k)) if *g == r.group => {
                *n += 1;
                *k += usize::from(inside);
            }
            _ => p.groups.push((r.group.clone(), 1, usize::from(inside))),
        }
    }
    p
}
