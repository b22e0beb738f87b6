//! Tidy tables written beside the report: `runs.csv` (one row per run), `scores.csv` (one row
//! per run × set × morphology) and the data behind every figure. Plain CSV: a header line, comma
//! separated, fields quoted only when they must be, `.` decimals, empty for a missing value,
//! `inf`/`-inf` for infinite rewards — one `pandas.read_csv` reads each. Columns with the same
//! meaning have the same name in every file (`run`, `group`, `set`, `i`, `j`, …).

use std::path::{Path, PathBuf};

use registry::Task;

use crate::groups::Group;
use crate::{Error, RunMetrics, Score};

/// A table with named columns.
#[derive(Clone, Debug, Default)]
pub(crate) struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    pub fn new<S: AsRef<str>>(columns: &[S]) -> Self {
        Table {
            header: columns.iter().map(|c| c.as_ref().to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Append a row (as many fields as columns).
    pub fn push(&mut self, row: Vec<String>) {
        debug_assert_eq!(row.len(), self.header.len());
        self.rows.push(row);
    }

    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Write it to `path`.
    pub fn write(&self, path: &Path) -> Result<PathBuf, Error> {
        let bad = |message: String| Error::Table {
            path: path.to_path_buf(),
            message,
        };
        let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
        w.write_record(&self.header)
            .map_err(|e| bad(e.to_string()))?;
        for r in &self.rows {
            w.write_record(r).map_err(|e| bad(e.to_string()))?;
        }
        let bytes = w.into_inner().map_err(|e| bad(e.to_string()))?;
        runfmt::atomic::write_atomic(path, &bytes).map_err(|e| Error::Table {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Ok(path.to_path_buf())
    }
}

/// A number as CSV text: Rust's shortest round-trip form, `inf`/`-inf`, empty for NaN.
pub(crate) fn num(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.to_string()
    } else {
        format!("{v}")
    }
}

/// An optional number (empty when absent).
pub(crate) fn opt<T: ToString>(v: Option<T>) -> String {
    v.map_or_else(String::new, |v| v.to_string())
}

/// An optional float (empty when absent).
pub(crate) fn optf(v: Option<f64>) -> String {
    v.map_or_else(String::new, num)
}

/// `runs.csv`: one row per run.
pub(crate) fn runs_table(groups: &[Group], score: Score) -> Table {
    let mut t = Table::new(&[
        "run",
        "task",
        "group",
        "config_hash",
        "algo",
        "schedule",
        "set_size",
        "seed",
        "stop_at_threshold",
        "max_evaluations",
        "threshold",
        "clusters",
        "generations",
        "evaluations",
        "score",
        "default_reward",
        "local_reward",
        "global_reward",
        "handled_level",
        "handled_well",
        "global_cells",
        "default_unstable",
        "local_unstable",
        "global_unstable",
    ]);
    for g in groups {
        for m in &g.runs {
            let man = &m.run.manifest;
            let reward = |k: usize| optf(m.fitness[k].map(|f| -f));
            t.push(vec![
                m.id.clone(),
                g.task.name().into(),
                g.id.clone(),
                g.hash.clone(),
                g.algo.name().into(),
                schedule_name(g),
                g.set_size.to_string(),
                man.seed.to_string(),
                g.stop_at_threshold.to_string(),
                opt(g.max_evaluations),
                num(man.threshold),
                opt(m.run.cluster_count()),
                opt(m.run.total_generations()),
                opt(m.run.total_evaluations()),
                score.name().into(),
                reward(0),
                reward(1),
                reward(2),
                num(m.threshold),
                opt(m.handled),
                opt(m.run.scores[2].as_ref().map(Vec::len)),
                m.left_out[0].to_string(),
                m.left_out[1].to_string(),
                m.left_out[2].to_string(),
            ]);
        }
    }
    t
}

/// The schedule column: empty for the baseline, which has none.
pub(crate) fn schedule_name(g: &Group) -> String {
    match g.algo {
        evo::Algo::Baseline => String::new(),
        evo::Algo::Generalist => g.schedule.name().into(),
    }
}

/// The body-parameter columns of `tasks`, in registry order, without repeats.
fn param_columns(tasks: &[Task]) -> Vec<(Task, usize, String)> {
    let mut cols: Vec<(Task, usize, String)> = Vec::new();
    for &t in tasks {
        for (k, p) in t.info().params().iter().enumerate() {
            let name = p.column_with_unit();
            if !cols.iter().any(|c| c.2 == name) {
                cols.push((t, k, name));
            }
        }
    }
    cols
}

/// `scores.csv`: one row per run × set × morphology, with the run's seed and the three scores.
pub(crate) fn scores_table(groups: &[Group]) -> Table {
    let mut tasks: Vec<Task> = groups.iter().map(|g| g.task).collect();
    tasks.dedup();
    let params = param_columns(&tasks);
    let mut header: Vec<String> = ["run", "task", "group", "seed", "set", "i", "j"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    header.extend(params.iter().map(|p| p.2.clone()));
    header.extend(["first", "nearest", "best"].map(String::from));
    let mut t = Table::new(&header);
    for g in groups {
        let mine = g.task.info().params().map(|p| p.column_with_unit());
        for m in &g.runs {
            for rows in m.run.scores.iter().flatten() {
                for r in rows {
                    let mut row = vec![
                        m.id.clone(),
                        g.task.name().into(),
                        g.id.clone(),
                        m.run.manifest.seed.to_string(),
                        r.set.name().into(),
                        r.i.to_string(),
                        r.j.to_string(),
                    ];
                    for (_, _, name) in &params {
                        row.push(if *name == mine[0] {
                            num(r.p1)
                        } else if *name == mine[1] {
                            num(r.p2)
                        } else {
                            String::new()
                        });
                    }
                    row.extend([num(r.first), num(r.nearest), num(r.best)]);
                    t.push(row);
                }
            }
        }
    }
    t
}

/// The per-run columns every figure table starts with.
pub(crate) const RUN_COLUMNS: [&str; 4] = ["run", "group", "set_size", "seed"];

/// The values of [`RUN_COLUMNS`] for one run.
pub(crate) fn run_fields(g: &Group, m: &RunMetrics) -> Vec<String> {
    vec![
        m.id.clone(),
        g.id.clone(),
        g.set_size.to_string(),
        m.run.manifest.seed.to_string(),
    ]
}
