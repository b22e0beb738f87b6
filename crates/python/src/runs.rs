//! The run drivers: evolve (new or resumed, progress to a Python callback, Ctrl-C checkpoints
//! and raises `KeyboardInterrupt`), scoring a run on named sets, one traced rollout, and a
//! run's task options.

use std::path::PathBuf;
use std::str::FromStr;
use std::time::Duration;

use experiment::bodies::BodyFlags;
use experiment::evolve::{Event, EvolveOptions};
use experiment::{Interrupt, Outcome, Overrides};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::envs::{body_of, task_of};
use crate::errors::{experiment as exp_err, value};
use crate::options::options_of;
use crate::signals::interruptible;

/// A named choice (`schedule="random"`, `box2d="debian"`) through the library type's own
/// `FromStr`: the same names as `generalist evolve --help`, and the library's message for a
/// name it does not know.
pub(crate) fn choice<T: FromStr>(key: &str, v: &Bound<'_, PyAny>) -> PyResult<T>
where
    T::Err: std::fmt::Display,
{
    let s: String = v
        .extract()
        .map_err(|_| value(format!("option `{key}` takes a name, not {v}")))?;
    s.parse().map_err(|e| value(format!("option `{key}`: {e}")))
}

/// A number option.
pub(crate) fn num_of<'a, 'py, T: FromPyObject<'a, 'py>>(
    key: &str,
    v: &'a Bound<'py, PyAny>,
) -> PyResult<T> {
    v.extract().map_err(|_| {
        value(format!(
            "option `{key}` takes a number of the right kind, not {v}"
        ))
    })
}

/// A body set given as `bodies=`: a CSV file, or a list of bodies (lists of numbers).
fn bodies_of(key: &str, v: &Bound<'_, PyAny>) -> PyResult<morph::Selection> {
    match v.extract::<Vec<Vec<f64>>>() {
        Ok(rows) => Ok(morph::Selection::List(rows)),
        Err(_) => Ok(morph::Selection::File(v.extract::<PathBuf>().map_err(
            |_| {
                value(format!(
                    "option `{key}` takes a CSV file or a list of bodies (lists of numbers)"
                ))
            },
        )?)),
    }
}

/// The configuration flags of `generalist evolve` from keyword options (`set_size=16`,
/// `schedule="random"`, …): the same names with `_` for `-`, the same values, into the same
/// [`Overrides`] — so the rules about which of them combine are the configuration's own.
pub(crate) fn overrides_of(opts: &Bound<'_, PyDict>) -> PyResult<Overrides> {
    let mut o = Overrides::default();
    let mut space = registry::PAPER.to_string();
    let mut body = BodyFlags::default();
    for (k, v) in opts.iter() {
        let key: String = k.extract()?;
        if v.is_none() {
            continue;
        }
        match key.as_str() {
            "task" => o.task = Some(task_of(&v.extract::<String>()?)?),
            "set_size" => o.set_size = Some(num_of(&key, &v)?),
            "schedule" => o.schedule = Some(choice(&key, &v)?),
            "algo" => o.algo = Some(choice(&key, &v)?),
            "generations" => o.generations = Some(num_of(&key, &v)?),
            "max_evaluations" => o.max_evaluations = Some(num_of(&key, &v)?),
            "seed" => o.seed = Some(num_of(&key, &v)?),
            "grid" => o.grid = Some(choice(&key, &v)?),
            "network" => o.network = Some(choice(&key, &v)?),
            "reset" => o.reset = Some(choice(&key, &v)?),
            "threshold" => o.threshold = Some(num_of(&key, &v)?),
            // `--no-threshold-stop` as the CLI spells it, and the configuration's own name.
            "no_threshold_stop" | "stop_at_threshold" => {
                let b: bool = num_of(&key, &v)?;
                let stop = if key == "no_threshold_stop" { !b } else { b };
                if o.stop_at_threshold.is_some_and(|s| s != stop) {
                    return Err(value(
                        "no_threshold_stop and stop_at_threshold contradict each other: give one",
                    ));
                }
                o.stop_at_threshold = Some(stop);
            }
            "patience" => o.patience = Some(num_of(&key, &v)?),
            "single_stagnation" => o.single_stagnation = Some(choice(&key, &v)?),
            "split" => o.split = Some(choice(&key, &v)?),
            "refresh_after_split" => o.refresh_after_split = Some(num_of(&key, &v)?),
            "replace" => o.replace = Some(choice(&key, &v)?),
            "branch_gate" => o.branch_gate = Some(choice(&key, &v)?),
            "popsize" => o.popsize = Some(num_of(&key, &v)?),
            "stdev_init" => o.stdev_init = Some(num_of(&key, &v)?),
            "incremental_order" => o.incremental_order = Some(choice(&key, &v)?),
            "walk_neighbourhood" => o.walk_neighbourhood = Some(choice(&key, &v)?),
            "graph_neighbours" => o.graph_neighbours = Some(num_of(&key, &v)?),
            "nearest" => o.nearest = Some(choice(&key, &v)?),
            "box2d" => o.box2d = Some(choice(&key, &v)?),
            "space" => space = v.extract()?,
            "bodies" => body.bodies = Some(bodies_of(&key, &v)?),
            "lattice" => body.lattice = Some(choice(&key, &v)?),
            "lattice_order" => body.lattice_order = Some(choice(&key, &v)?),
            "sample" => body.sample = Some(choice(&key, &v)?),
            other => {
                return Err(value(format!(
                "unknown option `{other}`: give the flags of `generalist evolve --help` with `_` \
                     for `-` (set_size, schedule, generations, seed, …)"
            )))
            }
        }
    }
    o.bodies = body.source(&space).map_err(value)?;
    Ok(o)
}

/// Wall seconds as a duration, refusing what cannot be one.
fn seconds(what: &str, s: f64) -> PyResult<Duration> {
    Duration::try_from_secs_f64(s).map_err(|_| value(format!("{what} is {s}: give seconds ≥ 0")))
}

/// Evolve into `out` (new, or continued with `resume`), calling `progress(dict)` after every
/// generation. Returns the summary dict; a Ctrl-C (or any signal Python raises on) checkpoints
/// and raises `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(name = "evolve", signature = (out, options, resume = false, progress = None, checkpoint_secs = 30.0, stop_after = None, threads = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_evolve<'py>(
    py: Python<'py>,
    out: PathBuf,
    options: &Bound<'py, PyDict>,
    resume: bool,
    progress: Option<Bound<'py, PyAny>>,
    checkpoint_secs: f64,
    stop_after: Option<usize>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let overrides = overrides_of(options)?;
    let pool = match threads {
        Some(t) => Some(std::sync::Arc::new(
            experiment::pool(Some(t)).map_err(exp_err)?,
        )),
        None => None,
    };
    let interrupt = Interrupt::new();
    let opts = EvolveOptions {
        checkpoint_every: seconds("checkpoint_secs", checkpoint_secs)?,
        stop_after,
        interrupt: interrupt.clone(),
        pool,
    };
    let config = if resume {
        None
    } else {
        Some(overrides.resolve(None).map_err(|e| exp_err(e.into()))?)
    };
    let progress = progress.map(|p| p.unbind());
    let mut raised: Option<PyErr> = None;
    let outcome = py.detach(|| {
        let mut observe = |e: Event<'_>| {
            let Event::Generation {
                record, work, wall, ..
            } = e
            else {
                return;
            };
            Python::attach(|py| {
                if let Err(err) = py.check_signals() {
                    interrupt.raise();
                    raised.get_or_insert(err);
                    return;
                }
                let Some(cb) = &progress else { return };
                let d = PyDict::new(py);
                let r = (|| -> PyResult<()> {
                    d.set_item("generation", record.generation)?;
                    d.set_item("cluster", record.cluster)?;
                    d.set_item("best", record.pop.best)?;
                    d.set_item("generalist_mean", record.generalist.mean)?;
                    d.set_item("evaluations", record.evaluations)?;
                    d.set_item("done", work.done)?;
                    d.set_item("total", work.total)?;
                    d.set_item("unit", work.unit.name())?;
                    d.set_item("wall_s", wall.as_secs_f64())?;
                    cb.bind(py).call1((d,))?;
                    Ok(())
                })();
                if let Err(err) = r {
                    // An exception in the callback stops the run the same way, checkpointed.
                    interrupt.raise();
                    raised.get_or_insert(err);
                }
            });
        };
        match config {
            Some(c) => experiment::evolve::start(c, &out, &opts, &mut observe),
            None => experiment::evolve::resume(&out, &overrides, &opts, &mut observe),
        }
    });
    let outcome = outcome.map_err(exp_err)?;
    let d = PyDict::new(py);
    d.set_item("out", out.clone())?;
    match outcome {
        Outcome::Done(s) => {
            d.set_item("status", "done")?;
            d.set_item("clusters", s.clusters)?;
            d.set_item("generations", s.generations)?;
            d.set_item("evaluations", s.evaluations)?;
            d.set_item("wall_s", s.wall_s)?;
            d.set_item("generalist_mean", s.generalist_mean)?;
            d.set_item("unstable_episodes", s.unstable_episodes)?;
            d.set_item("env_steps", s.env_steps)?;
        }
        Outcome::Paused { generation } => {
            d.set_item("status", "paused")?;
            d.set_item("generations", generation)?;
        }
        Outcome::Interrupted { generation, cause } => {
            let msg = format!(
                "the run in {} stopped ({cause}) at generation {generation}, checkpointed: continue \
                 it with generalist.evolve(out=..., resume=True)",
                out.display()
            );
            return Err(match raised {
                Some(e) if e.is_instance_of::<PyKeyboardInterrupt>(py) => {
                    PyKeyboardInterrupt::new_err(msg)
                }
                Some(e) => e,
                None => PyKeyboardInterrupt::new_err(msg),
            });
        }
    }
    Ok(d)
}

/// One set's scoring as a dict: `set`, `morphologies`, `nearest_mean`, `unstable` (per
/// controller), `provisional`.
fn score_dict<'py>(
    py: Python<'py>,
    s: &experiment::score::SetScore,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("set", s.set.to_string())?;
    d.set_item("morphologies", s.morphologies)?;
    d.set_item("nearest_mean", s.nearest_mean)?;
    d.set_item("unstable", s.unstable.clone())?;
    d.set_item("provisional", s.provisional)?;
    Ok(d)
}

/// Score the run in `run` on the named sets (`default`, `learning`, `local`, `global`; a
/// body-set run has `learning` and `default`), writing `RUN/eval/SET.csv` and
/// `SET-scores.csv`; or, with `bodies` (a CSV file or a list of bodies of `space`, which
/// defaults as `generalist evaluate --space` does), on that body set, into
/// `RUN/eval/bodies-NAME*.csv`. Returns one dict per set scored.
#[pyfunction]
#[pyo3(signature = (run, sets, bodies = None, space = None, name = None, threads = None, force = false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate_run<'py>(
    py: Python<'py>,
    run: PathBuf,
    sets: Vec<String>,
    bodies: Option<Bound<'py, PyAny>>,
    space: Option<String>,
    name: Option<String>,
    threads: Option<usize>,
    force: bool,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let pool = experiment::pool(threads).map_err(exp_err)?;
    let every = Duration::from_secs(3600);
    let selection = bodies.map(|b| bodies_of("bodies", &b)).transpose()?;
    experiment::bodies::check_space(space.as_deref(), selection.as_ref()).map_err(value)?;
    let scored = match selection {
        Some(selection) => interruptible(py, Some(&pool), |interrupt| {
            pool.install(|| {
                experiment::score::evaluate_selection(
                    &run,
                    &selection,
                    space.as_deref(),
                    name.as_deref(),
                    force,
                    every,
                    interrupt,
                    &|_| {},
                )
            })
        })?
        .map_err(exp_err)?
        .score
        .into_iter()
        .collect::<Vec<_>>(),
        None => {
            let kinds = sets
                .iter()
                .map(|s| s.parse::<morph::SetKind>().map_err(value))
                .collect::<PyResult<Vec<_>>>()?;
            interruptible(py, Some(&pool), |interrupt| {
                pool.install(|| {
                    experiment::score::evaluate_sets(&run, &kinds, None, every, interrupt, &|_| {})
                })
            })?
            .map_err(exp_err)?
        }
    };
    scored.iter().map(|s| score_dict(py, s)).collect()
}

/// One episode of a controller (`layout`, `variant`, `params`) on a body, as `generalist
/// rollout` runs it: `(reward, steps, terminated, unstable, trace_csv)`.
#[pyfunction]
#[pyo3(signature = (task, body, params, space = "paper", network = "reference", options = None, reset = "reference", max_steps = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn rollout(
    py: Python<'_>,
    task: &str,
    body: Vec<f64>,
    params: Vec<f64>,
    space: &str,
    network: &str,
    options: Option<&Bound<'_, PyDict>>,
    reset: &str,
    max_steps: Option<usize>,
) -> PyResult<(f64, usize, bool, bool, String)> {
    let t = task_of(task)?;
    let body = body_of(t, space, &body)?;
    let options = match options {
        None => tasks::TaskOptions::default(),
        Some(_) => options_of(options)?,
    };
    let mlp = tasks::Mlp::new(t.info().network, crate::eval::variant_of(network)?);
    mlp.check(&params).map_err(value)?;
    let controller = experiment::rollout::Controller { mlp, params };
    let req = experiment::rollout::RolloutRequest {
        task: t,
        body,
        options: &options,
        controller: &controller,
        reset: reset.parse().map_err(value)?,
        max_steps: max_steps.unwrap_or(t.info().max_steps()),
    };
    let mut trace = Vec::new();
    let ep = interruptible(py, None, |interrupt| {
        experiment::rollout::rollout(&req, Some(&mut trace), interrupt)
    })?
    .map_err(exp_err)?;
    let text = String::from_utf8(trace).map_err(value)?;
    Ok((ep.reward, ep.steps, ep.terminated, ep.unstable, text))
}

/// Read the run in `run` as `generalist report` does, refusing what it would leave out: a
/// manifest that does not match its hash or holds a configuration out of bounds (or one this
/// build cannot read), a symbolic link anywhere in the run directory, a `clusters.json` cell
/// outside the learning set, a junk row of `generations.csv` or of a scores table (named by
/// line and column). `read_run` calls it before it reads the tables with pandas.
#[pyfunction]
pub(crate) fn check_run(run: PathBuf) -> PyResult<()> {
    let r = report::read_run(&run).map_err(crate::errors::run)?;
    config::run_files::typed(&run, &r.manifest).map_err(|e| crate::errors::run(e.into()))?;
    Ok(())
}
