//! Studies from Python: plan one (`generalist study plan`), run its runs (`study run`), read
//! their state (`study status`) and report it (`generalist report`), each through the same
//! library calls as the command line, so a plan made here is the one the CLI would make.

use std::path::PathBuf;
use std::str::FromStr;
use std::time::Duration;

use config::NamedBodies;
use experiment::evolve::EvolveOptions;
use experiment::study::{self, PlanSpec, Select, StudyRunOptions};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::envs::task_of;
use crate::errors::{experiment as exp_err, run as report_err, value};
use crate::runs::{choice as parsed, num_of as num, overrides_of};
use crate::signals::interruptible;

/// Named body sets (`learn=`, `eval_bodies=`): a dict of `NAME` (or `NAME@SPACE`) to a CSV
/// file, `"lattice:AXES"`, `"sample:SPEC"` or a list of bodies, each as `--learn NAME=…`
/// reads it; the space `space` unless the name gives one.
fn named_sets(
    key: &str,
    sets: &Bound<'_, PyAny>,
    space: &str,
) -> PyResult<Vec<(String, String, morph::Selection)>> {
    let sets = sets.cast::<PyDict>().map_err(|_| {
        value(format!(
            "`{key}` takes a dict of set names to bodies (a CSV file, \"lattice:AXES\", \
             \"sample:SPEC\" or a list of bodies)"
        ))
    })?;
    let mut out = Vec::new();
    for (k, v) in sets.iter() {
        let head: String = k
            .extract()
            .map_err(|_| value(format!("`{key}`: a set's name must be text, not {k}")))?;
        let named = match v.extract::<Vec<Vec<f64>>>() {
            Ok(rows) => NamedBodies::named(&head, morph::Selection::List(rows)).map_err(value)?,
            Err(_) => {
                let spec: String = v.extract().map_err(|_| {
                    value(format!(
                        "`{key}[{head:?}]` takes a CSV file, \"lattice:AXES\", \"sample:SPEC\" or a \
                         list of bodies, not {v}"
                    ))
                })?;
                NamedBodies::from_str(&format!("{head}={spec}")).map_err(value)?
            }
        };
        out.push((
            named.name,
            named.space.unwrap_or_else(|| space.to_string()),
            named.selection,
        ));
    }
    Ok(out)
}

/// Plan the study `plan` describes (`budget`, `runs`, `generations`, `sizes`, `algo`,
/// `schedule`, `only`, `evaluate`, `learn`, `eval_bodies`, `space`, `variant`, `flat`,
/// `compare_evaluations`, `schedule_generations`, `schedule_fixed_budget`,
/// `compare_threshold_stop`, `config`) with `extra` evolve options for every run (as
/// `generalist.evolve`'s keywords; `seed` is the first run's) into `out/study.json`, or only
/// describe it (`dry_run`). Returns `out`, `task`, `budget`, `runs`, `groups` (one line each)
/// and `warnings`.
#[pyfunction]
#[pyo3(signature = (out, task, plan, extra, dry_run = false))]
pub(crate) fn study_plan<'py>(
    py: Python<'py>,
    out: PathBuf,
    task: String,
    plan: &Bound<'py, PyDict>,
    extra: &Bound<'py, PyDict>,
    dry_run: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let task = task_of(&task)?;
    let space: String = match plan.get_item("space")? {
        Some(s) if !s.is_none() => s.extract()?,
        _ => registry::PAPER.to_string(),
    };
    let mut overrides = overrides_of(extra)?;
    overrides.task = Some(task);
    let (overrides, seed) = study::extra_flags(task, overrides).map_err(|e| exp_err(e.into()))?;
    let mut spec = PlanSpec {
        overrides,
        first_seed: seed.unwrap_or(study::FIRST_SEED),
        ..PlanSpec::default()
    };
    for (k, v) in plan.iter() {
        let key: String = k.extract()?;
        if v.is_none() {
            continue;
        }
        match key.as_str() {
            "space" => {}
            "budget" => spec.budget = parsed(&key, &v)?,
            "runs" => spec.runs = Some(num(&key, &v)?),
            "generations" => spec.generations = Some(num(&key, &v)?),
            "sizes" => spec.sizes = Some(num(&key, &v)?),
            "algo" => spec.algo = Some(parsed(&key, &v)?),
            "schedule" => spec.schedule = Some(parsed(&key, &v)?),
            "only" => {
                let names: Vec<String> = num(&key, &v)?;
                spec.only = Some(
                    names
                        .iter()
                        .map(|n| n.parse().map_err(|e| value(format!("`only`: {e}"))))
                        .collect::<PyResult<_>>()?,
                );
            }
            "evaluate" => {
                let names: Vec<String> = num(&key, &v)?;
                spec.evaluate = Some(study::sets_to_score(&names).map_err(exp_err)?);
            }
            "learn" => spec.learn = named_sets(&key, &v, &space)?,
            "eval_bodies" => spec.eval_bodies = named_sets(&key, &v, &space)?,
            "variant" => spec.variant = Some(parsed(&key, &v)?),
            "flat" => spec.flat = num(&key, &v)?,
            "compare_evaluations" => spec.compare_evaluations = Some(num(&key, &v)?),
            "schedule_generations" => spec.schedule_generations = Some(num(&key, &v)?),
            "schedule_fixed_budget" => spec.schedule_fixed_budget = num(&key, &v)?,
            "compare_threshold_stop" => spec.compare_threshold_stop = num(&key, &v)?,
            "config" => spec.config_file = Some(num(&key, &v)?),
            other => {
                return Err(value(format!(
                    "unknown plan option `{other}`: give the flags of `generalist study plan \
                     --help` with `_` for `-`"
                )))
            }
        }
    }
    let planned =
        interruptible(py, None, |_| study::plan(&spec)).and_then(|r| r.map_err(exp_err))?;
    let planned = if dry_run {
        planned
    } else {
        study::write_planned(&out, planned).map_err(exp_err)?
    };
    let d = PyDict::new(py);
    d.set_item("out", out)?;
    d.set_item("task", planned.task.name())?;
    d.set_item("budget", &planned.budget)?;
    d.set_item("runs", planned.runs.len())?;
    let groups: Vec<String> = study::describe_groups(&planned)
        .lines()
        .map(|l| l.trim().to_string())
        .collect();
    d.set_item("groups", groups)?;
    d.set_item("warnings", study::plan_warnings(&planned))?;
    Ok(d)
}

/// Run the study in `dir`: run `index`, the runs of shard `shard` (`"I/N"`), or every run
/// (`parallel` at once) — evolved, resumed or scored as each needs. Ctrl-C checkpoints the runs
/// under way and raises `KeyboardInterrupt`. Returns one dict per run: `index`, `result`
/// (`skipped`, `completed`, `interrupted`, `busy`, `failed`), `message`.
#[pyfunction]
#[pyo3(signature = (dir, index = None, shard = None, parallel = None, threads = None, checkpoint_secs = 30.0))]
pub(crate) fn study_run<'py>(
    py: Python<'py>,
    dir: PathBuf,
    index: Option<usize>,
    shard: Option<String>,
    parallel: Option<usize>,
    threads: Option<usize>,
    checkpoint_secs: f64,
) -> PyResult<Bound<'py, PyList>> {
    let shard = shard
        .map(|s| s.parse::<Select>().map_err(value))
        .transpose()?;
    let select =
        Select::of_flags(index, shard, index.is_none() && shard.is_none()).map_err(exp_err)?;
    let every = Duration::try_from_secs_f64(checkpoint_secs).map_err(|_| {
        value(format!(
            "checkpoint_secs is {checkpoint_secs}: give seconds ≥ 0"
        ))
    })?;
    let results = interruptible(py, None, |interrupt| {
        let opts = StudyRunOptions {
            parallel,
            threads,
            evolve: EvolveOptions {
                checkpoint_every: every,
                stop_after: None,
                interrupt: interrupt.clone(),
                pool: None,
            },
            ..StudyRunOptions::default()
        };
        study::run_study(&dir, select, &opts, &|_| {})
    })?
    .map_err(exp_err)?;
    let out = PyList::empty(py);
    for (k, r) in results {
        let d = PyDict::new(py);
        d.set_item("index", k)?;
        let name = match &r {
            study::RunResult::Skipped => "skipped",
            study::RunResult::Completed => "completed",
            study::RunResult::Interrupted => "interrupted",
            study::RunResult::Busy => "busy",
            study::RunResult::Failed(_) => "failed",
        };
        d.set_item("result", name)?;
        d.set_item("message", r.to_string())?;
        out.append(d)?;
    }
    Ok(out)
}

/// The state of the study in `dir`, read from its directories alone: `task`, `done`,
/// `running`, `pending`, `failed`, `runs` (one dict per run: `index`, `group`, `state`) and
/// `text` (as `generalist study status` prints it, its ETA for `parallel` runs at once).
#[pyfunction]
#[pyo3(signature = (dir, parallel = 1))]
pub(crate) fn study_status<'py>(
    py: Python<'py>,
    dir: PathBuf,
    parallel: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let parallel = parallel.max(1);
    let s = study::status(&dir, parallel).map_err(exp_err)?;
    let (done, running, pending, failed) = s.counts();
    let d = PyDict::new(py);
    d.set_item("task", s.task.name())?;
    d.set_item("done", done)?;
    d.set_item("running", running)?;
    d.set_item("pending", pending)?;
    d.set_item("failed", failed)?;
    let runs = PyList::empty(py);
    for (k, (group, state)) in s.runs.iter().enumerate() {
        let r = PyDict::new(py);
        r.set_item("index", k)?;
        r.set_item("group", group)?;
        use study::RunState as S;
        let name = match state {
            S::Pending => "pending",
            S::Running { generation } => {
                r.set_item("generation", generation)?;
                "running"
            }
            S::Interrupted { generation } => {
                r.set_item("generation", generation)?;
                "interrupted"
            }
            S::Evolved => "evolved",
            S::Done { wall_s } => {
                r.set_item("wall_s", wall_s)?;
                "done"
            }
            S::Failed { message } => {
                r.set_item("message", message)?;
                "failed"
            }
            S::NotPlanned { message } => {
                r.set_item("message", message)?;
                "not_planned"
            }
        };
        r.set_item("state", name)?;
        runs.append(r)?;
    }
    d.set_item("runs", runs)?;
    d.set_item("text", s.describe(&dir, parallel))?;
    Ok(d)
}

/// The report of the runs under `dir` (a study or any tree of runs) into `out` (default
/// `dir/report`), as `generalist report DIR --no-gallery` writes it. Returns the path of
/// `report.md`.
#[pyfunction]
#[pyo3(signature = (dir, out = None))]
pub(crate) fn study_report(
    py: Python<'_>,
    dir: PathBuf,
    out: Option<PathBuf>,
) -> PyResult<PathBuf> {
    let out = out.unwrap_or_else(|| dir.join("report"));
    let opts = report::ReportOptions::default();
    interruptible(py, None, |_| report::build(&dir, &out, &opts))?.map_err(report_err)?;
    Ok(out.join("report.md"))
}
