//! Layer 0 (base): reading one run directory (`docs/run-format.md`).

use std::fs;
use std::path::{Path, PathBuf};

use morph::SetKind;
use runfmt::ConfigDoc;

use crate::error::Error;

/// The manifest as the report reads it: the configuration as a document (to group and compare
/// runs by), everything else typed.
pub type Manifest = runfmt::Manifest<ConfigDoc>;

pub use runfmt::{ClustersFile, GenerationRow, ScoreRow};

/// The test sets the report reads (`eval/{default,local,global}-scores.csv`).
pub const EVAL_SETS: [SetKind; 3] = SetKind::TEST_SETS;

/// Everything read from one run directory.
#[derive(Clone, Debug)]
pub struct Run {
    /// The run directory.
    pub dir: PathBuf,
    /// Its manifest.
    pub manifest: Manifest,
    /// `generations.csv` (empty when the file is missing; see `notes`).
    pub generations: Vec<GenerationRow>,
    /// `clusters.json`, if present.
    pub clusters: Option<ClustersFile>,
    /// Score rows of `default`, `local`, `global` (in [`EVAL_SETS`] order), `None` when the
    /// file is missing (always, for a run learned on a body set: it has no grid sets).
    pub scores: [Option<Vec<ScoreRow>>; 3],
    /// Its scores on body sets (`eval/bodies-NAME-scores.csv`, by name): for a run learned
    /// on a body set its `learning` and `default` sets among them.
    pub body_sets: Vec<runfmt::BodyScores>,
    /// Files that were missing.
    pub notes: Vec<String>,
}

impl Run {
    /// Whether the run learned on a body set (its configuration has `bodies`) instead of the
    /// paper's grid.
    pub fn learned_on_bodies(&self) -> bool {
        self.manifest
            .config
            .0
            .get("bodies")
            .is_some_and(|b| !b.is_null())
    }

    /// The schedule name.
    pub fn schedule(&self) -> &'static str {
        self.manifest.schedule.name()
    }

    /// Number of clusters: `clusters.json`, else the manifest summary.
    pub fn cluster_count(&self) -> Option<usize> {
        self.clusters
            .as_ref()
            .map(|c| c.clusters.len())
            .or_else(|| self.manifest.summary.as_ref().map(|s| s.clusters))
    }

    /// Total generations: the manifest summary, else the last row of `generations.csv`.
    pub fn total_generations(&self) -> Option<u64> {
        self.manifest
            .summary
            .as_ref()
            .map(|s| s.generations as u64)
            .or_else(|| self.generations.last().map(|g| g.generation as u64))
    }

    /// Total evaluations: the manifest summary, else the last row of `generations.csv`.
    pub fn total_evaluations(&self) -> Option<u64> {
        self.manifest
            .summary
            .as_ref()
            .map(|s| s.evaluations)
            .or_else(|| self.generations.last().map(|g| g.evaluations))
    }
}

/// A stored configuration (a manifest's or a plan's) read into its typed normal form: the
/// task's defaults filled in, other tasks' options checked and dropped
/// ([`config::ExperimentConfig::from_value`]); `what` names it in the error.
///
/// # Errors
/// Why the configuration cannot be read by this build, as text.
pub fn normal_form(config: &ConfigDoc, what: &str) -> Result<config::ExperimentConfig, String> {
    config::ExperimentConfig::from_value(config.0.clone(), None, what).map_err(|e| e.to_string())
}

/// Read `dir/manifest.json`.
///
/// # Errors
/// [`Error::Files`] naming the file and the problem.
pub fn read_manifest(dir: &Path) -> Result<Manifest, Error> {
    Ok(config::run_files::read_manifest_doc(dir)?)
}

/// Read a whole run directory. Missing data files are noted in [`Run::notes`], not errors.
///
/// # Errors
/// The manifest is missing or malformed, or a present file is malformed (naming the file and
/// the line).
pub fn read_run(dir: &Path) -> Result<Run, Error> {
    read_run_with(dir, read_manifest(dir)?)
}

/// [`read_run`] for a manifest already read.
///
/// # Errors
/// A present data file is malformed (naming the file and the line).
pub fn read_run_with(dir: &Path, manifest: Manifest) -> Result<Run, Error> {
    let mut notes = Vec::new();
    let generations = match runfmt::read_generations(dir, manifest.task) {
        Ok(g) => g,
        Err(e) if e.is_missing() => {
            notes.push("generations.csv missing".to_string());
            Vec::new()
        }
        Err(e) => return Err(e.into()),
    };
    let cl_path = dir.join(runfmt::paths::CLUSTERS);
    let clusters = if cl_path.is_file() {
        // Every cell checked against the learning set (a configuration this build cannot
        // read is left out of every group, with its reason, where runs are pooled).
        match config::run_files::typed(dir, &manifest) {
            Ok(typed) => Some(config::run_files::read_clusters(dir, &typed)?),
            Err(_) => Some(ClustersFile::read(dir)?),
        }
    } else {
        notes.push("clusters.json missing".to_string());
        None
    };
    let mut scores: [Option<Vec<ScoreRow>>; 3] = [None, None, None];
    let on_bodies = manifest
        .config
        .0
        .get("bodies")
        .is_some_and(|b| !b.is_null());
    // A run learned on a body set has no grid sets: its named sets are body sets.
    for (slot, set) in scores.iter_mut().zip(EVAL_SETS).filter(|_| !on_bodies) {
        let p = dir.join(runfmt::paths::scores(set, false));
        if p.is_file() {
            let rows: Vec<ScoreRow> = runfmt::read_set_csv(&p, manifest.task)?;
            // One row per morphology: a repeated cell would be averaged in twice.
            let mut seen = std::collections::HashSet::new();
            for (k, r) in rows.iter().enumerate() {
                if !seen.insert((r.i, r.j)) {
                    return Err(Error::Table {
                        path: p.clone(),
                        message: format!(
                            "line {}: cell ({}, {}) a second time (each morphology has one row)",
                            k + 2,
                            r.i,
                            r.j
                        ),
                    });
                }
            }
            *slot = Some(rows);
        } else {
            notes.push(format!("eval/{set}-scores.csv missing"));
        }
    }
    let mut body_sets = Vec::new();
    for name in runfmt::body_set_names(dir)? {
        body_sets.push(runfmt::read_body_scores(dir, &name, manifest.task)?);
    }
    if on_bodies && body_sets.is_empty() {
        notes.push(
            "learned on a body set, but has no body-set scores (eval/bodies-*-scores.csv): \
             score it with `generalist evaluate RUN --set learning,default`"
                .to_string(),
        );
    }
    Ok(Run {
        dir: dir.to_path_buf(),
        manifest,
        generations,
        clusters,
        scores,
        body_sets,
        notes,
    })
}

/// Every directory under `root` (itself included) that holds a `manifest.json`, sorted.
/// Run directories are not descended into, and symbolic links below `root` are not followed:
/// a report reads only what is inside the directory it was given.
///
/// # Errors
/// [`Error::Io`] when a directory cannot be listed.
pub fn find_run_dirs(root: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        if d.join("manifest.json").is_file() {
            out.push(d);
            continue;
        }
        let entries = fs::read_dir(&d).map_err(|e| Error::io(&d, e))?;
        for e in entries {
            let e = e.map_err(|e| Error::io(&d, e))?;
            let p = e.path();
            let real_dir = e.file_type().is_ok_and(|t| t.is_dir() && !t.is_symlink());
            if real_dir {
                stack.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}
