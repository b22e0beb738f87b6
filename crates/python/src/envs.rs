//! One environment (`Env`) and many stepped together in native threads (`VecEnv`), with
//! numpy arrays in and out; the Python classes in `generalist/envs.py` and
//! `generalist/vector.py` make them Gymnasium envs.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use ::tasks::{Env as _, Reset, StartDraw, Step, TaskEnv, TaskModel, TaskOptions};
use morph::Morphology;
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use registry::{GymAction, Task};

use crate::errors::{body as body_err, morph as morph_err, task as task_err, value};
use crate::numpy_rng::{NumpyPcg64, Pcg64Parts};

/// The task named `name` (a name or alias of the registry).
pub(crate) fn task_of(name: &str) -> PyResult<Task> {
    Task::parse(name).map_err(value)
}

/// The body `values` of `task`'s space `space`, checked against the registry's ranges.
pub(crate) fn body_of(task: Task, space: &str, values: &[f64]) -> PyResult<Morphology> {
    let (k, _) = task.info().space(space).map_err(value)?;
    Morphology::checked(task, k, values).map_err(morph_err)
}

/// The bodies `rows` of `task`'s space `space`, checked (errors name the body by position) and
/// compiled under `opts`, in `pool` when given, else in the calling thread.
pub(crate) fn compile(
    task: Task,
    space: &str,
    rows: &[Vec<f64>],
    opts: &TaskOptions,
    pool: Option<&rayon::ThreadPool>,
) -> PyResult<Vec<TaskModel>> {
    if rows.is_empty() {
        return Err(value("give at least one body"));
    }
    let (k, _) = task.info().space(space).map_err(value)?;
    let bodies = rows
        .iter()
        .enumerate()
        .map(|(i, b)| {
            Morphology::checked(task, k, b).map_err(|e| body_err(format!("body {i}: {e}")))
        })
        .collect::<PyResult<Vec<_>>>()?;
    let build_all = || {
        bodies
            .par_iter()
            .map(|&m| TaskModel::build(task, m, opts))
            .collect::<Result<Vec<_>, ::tasks::Error>>()
    };
    match pool {
        Some(p) => p.install(build_all),
        None => build_all(),
    }
    .map_err(task_err)
}

/// Task options from JSON text: a preset's (`options_json`) or a run's (`run_options`), or
/// a partial object laid over the authors' defaults.
pub(crate) fn options_of(json: Option<&str>) -> PyResult<TaskOptions> {
    match json {
        None => Ok(TaskOptions::gymnasium()),
        Some(text) => serde_json::from_str(text)
            .map_err(|e| value(format!("the task options are not valid: {e}"))),
    }
}

/// The task options of a preset as JSON: `gymnasium` (Gymnasium's own envs) or `paper` (the
/// authors' variant, what evolution runs by default).
#[pyfunction]
pub(crate) fn options_json(preset: &str) -> PyResult<String> {
    let o = match preset {
        "gymnasium" => TaskOptions::gymnasium(),
        "paper" | "reference" => TaskOptions::default(),
        other => {
            return Err(value(format!(
                "unknown options preset `{other}`: give gymnasium or paper, a run directory, \
                 or a dict of task options"
            )))
        }
    };
    serde_json::to_string(&o).map_err(value)
}

/// The reset `mode`: `reference` (the seed-0 state of the authors' code) or `seeded:N` (our
/// seeded generator, as `--reset seeded` runs).
fn reset_of(mode: &str) -> PyResult<Reset> {
    mode.parse().map_err(value)
}

/// Every task of the registry, as dicts of its facts (name, title, gym id and step limit,
/// spaces, network, episode length, threshold, xNES σ₀, simulator).
#[pyfunction]
#[pyo3(name = "tasks")]
pub(crate) fn task_facts(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    Task::all()
        .map(|t| {
            let i = t.info();
            let d = PyDict::new(py);
            d.set_item("name", i.name)?;
            d.set_item("title", i.title)?;
            d.set_item("aliases", i.aliases.to_vec())?;
            d.set_item("discrete", matches!(i.gym.action, GymAction::Discrete(_)))?;
            d.set_item("gym_id", i.gym_id.split(' ').next().unwrap_or(i.gym_id))?;
            d.set_item("max_episode_steps", i.gym.max_episode_steps)?;
            d.set_item("max_steps", i.max_steps())?;
            d.set_item("network", i.network.to_vec())?;
            d.set_item("threshold", i.threshold)?;
            d.set_item("stdev_init", i.stdev_init)?;
            d.set_item("simulator", i.simulator)?;
            d.set_item("default_body", i.default_body().to_vec())?;
            let spaces = i
                .spaces
                .iter()
                .map(|s| {
                    let sd = PyDict::new(py);
                    sd.set_item("name", s.name)?;
                    let params = s
                        .params
                        .iter()
                        .map(|p| {
                            let pd = PyDict::new(py);
                            pd.set_item("name", p.name)?;
                            pd.set_item("column", p.column_with_unit())?;
                            pd.set_item("unit", p.unit)?;
                            pd.set_item("default", p.default)?;
                            pd.set_item("range", (p.range[0], p.range[1]))?;
                            pd.set_item("span", (p.span[0], p.span[1]))?;
                            Ok(pd)
                        })
                        .collect::<PyResult<Vec<_>>>()?;
                    sd.set_item("params", params)?;
                    Ok(sd)
                })
                .collect::<PyResult<Vec<_>>>()?;
            d.set_item("spaces", spaces)?;
            Ok(d)
        })
        .collect()
}

/// The Gymnasium spaces of `model`'s env, as a dict the Python side turns into
/// `gymnasium.spaces`: `obs_float32`, `obs_low` and `obs_high` (infinite where unbounded),
/// `action` (`discrete` with the controller output of each action, or `box` with per-action
/// bounds).
fn spaces<'py>(
    py: Python<'py>,
    model: &TaskModel,
    obs_dim: usize,
    act_dim: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let gym = model.task().info().gym;
    let d = PyDict::new(py);
    d.set_item("obs_float32", gym.obs.float32)?;
    let high = match gym.obs.high {
        Some(h) if h.len() == obs_dim => h.to_vec(),
        _ => vec![f64::INFINITY; obs_dim],
    };
    let low = match gym.obs.low {
        Some(l) if l.len() == obs_dim => l.to_vec(),
        _ => high.iter().map(|h| -h).collect(),
    };
    d.set_item("obs_high", high)?;
    d.set_item("obs_low", low)?;
    let a = PyDict::new(py);
    match gym.action {
        GymAction::Discrete(values) => {
            a.set_item("kind", "discrete")?;
            a.set_item("values", values.to_vec())?;
        }
        GymAction::Box { low, high } => {
            a.set_item("kind", "box")?;
            a.set_item("low", vec![low; act_dim])?;
            a.set_item("high", vec![high; act_dim])?;
        }
        GymAction::CtrlRange => {
            let mj = model.mujoco().ok_or_else(|| {
                value(format!(
                    "{}: a control-range action space needs a MuJoCo model",
                    model.task()
                ))
            })?;
            let r = mj.actuator_ctrlrange();
            a.set_item("kind", "box")?;
            a.set_item("low", r.iter().step_by(2).copied().collect::<Vec<f64>>())?;
            a.set_item(
                "high",
                r.iter().skip(1).step_by(2).copied().collect::<Vec<f64>>(),
            )?;
        }
    }
    d.set_item("action", a)?;
    Ok(d)
}

/// Build `task`'s model for `body` under `options`, for a view of `render` pixels if given.
fn build(
    task: Task,
    body: Morphology,
    options: &TaskOptions,
    render: Option<(u32, u32)>,
) -> PyResult<TaskModel> {
    #[cfg(feature = "render")]
    let opts = match render {
        Some((w, h)) => render::with_render_look(task, options, w, h),
        None => options.clone(),
    };
    #[cfg(not(feature = "render"))]
    let opts = {
        if render.is_some() {
            return Err(value(
                "this build of generalist has no renderer (built without the `render` feature)",
            ));
        }
        options.clone()
    };
    TaskModel::build(task, body, &opts).map_err(task_err)
}

/// One environment of one body: `reset_from` (gym's draws), `reset` (our modes), `step`.
#[pyclass(unsendable, module = "generalist._native")]
pub(crate) struct Env {
    model: TaskModel,
    env: TaskEnv,
    obs: Vec<f64>,
    /// The task's start draws, and scratch for those `reset_drawn` makes.
    groups: Vec<StartDraw>,
    draws: Vec<f64>,
    space: String,
    #[cfg(feature = "render")]
    viewer: Option<(u32, u32, Option<render::Viewer>)>,
}

#[pymethods]
impl Env {
    /// `Env(task, body, space="paper", options=None, render_size=None)`: `options` is JSON
    /// task options (None: Gymnasium's own); `render_size=(w, h)` makes `render()` work.
    #[new]
    #[pyo3(signature = (task, body, space = "paper", options = None, render_size = None))]
    fn new(
        task: &str,
        body: Vec<f64>,
        space: &str,
        options: Option<&str>,
        render_size: Option<(u32, u32)>,
    ) -> PyResult<Self> {
        let t = task_of(task)?;
        let m = body_of(t, space, &body)?;
        let model = build(t, m, &options_of(options)?, render_size)?;
        let env = model.make_env().map_err(task_err)?;
        Ok(Env {
            obs: vec![0.0; env.obs_dim()],
            groups: env.start_draws(),
            draws: Vec::new(),
            env,
            model,
            space: space.to_string(),
            #[cfg(feature = "render")]
            viewer: render_size.map(|(w, h)| (w, h, None)),
        })
    }

    /// The task's name.
    #[getter]
    fn task(&self) -> &'static str {
        self.model.task().name()
    }
    /// The body's values, in its space's parameter order.
    #[getter]
    fn body(&self) -> Vec<f64> {
        self.model.morphology().values().to_vec()
    }
    /// The body space's name.
    #[getter]
    fn space(&self) -> &str {
        &self.space
    }
    /// Observation length.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }
    /// Action length (the controller's outputs).
    #[getter]
    fn act_dim(&self) -> usize {
        self.env.act_dim()
    }
    /// Simulated seconds per step.
    #[getter]
    fn dt(&self) -> f64 {
        self.model.dt()
    }
    /// Names of the pose values ([`Env::pose`]).
    #[getter]
    fn pose_columns(&self) -> Vec<&'static str> {
        self.env.pose_columns().to_vec()
    }

    /// The Gymnasium spaces, as a dict.
    fn spaces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        spaces(py, &self.model, self.env.obs_dim(), self.env.act_dim())
    }

    /// The draws gym's `reset` makes, as JSON (a list of groups).
    fn start_draws(&self) -> PyResult<String> {
        serde_json::to_string(&self.groups).map_err(value)
    }

    /// Start an episode from gym's draws; returns the first observation.
    fn reset_from<'py>(
        &mut self,
        py: Python<'py>,
        draws: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let d = draws.as_slice().map_err(value)?;
        self.env.reset_from(d, &mut self.obs).map_err(task_err)?;
        Ok(PyArray1::from_slice(py, &self.obs))
    }

    /// Whether `reset_drawn` can draw this task's starts (no normal draws, which only numpy
    /// makes).
    #[getter]
    fn native_draws(&self) -> bool {
        NumpyPcg64::can_draw(&self.groups)
    }

    /// Start an episode from gym's draws made here from `generator`, the fields of the env's
    /// numpy `PCG64` state (`(state, inc, has_uint32, uinteger)`): returns the first
    /// observation and the generator's state after the draws, to set back into numpy.
    fn reset_drawn<'py>(
        &mut self,
        py: Python<'py>,
        generator: Pcg64Parts,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Pcg64Parts)> {
        if !NumpyPcg64::can_draw(&self.groups) {
            return Err(value(format!(
                "{}'s start draws include numpy's normal draws: give them (reset_from)",
                self.model.task()
            )));
        }
        let mut rng = NumpyPcg64::from_parts(generator);
        rng.draw_start(&self.groups, &mut self.draws);
        self.env
            .reset_from(&self.draws, &mut self.obs)
            .map_err(task_err)?;
        Ok((PyArray1::from_slice(py, &self.obs), rng.parts()))
    }

    /// Start an episode in `mode` (`reference` or `seeded:N`); returns the first observation.
    fn reset<'py>(&mut self, py: Python<'py>, mode: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.env
            .reset(reset_of(mode)?, &mut self.obs)
            .map_err(task_err)?;
        Ok(PyArray1::from_slice(py, &self.obs))
    }

    /// One step: `(obs, reward, terminated, unstable)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64, bool, bool)> {
        let a = action.as_slice().map_err(value)?;
        let s = self.env.step(a, &mut self.obs).map_err(task_err)?;
        Ok((
            PyArray1::from_slice(py, &self.obs),
            s.reward,
            s.terminated,
            s.unstable,
        ))
    }

    /// The body's absolute pose now (`pose_columns` names the values).
    fn pose(&self) -> Vec<f64> {
        let mut p = vec![0.0; self.env.pose_columns().len()];
        self.env.pose(&mut p);
        p
    }

    /// The current state drawn as an `(h, w, 3)` uint8 array.
    fn render<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        #[cfg(feature = "render")]
        {
            let Some((w, h, viewer)) = self.viewer.as_mut() else {
                return Err(value(
                    "render() needs the env made with render_mode=\"rgb_array\"",
                ));
            };
            if viewer.is_none() {
                *viewer = Some(render::Viewer::new(&self.model, *w, *h).map_err(value)?);
            }
            let v = viewer.as_mut().ok_or_else(|| value("no viewer"))?;
            let rgba = v.draw(&self.env).map_err(value)?;
            let rgb: Vec<u8> = rgba
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect();
            let (w, h) = (*w as usize, *h as usize);
            PyArray1::from_vec(py, rgb).reshape([h, w, 3])
        }
        #[cfg(not(feature = "render"))]
        {
            let _ = py;
            Err(value(
                "this build of generalist has no renderer (built without the `render` feature)",
            ))
        }
    }
}

/// What `VecEnv.step` returns: observations, rewards, terminations (an unstable episode is
/// one), truncations, and which episodes were unstable.
type StepArrays<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

/// How a vector env's episodes start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum StartFrom {
    /// The seed-0 state of the authors' code (`reset="reference"`).
    Reference,
    /// Gymnasium's draws from the env's `np_random`.
    Gym,
}

/// One env of a vector env and its episode's bookkeeping (what Gymnasium's `TimeLimit` and
/// next-step autoreset keep per env).
struct Slot {
    env: TaskEnv,
    /// The env's `np_random`, when its start draws are made natively.
    rng: Option<NumpyPcg64>,
    /// The start draws of the episode being started (made here, or given by Python).
    draws: Vec<f64>,
    /// Python gave `draws` for the next start.
    given: bool,
    /// Steps taken in the current episode.
    elapsed: u64,
    /// The episode has ended: the env's next step starts a new one.
    pending: bool,
    /// What the env's last step reported (all zero for a step that started an episode).
    step: Step,
}

impl Slot {
    /// Start a new episode, its first observation into `obs`.
    fn start(
        &mut self,
        from: StartFrom,
        groups: &[StartDraw],
        obs: &mut [f64],
    ) -> Result<(), String> {
        let started = match from {
            StartFrom::Reference => self.env.reset(Reset::Reference, obs),
            StartFrom::Gym => {
                if !self.given {
                    let Some(rng) = self.rng.as_mut() else {
                        return Err(
                            "its start draws were not given, and it has no generator of \
                                    its own to draw them"
                                .into(),
                        );
                    };
                    rng.draw_start(groups, &mut self.draws);
                }
                self.env.reset_from(&self.draws, obs)
            }
        };
        self.given = false;
        started.map_err(|e| e.to_string())?;
        self.elapsed = 0;
        self.pending = false;
        self.step = Step::default();
        Ok(())
    }

    /// One step of the current episode; a step at the limit `max_steps` truncates it, as
    /// Gymnasium's `TimeLimit` does (whether or not it also terminated).
    fn advance(&mut self, action: &[f64], obs: &mut [f64], max_steps: u64) -> Result<(), String> {
        self.step = self.env.step(action, obs).map_err(|e| e.to_string())?;
        self.elapsed += 1;
        self.pending = self.step.terminated || self.step.unstable || self.truncated(max_steps);
        Ok(())
    }

    /// The last step reached the step limit (a step that started an episode never does:
    /// `elapsed` is 0 and the limit at least 1).
    fn truncated(&self, max_steps: u64) -> bool {
        self.elapsed >= max_steps
    }
}

/// One env's part of a vector step: its index, slot, observation row and action row.
type EnvRow<'a> = (usize, ((&'a mut Slot, &'a mut [f64]), &'a [f64]));

/// Many environments of one task, one per body, stepped together in native threads with the
/// GIL released; observations, actions and rewards are numpy arrays of all of them. Each env
/// keeps its own step count and restarts itself the step after its episode ends (Gymnasium's
/// next-step autoreset), its start drawn in the worker threads from its own copy of numpy's
/// generator (or, for a task whose draws only numpy makes, from draws Python gives).
#[pyclass(unsendable, module = "generalist._native")]
pub(crate) struct VecEnv {
    models: Vec<TaskModel>,
    slots: Vec<Slot>,
    obs: Vec<f64>,
    act: Vec<f64>,
    obs_dim: usize,
    act_dim: usize,
    groups: Vec<StartDraw>,
    from: StartFrom,
    max_steps: u64,
    pool: Option<rayon::ThreadPool>,
    /// The envs' own stepping time in the last step, in ns, summed over the envs (`u64::MAX`
    /// before the first): below [`PARALLEL_MIN_WORK_NS`] the next step runs in the calling
    /// thread, since handing it to the pool would cost more than it saves.
    work_ns: u64,
}

/// Step work (summed over the envs) below which a vector step is not worth handing to the
/// worker threads: waking them and waiting for them costs some 5–30 µs on two cores, more
/// than half of such a step. CartPole's 16 envs take about 2 µs, a MuJoCo env alone 60 µs
/// or more. Which thread steps an env never changes its numbers.
const PARALLEL_MIN_WORK_NS: u64 = 50_000;

impl VecEnv {
    fn check_index(&self, i: usize) -> PyResult<()> {
        if i < self.slots.len() {
            Ok(())
        } else {
            Err(value(format!(
                "env {i} does not exist: there are {}",
                self.slots.len()
            )))
        }
    }

    /// Take Python's start draws for the envs they name, each of which must be about to start
    /// an episode.
    fn take_draws(
        &mut self,
        draws: Option<Vec<(usize, PyReadonlyArray1<'_, f64>)>>,
    ) -> PyResult<()> {
        for (i, d) in draws.unwrap_or_default() {
            self.check_index(i)?;
            let slot = &mut self.slots[i];
            if !slot.pending {
                return Err(value(format!(
                    "start draws were given for env {i}, whose episode goes on"
                )));
            }
            slot.draws.clear();
            slot.draws.extend_from_slice(d.as_slice().map_err(value)?);
            slot.given = true;
        }
        Ok(())
    }

    /// Start or step every env (by its `pending` flag) with its row of `self.act`, in the pool
    /// when the last step's work was worth it, without the GIL.
    fn run(&mut self, py: Python<'_>) -> PyResult<()> {
        let (d, a) = (self.obs_dim, self.act_dim);
        let VecEnv {
            slots,
            obs,
            act,
            groups,
            from,
            max_steps,
            pool,
            work_ns,
            ..
        } = self;
        let (groups, from, max_steps) = (&groups[..], *from, *max_steps);
        let pool = pool.as_ref().filter(|_| *work_ns >= PARALLEL_MIN_WORK_NS);
        let work = AtomicU64::new(0);
        let result: Result<(), String> = py.detach(|| {
            let one = |(k, ((slot, o), a)): EnvRow<'_>| {
                let t0 = Instant::now();
                if slot.pending {
                    slot.start(from, groups, o)
                } else {
                    slot.advance(a, o, max_steps)
                }
                .map_err(|e| format!("env {k}: {e}"))?;
                let ns = u64::try_from(t0.elapsed().as_nanos()).unwrap_or(u64::MAX);
                work.fetch_add(ns, Ordering::Relaxed);
                Ok(())
            };
            match pool {
                // One env a task: the threads take the next env as they finish, so an env
                // that starts an episode (a Biped's new terrain and world) delays no other.
                Some(p) => p.install(|| {
                    slots
                        .par_iter_mut()
                        .zip(obs.par_chunks_mut(d))
                        .zip(act.par_chunks(a))
                        .enumerate()
                        .with_max_len(1)
                        .try_for_each(one)
                }),
                None => slots
                    .iter_mut()
                    .zip(obs.chunks_mut(d))
                    .zip(act.chunks(a))
                    .enumerate()
                    .try_for_each(one),
            }
        });
        result.map_err(value)?;
        *work_ns = work.into_inner();
        Ok(())
    }

    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        PyArray1::from_slice(py, &self.obs).reshape([self.slots.len(), self.obs_dim])
    }
}

#[pymethods]
impl VecEnv {
    /// `VecEnv(task, bodies, space="paper", options=None, threads=None, max_episode_steps=1000,
    /// reset="gymnasium")`: one env per body; `threads` native threads step them (None: one
    /// per core; 1: no threads); an episode is truncated at `max_episode_steps`; `reset` is
    /// `gymnasium` (Gymnasium's draws) or `reference` (the authors' seed-0 start).
    #[new]
    #[pyo3(signature = (task, bodies, space = "paper", options = None, threads = None,
                        max_episode_steps = 1000, reset = "gymnasium"))]
    fn new(
        task: &str,
        bodies: Vec<Vec<f64>>,
        space: &str,
        options: Option<&str>,
        threads: Option<usize>,
        max_episode_steps: u64,
        reset: &str,
    ) -> PyResult<Self> {
        let t = task_of(task)?;
        let opts = options_of(options)?;
        let from = match reset {
            "gymnasium" => StartFrom::Gym,
            "reference" => StartFrom::Reference,
            other => {
                return Err(value(format!(
                    "reset is `{other}`: give gymnasium or reference"
                )))
            }
        };
        if max_episode_steps == 0 {
            return Err(value("max_episode_steps is 0: give at least 1"));
        }
        let pool = match threads {
            Some(1) => None,
            n => Some(experiment::pool(n).map_err(crate::errors::experiment)?),
        };
        let models = compile(t, space, &bodies, &opts, pool.as_ref())?;
        let slots = models
            .iter()
            .map(|m| {
                Ok(Slot {
                    env: m.make_env().map_err(task_err)?,
                    rng: None,
                    draws: Vec::new(),
                    given: false,
                    elapsed: 0,
                    pending: true,
                    step: Step::default(),
                })
            })
            .collect::<PyResult<Vec<_>>>()?;
        let (obs_dim, act_dim) = (slots[0].env.obs_dim(), slots[0].env.act_dim());
        let groups = slots[0].env.start_draws();
        let n = slots.len();
        Ok(VecEnv {
            models,
            slots,
            obs: vec![0.0; n * obs_dim],
            act: vec![0.0; n * act_dim],
            obs_dim,
            act_dim,
            groups,
            from,
            max_steps: max_episode_steps,
            pool,
            work_ns: u64::MAX,
        })
    }

    /// How many envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.slots.len()
    }
    /// Observation length of each.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    /// Action length of each.
    #[getter]
    fn act_dim(&self) -> usize {
        self.act_dim
    }
    /// The bodies, one list of values per env.
    #[getter]
    fn bodies(&self) -> Vec<Vec<f64>> {
        self.models
            .iter()
            .map(|m| m.morphology().values().to_vec())
            .collect()
    }

    /// The Gymnasium spaces of one env, as a dict (all envs have the same).
    fn spaces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        spaces(py, &self.models[0], self.obs_dim, self.act_dim)
    }

    /// The draws gym's `reset` makes for one env, as JSON.
    fn start_draws(&self) -> PyResult<String> {
        serde_json::to_string(&self.groups).map_err(value)
    }

    /// Whether the envs draw their starts themselves once given generators (`seed`): false
    /// for a task whose draws only numpy makes; Python then gives them (`pending`).
    #[getter]
    fn native_draws(&self) -> bool {
        self.from == StartFrom::Reference || NumpyPcg64::can_draw(&self.groups)
    }

    /// Give every env its generator: the fields of each env's numpy `PCG64` state
    /// (`(state, inc, has_uint32, uinteger)`), or None for an env whose draws Python makes.
    fn seed(&mut self, generators: Vec<Option<Pcg64Parts>>) -> PyResult<()> {
        if generators.len() != self.slots.len() {
            return Err(value(format!(
                "{} generators for {} envs",
                generators.len(),
                self.slots.len()
            )));
        }
        let native = self.native_draws();
        for (slot, g) in self.slots.iter_mut().zip(generators) {
            slot.rng = g.filter(|_| native).map(NumpyPcg64::from_parts);
        }
        Ok(())
    }

    /// The envs' generators as they stand now (as `seed` takes them).
    fn generators(&self) -> Vec<Option<Pcg64Parts>> {
        self.slots
            .iter()
            .map(|s| s.rng.as_ref().map(NumpyPcg64::parts))
            .collect()
    }

    /// The envs whose next step starts an episode from start draws Python must give (those
    /// without a generator of their own).
    fn pending(&self) -> Vec<usize> {
        if self.from == StartFrom::Reference {
            return Vec::new();
        }
        self.slots
            .iter()
            .enumerate()
            .filter(|(_, s)| s.pending && s.rng.is_none())
            .map(|(i, _)| i)
            .collect()
    }

    /// Start a new episode in every env (from `draws`, `(i, draws)` pairs, for those Python
    /// draws for); returns the first observations, `(num_envs, obs_dim)`.
    #[pyo3(signature = (draws = None))]
    fn reset_all<'py>(
        &mut self,
        py: Python<'py>,
        draws: Option<Vec<(usize, PyReadonlyArray1<'py, f64>)>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        for s in &mut self.slots {
            s.pending = true;
            s.given = false;
        }
        self.take_draws(draws)?;
        self.run(py)?;
        self.observations(py)
    }

    /// Step every env with its row of `actions`, in native threads without the GIL — an env
    /// whose episode ended in the last step starts a new one instead (reward 0, no flag, its
    /// first observation; from `draws` if Python gives them, `(i, draws)` pairs): `(obs,
    /// rewards, terminated, truncated, unstable)`.
    #[pyo3(signature = (actions, draws = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
        draws: Option<Vec<(usize, PyReadonlyArray1<'py, f64>)>>,
    ) -> PyResult<StepArrays<'py>> {
        let n = self.slots.len();
        let shape = actions.shape();
        if shape != [n, self.act_dim] {
            return Err(value(format!(
                "actions have shape {shape:?}; give ({n}, {}) — one row per env",
                self.act_dim
            )));
        }
        self.take_draws(draws)?;
        // Copied under the GIL: no Python code can change them while the threads read them.
        self.act.copy_from_slice(actions.as_slice().map_err(value)?);
        self.run(py)?;
        let s = &self.slots;
        Ok((
            self.observations(py)?,
            PyArray1::from_iter(py, s.iter().map(|s| s.step.reward)),
            PyArray1::from_iter(py, s.iter().map(|s| s.step.terminated || s.step.unstable)),
            PyArray1::from_iter(py, s.iter().map(|s| s.truncated(self.max_steps))),
            PyArray1::from_iter(py, s.iter().map(|s| s.step.unstable)),
        ))
    }
}
