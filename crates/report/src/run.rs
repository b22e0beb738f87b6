//! Reading one run directory (`docs/run-format.md`).

use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};

use morph::{GridSpec, Task};
use serde::Deserialize;

use crate::Error;

/// `manifest.json`: the fields the report uses (all others are ignored).
#[derive(Clone, Debug, Deserialize)]
pub struct Manifest {
    /// `"done"` for a finished run, `"running"` while in progress.
    pub status: String,
    /// The task.
    pub task: Task,
    /// `generalist` or `baseline`.
    pub algo: String,
    /// The training schedule (`incremental`, `random`, `walk1`, `walk5`); may be absent or null
    /// for the baseline.
    #[serde(default)]
    pub schedule: Option<String>,
    /// Number of learning morphologies |M|.
    pub set_size: usize,
    /// The run's seed.
    #[serde(default)]
    pub seed: u64,
    /// Reward at which a morphology counts as handled well.
    pub threshold: f64,
    /// The morphology grid.
    pub grid: GridSpec,
    /// Totals, present once the run is done.
    #[serde(default)]
    pub summary: Option<ManifestSummary>,
}

/// The `summary` object of a finished run's manifest.
#[derive(Clone, Debug, Default, Deserialize)]
pub struct ManifestSummary {
    /// Number of clusters (controllers) of the ensemble.
    #[serde(default)]
    pub clusters: Option<usize>,
    /// Generations over all clusters.
    #[serde(default)]
    pub generations: Option<u64>,
    /// Episodes run over the whole run.
    #[serde(default)]
    pub evaluations: Option<u64>,
    /// Mean reward of the first cluster's controller on M.
    #[serde(default)]
    pub generalist_mean: Option<f64>,
}

/// One row of `generations.csv` (the columns the report uses).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GenerationRow {
    /// Generation number, from 1, counted across clusters.
    pub generation: u64,
    /// 0-based cluster index.
    pub cluster: usize,
    /// Best reward of the population.
    pub pop_best: f64,
    /// Mean reward of the population.
    pub pop_mean: f64,
    /// Mean reward of the stored generalist on the cluster's current M.
    pub generalist_mean: f64,
    /// Episodes run so far.
    pub evaluations: u64,
}

/// One cluster of `clusters.json`.
#[derive(Clone, Debug, Deserialize)]
pub struct ClusterInfo {
    /// 0-based cluster index.
    pub cluster: usize,
    /// Grid cells (i, j) this controller owns.
    #[serde(default)]
    pub morphologies: Vec<[usize; 2]>,
    /// Generations this cluster ran.
    #[serde(default)]
    pub generations: Option<u64>,
    /// Why the cluster stopped.
    #[serde(default)]
    pub stop: Option<String>,
}

/// `clusters.json`.
#[derive(Clone, Debug, Deserialize)]
pub struct Clusters {
    /// The ensemble's clusters.
    pub clusters: Vec<ClusterInfo>,
    /// Learning cells no controller owns.
    #[serde(default)]
    pub unassigned: Vec<[usize; 2]>,
}

/// One row of `eval/SET-scores.csv`: the ensemble's reward on one morphology, three ways.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScoreRow {
    /// Grid index along parameter 1.
    pub i: usize,
    /// Grid index along parameter 2.
    pub j: usize,
    /// Parameter 1.
    pub p1: f64,
    /// Parameter 2.
    pub p2: f64,
    /// Reward of the first cluster's controller.
    pub first: f64,
    /// Reward of the controller owning the nearest learning cell.
    pub nearest: f64,
    /// Best reward over the ensemble.
    pub best: f64,
}

/// The test sets the report reads (`eval/{default,local,global}-scores.csv`).
pub const EVAL_SETS: [&str; 3] = ["default", "local", "global"];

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
    pub clusters: Option<Clusters>,
    /// Score rows of `default`, `local`, `global` (in [`EVAL_SETS`] order), `None` when the
    /// file is missing.
    pub scores: [Option<Vec<ScoreRow>>; 3],
    /// Files that were missing.
    pub notes: Vec<String>,
}

impl Run {
    /// The schedule name (`incremental` when the manifest has none).
    pub fn schedule(&self) -> &str {
        self.manifest.schedule.as_deref().unwrap_or("incremental")
    }

    /// Number of clusters: `clusters.json`, else the manifest summary.
    pub fn cluster_count(&self) -> Option<usize> {
        self.clusters
            .as_ref()
            .map(|c| c.clusters.len())
            .or_else(|| self.manifest.summary.as_ref().and_then(|s| s.clusters))
    }

    /// Total generations: the manifest summary, else the last row of `generations.csv`.
    pub fn total_generations(&self) -> Option<u64> {
        self.manifest
            .summary
            .as_ref()
            .and_then(|s| s.generations)
            .or_else(|| self.generations.last().map(|g| g.generation))
    }

    /// Total evaluations: the manifest summary, else the last row of `generations.csv`.
    pub fn total_evaluations(&self) -> Option<u64> {
        self.manifest
            .summary
            .as_ref()
            .and_then(|s| s.evaluations)
            .or_else(|| self.generations.last().map(|g| g.evaluations))
    }
}

/// Read `dir/manifest.json`.
///
/// # Errors
/// [`Error::Io`] if it cannot be read, [`Error::Json`] if it does not parse.
pub fn read_manifest(dir: &Path) -> Result<Manifest, Error> {
    let path = dir.join("manifest.json");
    let text = fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    serde_json::from_str(&text).map_err(|source| Error::Json { path, source })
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
    let gen_path = dir.join("generations.csv");
    let generations = if gen_path.is_file() {
        read_generations(&gen_path)?
    } else {
        notes.push("generations.csv missing".to_string());
        Vec::new()
    };
    let cl_path = dir.join("clusters.json");
    let clusters = if cl_path.is_file() {
        let text = fs::read_to_string(&cl_path).map_err(|e| Error::io(&cl_path, e))?;
        Some(
            serde_json::from_str::<Clusters>(&text).map_err(|source| Error::Json {
                path: cl_path.clone(),
                source,
            })?,
        )
    } else {
        notes.push("clusters.json missing".to_string());
        None
    };
    let mut scores: [Option<Vec<ScoreRow>>; 3] = [None, None, None];
    for (slot, set) in scores.iter_mut().zip(EVAL_SETS) {
        let p = dir.join("eval").join(format!("{set}-scores.csv"));
        if p.is_file() {
            *slot = Some(read_scores(&p)?);
        } else {
            notes.push(format!("eval/{set}-scores.csv missing"));
        }
    }
    Ok(Run {
        dir: dir.to_path_buf(),
        manifest,
        generations,
        clusters,
        scores,
        notes,
    })
}

/// A parsed CSV file: header column positions and data rows with their line numbers.
struct Csv<'a> {
    path: &'a Path,
    columns: HashMap<String, usize>,
    rows: Vec<(usize, Vec<&'a str>)>,
}

impl<'a> Csv<'a> {
    fn parse(path: &'a Path, text: &'a str, required: &[&str]) -> Result<Self, Error> {
        let mut lines = text.lines().enumerate();
        let header = loop {
            match lines.next() {
                Some((_, l)) if l.trim().is_empty() => continue,
                Some((n, l)) => break (n + 1, l),
                None => {
                    return Err(Error::Csv {
                        path: path.to_path_buf(),
                        line: 1,
                        message: "empty file: no header".into(),
                    })
                }
            }
        };
        let names: Vec<&str> = header.1.split(',').map(str::trim).collect();
        let columns: HashMap<String, usize> = names
            .iter()
            .enumerate()
            .map(|(k, n)| (n.to_string(), k))
            .collect();
        for r in required {
            if !columns.contains_key(*r) {
                return Err(Error::Csv {
                    path: path.to_path_buf(),
                    line: header.0,
                    message: format!("header lacks column `{r}` (found `{}`)", header.1.trim()),
                });
            }
        }
        let mut rows = Vec::new();
        for (n, l) in lines {
            if l.trim().is_empty() {
                continue;
            }
            let fields: Vec<&str> = l.split(',').map(str::trim).collect();
            if fields.len() != names.len() {
                return Err(Error::Csv {
                    path: path.to_path_buf(),
                    line: n + 1,
                    message: format!(
                        "expected {} fields as in the header, found {}",
                        names.len(),
                        fields.len()
                    ),
                });
            }
            rows.push((n + 1, fields));
        }
        Ok(Csv {
            path,
            columns,
            rows,
        })
    }

    fn field(&self, row: &(usize, Vec<&'a str>), col: &str) -> Result<&'a str, Error> {
        self.columns
            .get(col)
            .and_then(|&k| row.1.get(k).copied())
            .ok_or_else(|| Error::Csv {
                path: self.path.to_path_buf(),
                line: row.0,
                message: format!("no column `{col}`"),
            })
    }

    fn num<T: std::str::FromStr>(
        &self,
        row: &(usize, Vec<&'a str>),
        col: &str,
    ) -> Result<T, Error> {
        let s = self.field(row, col)?;
        s.parse::<T>().map_err(|_| Error::Csv {
            path: self.path.to_path_buf(),
            line: row.0,
            message: format!("column `{col}`: cannot parse `{s}` as a number"),
        })
    }
}

/// Read `generations.csv`.
///
/// # Errors
/// [`Error::Io`], or [`Error::Csv`] naming the line of a malformed row.
pub fn read_generations(path: &Path) -> Result<Vec<GenerationRow>, Error> {
    let text = fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let cols = [
        "generation",
        "cluster",
        "pop_best",
        "pop_mean",
        "generalist_mean",
        "evaluations",
    ];
    let csv = Csv::parse(path, &text, &cols)?;
    csv.rows
        .iter()
        .map(|r| {
            Ok(GenerationRow {
                generation: csv.num(r, "generation")?,
                cluster: csv.num(r, "cluster")?,
                pop_best: csv.num(r, "pop_best")?,
                pop_mean: csv.num(r, "pop_mean")?,
                generalist_mean: csv.num(r, "generalist_mean")?,
                evaluations: csv.num(r, "evaluations")?,
            })
        })
        .collect()
}

/// Read `eval/SET-scores.csv`.
///
/// # Errors
/// [`Error::Io`], or [`Error::Csv`] naming the line of a malformed row.
pub fn read_scores(path: &Path) -> Result<Vec<ScoreRow>, Error> {
    let text = fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let cols = ["i", "j", "p1", "p2", "first", "nearest", "best"];
    let csv = Csv::parse(path, &text, &cols)?;
    csv.rows
        .iter()
        .map(|r| {
            Ok(ScoreRow {
                i: csv.num(r, "i")?,
                j: csv.num(r, "j")?,
                p1: csv.num(r, "p1")?,
                p2: csv.num(r, "p2")?,
                first: csv.num(r, "first")?,
                nearest: csv.num(r, "nearest")?,
                best: csv.num(r, "best")?,
            })
        })
        .collect()
}

/// Every directory under `root` (itself included) that holds a `manifest.json`, sorted.
/// Run directories are not descended into.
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
            if p.is_dir() {
                stack.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}
