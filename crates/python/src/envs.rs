//! One environment (`Env`) and many stepped together in native threads (`VecEnv`), with
//! numpy arrays in and out; the Python classes in `generalist/envs.py` and
//! `generalist/vector.py` make them Gymnasium envs.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use ::tasks::{Env as _, Reset, Step, TaskEnv, TaskModel, TaskOptions};
use morph::Morphology;
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use registry::{GymAction, Task};

use crate::errors::{task as task_err, value};

/// The task named `name` (a name or alias of the registry).
pub(crate) fn task_of(name: &str) -> PyResult<Task> {
    Task::parse(name).map_err(value)
}

/// The body `values` of `task`'s space `space`, checked against the registry's ranges.
pub(crate) fn body_of(task: Task, space: &str, values: &[f64]) -> PyResult<Morphology> {
    let (k, _) = task.info().space(space).map_err(value)?;
    Morphology::checked(task, k, values).map_err(value)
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
    let bodies = rows
        .iter()
        .enumerate()
        .map(|(k, b)| body_of(task, space, b).map_err(|e| value(format!("body {k}: {e}"))))
        .collect::<PyResult<Vec<_>>>()?;
    let build_all = || {
        bodies
            .par_iter()
            .map(|&m| TaskModel::build(task, m, opts).map_err(|e| e.to_string()))
            .collect::<Result<Vec<_>, String>>()
    };
    match pool {
        Some(p) => p.install(build_all),
        None => build_all(),
    }
    .map_err(value)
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
/// spaces, network, episode length, threshold).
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
/// `gymnasium.spaces`: `obs_float32`, `obs_high` (or None), `action` (`discrete` with the
/// controller output of each action, or `box` with per-action bounds).
fn spaces<'py>(
    py: Python<'py>,
    model: &TaskModel,
    obs_dim: usize,
    act_dim: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let gym = model.task().info().gym;
    let d = PyDict::new(py);
    d.set_item("obs_float32", gym.obs.float32)?;
    match gym.obs.high {
        Some(h) if h.len() == obs_dim => d.set_item("obs_high", h.to_vec())?,
        _ => d.set_item("obs_high", vec![f64::INFINITY; obs_dim])?,
    }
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
        serde_json::to_string(&self.env.start_draws()).map_err(value)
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

/// What `VecEnv.step` returns: observations, rewards, terminated and unstable flags.
type StepArrays<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

/// One env's part of a vector step: its index, env, observation row, action row and result.
type EnvRow<'a> = (
    usize,
    (((&'a mut TaskEnv, &'a mut [f64]), &'a [f64]), &'a mut Step),
);

/// Many environments of one task, one per body, stepped together in native threads with the
/// GIL released; observations, actions and rewards are numpy arrays of all of them.
#[pyclass(unsendable, module = "generalist._native")]
pub(crate) struct VecEnv {
    models: Vec<TaskModel>,
    envs: Vec<TaskEnv>,
    obs: Vec<f64>,
    act: Vec<f64>,
    steps: Vec<Step>,
    obs_dim: usize,
    act_dim: usize,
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
        if i < self.envs.len() {
            Ok(())
        } else {
            Err(value(format!(
                "env {i} does not exist: there are {}",
                self.envs.len()
            )))
        }
    }
}

#[pymethods]
impl VecEnv {
    /// `VecEnv(task, bodies, space="paper", options=None, threads=None)`: one env per body;
    /// `threads` native threads step them (None: one per core; 1: no threads).
    #[new]
    #[pyo3(signature = (task, bodies, space = "paper", options = None, threads = None))]
    fn new(
        task: &str,
        bodies: Vec<Vec<f64>>,
        space: &str,
        options: Option<&str>,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        let t = task_of(task)?;
        let opts = options_of(options)?;
        let pool = match threads {
            Some(1) => None,
            n => Some(experiment::pool(n).map_err(crate::errors::experiment)?),
        };
        let models = compile(t, space, &bodies, &opts, pool.as_ref())?;
        let envs = models
            .iter()
            .map(|m| m.make_env().map_err(task_err))
            .collect::<PyResult<Vec<_>>>()?;
        let (obs_dim, act_dim) = (envs[0].obs_dim(), envs[0].act_dim());
        let n = envs.len();
        Ok(VecEnv {
            models,
            envs,
            obs: vec![0.0; n * obs_dim],
            act: vec![0.0; n * act_dim],
            steps: vec![Step::default(); n],
            obs_dim,
            act_dim,
            pool,
            work_ns: u64::MAX,
        })
    }

    /// How many envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.len()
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
        serde_json::to_string(&self.envs[0].start_draws()).map_err(value)
    }

    /// Start env `i`'s episode from gym's draws (its row of `observations()` is the first
    /// observation).
    fn reset_from(&mut self, i: usize, draws: PyReadonlyArray1<'_, f64>) -> PyResult<()> {
        self.check_index(i)?;
        let d = draws.as_slice().map_err(value)?;
        let obs = &mut self.obs[i * self.obs_dim..(i + 1) * self.obs_dim];
        self.envs[i]
            .reset_from(d, obs)
            .map_err(|e| value(format!("env {i}: {e}")))
    }

    /// Start env `i`'s episode in `mode` (`reference` or `seeded:N`).
    fn reset(&mut self, i: usize, mode: &str) -> PyResult<()> {
        self.check_index(i)?;
        let r = reset_of(mode)?;
        let obs = &mut self.obs[i * self.obs_dim..(i + 1) * self.obs_dim];
        self.envs[i]
            .reset(r, obs)
            .map_err(|e| value(format!("env {i}: {e}")))
    }

    /// Every env's current observation, `(num_envs, obs_dim)`.
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        PyArray1::from_slice(py, &self.obs).reshape([self.envs.len(), self.obs_dim])
    }

    /// Step every env whose `skip` is false with its row of `actions`, in native threads
    /// without the GIL: `(obs, rewards, terminated, unstable)`, a skipped env's reward 0 and
    /// flags false, its observation as it was — or, if `resets` names it, its first
    /// observation: `resets` lists `(i, draws)` for skipped envs to start a new episode in the
    /// same threads (from gym's `draws`, as `reset_from`; None: the reference start).
    #[pyo3(signature = (actions, skip, resets = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
        skip: PyReadonlyArray1<'py, bool>,
        resets: Option<Vec<(usize, Option<PyReadonlyArray1<'py, f64>>)>>,
    ) -> PyResult<StepArrays<'py>> {
        let n = self.envs.len();
        let shape = actions.shape();
        if shape != [n, self.act_dim] {
            return Err(value(format!(
                "actions have shape {shape:?}; give ({n}, {}) — one row per env",
                self.act_dim
            )));
        }
        let skip = skip.as_slice().map_err(value)?;
        if skip.len() != n {
            return Err(value(format!(
                "skip has {} values for {n} envs",
                skip.len()
            )));
        }
        // The episodes to start, by env: `Some(None)` the reference start, `Some(Some(d))`
        // gym's draws `d`; only skipped envs (their step is the reset).
        let mut starts: Vec<Option<Option<Vec<f64>>>> = vec![None; n];
        for (i, draws) in resets.unwrap_or_default() {
            self.check_index(i)?;
            if !skip[i] {
                return Err(value(format!("env {i} is reset but not skipped")));
            }
            starts[i] = Some(match draws {
                Some(d) => Some(d.as_slice().map_err(value)?.to_vec()),
                None => None,
            });
        }
        // Copied under the GIL: no Python code can change them while the threads read them.
        self.act.copy_from_slice(actions.as_slice().map_err(value)?);
        let skip = skip.to_vec();
        let (d, a) = (self.obs_dim, self.act_dim);
        let VecEnv {
            envs,
            obs,
            act,
            steps,
            pool,
            work_ns,
            ..
        } = self;
        let pool = pool.as_ref().filter(|_| *work_ns >= PARALLEL_MIN_WORK_NS);
        let work = AtomicU64::new(0);
        let result: Result<(), String> = py.detach(|| {
            let one = |(k, (((env, o), a), s)): EnvRow<'_>| {
                let t0 = Instant::now();
                *s = if skip[k] {
                    match &starts[k] {
                        Some(Some(d)) => env.reset_from(d, o),
                        Some(None) => env.reset(Reset::Reference, o),
                        None => Ok(()),
                    }
                    .map_err(|e| format!("env {k}: {e}"))?;
                    Step::default()
                } else {
                    env.step(a, o).map_err(|e| format!("env {k}: {e}"))?
                };
                let ns = u64::try_from(t0.elapsed().as_nanos()).unwrap_or(u64::MAX);
                work.fetch_add(ns, Ordering::Relaxed);
                Ok(())
            };
            match pool {
                Some(p) => p.install(|| {
                    let chunk = n.div_ceil(p.current_num_threads()).max(1);
                    envs.par_iter_mut()
                        .zip(obs.par_chunks_mut(d))
                        .zip(act.par_chunks(a))
                        .zip(steps.par_iter_mut())
                        .enumerate()
                        .with_min_len(chunk)
                        .try_for_each(one)
                }),
                None => envs
                    .iter_mut()
                    .zip(obs.chunks_mut(d))
                    .zip(act.chunks(a))
                    .zip(steps.iter_mut())
                    .enumerate()
                    .try_for_each(one),
            }
        });
        result.map_err(value)?;
        *work_ns = work.into_inner();
        let rewards: Vec<f64> = self.steps.iter().map(|s| s.reward).collect();
        let terminated: Vec<bool> = self.steps.iter().map(|s| s.terminated).collect();
        let unstable: Vec<bool> = self.steps.iter().map(|s| s.unstable).collect();
        Ok((
            PyArray1::from_slice(py, &self.obs).reshape([n, d])?,
            PyArray1::from_vec(py, rewards),
            PyArray1::from_vec(py, terminated),
            PyArray1::from_vec(py, unstable),
        ))
    }
}
