//! Layer 2 (tables): the tidy tables (`runs.csv`, `scores.csv`, `body-sets.csv`) and their CSV.
//!
//! Tidy tables written beside the report: `runs.csv` (one row per run), `scores.csv` (one row
//! per run × set × morphology) and the data behind every figure. Plain CSV: a header line, comma
//! separated, fields quoted only when they must be, `.` decimals, empty for a missing value,
//! `inf`/`-inf` for infinite rewards — one `pandas.read_csv` reads each. Columns with the same
//! meaning have the same name in every file (`run`, `group`, `set`, `i`, `j`, …).

use std::path::{Path, PathBuf};

use registry::Task;

use crate::error::Error;
use crate::options::Score;
use crate::runs::groups::Group;
use crate::runs::metrics::RunMetrics;
use crate::tables::bodies::Labels;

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

/// `runs.csv`: one row per run; with `bodies` (a run learned on a body set or scored on one
/// is in the report) also the learning set's body space and source, and how many body sets
/// the run was scored on.
pub(crate) fn runs_table(groups: &[Group], score: Score, bodies: bool) -> Table {
    let mut columns = vec![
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
        "stop",
    ];
    if bodies {
        columns.extend(["space", "learning_bodies", "body_sets"]);
    }
    let mut t = Table::new(&columns);
    for g in groups {
        for m in &g.runs {
            let man = &m.run.manifest;
            let reward = |k: usize| optf(m.fitness[k].map(|f| -f));
            let mut row = vec![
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
                // Why the run ended (`summary.stop.reason`; empty where not recorded).
                man.summary
                    .as_ref()
                    .and_then(|s| s.stop)
                    .map_or_else(String::new, |s| s.reason.name().into()),
            ];
            if bodies {
                let (space, learning) = match &m.learning {
                    Some(l) => (
                        l.space.clone(),
                        crate::runs::groups::show_at(&g.config, "bodies"),
                    ),
                    None => (registry::PAPER.to_string(), String::new()),
                };
                row.extend([space, learning, m.body_sets.len().to_string()]);
            }
            t.push(row);
        }
    }
    t
}

/// `body-sets.csv`: one row per run × body set: the set's label and space, its bodies, the
/// run's mean reward on it (score `score`), bodies handled well and bodies left out.
pub(crate) fn body_sets_table(groups: &[Group], labels: &Labels, score: Score) -> Table {
    let mut t = Table::new(&[
        "run",
        "task",
        "group",
        "seed",
        "set",
        "space",
        "bodies",
        "score",
        "reward",
        "handled_level",
        "handled_well",
        "unstable",
    ]);
    for g in groups {
        for m in &g.runs {
            for b in &m.body_sets {
                t.push(vec![
                    m.id.clone(),
                    g.task.name().into(),
                    g.id.clone(),
                    m.run.manifest.seed.to_string(),
                    labels.of(g.task, &b.key),
                    g.task.info().spaces[b.space].name.to_string(),
                    b.bodies.len().to_string(),
                    score.name().into(),
                    optf(b.mean.map(|f| -f)),
                    num(m.threshold),
                    b.handled.to_string(),
                    b.left_out.to_string(),
                ]);
            }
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

/// The body-parameter columns of `tasks`, in registry order, without repeats: every task's
/// paper parameters, then (with `spaces`) the other parameters of every space in `spaces`.
fn param_columns(tasks: &[Task], spaces: &[(Task, usize)]) -> Vec<String> {
    let mut cols: Vec<String> = Vec::new();
    let mut add = |name: String| {
        if !cols.contains(&name) {
            cols.push(name);
        }
    };
    for &t in tasks {
        for p in t.info().params() {
            add(p.column_with_unit());
        }
    }
    for &(t, s) in spaces {
        for p in t.info().spaces[s].params {
            add(p.column_with_unit());
        }
    }
    cols
}

/// `scores.csv`: one row per run × set × morphology, with the run's seed and the three scores.
/// A body set's rows name the set (`bodies-NAME`), its body's row as `i` (`j` empty) and its
/// values under the registry's column names of its space; when there are such rows, a
/// `space` column says each row's body space and the columns of the spaces beyond the paper's
/// follow the paper's (a report without them has exactly the paper's columns).
pub(crate) fn scores_table(groups: &[Group], labels: &Labels) -> Table {
    let mut tasks: Vec<Task> = groups.iter().map(|g| g.task).collect();
    tasks.dedup();
    let mut spaces: Vec<(Task, usize)> = groups
        .iter()
        .flat_map(|g| {
            g.runs
                .iter()
                .flat_map(move |m| m.body_sets.iter().map(move |b| (g.task, b.space)))
        })
        .collect();
    spaces.sort();
    spaces.dedup();
    let bodies = !spaces.is_empty();
    let params = param_columns(&tasks, &spaces);
    let mut header: Vec<String> = ["run", "task", "group", "seed", "set"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    if bodies {
        header.push("space".into());
    }
    header.extend(["i", "j"].map(String::from));
    header.extend(params.iter().cloned());
    header.extend(["first", "nearest", "best"].map(String::from));
    let mut t = Table::new(&header);
    for g in groups {
        let info = g.task.info();
        let mine = info.params().map(|p| p.column_with_unit());
        for m in &g.runs {
            let head = |set: String| {
                let row = vec![
                    m.id.clone(),
                    g.task.name().into(),
                    g.id.clone(),
                    m.run.manifest.seed.to_string(),
                    set,
                ];
                row
            };
            for rows in m.run.scores.iter().flatten() {
                for r in rows {
                    let mut row = head(r.set.name().into());
                    if bodies {
                        row.push(registry::PAPER.into());
                    }
                    row.extend([r.i.to_string(), r.j.to_string()]);
                    for name in &params {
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
            for (b, s) in m.body_sets.iter().zip(&m.run.body_sets) {
                let space = &info.spaces[b.space];
                let columns: Vec<String> =
                    space.params.iter().map(|p| p.column_with_unit()).collect();
                for r in &s.rows {
                    let mut row = head(labels.of(g.task, &b.key));
                    row.extend([space.name.to_string(), r.body.to_string(), String::new()]);
                    for name in &params {
                        row.push(
                            columns
                                .iter()
                                .position(|c| c == name)
                                .map_or_else(String::new, |k| num(r.values[k])),
                        );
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
