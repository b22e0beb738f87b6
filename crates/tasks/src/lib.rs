//! `tasks`: everything that turns a parameter vector and a morphology into a reward — the four
//! environments (CartPole, BipedalWalker, Ant, Walker2d), the controller network, and the
//! allocation-free episode loop.
//!
//! Every task is split in two: a *model* compiled once per morphology and shared read-only
//! between threads ([`TaskModel`]), and an *environment* holding one simulator state, made
//! from the model once per worker ([`TaskEnv`]).
#![warn(missing_docs)]

pub mod ant;
pub mod biped;
pub mod cartpole;
mod episode;
mod error;
pub mod mlp;
mod mujoco_env;
pub mod walker2d;

use std::sync::Arc;

use morph::{Morphology, Task};
use serde::{Deserialize, Serialize};

pub use episode::{run_episode, Episode, Scratch, TraceRow};
pub use error::Error;
pub use mlp::{Mlp, NetworkVariant};

/// How an episode's initial state is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Reset {
    /// The authors' code: every evaluation starts from gym's `reset(seed=0)` state (the seed-0
    /// constants of the reference report, Appendix A), so fitness is deterministic.
    Reference,
    /// Gym's reset distribution, drawn from a ChaCha RNG seeded with this value.
    Seeded(u64),
}

/// What one environment step reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Step {
    /// Reward of this step.
    pub reward: f64,
    /// The task's termination rule fired (fell, left the track, reached the end).
    pub terminated: bool,
    /// The simulator went unstable (non-finite state, overflowed buffers): the episode must end
    /// here and keeps the reward gathered so far (see `docs/fidelity.md`).
    pub unstable: bool,
}

/// A task environment: one simulator state for one morphology, stepped by the episode loop.
///
/// Observation and action buffers belong to the caller, so stepping allocates nothing.
pub trait Env {
    /// Length of the observation vector.
    fn obs_dim(&self) -> usize;
    /// Length of the action vector.
    fn act_dim(&self) -> usize;
    /// Start an episode and write the first observation into `obs`.
    ///
    /// # Errors
    /// When `obs` has the wrong length.
    fn reset(&mut self, reset: Reset, obs: &mut [f64]) -> Result<(), Error>;
    /// Apply `action`, advance one control step, write the next observation into `obs`.
    ///
    /// # Errors
    /// When `action` or `obs` has the wrong length.
    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step, Error>;
}

/// Fidelity switches of every task, each defaulting to what the authors' code does.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TaskOptions {
    /// CartPole switches.
    pub cartpole: cartpole::CartPoleOptions,
    /// BipedalWalker switches.
    pub biped: biped::BipedOptions,
    /// Ant switches.
    pub ant: ant::AntOptions,
    /// Walker2d switches.
    pub walker2d: walker2d::WalkerOptions,
}

/// A task compiled for one morphology; cheap to clone and shared read-only across threads.
#[derive(Clone)]
pub enum TaskModel {
    /// CartPole physical constants.
    CartPole(cartpole::CartPoleModel),
    /// BipedalWalker body spec.
    Biped(Arc<biped::BipedModel>),
    /// Compiled Ant MJCF.
    Ant(Arc<ant::AntModel>),
    /// Compiled Walker2d MJCF.
    Walker2d(Arc<walker2d::WalkerModel>),
}

impl TaskModel {
    /// Compile `task` for morphology `m`.
    ///
    /// # Errors
    /// When the morphology is impossible or the simulator rejects the generated model.
    pub fn build(task: Task, m: Morphology, opts: &TaskOptions) -> Result<Self, Error> {
        Ok(match task {
            Task::CartPole => TaskModel::CartPole(cartpole::CartPoleModel::new(m, &opts.cartpole)?),
            Task::Biped => TaskModel::Biped(Arc::new(biped::BipedModel::new(m, &opts.biped)?)),
            Task::Ant => TaskModel::Ant(Arc::new(ant::AntModel::new(m, &opts.ant)?)),
            Task::Walker2d => {
                TaskModel::Walker2d(Arc::new(walker2d::WalkerModel::new(m, &opts.walker2d)?))
            }
        })
    }

    /// The task this model belongs to.
    pub fn task(&self) -> Task {
        match self {
            TaskModel::CartPole(_) => Task::CartPole,
            TaskModel::Biped(_) => Task::Biped,
            TaskModel::Ant(_) => Task::Ant,
            TaskModel::Walker2d(_) => Task::Walker2d,
        }
    }

    /// A fresh environment (one simulator state) for this model.
    ///
    /// # Errors
    /// When the simulator cannot allocate its state.
    pub fn make_env(&self) -> Result<TaskEnv, Error> {
        Ok(match self {
            TaskModel::CartPole(m) => TaskEnv::CartPole(m.make_env()),
            TaskModel::Biped(m) => TaskEnv::Biped(Box::new(biped::BipedModel::make_env(m)?)),
            TaskModel::Ant(m) => TaskEnv::Ant(Box::new(ant::AntModel::make_env(m)?)),
            TaskModel::Walker2d(m) => {
                TaskEnv::Walker2d(Box::new(walker2d::WalkerModel::make_env(m)?))
            }
        })
    }
}

/// An environment of any task (static dispatch by `match`).
pub enum TaskEnv {
    /// CartPole.
    CartPole(cartpole::CartPoleEnv),
    /// BipedalWalker.
    Biped(Box<biped::BipedEnv>),
    /// Ant.
    Ant(Box<ant::AntEnv>),
    /// Walker2d.
    Walker2d(Box<walker2d::WalkerEnv>),
}

macro_rules! dispatch {
    ($self:ident, $e:ident => $body:expr) => {
        match $self {
            TaskEnv::CartPole($e) => $body,
            TaskEnv::Biped($e) => $body,
            TaskEnv::Ant($e) => $body,
            TaskEnv::Walker2d($e) => $body,
        }
    };
}

impl Env for TaskEnv {
    fn obs_dim(&self) -> usize {
        dispatch!(self, e => e.obs_dim())
    }
    fn act_dim(&self) -> usize {
        dispatch!(self, e => e.act_dim())
    }
    fn reset(&mut self, reset: Reset, obs: &mut [f64]) -> Result<(), Error> {
        dispatch!(self, e => e.reset(reset, obs))
    }
    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step, Error> {
        dispatch!(self, e => e.step(action, obs))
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
