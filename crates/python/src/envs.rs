//! One environment (`Env`) and many stepped together in native threads (`VecEnv`), with
//! numpy arrays in and out; the Python classes in `generalist/envs.py` and
//! `generalist/vector.py` make them Gymnasium envs.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};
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

use crate::crew::Crew;
use crate::errors::{body as body_err, morph as morph_err, task as task_err, value};
use crate::numpy_rng::{NumpyPcg64, Pcg64Parts};
use crate::options::options_of;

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

/// `options` for a view of `render` pixels if given (the MuJoCo models' offscreen buffer and
/// look; the simulation is the same).
fn look(task: Task, options: &TaskOptions, render: Option<(u32, u32)>) -> PyResult<TaskOptions> {
    #[cfg(feature = "render")]
    let opts = match render {
        Some((w, h)) => render::with_render_look(task, options, w, h),
        None => options.clone(),
    };
    #[cfg(not(feature = "render"))]
    let opts = {
        let _ = task;
        if render.is_some() {
            return Err(value(
                "this build of generalist has no renderer (built without the `render` feature)",
            ));
        }
        options.clone()
    };
    Ok(opts)
}

/// Build `task`'s model for `body` under `options`, for a view of `render` pixels if given.
fn build(
    task: Task,
    body: Morphology,
    options: &TaskOptions,
    render: Option<(u32, u32)>,
) -> PyResult<TaskModel> {
    TaskModel::build(task, body, &look(task, options, render)?).map_err(task_err)
}

/// A `w × h` view of one env: made at its first picture, dropped with its model.
#[cfg(feature = "render")]
type View = Option<render::Viewer>;
#[cfg(not(feature = "render"))]
type View = ();

/// `env`'s current state drawn as an `(h, w, 3)` uint8 array, by `view` (made now if it is not
/// yet), or the reason there is no picture.
fn frame<'py>(
    py: Python<'py>,
    view: &mut View,
    size: Option<(u32, u32)>,
    model: &TaskModel,
    env: &TaskEnv,
) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
    #[cfg(feature = "render")]
    {
        let Some((w, h)) = size else {
            return Err(value(
                "render() needs the env made with render_mode=\"rgb_array\"",
            ));
        };
        if view.is_none() {
            *view = Some(render::Viewer::new(model, w, h).map_err(value)?);
        }
        let v = view.as_mut().ok_or_else(|| value("no viewer"))?;
        let rgba = v.draw(env).map_err(value)?;
        let rgb: Vec<u8> = rgba
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        PyArray1::from_vec(py, rgb).reshape([h as usize, w as usize, 3])
    }
    #[cfg(not(feature = "render"))]
    {
        let _ = (py, view, size, model, env);
        Err(value(
            "this build of generalist has no renderer (built without the `render` feature)",
        ))
    }
}

/// Whether two observations are the same bit for bit (NaN included).
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Whether an env of `task` that has started `episodes` episodes since it was made can be made
/// again by replaying only the episode under way: always, but for the Biped after its first
/// episode — its Box2D world lives on from episode to episode (as Gymnasium's does, bodies
/// destroyed and made anew in it), and keeps in its broad phase and contacts what earlier
/// episodes left, which changes later steps; a fresh world replaying the last episode would
/// step differently.
fn replayable(task: Task, episodes: u64) -> Result<(), String> {
    if task != registry::BIPED || episodes <= 1 {
        return Ok(());
    }
    Err(format!(
        "this {task} env cannot be pickled or copied: it has started {episodes} episodes, and \
         its Box2D world keeps state of the earlier ones (as Gymnasium's BipedalWalker does) that \
         replaying the episode under way cannot make again; copy it before its second reset, \
         or make a new env"
    ))
}

/// What a replayed env must come back to, or a `SimulationError` saying it did not.
fn check_replay(what: &str, got: &[f64], want: &[f64]) -> PyResult<()> {
    if same_bits(got, want) {
        Ok(())
    } else {
        Err(crate::errors::SimulationError::new_err(format!(
            "{what}: replaying its episode gave another state than the one saved (a build \
             whose simulator differs from the one that saved it?)"
        )))
    }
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
    size: Option<(u32, u32)>,
    view: View,
    /// How the episode under way started (`drawn`: from `draws`; else a reset mode), None
    /// before the first reset; and its actions since, one row after another: enough to make
    /// the env again where it is (`snapshot`, `restore`).
    start: Option<String>,
    history: Vec<f64>,
    /// Episodes started since the env was made.
    episodes: u64,
}

#[pymethods]
impl Env {
    /// `Env(task, body, space="paper", options=None, render_size=None)`: `options` is a dict
    /// of task options (None: Gymnasium's own); `render_size=(w, h)` makes `render()` work.
    #[new]
    #[pyo3(signature = (task, body, space = "paper", options = None, render_size = None))]
    fn new(
        task: &str,
        body: Vec<f64>,
        space: &str,
        options: Option<&Bound<'_, PyDict>>,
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
            size: render_size,
            view: View::default(),
            start: None,
            history: Vec::new(),
            episodes: 0,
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
        self.started("drawn");
        self.draws.clear();
        self.draws.extend_from_slice(d);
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
        self.started("drawn");
        Ok((PyArray1::from_slice(py, &self.obs), rng.parts()))
    }

    /// Start an episode in `mode` (`reference` or `seeded:N`); returns the first observation.
    fn reset<'py>(&mut self, py: Python<'py>, mode: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.env
            .reset(reset_of(mode)?, &mut self.obs)
            .map_err(task_err)?;
        self.started(mode);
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
        if self.start.is_some() {
            self.history.extend_from_slice(a);
        }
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
        frame(py, &mut self.view, self.size, &self.model, &self.env)
    }

    /// What makes this env again where it is: `(start, draws, actions, obs)` — how the episode
    /// under way started (None before the first reset), its start draws, its actions since
    /// (`steps × act_dim` values), and the observation now. A `SimulationError` for an env
    /// that replaying cannot make again (a Biped after its first episode).
    #[allow(clippy::type_complexity)]
    fn snapshot(&self) -> PyResult<(Option<String>, Vec<f64>, Vec<f64>, Vec<f64>)> {
        replayable(self.model.task(), self.episodes)
            .map_err(crate::errors::SimulationError::new_err)?;
        Ok((
            self.start.clone(),
            self.draws.clone(),
            self.history.clone(),
            self.obs.clone(),
        ))
    }

    /// Make this env (just made, of the same task, body and options) where `snapshot` found
    /// the one it was taken of, by starting its episode again and replaying its actions; a
    /// `SimulationError` if it does not come back to the saved observation.
    fn restore(
        &mut self,
        start: Option<String>,
        draws: Vec<f64>,
        actions: Vec<f64>,
        obs: Vec<f64>,
    ) -> PyResult<()> {
        let Some(mode) = start else {
            return Ok(());
        };
        if mode == "drawn" {
            self.env
                .reset_from(&draws, &mut self.obs)
                .map_err(task_err)?;
        } else {
            self.env
                .reset(reset_of(&mode)?, &mut self.obs)
                .map_err(task_err)?;
        }
        let a = self.env.act_dim().max(1);
        for row in actions.chunks(a) {
            self.env.step(row, &mut self.obs).map_err(task_err)?;
        }
        check_replay(self.model.task().name(), &self.obs, &obs)?;
        self.start = Some(mode);
        self.draws = draws;
        self.history = actions;
        self.episodes = 1;
        Ok(())
    }
}

impl Env {
    /// An episode started (`how`: `drawn` or the reset mode): its history starts empty.
    fn started(&mut self, how: &str) {
        self.start = Some(how.to_string());
        self.history.clear();
        self.episodes += 1;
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

/// When an env whose episode ended starts the next: Gymnasium's `AutoresetMode`s, by their
/// values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Autoreset {
    /// `NextStep`: the env's next step starts it (reward 0, neither flag).
    NextStep,
    /// `SameStep`: the step that ended it starts the next, the last observation kept aside.
    SameStep,
    /// `Disabled`: only a reset starts it; a step before that is refused.
    Disabled,
}

impl Autoreset {
    fn parse(mode: &str) -> PyResult<Autoreset> {
        match mode {
            "NextStep" => Ok(Autoreset::NextStep),
            "SameStep" => Ok(Autoreset::SameStep),
            "Disabled" => Ok(Autoreset::Disabled),
            other => Err(value(format!(
                "autoreset_mode is `{other}`: give NextStep, SameStep or Disabled"
            ))),
        }
    }
}

/// One env of a vector env and its episode's bookkeeping (what Gymnasium's `TimeLimit` and
/// the vector env's autoreset keep per env).
struct Slot {
    env: TaskEnv,
    /// The env's `np_random`, when its start draws are made natively.
    rng: Option<NumpyPcg64>,
    /// The start draws of the episode under way or being started (made here, or given by
    /// Python).
    draws: Vec<f64>,
    /// Python gave `draws` for the next start.
    given: bool,
    /// An episode has started since the env was made (or its body changed).
    started: bool,
    /// The actions of the episode under way, one row after another (what `restore` replays).
    history: Vec<f64>,
    /// Episodes started since the env was made.
    episodes: u64,
    /// The env must be reset before it steps: never reset, or a new body.
    needs_reset: bool,
    /// The episode has ended: the env's next step (or reset) starts a new one.
    pending: bool,
    /// What the env's last step reported (all zero for a step that started an episode), and
    /// whether it reached the step limit.
    step: Step,
    truncated: bool,
    /// How long the env's last step and its last start took, in ns (0 before one was timed):
    /// a shared vector step takes the dearest envs first ([`VecEnv::run`]).
    cost_ns: [u64; 2],
}

impl Slot {
    fn new(env: TaskEnv) -> Slot {
        Slot {
            env,
            rng: None,
            draws: Vec::new(),
            given: false,
            started: false,
            history: Vec::new(),
            episodes: 0,
            needs_reset: true,
            pending: true,
            step: Step::default(),
            truncated: false,
            cost_ns: [0; 2],
        }
    }

    /// Start a new episode, its first observation into `obs` (the last step's report kept).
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
        self.history.clear();
        self.started = true;
        self.episodes += 1;
        self.needs_reset = false;
        self.pending = false;
        Ok(())
    }

    /// Whether the env can start its next episode itself (Python need not give draws).
    fn draws_itself(&self, from: StartFrom) -> bool {
        from == StartFrom::Reference || self.rng.is_some()
    }

    /// One step of the current episode; a step at the limit `max_steps` truncates it, as
    /// Gymnasium's `TimeLimit` does (whether or not it also terminated).
    fn advance(&mut self, action: &[f64], obs: &mut [f64], max_steps: u64) -> Result<(), String> {
        self.step = self.env.step(action, obs).map_err(|e| e.to_string())?;
        self.history.extend_from_slice(action);
        let elapsed = (self.history.len() / action.len().max(1)) as u64;
        self.truncated = elapsed >= max_steps;
        self.pending = self.step.terminated || self.step.unstable || self.truncated;
        Ok(())
    }

    /// Start again the episode `draws` started and replay `actions` (as `advance` took them).
    fn replay(
        &mut self,
        from: StartFrom,
        draws: &[f64],
        actions: &[f64],
        act_dim: usize,
        obs: &mut [f64],
        max_steps: u64,
    ) -> Result<(), String> {
        self.draws.clear();
        self.draws.extend_from_slice(draws);
        self.given = true;
        self.start(from, &[], obs)?;
        for row in actions.chunks(act_dim.max(1)) {
            self.advance(row, obs, max_steps)?;
        }
        Ok(())
    }
}

/// What one env's `snapshot` holds: whether an episode started, whether it must be reset,
/// its start draws, its actions since, its generator now, its observation now.
type SlotState = (bool, bool, Vec<f64>, Vec<f64>, Option<Pcg64Parts>, Vec<f64>);

/// One claim of a vector step: its index, and its envs' slots, observation rows,
/// final-observation rows and action rows.
type EnvRun<'a> = (
    usize,
    (((&'a mut [Slot], &'a mut [f64]), &'a mut [f64]), &'a [f64]),
);

/// Many environments of one task, one per body, stepped together in native threads with the
/// GIL released; observations, actions and rewards are numpy arrays of all of them. Each env
/// keeps its own step count and restarts itself as Gymnasium's `AutoresetMode` says (the next
/// step, the same step, or never), its start drawn in the worker threads from its own copy of
/// numpy's generator (or, for a task whose draws only numpy makes, from draws Python gives).
#[pyclass(unsendable, module = "generalist._native")]
pub(crate) struct VecEnv {
    models: Vec<TaskModel>,
    slots: Vec<Slot>,
    obs: Vec<f64>,
    /// Under `SameStep`, the last observation of each episode the last step ended.
    finals: Vec<f64>,
    act: Vec<f64>,
    obs_dim: usize,
    act_dim: usize,
    groups: Vec<StartDraw>,
    from: StartFrom,
    autoreset: Autoreset,
    max_steps: u64,
    space: String,
    /// The task options the models were built with (with the render look, if any).
    opts: TaskOptions,
    size: Option<(u32, u32)>,
    views: Vec<View>,
    /// The worker threads that build the models and replay a snapshot (None: one thread).
    pool: Option<rayon::ThreadPool>,
    /// The threads that step the envs beside the calling one (None: one thread).
    crew: Option<Crew>,
    /// The envs' own stepping time in the last step, in ns, summed over the envs (`u64::MAX`
    /// before the first): the next step runs in the calling thread alone unless it is worth
    /// sharing ([`worth_sharing`]).
    work_ns: u64,
    /// The order in which a shared step's claims are taken, and the columns a step returns
    /// before numpy copies them: kept so that a step allocates nothing of its own.
    order: Vec<usize>,
    rewards: Vec<f64>,
    flags: Vec<bool>,
}

/// `buf` holding the values of `values`, its allocation reused.
fn column<T>(buf: &mut Vec<T>, values: impl Iterator<Item = T>) -> &[T] {
    buf.clear();
    buf.extend(values);
    buf
}

/// Step work (summed over the envs) below which a vector step runs in the calling thread.
const PARALLEL_MIN_WORK_NS: u64 = 50_000;
/// A mean env's step below which a vector step runs in the calling thread, however many envs.
const PARALLEL_MIN_ENV_NS: u64 = 1_000;

/// Whether a vector step of `n` envs whose last step's work was `work_ns` is worth sharing
/// with the helper threads. Measured on 2026-12-24 (2 cores, otherwise idle; µs a vector step,
/// one thread against two with these rules switched off): sharing costs about 1 µs a step
/// (CartPole, 16 envs: 6.4 → 7.2) and pays from a few MuJoCo envs on (HalfCheetah, ~27 µs an
/// env: 2 envs 57 → 42, 8 envs 224 → 119; Hopper, 2 envs 110 → 64), so above
/// [`PARALLEL_MIN_WORK_NS`] of work; but CartPole, whose env step takes some 30 ns, never
/// gained, at any size (64 envs 8.3 → 8.2, 256: 15 → 22, 1,024: 45 → 52, 4,096: 170 → 195):
/// there the step's cost is moving memory, not arithmetic. Hence also
/// [`PARALLEL_MIN_ENV_NS`], which no MuJoCo or Box2D env (20 µs and more) is near. Which
/// thread steps an env never changes its numbers.
fn worth_sharing(n: usize, work_ns: u64) -> bool {
    work_ns == u64::MAX
        || (work_ns >= PARALLEL_MIN_WORK_NS && work_ns / (n.max(1) as u64) >= PARALLEL_MIN_ENV_NS)
}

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

    /// The envs `which` says, as a mask (None: all).
    fn mask(&self, which: Option<Vec<bool>>) -> PyResult<Vec<bool>> {
        let n = self.slots.len();
        match which {
            None => Ok(vec![true; n]),
            Some(m) if m.len() == n => Ok(m),
            Some(m) => Err(value(format!("a mask of {} for {n} envs", m.len()))),
        }
    }

    /// Start or step the envs of `mask` (None: every env), each by its `pending` flag, with
    /// its row of `self.act`, with the helper threads when the last step was worth sharing,
    /// without the GIL; under `SameStep` (when `step`), an env whose episode ends keeps its
    /// last observation in `finals` and starts the next at once if it draws its starts itself.
    /// Allocates nothing.
    fn run(&mut self, py: Python<'_>, mask: Option<&[bool]>, step: bool) -> PyResult<()> {
        let (d, a) = (self.obs_dim, self.act_dim);
        let VecEnv {
            slots,
            obs,
            finals,
            act,
            groups,
            from,
            autoreset,
            max_steps,
            crew,
            work_ns,
            order,
            ..
        } = self;
        let (groups, from, max_steps) = (&groups[..], *from, *max_steps);
        let same_step = step && *autoreset == Autoreset::SameStep;
        let n = slots.len();
        let crew = crew.as_ref().filter(|_| worth_sharing(n, *work_ns));
        let per_claim = match crew {
            None => n,
            Some(c) => claim_size(n, *work_ns, c.threads()),
        };
        let work = AtomicU64::new(0);
        let result: Result<(), String> = py.detach(|| {
            let one = |k: usize, slot: &mut Slot, o: &mut [f64], f: &mut [f64], a: &[f64]| {
                if mask.is_some_and(|m| !m[k]) {
                    return Ok(());
                }
                if slot.pending {
                    slot.start(from, groups, o).map(|()| {
                        slot.step = Step::default();
                        slot.truncated = false;
                    })
                } else {
                    slot.advance(a, o, max_steps).and_then(|()| {
                        if !(same_step && slot.pending) {
                            return Ok(());
                        }
                        f.copy_from_slice(o);
                        if slot.draws_itself(from) {
                            slot.start(from, groups, o)
                        } else {
                            Ok(())
                        }
                    })
                }
                .map_err(|e| format!("env {k}: {e}"))
            };
            // The envs of one claim, one after another, timed together.
            let claim = |(c, (((s, o), f), acts)): EnvRun<'_>| {
                let t0 = Instant::now();
                let starts = usize::from(s.first().is_some_and(|x| x.pending));
                let done = s
                    .iter_mut()
                    .zip(o.chunks_mut(d))
                    .zip(f.chunks_mut(d))
                    .zip(acts.chunks(a))
                    .enumerate()
                    .try_for_each(|(j, (((slot, o), f), a))| one(c * per_claim + j, slot, o, f, a));
                let ns = u64::try_from(t0.elapsed().as_nanos()).unwrap_or(u64::MAX);
                work.fetch_add(ns, Ordering::Relaxed);
                if let [one] = s {
                    one.cost_ns[starts] = ns;
                }
                done
            };
            match crew {
                Some(c) => {
                    order.clear();
                    order.extend(0..n.div_ceil(per_claim));
                    if per_claim == 1 {
                        // The dearest first, by what each env's last step or start (whichever
                        // it does now) took, so that the cheap ones fill the end (a MuJoCo
                        // env's start costs less than its step, a Biped's more): the threads
                        // then end together. The order changes no env's numbers.
                        order.sort_unstable_by_key(|&k| {
                            let s = &slots[k];
                            let cost = if mask.is_none_or(|m| m[k]) {
                                s.cost_ns[usize::from(s.pending)]
                            } else {
                                0
                            };
                            (std::cmp::Reverse(cost), k)
                        });
                    }
                    let parts = Claims::new(slots, obs, finals, act, (d, a), per_claim);
                    // SAFETY: `shared` hands each index of `order`, a permutation of the
                    // claims, to one call only, so no two live parts overlap.
                    shared(c, order, |k| claim(unsafe { parts.part(k) }))
                }
                None => slots
                    .chunks_mut(per_claim)
                    .zip(obs.chunks_mut(per_claim * d))
                    .zip(finals.chunks_mut(per_claim * d))
                    .zip(act.chunks(per_claim * a))
                    .enumerate()
                    .try_for_each(claim),
            }
        });
        result.map_err(value)?;
        *work_ns = work.into_inner();
        Ok(())
    }

    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        PyArray1::from_slice(py, &self.obs).reshape([self.slots.len(), self.obs_dim])
    }

    /// A `ResetNeededError` if an env may not step now: never reset, a new body, or (with
    /// autoreset disabled) an episode that ended.
    fn check_steppable(&self) -> PyResult<()> {
        let held: Vec<usize> = (0..self.slots.len())
            .filter(|&i| {
                let s = &self.slots[i];
                s.needs_reset || (self.autoreset == Autoreset::Disabled && s.pending)
            })
            .collect();
        if held.is_empty() {
            return Ok(());
        }
        let why = if self.autoreset == Autoreset::Disabled {
            "whose episodes ended (autoreset is disabled), or that were never reset or have a \
             new body"
        } else {
            "never reset since they were made or given a new body"
        };
        Err(crate::errors::ResetNeededError::new_err(format!(
            "envs {held:?} cannot step: {why}; reset them first (reset(), or reset(options=\
             {{\"reset_mask\": mask}}) for some)"
        )))
    }
}

/// The work of one claim of a parallel vector step (envs a thread takes at a time), by the
/// last step's: taking an env costs a thread some 0.2–0.5 µs (shared counters moving between
/// the cores), as much as a CartPole env's step, so cheap envs are taken many at a time.
const CLAIM_NS: u64 = 10_000;

/// Envs a claim of a step of `n` envs whose last step took `work_ns` (summed), on `threads`
/// threads: about [`CLAIM_NS`] of work, at least one env, and at most what leaves every
/// thread two claims (one env a claim before any step has been timed).
fn claim_size(n: usize, work_ns: u64, threads: usize) -> usize {
    if work_ns == u64::MAX || n == 0 {
        return 1;
    }
    let per_env = (work_ns / n as u64).max(1);
    let want = usize::try_from(CLAIM_NS.div_ceil(per_env)).unwrap_or(n);
    want.clamp(1, n.div_ceil(2 * threads.max(1)).max(1))
}

/// A vector step's buffers, handed out claim by claim to the threads that take them: the
/// slots, observation rows, final-observation rows and action rows of envs
/// `k · per_claim ..`, without building the claims' borrows beforehand (which would allocate
/// every step).
struct Claims<'a> {
    slots: *mut Slot,
    obs: *mut f64,
    finals: *mut f64,
    act: *const f64,
    n: usize,
    dims: (usize, usize),
    per_claim: usize,
    _borrows: std::marker::PhantomData<(&'a mut [Slot], &'a mut [f64], &'a [f64])>,
}

// SAFETY: `Claims` only hands out disjoint parts of buffers it borrows mutably for `'a` (see
// `part`), whose contents may move between threads: `f64`, and `Slot`, which is `Send`
// (`_slots_are_send` fails to compile otherwise).
unsafe impl Sync for Claims<'_> {}

/// Compiles only while a `Slot` may be sent to another thread, as `Claims` needs.
fn _slots_are_send() {
    fn send<T: Send>() {}
    send::<Slot>();
}

impl<'a> Claims<'a> {
    /// The buffers of `slots.len()` envs of observation and action sizes `dims`.
    ///
    /// # Panics
    /// When a buffer's length does not fit the number of envs (a bug: the vector env keeps
    /// them in step).
    fn new(
        slots: &'a mut [Slot],
        obs: &'a mut [f64],
        finals: &'a mut [f64],
        act: &'a [f64],
        dims: (usize, usize),
        per_claim: usize,
    ) -> Self {
        let n = slots.len();
        assert!(
            obs.len() == n * dims.0 && finals.len() == n * dims.0 && act.len() == n * dims.1,
            "the vector env's buffers do not fit its {n} envs"
        );
        Claims {
            slots: slots.as_mut_ptr(),
            obs: obs.as_mut_ptr(),
            finals: finals.as_mut_ptr(),
            act: act.as_ptr(),
            n,
            dims,
            per_claim: per_claim.max(1),
            _borrows: std::marker::PhantomData,
        }
    }

    /// Claim `k`'s envs (the last claim may be short).
    ///
    /// # Safety
    /// While a part is in use, no other call may be given the same `k`.
    unsafe fn part(&self, k: usize) -> EnvRun<'a> {
        let (d, a) = self.dims;
        let lo = (k * self.per_claim).min(self.n);
        let len = self.per_claim.min(self.n - lo);
        // SAFETY: `lo + len ≤ n`, and each buffer holds `n` rows (checked in `new`), so every
        // range lies inside its buffer, borrowed for `'a`; different claims' ranges are
        // disjoint, and the caller gives each claim to one call at a time.
        unsafe {
            (
                k,
                (
                    (
                        (
                            std::slice::from_raw_parts_mut(self.slots.add(lo), len),
                            std::slice::from_raw_parts_mut(self.obs.add(lo * d), len * d),
                        ),
                        std::slice::from_raw_parts_mut(self.finals.add(lo * d), len * d),
                    ),
                    std::slice::from_raw_parts(self.act.add(lo * a), len * a),
                ),
            )
        }
    }
}

/// `f` on every claim of `order`, by the calling thread and `crew`'s helpers together, each
/// taking the next claim as it finishes one, so that a claim that takes long (a Biped's new
/// episode) delays no other; each claim is given to one call only. After an error no further
/// claim is started; the error of the lowest claim is returned. Which thread runs a claim never
/// changes what it computes. Allocates nothing.
fn shared(
    crew: &Crew,
    order: &[usize],
    f: impl Fn(usize) -> Result<(), String> + Sync,
) -> Result<(), String> {
    let (next, stop) = (AtomicUsize::new(0), AtomicBool::new(false));
    let failed: Mutex<Option<(usize, String)>> = Mutex::new(None);
    let take = || loop {
        let i = next.fetch_add(1, Ordering::SeqCst);
        let k = match order.get(i) {
            Some(&k) if !stop.load(Ordering::SeqCst) => k,
            _ => break,
        };
        if let Err(e) = f(k) {
            stop.store(true, Ordering::SeqCst);
            let mut first = failed.lock().unwrap_or_else(PoisonError::into_inner);
            if first.as_ref().is_none_or(|(j, _)| k < *j) {
                *first = Some((k, e));
            }
        }
    };
    crew.run(&take)?;
    match failed.into_inner().unwrap_or_else(PoisonError::into_inner) {
        Some((_, e)) => Err(e),
        None => Ok(()),
    }
}

#[pymethods]
impl VecEnv {
    /// `VecEnv(task, bodies, space="paper", options=None, threads=None, max_episode_steps=1000,
    /// reset="gymnasium", autoreset="NextStep", render_size=None)`: one env per body, under
    /// the dict of task options `options` (None: Gymnasium's own); `threads`
    /// native threads step them (None: one per core; 1: no threads); an episode is truncated
    /// at `max_episode_steps`; `reset` is `gymnasium` (Gymnasium's draws) or `reference` (the
    /// authors' seed-0 start); `autoreset` an `AutoresetMode`'s value; `render_size=(w, h)`
    /// makes `render` work.
    #[new]
    #[pyo3(signature = (task, bodies, space = "paper", options = None, threads = None,
                        max_episode_steps = 1000, reset = "gymnasium", autoreset = "NextStep",
                        render_size = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        task: &str,
        bodies: Vec<Vec<f64>>,
        space: &str,
        options: Option<&Bound<'_, PyDict>>,
        threads: Option<usize>,
        max_episode_steps: u64,
        reset: &str,
        autoreset: &str,
        render_size: Option<(u32, u32)>,
    ) -> PyResult<Self> {
        let t = task_of(task)?;
        let opts = look(t, &options_of(options)?, render_size)?;
        let from = match reset {
            "gymnasium" => StartFrom::Gym,
            "reference" => StartFrom::Reference,
            other => {
                return Err(value(format!(
                    "reset is `{other}`: give gymnasium or reference"
                )))
            }
        };
        let autoreset = Autoreset::parse(autoreset)?;
        if max_episode_steps == 0 {
            return Err(value("max_episode_steps is 0: give at least 1"));
        }
        let pool = match threads {
            Some(1) => None,
            n => Some(experiment::pool(n).map_err(crate::errors::experiment)?),
        };
        let models = compile(t, space, &bodies, &opts, pool.as_ref())?;
        let crew = match pool.as_ref().map(rayon::ThreadPool::current_num_threads) {
            Some(k) if k > 1 => Some(Crew::new(k - 1).map_err(|e| {
                value(format!(
                    "cannot start the vector env's {} worker threads: {e}",
                    k - 1
                ))
            })?),
            _ => None,
        };
        let slots = models
            .iter()
            .map(|m| Ok(Slot::new(m.make_env().map_err(task_err)?)))
            .collect::<PyResult<Vec<_>>>()?;
        let (obs_dim, act_dim) = (slots[0].env.obs_dim(), slots[0].env.act_dim());
        let groups = slots[0].env.start_draws();
        let n = slots.len();
        Ok(VecEnv {
            views: (0..n).map(|_| View::default()).collect(),
            models,
            slots,
            obs: vec![0.0; n * obs_dim],
            finals: vec![0.0; n * obs_dim],
            act: vec![0.0; n * act_dim],
            obs_dim,
            act_dim,
            groups,
            from,
            autoreset,
            max_steps: max_episode_steps,
            space: space.to_string(),
            opts,
            size: render_size,
            crew,
            pool,
            work_ns: u64::MAX,
            order: Vec::with_capacity(n),
            rewards: Vec::with_capacity(n),
            flags: Vec::with_capacity(n),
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
    /// Simulated seconds per step (the same in every env).
    #[getter]
    fn dt(&self) -> f64 {
        self.models[0].dt()
    }
    /// Names of the pose values ([`VecEnv::pose`]).
    #[getter]
    fn pose_columns(&self) -> Vec<&'static str> {
        self.slots[0].env.pose_columns().to_vec()
    }
    /// The bodies, one list of values per env.
    #[getter]
    fn bodies(&self) -> Vec<Vec<f64>> {
        self.models
            .iter()
            .map(|m| m.morphology().values().to_vec())
            .collect()
    }

    /// Give the envs `which` the bodies `rows` (of the vector env's space), all checked and
    /// built before any env changes; each must then be reset before it steps again.
    fn set_bodies(&mut self, which: Vec<usize>, rows: Vec<Vec<f64>>) -> PyResult<()> {
        if which.len() != rows.len() {
            return Err(value(format!(
                "{} bodies for {} envs",
                rows.len(),
                which.len()
            )));
        }
        for &i in &which {
            self.check_index(i)?;
        }
        let t = self.models[0].task();
        let (k, _) = t.info().space(&self.space).map_err(value)?;
        let built = which
            .iter()
            .zip(&rows)
            .map(|(&i, b)| {
                let m = Morphology::checked(t, k, b)
                    .map_err(|e| body_err(format!("the body of env {i}: {e}")))?;
                let model = TaskModel::build(t, m, &self.opts).map_err(task_err)?;
                let env = model.make_env().map_err(task_err)?;
                Ok((model, env))
            })
            .collect::<PyResult<Vec<_>>>()?;
        for (&i, (model, env)) in which.iter().zip(built) {
            self.models[i] = model;
            let rng = self.slots[i].rng.take();
            self.slots[i] = Slot::new(env);
            self.slots[i].rng = rng;
            self.views[i] = View::default();
        }
        Ok(())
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

    /// The envs whose next start (the next step's, or under `SameStep` the one the last step
    /// owes) needs start draws Python must give (those without a generator of their own).
    fn pending(&self) -> Vec<usize> {
        self.slots
            .iter()
            .enumerate()
            .filter(|(_, s)| s.pending && !s.draws_itself(self.from))
            .map(|(i, _)| i)
            .collect()
    }

    /// Start a new episode in every env of `mask` (None: all; from `draws`, `(i, draws)`
    /// pairs, for those Python draws for); returns the observations of all envs, `(num_envs,
    /// obs_dim)` (those outside the mask as they were).
    #[pyo3(signature = (draws = None, mask = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        draws: Option<Vec<(usize, PyReadonlyArray1<'py, f64>)>>,
        mask: Option<Vec<bool>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mask = self.mask(mask)?;
        for (s, &m) in self.slots.iter_mut().zip(&mask) {
            if m {
                s.pending = true;
                s.given = false;
            }
        }
        self.take_draws(draws)?;
        self.run(py, Some(&mask), false)?;
        self.observations(py)
    }

    /// Under `SameStep`, start the envs whose episodes the last step ended and that could not
    /// start their next one themselves, from `draws` (`(i, draws)` pairs); returns all
    /// observations.
    fn start_pending<'py>(
        &mut self,
        py: Python<'py>,
        draws: Vec<(usize, PyReadonlyArray1<'py, f64>)>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mut mask = vec![false; self.slots.len()];
        for (i, _) in &draws {
            self.check_index(*i)?;
            mask[*i] = true;
        }
        self.take_draws(Some(draws))?;
        self.run(py, Some(&mask), false)?;
        self.observations(py)
    }

    /// Under `SameStep`, the last observation of each episode the last step ended (other rows
    /// are stale), `(num_envs, obs_dim)`.
    fn final_observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        PyArray1::from_slice(py, &self.finals).reshape([self.slots.len(), self.obs_dim])
    }

    /// Step every env with its row of `actions`, in native threads without the GIL — under
    /// `NextStep` an env whose episode ended in the last step starts a new one instead (reward
    /// 0, no flag, its first observation; from `draws` if Python gives them, `(i, draws)`
    /// pairs), under `SameStep` an env whose episode ends starts the next at once (Python
    /// gives the draws of those it `pending` names, `start_pending`), and under `Disabled` an
    /// ended episode is refused: `(obs, rewards, terminated, truncated, unstable)`.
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
        self.check_steppable()?;
        self.take_draws(draws)?;
        // Copied under the GIL: no Python code can change them while the threads read them.
        self.act.copy_from_slice(actions.as_slice().map_err(value)?);
        self.run(py, None, true)?;
        let obs = self.observations(py)?;
        let (s, rewards, flags) = (&self.slots, &mut self.rewards, &mut self.flags);
        Ok((
            obs,
            PyArray1::from_slice(py, column(rewards, s.iter().map(|s| s.step.reward))),
            PyArray1::from_slice(
                py,
                column(
                    flags,
                    s.iter().map(|s| s.step.terminated || s.step.unstable),
                ),
            ),
            PyArray1::from_slice(py, column(flags, s.iter().map(|s| s.truncated))),
            PyArray1::from_slice(py, column(flags, s.iter().map(|s| s.step.unstable))),
        ))
    }

    /// Env `i`'s current state drawn as an `(h, w, 3)` uint8 array.
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        i: usize,
    ) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        self.check_index(i)?;
        frame(
            py,
            &mut self.views[i],
            self.size,
            &self.models[i],
            &self.slots[i].env,
        )
    }

    /// Env `i`'s body's absolute pose now (`pose_columns` names the values).
    fn pose(&self, i: usize) -> PyResult<Vec<f64>> {
        self.check_index(i)?;
        let env = &self.slots[i].env;
        let mut p = vec![0.0; env.pose_columns().len()];
        env.pose(&mut p);
        Ok(p)
    }

    /// What makes these envs again where they are, one `(started, needs_reset, draws,
    /// actions, generator, obs)` per env: whether an episode started, whether the env must be
    /// reset before it steps, the start draws and actions since of its episode, its generator
    /// now, its observation now.
    fn snapshot(&self) -> PyResult<Vec<SlotState>> {
        let d = self.obs_dim;
        let task = self.models[0].task();
        for (i, s) in self.slots.iter().enumerate() {
            replayable(task, s.episodes)
                .map_err(|e| crate::errors::SimulationError::new_err(format!("env {i}: {e}")))?;
        }
        Ok(self
            .slots
            .iter()
            .zip(self.obs.chunks(d))
            .map(|(s, o)| {
                (
                    s.started,
                    s.needs_reset,
                    s.draws.clone(),
                    s.history.clone(),
                    s.rng.as_ref().map(NumpyPcg64::parts),
                    o.to_vec(),
                )
            })
            .collect())
    }

    /// Make these envs (just made, of the same task, bodies and options) where `snapshot`
    /// found the ones it was taken of: each env's episode started again from its draws and
    /// its actions replayed (in the worker threads), its generator set; a `SimulationError` if
    /// an env does not come back to its saved observation.
    fn restore(&mut self, py: Python<'_>, states: Vec<SlotState>) -> PyResult<()> {
        if states.len() != self.slots.len() {
            return Err(value(format!(
                "a snapshot of {} envs for {} envs",
                states.len(),
                self.slots.len()
            )));
        }
        let (d, a, from, max_steps) = (self.obs_dim, self.act_dim, self.from, self.max_steps);
        let VecEnv {
            slots, obs, pool, ..
        } = self;
        let result: Result<(), String> = py.detach(|| {
            let one = |(k, ((slot, o), st)): (usize, ((&mut Slot, &mut [f64]), &SlotState))| {
                let (started, needs_reset, draws, actions, rng, saved) = st;
                if *started {
                    slot.replay(from, draws, actions, a, o, max_steps)
                        .map_err(|e| format!("env {k}: {e}"))?;
                    if !same_bits(o, saved) {
                        return Err(format!(
                            "env {k}: replaying its episode gave another state than the one \
                             saved (a build whose simulator differs from the one that saved it?)"
                        ));
                    }
                } else {
                    o.copy_from_slice(saved);
                }
                slot.needs_reset = *needs_reset;
                slot.rng = rng.map(NumpyPcg64::from_parts);
                Ok(())
            };
            match pool {
                Some(p) => p.install(|| {
                    slots
                        .par_iter_mut()
                        .zip(obs.par_chunks_mut(d))
                        .zip(states.par_iter())
                        .enumerate()
                        .with_max_len(1)
                        .try_for_each(one)
                }),
                None => slots
                    .iter_mut()
                    .zip(obs.chunks_mut(d))
                    .zip(states.iter())
                    .enumerate()
                    .try_for_each(one),
            }
        });
        result.map_err(crate::errors::SimulationError::new_err)
    }
}
