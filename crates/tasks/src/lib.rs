//! `tasks`: everything that turns a parameter vector and a morphology into a reward — the
//! environments of every task of the `registry` (one module each), the controller network,
//! and the allocation-free episode loops: one episode at a time ([`run_episode`]) and many in
//! lockstep with their networks batched ([`Lockstep`]), with the same results.
//!
//! Every task is split in two: a *model* compiled once per morphology and shared read-only
//! between threads ([`TaskModel`]), and an *environment* holding one simulator state, made
//! from the model once per worker ([`TaskEnv`]). [`ENVIRONMENTS`] pairs every task of the
//! `registry` with the function that builds its model; nothing else lists the tasks.
//!
//! What this crate does not do: choose which episodes to run. That is the `experiment`
//! crate's job.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod ant;
pub mod biped;
pub mod cartpole;
mod episode;
mod error;
pub mod halfcheetah;
pub mod hopper;
pub mod locomotion;
/// The controller network (the `evo` crate's, re-exported where the episodes use it).
pub mod mlp {
    pub use evo::mlp::*;
}
pub mod walker2d;

use std::any::Any;
use std::sync::Arc;

use morph::Morphology;
use registry::Task;
use serde::Serialize;

pub use config::options::{Reset, TaskOptions};
pub use episode::{run_episode, Episode, LaneJob, LaneJobs, Lockstep, Scratch, TraceRow};
pub use error::Error;
pub use evo::mlp::{Mlp, NetworkVariant};

/// One group of the random numbers gym's `reset` draws from its generator, in order
/// ([`Env::start_draws`]); [`Env::reset_from`] takes them as drawn.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StartDraw {
    /// `np_random.uniform(low, high, size=n)`, given as drawn.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound (exclusive).
        high: f64,
        /// How many.
        n: usize,
    },
    /// `scale * np_random.standard_normal(n)`, given scaled.
    Normal {
        /// The factor gym multiplies the draws by.
        scale: f64,
        /// How many.
        n: usize,
    },
    /// The draws of gym BipedalWalker's normal terrain (`_generate_terrain(hardcore=False)`),
    /// given in the order made: a `uniform(-1, 1)` kick for every point after the start pad
    /// that is not a grass restart, and an `integers(grass / 2, grass)` counter each time the
    /// counter (`startpad` at first) runs out.
    Terrain {
        /// Terrain points.
        length: usize,
        /// Flat points at the start.
        startpad: usize,
        /// The grass counter's bound.
        grass: usize,
    },
    /// `n` scalar `uniform` draws that only move the generator on (gym's clouds): not given.
    Skip {
        /// How many.
        n: usize,
    },
}

/// What one environment step reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Step {
    /// Reward of this step.
    pub reward: f64,
    /// The task's termination rule fired (fell, left the track, reached the end).
    pub terminated: bool,
    /// The simulator went unstable (non-finite state, overflowed buffers): the episode must end
    /// here and scores −∞ (see [`Episode::score`] and `docs/fidelity.md`).
    pub unstable: bool,
}

/// Lets a caller look behind a [`TaskEnv`] or [`TaskModel`] at the concrete type (for
/// rendering, benches and tests). Implemented for every `'static` type.
pub trait AsAny: Any {
    /// `self` as [`Any`].
    fn as_any(&self) -> &dyn Any;
}

impl<T: Any> AsAny for T {
    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// A task environment: one simulator state for one morphology, stepped by the episode loop.
///
/// Observation and action buffers belong to the caller, so stepping allocates nothing.
pub trait Env: AsAny + Send {
    /// The task.
    fn task(&self) -> Task;
    /// Length of the observation vector.
    fn obs_dim(&self) -> usize;
    /// Length of the action vector.
    fn act_dim(&self) -> usize;
    /// Start an episode and write the first observation into `obs`.
    ///
    /// # Errors
    /// When `obs` has the wrong length.
    fn reset(&mut self, reset: Reset, obs: &mut [f64]) -> Result<(), Error>;
    /// Start an episode from the random numbers gym's own `reset` draws, in the order it draws
    /// them, and write the first observation into `obs`. A caller that holds gym's generator
    /// (numpy's `np_random`, in the Python package) so starts every episode exactly where gym
    /// would, whatever the seed. What each task takes:
    ///
    /// - CartPole: the 4 state values (`uniform(-0.05, 0.05, 4)`).
    /// - The MuJoCo tasks: the noise added to `qpos` (`nq` values), then to `qvel` (`nv`), as
    ///   gym computes them (each task's [`start_draws`](Env::start_draws); e.g. Ant:
    ///   `uniform(-0.1, 0.1, nq)` and `0.1 * standard_normal(nv)`; the planar walkers
    ///   `uniform(-5e-3, 5e-3, ·)` for both).
    /// - BipedalWalker: the terrain generator's draws in order — each `uniform(-1, 1)` velocity
    ///   kick and each grass counter `integers(5, 10)` as it is drawn — then the hull push
    ///   `uniform(-INITIAL_RANDOM, INITIAL_RANDOM)` (the clouds' draws in between only move
    ///   gym's generator on and are not given).
    ///
    /// # Errors
    /// [`Error::Draws`] when the draws are too few, too many, or not values gym can draw;
    /// [`Error::BufferLength`] for a wrong `obs`.
    fn reset_from(&mut self, draws: &[f64], obs: &mut [f64]) -> Result<(), Error>;
    /// The draws gym's `reset` makes for this environment, in order: what a caller holding
    /// gym's generator draws and gives to [`Env::reset_from`].
    fn start_draws(&self) -> Vec<StartDraw>;
    /// Apply `action`, advance one control step, write the next observation into `obs`.
    ///
    /// # Errors
    /// When `action` or `obs` has the wrong length.
    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step, Error>;
    /// Whether the task reads nothing of an action but whether each entry is `> 0.0`
    /// (CartPole's push left or right): then [`Lockstep`] hands it the network's outputs before
    /// their tanh, which keeps exactly that (see `evo::mlp::Batch::action_sign`).
    fn reads_action_sign(&self) -> bool {
        false
    }
    /// Names of the pose values: the absolute positions a replay needs (at most
    /// [`MAX_POSE`]), e.g. `["x", "theta"]` for CartPole.
    fn pose_columns(&self) -> &'static [&'static str];
    /// Write the pose of the current state (after the last reset or step) into
    /// `out[..pose_columns().len()]`. Allocates nothing.
    ///
    /// # Panics
    /// When `out` is shorter than [`pose_columns`](Env::pose_columns).
    fn pose(&self, out: &mut [f64]);
    /// The MuJoCo state, for tasks simulated by MuJoCo (rendering, diagnostics).
    fn mujoco_data(&self) -> Option<&mujoco::Data> {
        None
    }
}

/// The most pose values any task has (Ant: torso position and quaternion).
pub const MAX_POSE: usize = 7;

/// A task compiled for one morphology, shared read-only between threads.
pub trait Model: AsAny + Send + Sync {
    /// The task.
    fn task(&self) -> Task;
    /// The body it was built for.
    fn morphology(&self) -> Morphology;
    /// The control period: simulated seconds per environment step.
    fn dt(&self) -> f64;
    /// A fresh environment (one simulator state).
    ///
    /// # Errors
    /// When the simulator cannot allocate its state.
    fn make_env(self: Arc<Self>) -> Result<Box<dyn Env>, Error>;
    /// The compiled MuJoCo model, for tasks simulated by MuJoCo.
    fn mujoco_model(&self) -> Option<&Arc<mujoco::Model>> {
        None
    }
    /// How many episodes a worker steps in lockstep ([`Lockstep`]): more where the network's
    /// forward pass is a large part of a step, one where the simulator's step is nearly all
    /// of it (a wider batch there only holds more episodes on one worker at the end of a
    /// generation). Changes no result, only the speed (measured: `BENCHMARKS.md`).
    fn lockstep_width(&self) -> usize {
        1
    }
}

/// Builds a task's model of a body under the task options.
pub type BuildFn = fn(Morphology, &TaskOptions) -> Result<TaskModel, Error>;

/// Writes a body's model text (MJCF) under the task options.
pub type DescribeFn = fn(Morphology, &TaskOptions) -> Result<String, Error>;

/// A task's environment: how to build its model for a morphology.
#[derive(Clone, Copy)]
pub struct Environment {
    /// The task (its facts are in the registry).
    pub task: Task,
    /// Build the model of a body under the task options.
    pub build: BuildFn,
    /// The body's model text, for tasks simulated from one (MJCF); `generalist model`
    /// prints it.
    pub describe: Option<DescribeFn>,
    /// How pictures and videos show the task (the `render` crate asks here, never by name).
    pub view: View,
}

/// How pictures and videos of a task are made: what the `render` crate needs to know of it.
#[derive(Clone, Copy)]
pub struct View {
    /// Seconds of simulated time per environment step (the same for every body).
    pub step_seconds: f64,
    /// A video's default frame rate: the physics rate where it is at most 50 Hz, else a whole
    /// fraction of it.
    pub fps: f64,
    /// The default picture size: Gymnasium's 600×400 for the 2-D tasks, 480×480 for MuJoCo's.
    pub size: (u32, u32),
    /// Short names of the paper's two body parameters, for labels.
    pub short_names: [&'static str; 2],
    /// How a MuJoCo task's tracking camera frames a set of bodies.
    pub framing: Framing,
    /// Lay a render look (offscreen buffer, floor, light, colours; the physics unchanged) into
    /// the task's options; `None` for the tasks drawn in 2-D.
    pub render_look: Option<fn(&mut TaskOptions, morph::mjcf::RenderLook)>,
}

/// How a MuJoCo task's tracking camera frames the largest of a set of bodies.
#[derive(Clone, Copy)]
pub enum Framing {
    /// Drawn in 2-D, no camera.
    Flat,
    /// From an elevated diagonal, at 2.75 times the body's reach (`reach(m)`, from the torso's
    /// centre to the far end of a leg): the Ant.
    Reach(fn(Morphology) -> f64),
    /// From the side, a planar body `height(m)` tall standing on the floor (the planar
    /// walkers).
    Standing(fn(Morphology) -> f64),
}

/// Every task's environment, one line each (see `docs/adding-a-task.md`).
pub const ENVIRONMENTS: &[Environment] = &[
    Environment {
        task: registry::CARTPOLE,
        build: |m, o| {
            Ok(TaskModel::new(cartpole::CartPoleModel::new(
                m,
                &o.cartpole,
            )?))
        },
        describe: None,
        view: View {
            step_seconds: cartpole::TAU,
            fps: 50.0,
            size: (600, 400),
            short_names: ["mass", "half-length"],
            framing: Framing::Flat,
            render_look: None,
        },
    },
    Environment {
        task: registry::BIPED,
        build: |m, o| Ok(TaskModel::new(biped::BipedModel::new(m, &o.biped)?)),
        describe: None,
        view: View {
            step_seconds: 1.0 / biped::FPS,
            fps: 50.0,
            size: (600, 400),
            short_names: ["width", "height"],
            framing: Framing::Flat,
            render_look: None,
        },
    },
    Environment {
        task: registry::ANT,
        build: |m, o| Ok(TaskModel::new(ant::AntModel::new(m, &o.ant)?)),
        describe: Some(|m, o| ant::mjcf(m, &o.ant)),
        view: View {
            step_seconds: 0.01 * ant::FRAME_SKIP as f64,
            fps: 20.0,
            size: (480, 480),
            short_names: ["upper", "lower"],
            // Torso radius + hip socket + both leg segments along the diagonal + capsule radius.
            framing: Framing::Reach(|m| {
                0.25 + (0.2 + m[0] + m[1]) * std::f64::consts::SQRT_2 + 0.08
            }),
            render_look: Some(|o, look| o.ant.spec.render = Some(look)),
        },
    },
    Environment {
        task: registry::WALKER2D,
        build: |m, o| Ok(TaskModel::new(walker2d::WalkerModel::new(m, &o.walker2d)?)),
        describe: Some(|m, o| walker2d::mjcf(m, &o.walker2d)),
        view: View {
            step_seconds: 0.002 * walker2d::FRAME_SKIP as f64,
            fps: 25.0,
            size: (480, 480),
            short_names: ["thigh", "leg"],
            // Standing height: the torso top over the feet (see morph::mjcf::walker2d).
            framing: Framing::Standing(|m| 1.25 + 2.0 * (m[0] - 0.225) + 2.0 * (m[1] - 0.25) + 0.2),
            render_look: Some(|o, look| o.walker2d.spec.render = Some(look)),
        },
    },
    Environment {
        task: registry::HOPPER,
        build: |m, o| Ok(TaskModel::new(hopper::HopperModel::new(m, &o.hopper)?)),
        describe: Some(|m, o| hopper::mjcf(m, &o.hopper)),
        view: View {
            step_seconds: 0.002 * hopper::FRAME_SKIP as f64,
            fps: 25.0,
            size: (480, 480),
            short_names: ["thigh", "leg"],
            // Standing height: the torso top over the floor (see morph::mjcf::hopper).
            framing: Framing::Standing(|m| {
                morph::mjcf::HopperBody::of(m)
                    .unwrap_or(morph::mjcf::HopperBody::GYM)
                    .torso_z()
                    + 0.2
            }),
            render_look: Some(|o, look| o.hopper.spec.render = Some(look)),
        },
    },
    Environment {
        task: registry::HALFCHEETAH,
        build: |m, o| {
            Ok(TaskModel::new(halfcheetah::HalfCheetahModel::new(
                m,
                &o.halfcheetah,
            )?))
        },
        describe: Some(|m, o| halfcheetah::mjcf(m, &o.halfcheetah)),
        view: View {
            step_seconds: 0.01 * halfcheetah::FRAME_SKIP as f64,
            fps: 20.0,
            size: (480, 480),
            short_names: ["thigh", "shin"],
            // From the side, framed to hold the standing height or, for this long body, three
            // quarters of its length, whichever is more (see morph::halfcheetah).
            framing: Framing::Standing(|m| {
                let b = morph::halfcheetah::limbs_of(m).unwrap_or(morph::mjcf::CheetahLimbs::GYM);
                b.standing_height().max(0.75 * b.length())
            }),
            render_look: Some(|o, look| o.halfcheetah.spec.render = Some(look)),
        },
    },
];

/// The environment of `task`.
///
/// # Errors
/// [`Error::NoEnvironment`] for a registry task nobody implemented.
pub fn environment(task: Task) -> Result<&'static Environment, Error> {
    ENVIRONMENTS
        .iter()
        .find(|e| e.task == task)
        .ok_or(Error::NoEnvironment(task.name()))
}

/// A task compiled for one morphology; cheap to clone and shared read-only across threads.
#[derive(Clone)]
pub struct TaskModel(Arc<dyn Model>, Morphology);

impl TaskModel {
    /// Wrap a model.
    pub fn new<M: Model + 'static>(model: M) -> Self {
        let m = model.morphology();
        TaskModel(Arc::new(model), m)
    }

    /// Compile `task` for morphology `m` (a body of any of the task's spaces).
    ///
    /// # Errors
    /// When the morphology does not fit the task's space, is impossible, or the simulator
    /// rejects the generated model.
    pub fn build(task: Task, m: Morphology, opts: &TaskOptions) -> Result<Self, Error> {
        m.check(task)?;
        let model = (environment(task)?.build)(m, opts)?;
        Ok(TaskModel(model.0, m))
    }

    /// The task this model belongs to.
    pub fn task(&self) -> Task {
        self.0.task()
    }

    /// The body it was built for.
    pub fn morphology(&self) -> Morphology {
        self.1
    }

    /// The control period: simulated seconds per environment step.
    pub fn dt(&self) -> f64 {
        self.0.dt()
    }

    /// A fresh environment (one simulator state) for this model.
    ///
    /// # Errors
    /// When the simulator cannot allocate its state.
    pub fn make_env(&self) -> Result<TaskEnv, Error> {
        Ok(TaskEnv(Arc::clone(&self.0).make_env()?))
    }

    /// How many episodes a worker steps in lockstep ([`Model::lockstep_width`]).
    pub fn lockstep_width(&self) -> usize {
        self.0.lockstep_width().max(1)
    }

    /// The compiled MuJoCo model, for tasks simulated by MuJoCo.
    pub fn mujoco(&self) -> Option<&Arc<mujoco::Model>> {
        self.0.mujoco_model()
    }

    /// The concrete model, if it is a `M`.
    pub fn downcast_ref<M: Model + 'static>(&self) -> Option<&M> {
        self.0.as_any().downcast_ref::<M>()
    }
}

/// An environment of any task.
pub struct TaskEnv(Box<dyn Env>);

impl TaskEnv {
    /// Wrap an environment.
    pub fn new<E: Env + 'static>(env: E) -> Self {
        TaskEnv(Box::new(env))
    }

    /// The concrete environment, if it is an `E`.
    pub fn downcast_ref<E: Env + 'static>(&self) -> Option<&E> {
        (*self.0).as_any().downcast_ref::<E>()
    }
}

impl Env for TaskEnv {
    fn task(&self) -> Task {
        self.0.task()
    }
    fn obs_dim(&self) -> usize {
        self.0.obs_dim()
    }
    fn act_dim(&self) -> usize {
        self.0.act_dim()
    }
    fn reset(&mut self, reset: Reset, obs: &mut [f64]) -> Result<(), Error> {
        self.0.reset(reset, obs)
    }
    fn reset_from(&mut self, draws: &[f64], obs: &mut [f64]) -> Result<(), Error> {
        self.0.reset_from(draws, obs)
    }
    fn start_draws(&self) -> Vec<StartDraw> {
        self.0.start_draws()
    }
    fn reads_action_sign(&self) -> bool {
        self.0.reads_action_sign()
    }
    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step, Error> {
        self.0.step(action, obs)
    }
    fn pose_columns(&self) -> &'static [&'static str] {
        self.0.pose_columns()
    }
    fn pose(&self, out: &mut [f64]) {
        self.0.pose(out)
    }
    fn mujoco_data(&self) -> Option<&mujoco::Data> {
        self.0.mujoco_data()
    }
}

impl Model for cartpole::CartPoleModel {
    fn task(&self) -> Task {
        registry::CARTPOLE
    }
    fn morphology(&self) -> Morphology {
        cartpole::CartPoleModel::morphology(self)
    }
    fn dt(&self) -> f64 {
        cartpole::TAU
    }
    fn make_env(self: Arc<Self>) -> Result<Box<dyn Env>, Error> {
        Ok(Box::new(cartpole::CartPoleModel::make_env(&self)))
    }
    fn lockstep_width(&self) -> usize {
        cartpole::LOCKSTEP_WIDTH
    }
}

impl Model for biped::BipedModel {
    fn task(&self) -> Task {
        registry::BIPED
    }
    fn morphology(&self) -> Morphology {
        biped::BipedModel::morphology(self)
    }
    fn dt(&self) -> f64 {
        1.0 / biped::FPS
    }
    fn make_env(self: Arc<Self>) -> Result<Box<dyn Env>, Error> {
        Ok(Box::new(biped::BipedModel::make_env(&self)?))
    }
}

impl<L: locomotion::Locomotion> Model for locomotion::LocomotionModel<L> {
    fn task(&self) -> Task {
        L::TASK
    }
    fn morphology(&self) -> Morphology {
        locomotion::LocomotionModel::morphology(self)
    }
    fn dt(&self) -> f64 {
        locomotion::LocomotionModel::dt(self)
    }
    fn make_env(self: Arc<Self>) -> Result<Box<dyn Env>, Error> {
        Ok(Box::new(locomotion::LocomotionModel::make_env(&self)?))
    }
    fn mujoco_model(&self) -> Option<&Arc<mujoco::Model>> {
        Some(self.mujoco())
    }
}

/// [`Error::Draws`] of `task` unless `draws` has `expected` values, all finite.
pub(crate) fn check_draws(task: &'static str, expected: usize, draws: &[f64]) -> Result<(), Error> {
    if draws.len() != expected {
        return Err(Error::Draws {
            task,
            message: format!("{} values given, {expected} expected", draws.len()),
        });
    }
    match draws.iter().position(|d| !d.is_finite()) {
        Some(k) => Err(Error::Draws {
            task,
            message: format!("value {k} is {}", draws[k]),
        }),
        None => Ok(()),
    }
}

/// Check a caller buffer's length.
pub(crate) fn check_len(
    task: &'static str,
    what: &'static str,
    expected: usize,
    got: usize,
) -> Result<(), Error> {
    if expected == got {
        Ok(())
    } else {
        Err(Error::BufferLength {
            task,
            what,
            expected,
            got,
        })
    }
}

/// Versions of the simulators this build links.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SimulatorVersions {
    /// MuJoCo, as `mj_versionString()` reports it.
    pub mujoco: String,
    /// The Box2D backends built, the default first, each as `name: version`, e.g.
    /// `pybox2d: 2.3.0 (pybox2d box2d-py 2.3.8 core), debian: 2.4.1`.
    pub box2d: String,
}

/// Versions of the simulators this build links.
pub fn simulator_versions() -> SimulatorVersions {
    use box2d::BackendExt;
    let box2d = box2d::Backend::available()
        .iter()
        .map(|b| format!("{b}: {}", b.version().unwrap_or_else(|| "unknown".into())))
        .collect::<Vec<_>>()
        .join(", ");
    SimulatorVersions {
        mujoco: mujoco::version_string(),
        box2d,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_registry_task_has_exactly_one_environment_that_fits_its_network() {
        for task in Task::all() {
            let n = ENVIRONMENTS.iter().filter(|e| e.task == task).count();
            assert_eq!(n, 1, "{task}");
            let [p1, p2] = task.info().default_body();
            let model = TaskModel::build(task, Morphology::new(p1, p2), &TaskOptions::default())
                .unwrap_or_else(|e| panic!("{task}: {e}"));
            assert_eq!(model.task(), task);
            let env = model.make_env().unwrap();
            let [i, _, o] = task.info().network;
            assert_eq!((env.obs_dim(), env.act_dim()), (i, o), "{task}");
        }
        assert_eq!(ENVIRONMENTS.len(), registry::TABLE.len());
    }
}
