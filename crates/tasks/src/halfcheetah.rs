//! HalfCheetah as gym 0.26.2's `HalfCheetah-v4`, on a body generated from the morphology's
//! thigh and shin factors (`morph::mjcf::halfcheetah`; one factor per segment in the
//! per-segment space).
//!
//! - Observation (17): `qpos[1..]` (z relative to the start, torso angle, 6 joint angles) then
//!   `qvel` (9), unclipped.
//! - Action (6): written to `ctrl`; MuJoCo clamps it to the `ctrlrange` ±1 (`ctrllimited`),
//!   gears 120, 90, 60, 120, 60, 30.
//! - Step: frame skip 5 × Euler `mj_step` with timestep 0.01, so `dt` = 0.05.
//! - Reward: `forward_reward_weight·(qpos[0]_after − qpos[0]_before)/dt − 0.1·Σa²`, the
//!   control cost on the unclamped action, as gym (weights 1 and 0.1).
//! - Termination: none (gym's HalfCheetah never terminates; its `TimeLimit` truncates at
//!   1000 steps, the reference code's episode at `n_step + 1`).
//! - Reset: `mj_resetData`, `qpos = qpos0 + noise`, `qvel = noise`, `mj_forward`. With
//!   [`Reset::Reference`] the noise is gym's `reset(seed=0)` draw; with [`Reset::Seeded`] it is
//!   gym's distribution, U(±0.1) on `qpos` and 0.1·N(0, 1) on `qvel`, as Ant's.
//! - Instability: see `locomotion` (non-finite state or a MuJoCo warning ends the episode).
//!
//! [`Reset::Reference`]: crate::Reset::Reference
//! [`Reset::Seeded`]: crate::Reset::Seeded

pub use config::options::HalfCheetahOptions;
use morph::mjcf::CheetahLimbs;
use morph::Morphology;
use mujoco::{Data, Model};
use rand_chacha::ChaCha8Rng;

use crate::locomotion::{
    self, body, mean, planar, Locomotion, LocomotionEnv, LocomotionModel, RewardTerms,
};
use crate::Error;

/// Observation length.
pub const OBS_DIM: usize = 17;
/// Action length.
pub const ACT_DIM: usize = 6;
/// `mj_step`s per environment step.
pub const FRAME_SKIP: usize = 5;

/// gym 0.26.2 `HalfCheetah-v4` `reset(seed=0)`: the raw draws `np_random.uniform(-0.1, 0.1, 9)`
/// added to `init_qpos` (`fixtures/gen_halfcheetah_fixtures.py` records and checks them).
pub const REFERENCE_QPOS_NOISE: [f64; 9] = [
    0.027392337464290872,
    -0.04604265724722594,
    -0.09180529521276107,
    -0.09669447289429418,
    0.06265404784005449,
    0.08255111545554436,
    0.021327155153435973,
    0.045899312196799685,
    0.008724998293084568,
];

/// gym 0.26.2 `HalfCheetah-v4` `reset(seed=0)`: `qvel`, `0.1 · np_random.standard_normal(9)`,
/// drawn after the qpos noise.
pub const REFERENCE_QVEL: [f64; 9] = [
    -0.12654214710460526,
    -0.06232744625373522,
    0.00413259793472436,
    -0.23250307746388343,
    -0.021879166393254573,
    -0.12459109472530652,
    -0.07322673547034517,
    -0.054425898285730995,
    -0.031630015636915455,
];

/// The MJCF text of the HalfCheetah body `m` (of either space) under `opts` (what
/// `generalist model --task halfcheetah` prints).
///
/// # Errors
/// [`Error::Morph`] for an impossible body.
pub fn mjcf(m: Morphology, opts: &HalfCheetahOptions) -> Result<String, Error> {
    Ok(morph::mjcf::halfcheetah(m, &opts.spec)?)
}

/// The MJCF text of the per-segment HalfCheetah body `limbs` under `opts`.
///
/// # Errors
/// [`Error::Morph`] for an impossible segment (the message names it).
pub fn limbs_mjcf(limbs: &CheetahLimbs, opts: &HalfCheetahOptions) -> Result<String, Error> {
    Ok(morph::mjcf::halfcheetah_limbs(limbs, &opts.spec)?)
}

/// HalfCheetah's part of the locomotion scaffold (the rewarded coordinate is `qpos[0]`).
#[derive(Debug)]
pub struct HalfCheetah {
    torso: usize,
}

impl Locomotion for HalfCheetah {
    const TASK: registry::Task = registry::HALFCHEETAH;
    const OBS_DIM: usize = OBS_DIM;
    const ACT_DIM: usize = ACT_DIM;
    const QDIMS: (usize, usize) = (9, 9);
    const FRAME_SKIP: usize = FRAME_SKIP;
    const REFERENCE_QPOS_NOISE: &'static [f64] = &REFERENCE_QPOS_NOISE;
    const REFERENCE_QVEL: &'static [f64] = &REFERENCE_QVEL;
    const START_NOISE: [crate::StartDraw; 2] = locomotion::uniform_normal_draws(Self::QDIMS, 0.1);
    type Options = HalfCheetahOptions;
    type Body = CheetahLimbs;

    fn body_of(m: Morphology) -> Result<CheetahLimbs, Error> {
        Ok(morph::halfcheetah::limbs_of(m)?)
    }

    fn label(body: &CheetahLimbs) -> Morphology {
        let (t, s) = body.as_symmetric().unwrap_or_else(|| {
            (
                mean(&[body.back[0], body.front[0]]),
                mean(&[body.back[1], body.front[1]]),
            )
        });
        Morphology::new(t, s)
    }

    fn body_mjcf(body: &CheetahLimbs, opts: &HalfCheetahOptions) -> Result<String, Error> {
        limbs_mjcf(body, opts)
    }

    fn mjcf(m: Morphology, opts: &HalfCheetahOptions) -> Result<String, Error> {
        mjcf(m, opts)
    }

    fn prepare(model: &Model) -> Result<Self, String> {
        Ok(HalfCheetah {
            torso: body(model, "torso")?,
        })
    }

    fn terms(o: &HalfCheetahOptions) -> RewardTerms {
        RewardTerms {
            forward_reward_weight: o.forward_reward_weight,
            healthy_reward: 0.0,
            ctrl_cost_weight: o.ctrl_cost_weight,
            rne_post_constraint: o.rne_post_constraint,
        }
    }

    fn seeded_noise(rng: &mut ChaCha8Rng, qpos: &mut [f64], qvel: &mut [f64]) {
        locomotion::uniform_normal_noise(rng, qpos, qvel, 0.1);
    }

    fn progress(&self, data: &Data) -> f64 {
        data.qpos()[0]
    }

    /// `qpos[1..]` then `qvel`, unclipped (gym's `_get_obs`).
    fn observe(&self, data: &Data, obs: &mut [f64]) {
        let q = data.qpos();
        let (pos, vel) = obs.split_at_mut(q.len() - 1);
        pos.copy_from_slice(&q[1..]);
        vel.copy_from_slice(data.qvel());
    }

    const POSE: &'static [&'static str] = planar::POSE;

    /// The torso's `body_pos` plus the slide joints' displacements, and the hinge `qpos[2]`.
    fn pose(&self, model: &Model, data: &Data, out: &mut [f64]) {
        planar::pose(self.torso, model, data, out);
    }

    /// Always: gym's HalfCheetah has no health rule (a non-finite state is unstable instead).
    fn healthy(&self, _data: &Data, _o: &HalfCheetahOptions) -> bool {
        true
    }
}

/// The HalfCheetah compiled for one morphology, shared read-only between workers.
pub type HalfCheetahModel = LocomotionModel<HalfCheetah>;

impl HalfCheetahModel {
    /// Generate and compile the per-segment body `limbs` ([`LocomotionModel::from_body`]).
    ///
    /// # Errors
    /// [`Error::Morph`] for an impossible segment (the message names it), [`Error::Model`]
    /// when MuJoCo rejects the body.
    pub fn from_limbs(limbs: &CheetahLimbs, opts: &HalfCheetahOptions) -> Result<Self, Error> {
        Self::from_body(limbs, opts)
    }
}

/// A HalfCheetah episode in progress.
pub type HalfCheetahEnv = LocomotionEnv<HalfCheetah>;
