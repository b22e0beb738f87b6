//! The CSV files: `generations.csv` (one row per generation), `eval/SET.csv` (one row per
//! controller × morphology) and `eval/SET-scores.csv` (one row per morphology), through the
//! `csv` crate with serde, so the header is the struct and renaming a column is one edit; the
//! evaluation tables name their body columns after the task ([`write_set_csv`]).

use std::fs;
use std::io::Write;
use std::path::Path;

use morph::SetKind;
use registry::Task;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::{atomic, paths, Error};

/// One row of `generations.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerationRow {
    /// Generation number, from 1, across clusters.
    pub generation: usize,
    /// 0-based cluster index.
    pub cluster: usize,
    /// Grid index (parameter 1) of the cell trained on; empty for the baseline.
    pub i: Option<usize>,
    /// Grid index (parameter 2) of the cell trained on; empty for the baseline.
    pub j: Option<usize>,
    /// Body parameter 1 of the cell trained on, in the task's units (written under its
    /// registry name, e.g. `pole_mass_kg`); empty for the baseline and in logs written before
    /// the column existed.
    #[serde(default)]
    pub p1: Option<f64>,
    /// Body parameter 2 of the cell trained on.
    #[serde(default)]
    pub p2: Option<f64>,
    /// Best reward of the population (baseline: of the per-individual means over M).
    pub pop_best: f64,
    /// Mean reward of the population.
    pub pop_mean: f64,
    /// Median reward of the population.
    pub pop_median: f64,
    /// Worst reward of the population.
    pub pop_worst: f64,
    /// Mean reward of the stored generalist on the cluster's current M.
    pub generalist_mean: f64,
    /// Population standard deviation of those rewards.
    pub generalist_std: f64,
    /// Best of those rewards.
    pub generalist_best: f64,
    /// Worst of those rewards.
    pub generalist_worst: f64,
    /// Episodes run so far in the whole run.
    pub evaluations: u64,
    /// Wall time since the run started, in milliseconds (the one column that is not
    /// reproducible).
    pub wall_ms: u64,
}

/// One row of `eval/SET.csv`: one controller on one morphology of the set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalRow {
    /// The set.
    pub set: SetKind,
    /// The controller's cluster.
    pub cluster: usize,
    /// Grid index along parameter 1.
    pub i: usize,
    /// Grid index along parameter 2.
    pub j: usize,
    /// Body parameter 1 (the task's units; written under its registry name, e.g.
    /// `pole_mass_kg`).
    pub p1: f64,
    /// Body parameter 2.
    pub p2: f64,
    /// Reward gathered (up to the step that went unstable, if one did).
    pub reward: f64,
    /// Steps run.
    pub steps: usize,
    /// The simulation went unstable (the episode scores −∞ in the ensemble's scores).
    pub unstable: bool,
}

/// One row of `eval/SET-scores.csv`: the ensemble's score on one morphology, three ways.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScoreRow {
    /// The set.
    pub set: SetKind,
    /// Grid index along parameter 1.
    pub i: usize,
    /// Grid index along parameter 2.
    pub j: usize,
    /// Body parameter 1 (written under its registry name, e.g. `pole_mass_kg`).
    pub p1: f64,
    /// Body parameter 2.
    pub p2: f64,
    /// Score of the first cluster's controller (−∞ if its episode was unstable).
    pub first: f64,
    /// Score of the controller owning the nearest learning cell.
    pub nearest: f64,
    /// Best score over the ensemble.
    pub best: f64,
    /// Which cluster `nearest` used.
    pub nearest_cluster: usize,
    /// How many of the ensemble's controllers went unstable on this body.
    pub unstable: usize,
}

/// Read a CSV file of `T` rows, naming the file and the line of any malformed row.
///
/// # Errors
/// [`Error::Missing`], [`Error::Io`], [`Error::Malformed`].
pub fn read_csv<T: DeserializeOwned>(path: &Path) -> Result<Vec<T>, Error> {
    read_rows(path, |h| Ok(h.clone()))
}

/// The rows of `path`, its header first passed through `header` (which gives the names the
/// fields of `T` are read under).
fn read_rows<T: DeserializeOwned>(
    path: &Path,
    header: impl FnOnce(&csv::StringRecord) -> Result<csv::StringRecord, String>,
) -> Result<Vec<T>, Error> {
    let bytes = atomic::read(path, "")?;
    read_rows_from(path, &bytes, header)
}

/// [`read_rows`] of `bytes`, the text of `path`.
fn read_rows_from<T: DeserializeOwned>(
    path: &Path,
    bytes: &[u8],
    header: impl FnOnce(&csv::StringRecord) -> Result<csv::StringRecord, String>,
) -> Result<Vec<T>, Error> {
    let mut rdr = csv::ReaderBuilder::new().from_reader(bytes);
    let written = rdr
        .headers()
        .map_err(|e| Error::malformed(path, format!("line 1: {e}")))?
        .clone();
    let fields = header(&written).map_err(|m| Error::malformed(path, format!("line 1: {m}")))?;
    rdr.set_headers(fields);
    let header = written;
    let mut rows = Vec::new();
    for (k, r) in rdr.deserialize::<T>().enumerate() {
        rows.push(r.map_err(|e| {
            let line = e.position().map_or(k as u64 + 2, |p| p.line());
            let message = match e.kind() {
                csv::ErrorKind::Deserialize { err, .. } => {
                    let column = err
                        .field()
                        .and_then(|f| header.get(f as usize))
                        .map_or_else(String::new, |c| format!(", column `{c}`"));
                    format!("line {line}{column}: {}", err.kind())
                }
                _ => format!("line {line}: {e}"),
            };
            Error::malformed(path, message)
        })?);
    }
    Ok(rows)
}

/// The columns of an evaluation table ([`EvalRow`], [`ScoreRow`]) that hold the body
/// parameters: the fields `p1`, `p2`, written under the task's registry names with units
/// (`pole_mass_kg`, `half_length_m`, …) — the names of the report's tables.
fn body_columns(task: Task) -> [String; 2] {
    task.info().params().map(|p| p.column_with_unit())
}

/// Write an evaluation table of `task` (`eval/SET.csv`, `eval/SET-scores.csv`) atomically, the
/// body parameters under their registry names.
///
/// # Errors
/// [`Error::Io`].
pub fn write_set_csv<T: Serialize>(path: &Path, task: Task, rows: &[T]) -> Result<(), Error> {
    atomic::write_atomic(path, &named_body_columns(&to_csv(path, rows)?, task))
}

/// CSV `text` with its header's generic body columns `p1`, `p2` renamed to `task`'s registry
/// names.
fn named_body_columns(text: &[u8], task: Task) -> Vec<u8> {
    let end = text
        .iter()
        .position(|&b| b == b'\n')
        .map_or(text.len(), |p| p + 1);
    let names = body_columns(task);
    let head = String::from_utf8_lossy(&text[..end]);
    let head: Vec<&str> = head
        .trim_end()
        .split(',')
        .map(|f| match f {
            "p1" => names[0].as_str(),
            "p2" => names[1].as_str(),
            f => f,
        })
        .collect();
    let mut out = head.join(",").into_bytes();
    out.push(b'\n');
    out.extend_from_slice(&text[end..]);
    out
}

/// Read an evaluation table of `task` written by [`write_set_csv`] (or with the generic body
/// columns `p1`, `p2`).
///
/// # Errors
/// [`Error::Missing`], [`Error::Io`], [`Error::Malformed`] (also for a table of another task).
pub fn read_set_csv<T: DeserializeOwned>(path: &Path, task: Task) -> Result<Vec<T>, Error> {
    let names = body_columns(task);
    read_rows(path, |h| {
        let generic = h.iter().any(|f| f == "p1" || f == "p2");
        if !generic && !names.iter().all(|n| h.iter().any(|f| f == n)) {
            return Err(format!(
                "expected the body columns `{}` and `{}` of {task}, found `{}`",
                names[0],
                names[1],
                h.iter().collect::<Vec<_>>().join(",")
            ));
        }
        body_fields(h, task)
    })
}

/// `rows` as CSV text with a header.
///
/// # Errors
/// [`Error::Invalid`] if a row cannot be written (never for this crate's types).
pub fn to_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<Vec<u8>, Error> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(true)
        .from_writer(Vec::new());
    for r in rows {
        w.serialize(r)
            .map_err(|e| Error::invalid(path, format!("cannot write a row: {e}")))?;
    }
    w.into_inner()
        .map_err(|e| Error::invalid(path, format!("cannot write: {e}")))
}

/// One field of a table whose columns are known only at run time (a body set's parameters).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Field {
    /// A count or index.
    Int(u64),
    /// A number, written as every other table writes it (`38.0`, `-inf`).
    Num(f64),
    /// A flag.
    Flag(bool),
}

/// Write a table of `header` and `rows` atomically, fields formatted as every typed table's.
///
/// # Errors
/// A row of another length than the header; the write failing.
pub fn write_table(path: &Path, header: &[String], rows: &[Vec<Field>]) -> Result<(), Error> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.write_record(header)
        .map_err(|e| Error::invalid(path, format!("cannot write the header: {e}")))?;
    for r in rows {
        if r.len() != header.len() {
            return Err(Error::invalid(
                path,
                format!("a row of {} fields under {} columns", r.len(), header.len()),
            ));
        }
        w.serialize(r)
            .map_err(|e| Error::invalid(path, format!("cannot write a row: {e}")))?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Error::invalid(path, format!("cannot write: {e}")))?;
    atomic::write_atomic(path, &bytes)
}

/// The header line of a `T` table (so an empty file still says what it holds).
fn header<T: Serialize + Default>(path: &Path) -> Result<Vec<u8>, Error> {
    let text = to_csv(path, &[T::default()])?;
    let end = text
        .iter()
        .position(|&b| b == b'\n')
        .map_or(text.len(), |p| p + 1);
    Ok(text[..end].to_vec())
}

/// Write a CSV file of `rows` atomically.
///
/// # Errors
/// [`Error::Io`].
pub fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<(), Error> {
    atomic::write_atomic(path, &to_csv(path, rows)?)
}

impl Default for GenerationRow {
    fn default() -> Self {
        GenerationRow {
            generation: 0,
            cluster: 0,
            i: None,
            j: None,
            p1: None,
            p2: None,
            pop_best: 0.0,
            pop_mean: 0.0,
            pop_median: 0.0,
            pop_worst: 0.0,
            generalist_mean: 0.0,
            generalist_std: 0.0,
            generalist_best: 0.0,
            generalist_worst: 0.0,
            evaluations: 0,
            wall_ms: 0,
        }
    }
}

/// `generations.csv` open for appending, one row per generation.
pub struct GenerationsLog {
    path: std::path::PathBuf,
    file: fs::File,
}

/// The header line of `generations.csv` of `task`.
fn generations_header(path: &Path, task: Task) -> Result<Vec<u8>, Error> {
    Ok(named_body_columns(&header::<GenerationRow>(path)?, task))
}

impl GenerationsLog {
    /// Start `RUN/generations.csv` of a run of `task` with its header only (replacing any).
    ///
    /// # Errors
    /// [`Error::Io`].
    pub fn create(run: &Path, task: Task) -> Result<Self, Error> {
        let path = run.join(paths::GENERATIONS);
        atomic::write_atomic(&path, &generations_header(&path, task)?)?;
        Self::open(path)
    }

    /// Reopen `RUN/generations.csv` of a resumed run of `task`, keeping exactly its first
    /// `keep` rows (those the checkpoint had seen); later rows belong to generations that
    /// will be run again. A log written before the body columns existed is rewritten with
    /// them (empty in its old rows).
    ///
    /// # Errors
    /// [`Error::Malformed`] if fewer than `keep` rows are there, [`Error::Io`].
    pub fn resume(run: &Path, keep: usize, task: Task) -> Result<Self, Error> {
        let path = run.join(paths::GENERATIONS);
        let bytes = match atomic::read(&path, "") {
            Ok(b) => b,
            Err(e) if e.is_missing() => Vec::new(),
            Err(e) => return Err(e),
        };
        // The header and the first `keep` rows; what follows (rows of generations that will
        // run again, or half a line written when the process died) is dropped unread.
        let mut end = 0;
        let mut lines = 0;
        while lines < keep + 1 {
            match bytes[end..].iter().position(|&b| b == b'\n') {
                Some(p) => {
                    end += p + 1;
                    lines += 1;
                }
                None => break,
            }
        }
        if lines < keep + 1 {
            return Err(Error::malformed(
                &path,
                format!(
                    "has {} complete rows but the checkpoint is at generation {keep}",
                    lines.saturating_sub(1)
                ),
            ));
        }
        let kept = &bytes[..end];
        let rows: Vec<GenerationRow> = read_rows_from(&path, kept, |h| body_fields(h, task))?;
        let mut text = generations_header(&path, task)?;
        let body_start = kept
            .iter()
            .position(|&b| b == b'\n')
            .map_or(kept.len(), |p| p + 1);
        if kept[..body_start] == text[..] {
            text.extend_from_slice(&kept[body_start..]);
        } else {
            // Another header (an older format): the kept rows under the new one.
            for r in &rows {
                text.extend_from_slice(&row_bytes(&path, r)?);
            }
        }
        atomic::write_atomic(&path, &text)?;
        Self::open(path)
    }

    fn open(path: std::path::PathBuf) -> Result<Self, Error> {
        let file = fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(|e| Error::io(&path, e))?;
        Ok(GenerationsLog { path, file })
    }

    /// Append a row.
    ///
    /// # Errors
    /// [`Error::Io`] (e.g. a full disk).
    pub fn append(&mut self, row: &GenerationRow) -> Result<(), Error> {
        let bytes = row_bytes(&self.path, row)?;
        self.file
            .write_all(&bytes)
            .map_err(|e| Error::io(&self.path, e))
    }

    /// Make what was appended durable (at checkpoints).
    ///
    /// # Errors
    /// [`Error::Io`].
    pub fn sync(&mut self) -> Result<(), Error> {
        self.file.flush().map_err(|e| Error::io(&self.path, e))?;
        self.file.sync_data().map_err(|e| Error::io(&self.path, e))
    }
}

/// One CSV line of `row`, without a header.
fn row_bytes<T: Serialize>(path: &Path, row: &T) -> Result<Vec<u8>, Error> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.serialize(row)
        .map_err(|e| Error::invalid(path, format!("cannot write a row: {e}")))?;
    w.into_inner()
        .map_err(|e| Error::invalid(path, format!("cannot write: {e}")))
}

/// The header `h` of a table with `task`'s named body columns, under the field names `p1`,
/// `p2`; a header without them (a log written before they existed) reads as it is.
fn body_fields(h: &csv::StringRecord, task: Task) -> Result<csv::StringRecord, String> {
    let names = body_columns(task);
    Ok(h.iter()
        .map(|f| match f {
            f if f == names[0] => "p1",
            f if f == names[1] => "p2",
            f => f,
        })
        .collect())
}

/// Read `RUN/generations.csv` of a run of `task`.
///
/// # Errors
/// As [`read_csv`].
pub fn read_generations(run: &Path, task: Task) -> Result<Vec<GenerationRow>, Error> {
    let path = run.join(paths::GENERATIONS);
    let bytes = atomic::read(&path, "")?;
    read_rows_from(&path, &bytes, |h| body_fields(h, task))
}
