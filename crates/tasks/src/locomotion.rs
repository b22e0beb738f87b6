//! The MuJoCo locomotion scaffold every MuJoCo task runs on: compile a generated body once,
//! one simulation state per environment with its instability check, the frame-skip step, the
//! gym reset rules and the reward shape of gym's v4 locomotion tasks
//! `w·(x_after − x_before)/dt + healthy_reward − c·Σa²` with termination when unhealthy.
//!
//! A task supplies what differs through [`Locomotion`]: its MJCF, dimensions, frame skip,
//! seed-0 reset draws and seeded reset distribution, the coordinate whose progress is
//! rewarded, its observation and its health rule (`ant.rs`, `walker2d.rs`, …).
//!
//! **Instability rule.** A step is reported `unstable` when, after its frame-skip, any `qpos` or
//! `qvel` value is non-finite, when the action holds a non-finite value (nothing is simulated
//! then), or when any of MuJoCo's warning counters (`mjData.warning[i].number`: contact or
//! constraint buffer full, bad qpos/qvel/qacc, …) changed during the step. MuJoCo itself does not
//! stop on these: on a bad qacc it silently resets the state to `qpos0` and carries on (which is
//! what gym does too); we end the episode there instead.

use std::sync::Arc;

use morph::Morphology;
use mujoco::{Data, Model, N_WARNINGS};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use registry::Task;

use crate::{check_draws, check_len, Env, Error, Reset, Step};

/// The reward terms every locomotion task shares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RewardTerms {
    /// Weight `w` of the forward velocity (gym's `forward_reward_weight`; 1 for every task
    /// so far, and `1.0 · v` is `v` bit for bit).
    pub forward_reward_weight: f64,
    /// Reward per step while healthy.
    pub healthy_reward: f64,
    /// Weight of `Σa²` (the unclamped action, as gym).
    pub ctrl_cost_weight: f64,
    /// Call `mj_rnePostConstraint` after the frame skip.
    pub rne_post_constraint: bool,
}

/// What a MuJoCo locomotion task specifies; the scaffold does the rest.
pub trait Locomotion: Sized + Send + Sync + 'static {
    /// The task.
    const TASK: Task;
    /// Observation length.
    const OBS_DIM: usize;
    /// Action length (`nu`).
    const ACT_DIM: usize;
    /// `(nq, nv)` of the generated body.
    const QDIMS: (usize, usize);
    /// `mj_step`s per environment step.
    const FRAME_SKIP: usize;
    /// gym's `reset(seed=0)` draw added to `qpos0`.
    const REFERENCE_QPOS_NOISE: &'static [f64];
    /// gym's `reset(seed=0)` `qvel`.
    const REFERENCE_QVEL: &'static [f64];
    /// The task's fidelity switches.
    type Options: Clone + std::fmt::Debug + Send + Sync + 'static;
    /// The task's per-limb body description (`morph::mjcf::AntLegs`, `WalkerLimbs`); its
    /// `Display` names the body in error messages.
    type Body: Clone
        + Copy
        + std::fmt::Debug
        + std::fmt::Display
        + PartialEq
        + Send
        + Sync
        + 'static;

    /// The per-limb body of `m`, a body of any of the task's spaces (a paper point: all legs
    /// alike).
    ///
    /// # Errors
    /// [`Error::Morph`] for a body of another space or size, or an impossible paper point.
    fn body_of(m: Morphology) -> Result<Self::Body, Error>;
    /// The two-parameter point a body is labelled with ([`LocomotionModel::morphology`]):
    /// the point itself for a symmetric body, else the mean of each parameter over the legs
    /// (a label, not the body: [`LocomotionModel::body`] is the body).
    fn label(body: &Self::Body) -> Morphology;
    /// The body's MJCF text.
    ///
    /// # Errors
    /// [`Error::Morph`] for an impossible body.
    fn body_mjcf(body: &Self::Body, opts: &Self::Options) -> Result<String, Error>;
    /// The MJCF text of the body `m`: the same text as [`Locomotion::body_mjcf`] of
    /// [`Locomotion::body_of`], with errors that use the space's parameter names.
    ///
    /// # Errors
    /// [`Error::Morph`] for an impossible body.
    fn mjcf(m: Morphology, opts: &Self::Options) -> Result<String, Error> {
        Self::body_mjcf(&Self::body_of(m)?, opts)
    }
    /// What the task looks up once in a compiled model (e.g. a body id).
    ///
    /// # Errors
    /// A message naming what the model lacks.
    fn prepare(model: &Model) -> Result<Self, String>;
    /// The shared reward terms of `opts`.
    fn terms(opts: &Self::Options) -> RewardTerms;
    /// gym's reset draws: the noise added to `qpos`, then to `qvel` ([`crate::Env::start_draws`]).
    const START_NOISE: [crate::StartDraw; 2];
    /// gym's reset distribution: add noise to `qpos` (already `qpos0`) and `qvel` (zeros).
    fn seeded_noise(rng: &mut ChaCha8Rng, qpos: &mut [f64], qvel: &mut [f64]);
    /// The coordinate whose change per second is rewarded.
    fn progress(&self, data: &Data) -> f64;
    /// Write the observation.
    fn observe(&self, data: &Data, obs: &mut [f64]);
    /// gym's health rule (not healthy terminates the episode).
    fn healthy(&self, data: &Data, opts: &Self::Options) -> bool;
    /// Names of the pose values ([`crate::Env::pose_columns`]).
    const POSE: &'static [&'static str];
    /// The torso's absolute pose, from `qpos` (current after a step, unlike `xpos`, which
    /// MuJoCo computes before the last integration).
    fn pose(&self, model: &Model, data: &Data, out: &mut [f64]);
}

/// A MuJoCo task compiled for one morphology, shared read-only between workers.
#[derive(Debug)]
pub struct LocomotionModel<L: Locomotion> {
    model: Arc<Model>,
    body: L::Body,
    morph: Morphology,
    /// `qpos0`, gym's `init_qpos`.
    init_qpos: Vec<f64>,
    /// Control period `timestep × frame_skip`.
    dt: f64,
    opts: L::Options,
    task: L,
}

/// The id of the body `name` in `model`, for [`Locomotion::prepare`].
///
/// # Errors
/// A message naming the missing body.
pub(crate) fn body(model: &Model, name: &str) -> Result<usize, String> {
    model
        .body_id(name)
        .ok_or_else(|| format!("no body named `{name}`"))
}

fn model_error(task: Task, body: &impl std::fmt::Display, message: String) -> Error {
    Error::Model {
        task: task.name(),
        morph: body.to_string(),
        message,
    }
}

impl<L: Locomotion> LocomotionModel<L> {
    /// Generate and compile the body `m` (of any of the task's spaces), and check its
    /// dimensions: [`LocomotionModel::from_body`] of [`Locomotion::body_of`], labelled `m`.
    ///
    /// # Errors
    /// [`Error::Morph`] for an impossible body, [`Error::Model`] when MuJoCo rejects it.
    pub fn new(m: Morphology, opts: &L::Options) -> Result<Self, Error> {
        let xml = L::mjcf(m, opts)?;
        let mut model = Self::from_mjcf(&xml, L::body_of(m)?, opts)?;
        model.morph = m;
        Ok(model)
    }

    /// Generate and compile a per-limb body, and check its dimensions.
    ///
    /// # Errors
    /// [`Error::Morph`] for an impossible body (naming the limb), [`Error::Model`] when
    /// MuJoCo rejects it.
    pub fn from_body(body: &L::Body, opts: &L::Options) -> Result<Self, Error> {
        let xml = L::body_mjcf(body, opts)?;
        Self::from_mjcf(&xml, *body, opts)
    }

    /// Compile MJCF text said to describe `body` (e.g. a generated file edited by hand) and
    /// check its dimensions and the bodies the task looks up. `body` is what
    /// [`LocomotionModel::body`] reports; nothing checks that the text matches it.
    ///
    /// # Errors
    /// [`Error::Model`] when MuJoCo rejects the text or it is not this task's model.
    pub fn from_mjcf(xml: &str, body: L::Body, opts: &L::Options) -> Result<Self, Error> {
        let m = &body;
        let model = Model::from_xml_str(xml)
            .map(Arc::new)
            .map_err(|e| model_error(L::TASK, m, e.to_string()))?;
        let got = (model.nq(), model.nv(), model.nu());
        let want = (L::QDIMS.0, L::QDIMS.1, L::ACT_DIM);
        if got != want {
            return Err(model_error(
                L::TASK,
                m,
                format!("expected (nq, nv, nu) = {want:?}, got {got:?}"),
            ));
        }
        let task = L::prepare(&model).map_err(|e| model_error(L::TASK, m, e))?;
        Ok(LocomotionModel {
            init_qpos: model.qpos0().to_vec(),
            dt: model.timestep() * L::FRAME_SKIP as f64,
            model,
            morph: L::label(&body),
            body,
            opts: opts.clone(),
            task,
        })
    }

    /// A fresh environment (one MuJoCo state) for this body, reset to the reference start.
    ///
    /// # Errors
    /// [`Error::State`] when MuJoCo cannot allocate the state.
    pub fn make_env(self: &Arc<Self>) -> Result<LocomotionEnv<L>, Error> {
        let data = Data::new(Arc::clone(&self.model)).map_err(|e| Error::State {
            task: L::TASK.name(),
            message: e.to_string(),
        })?;
        let warnings = data.warnings();
        let mut env = LocomotionEnv {
            model: Arc::clone(self),
            data,
            warnings,
        };
        env.reset_state(Reset::Reference);
        Ok(env)
    }

    /// The compiled MuJoCo model.
    pub fn mujoco(&self) -> &Arc<Model> {
        &self.model
    }

    /// The two-parameter label of the body this model was built for: the body itself when
    /// all legs are alike, else each parameter's mean over the legs ([`Locomotion::label`]).
    pub fn morphology(&self) -> Morphology {
        self.morph
    }

    /// The per-limb body this model was built for.
    pub fn body(&self) -> &L::Body {
        &self.body
    }

    /// Control period `timestep × frame_skip`.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// `qpos0`.
    pub fn init_qpos(&self) -> &[f64] {
        &self.init_qpos
    }

    /// The options it was built with.
    pub fn options(&self) -> &L::Options {
        &self.opts
    }
}

/// An episode of a MuJoCo task in progress: one MuJoCo state and the warning counters seen at
/// the end of the previous step.
pub struct LocomotionEnv<L: Locomotion> {
    model: Arc<LocomotionModel<L>>,
    data: Data,
    warnings: [i32; N_WARNINGS],
}

impl<L: Locomotion> LocomotionEnv<L> {
    /// The MuJoCo state (read-only).
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// The model this environment runs.
    pub fn model(&self) -> &Arc<LocomotionModel<L>> {
        &self.model
    }

    /// gym's `reset`: `mj_resetData`, then `qpos = init_qpos + dq`, `qvel = v`, then
    /// `mj_forward` (which normalises a free joint's quaternion in `qpos`, as in gym).
    fn reset_state(&mut self, reset: Reset) {
        self.data.reset();
        let (qpos, qvel) = self.data.state_mut();
        qpos.copy_from_slice(&self.model.init_qpos);
        qvel.fill(0.0);
        match reset {
            Reset::Reference => {
                for (q, d) in qpos.iter_mut().zip(L::REFERENCE_QPOS_NOISE) {
                    *q += d;
                }
                qvel.copy_from_slice(L::REFERENCE_QVEL);
            }
            Reset::Seeded(seed) => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                L::seeded_noise(&mut rng, qpos, qvel);
            }
        }
        self.data.forward();
        self.warnings = self.data.warnings();
    }

    /// Set the controls (MuJoCo clamps them to `ctrlrange`) and run the frame skip. Returns
    /// `false` when the step is unstable (see the module docs).
    fn advance(data: &mut Data, seen: &mut [i32; N_WARNINGS], action: &[f64], rne: bool) -> bool {
        if data.set_ctrl(action).is_err() {
            // Length was checked by the caller, so this is a non-finite action.
            return false;
        }
        data.step(L::FRAME_SKIP);
        if rne {
            data.rne_post_constraint();
        }
        let warnings = data.warnings();
        let quiet = warnings == *seen;
        *seen = warnings;
        quiet && state_finite(data)
    }

    /// Every `qpos` and `qvel` value is finite.
    pub fn state_finite(&self) -> bool {
        state_finite(&self.data)
    }
}

/// gym's `reset_noise_scale` draws of Ant-v4 and HalfCheetah-v4-like tasks for `(nq, nv)`
/// coordinates: `uniform(-scale, scale, nq)` for `qpos`, then `scale · standard_normal(nv)`
/// for `qvel` ([`Locomotion::START_NOISE`]).
pub const fn uniform_normal_draws((nq, nv): (usize, usize), scale: f64) -> [crate::StartDraw; 2] {
    [
        crate::StartDraw::Uniform {
            low: -scale,
            high: scale,
            n: nq,
        },
        crate::StartDraw::Normal { scale, n: nv },
    ]
}

/// The seeded counterpart of [`uniform_normal_draws`] ([`Locomotion::seeded_noise`]): U(±scale)
/// on every `qpos` coordinate, then `scale · N(0, 1)` on every `qvel` one, in that order.
pub fn uniform_normal_noise(rng: &mut ChaCha8Rng, qpos: &mut [f64], qvel: &mut [f64], scale: f64) {
    use rand::Rng;
    for q in qpos.iter_mut() {
        *q += rng.gen_range(-scale..scale);
    }
    for v in qvel.iter_mut() {
        *v += scale * rng.sample::<f64, _>(rand_distr::StandardNormal);
    }
}

/// The mean of a few values, for a per-limb body's two-parameter label
/// ([`Locomotion::label`]).
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// Every `qpos` and `qvel` value of `data` is finite.
pub fn state_finite(data: &Data) -> bool {
    data.qpos().iter().chain(data.qvel()).all(|v| v.is_finite())
}

impl<L: Locomotion> LocomotionEnv<L> {
    /// The task's health rule on the current state.
    pub fn healthy(&self) -> bool {
        self.model.task.healthy(&self.data, &self.model.opts)
    }
}

impl<L: Locomotion> Env for LocomotionEnv<L> {
    fn task(&self) -> Task {
        L::TASK
    }
    fn obs_dim(&self) -> usize {
        L::OBS_DIM
    }
    fn act_dim(&self) -> usize {
        L::ACT_DIM
    }

    fn reset(&mut self, reset: Reset, obs: &mut [f64]) -> Result<(), Error> {
        check_len(L::TASK.name(), "observation", L::OBS_DIM, obs.len())?;
        self.reset_state(reset);
        self.model.task.observe(&self.data, obs);
        Ok(())
    }

    fn start_draws(&self) -> Vec<crate::StartDraw> {
        L::START_NOISE.to_vec()
    }

    fn reset_from(&mut self, draws: &[f64], obs: &mut [f64]) -> Result<(), Error> {
        check_len(L::TASK.name(), "observation", L::OBS_DIM, obs.len())?;
        let nq = self.model.init_qpos.len();
        let nv = self.data.qvel().len();
        check_draws(L::TASK.name(), nq + nv, draws)?;
        self.data.reset();
        let (qpos, qvel) = self.data.state_mut();
        // gym: `init_qpos + noise`, `init_qvel + noise` with `init_qvel` all zeros.
        for ((q, q0), d) in qpos.iter_mut().zip(&self.model.init_qpos).zip(draws) {
            *q = q0 + d;
        }
        for (v, d) in qvel.iter_mut().zip(&draws[nq..]) {
            *v = 0.0 + d;
        }
        self.data.forward();
        self.warnings = self.data.warnings();
        self.model.task.observe(&self.data, obs);
        Ok(())
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step, Error> {
        check_len(L::TASK.name(), "action", L::ACT_DIM, action.len())?;
        check_len(L::TASK.name(), "observation", L::OBS_DIM, obs.len())?;
        let model = &*self.model;
        let terms = L::terms(&model.opts);
        let before = model.task.progress(&self.data);
        let stable = Self::advance(
            &mut self.data,
            &mut self.warnings,
            action,
            terms.rne_post_constraint,
        );
        let after = model.task.progress(&self.data);
        let ctrl_cost = terms.ctrl_cost_weight * action.iter().map(|a| a * a).sum::<f64>();
        let healthy = model.task.healthy(&self.data, &model.opts);
        model.task.observe(&self.data, obs);
        Ok(Step {
            reward: terms.forward_reward_weight * ((after - before) / model.dt)
                + terms.healthy_reward
                - ctrl_cost,
            terminated: !healthy,
            unstable: !stable,
        })
    }

    fn pose_columns(&self) -> &'static [&'static str] {
        L::POSE
    }

    fn pose(&self, out: &mut [f64]) {
        self.model.task.pose(&self.model.model, &self.data, out);
    }

    fn mujoco_data(&self) -> Option<&Data> {
        Some(&self.data)
    }
}

/// What gym's planar bodies share: the root is a slide x, a slide z and a hinge (the pose);
/// the planar walkers (Walker2d-v4, Hopper-v4) also observe `qpos[1:]` and the clipped `qvel`
/// and start with U(±5e-3) on every coordinate.
pub(crate) mod planar {
    use mujoco::{Data, Model};
    use rand::Rng;
    use rand_chacha::ChaCha8Rng;

    /// gym's `np.clip(qvel, -10, 10)`.
    pub(crate) const QVEL_CLIP: f64 = 10.0;

    /// Pose columns: the torso's x and z and its angle.
    pub(crate) const POSE: &[&str] = &["torso_x", "torso_z", "torso_angle"];

    /// gym's draws for `(nq, nv)` coordinates: `uniform(-5e-3, 5e-3)` for each.
    pub(crate) const fn start_noise((nq, nv): (usize, usize)) -> [crate::StartDraw; 2] {
        [
            crate::StartDraw::Uniform {
                low: -5e-3,
                high: 5e-3,
                n: nq,
            },
            crate::StartDraw::Uniform {
                low: -5e-3,
                high: 5e-3,
                n: nv,
            },
        ]
    }

    /// U(±5e-3) on every `qpos` and `qvel` coordinate.
    pub(crate) fn seeded_noise(rng: &mut ChaCha8Rng, qpos: &mut [f64], qvel: &mut [f64]) {
        for x in qpos.iter_mut().chain(qvel.iter_mut()) {
            *x += rng.gen_range(-5e-3..5e-3);
        }
    }

    /// `qpos[1:]` then `qvel` clipped to ±[`QVEL_CLIP`].
    pub(crate) fn observe(data: &Data, obs: &mut [f64]) {
        let q = data.qpos();
        let (pos, vel) = obs.split_at_mut(q.len() - 1);
        pos.copy_from_slice(&q[1..]);
        for (o, v) in vel.iter_mut().zip(data.qvel()) {
            *o = v.clamp(-QVEL_CLIP, QVEL_CLIP);
        }
    }

    /// The torso's `body_pos` plus the slide joints' displacements from their reference
    /// (`qpos[0] − qpos0[0]`, `qpos[1] − qpos0[1]`: `rootz` starts at its `ref` for every body,
    /// the torso at its own height), and the hinge `qpos[2]`.
    pub(crate) fn pose(torso: usize, model: &Model, data: &Data, out: &mut [f64]) {
        let q = data.qpos();
        let q0 = model.qpos0();
        let p = &model.body_pos()[3 * torso..3 * torso + 3];
        out[0] = p[0] + q[0] - q0[0];
        out[1] = p[2] + q[1] - q0[1];
        out[2] = q[2];
    }
}
