//! Ant as gym 0.26.2's `Ant-v4` with the authors' settings, on a body generated from the
//! morphology's upper- and lower-leg extents (`morph::mjcf::ant`).
//!
//! - Observation (27): `qpos[2..]` (torso z, orientation quaternion, 8 joint angles) then
//!   `qvel` (14); no contact forces (`use_contact_forces=False`).
//! - Action (8): written to `ctrl`; MuJoCo clamps it to the `ctrlrange` ±1 (`ctrllimited`).
//! - Step: frame skip 5 × RK4 `mj_step` with timestep 0.01, so `dt` = 0.05.
//! - Reward: `(x_after − x_before)/dt + healthy_reward − 0.5·Σa²` where `x` is the torso body
//!   frame's world x (`xpos`, which MuJoCo computes at the start of each `mj_step`, exactly what
//!   gym's `get_body_com("torso")` reads). The authors set `healthy_reward = 0`; the control
//!   cost uses the unclamped action, as gym does.
//! - Termination: unhealthy, i.e. a non-finite state or torso z outside `[0.2, 5.0]` (the
//!   authors'; gym's default is `[0.2, 1.0]`, see [`AntOptions::gym`]).
//! - Reset: `mj_resetData`, `qpos = qpos0 + noise`, `qvel = noise`, `mj_forward`. With
//!   [`Reset::Reference`] the noise is gym's `reset(seed=0)` draw (reference report,
//!   Appendix A); with [`Reset::Seeded`] it is gym's distribution, `qpos` + U(±0.1) on all 15
//!   entries (the quaternion included; `mj_forward` then normalises it in `qpos`, as in gym)
//!   and `qvel` + 0.1·N(0, 1).
//! - Instability: see `locomotion` (non-finite state or a MuJoCo warning ends the episode).

pub use config::options::AntOptions;
use morph::mjcf::AntLegs;
use morph::Morphology;
use mujoco::{Data, Model};
use rand_chacha::ChaCha8Rng;

use crate::locomotion::{
    self, body, mean, Locomotion, LocomotionEnv, LocomotionModel, RewardTerms,
};
use crate::Error;

/// Observation length.
pub const OBS_DIM: usize = 27;
/// Action length.
pub const ACT_DIM: usize = 8;
/// `mj_step`s per environment step.
pub const FRAME_SKIP: usize = 5;

/// gym 0.26.2 `Ant-v4` `reset(seed=0)`: the `qpos` noise, i.e. the raw draws
/// `np_random.uniform(-0.1, 0.1, 15)` of `gym.utils.seeding.np_random(0)` at full precision.
///
/// The reference report's Appendix A lists `qpos − init_qpos` *after* the reset, where
/// `mj_forward` has already normalised the free joint's quaternion (entries 3–6 differ from these
/// draws for that reason); adding these draws and calling `mj_forward`, as gym does, gives that
/// state (tested against gym).
pub const REFERENCE_QPOS_NOISE: [f64; 15] = [
    0.027392337464290872,
    -0.04604265724722594,
    -0.09180529521276107,
    -0.09669447289429418,
    0.06265404784005449,
    0.08255111545554436,
    0.021327155153435973,
    0.045899312196799685,
    0.008724998293084568,
    0.08701448475755366,
    0.06317071082430645,
    -0.09945229996597038,
    0.07148085531751389,
    -0.09328288493890713,
    0.045931089285988824,
];

/// gym 0.26.2 `Ant-v4` `reset(seed=0)`: `qvel`, i.e. `0.1 · np_random.standard_normal(14)`
/// (reference report, Appendix A, at full precision).
pub const REFERENCE_QVEL: [f64; 14] = [
    -0.07322673547034517,
    -0.054425898285730995,
    -0.031630015636915455,
    0.04116305363741329,
    0.10425133694426776,
    -0.012853466294403426,
    0.1366463470549686,
    -0.06651946734866136,
    0.035151007009301974,
    0.09034701816518087,
    0.009401229776087457,
    -0.07434992493538084,
    -0.09217253762584195,
    -0.045772582566733916,
];

/// The MJCF text of the Ant body `m` under `opts` (what `generalist model --task ant` prints).
///
/// # Errors
/// [`Error::Morph`] for an impossible body.
pub fn mjcf(m: Morphology, opts: &AntOptions) -> Result<String, Error> {
    Ok(morph::mjcf::ant(m, &opts.spec)?)
}

/// The MJCF text of the per-leg Ant body `legs` under `opts`.
///
/// # Errors
/// [`Error::Morph`] for an impossible leg (the message names it).
pub fn legs_mjcf(legs: &AntLegs, opts: &AntOptions) -> Result<String, Error> {
    Ok(morph::mjcf::ant_legs(legs, &opts.spec)?)
}

/// The Ant's part of the locomotion scaffold: the torso body whose x is rewarded.
#[derive(Debug)]
pub struct Ant {
    torso: usize,
}

impl Locomotion for Ant {
    const TASK: registry::Task = registry::ANT;
    const OBS_DIM: usize = OBS_DIM;
    const ACT_DIM: usize = ACT_DIM;
    const QDIMS: (usize, usize) = (15, 14);
    const FRAME_SKIP: usize = FRAME_SKIP;
    const REFERENCE_QPOS_NOISE: &'static [f64] = &REFERENCE_QPOS_NOISE;
    const REFERENCE_QVEL: &'static [f64] = &REFERENCE_QVEL;
    const START_NOISE: [crate::StartDraw; 2] = locomotion::uniform_normal_draws(Self::QDIMS, 0.1);
    type Options = AntOptions;
    type Body = AntLegs;

    fn body_of(m: Morphology) -> Result<AntLegs, Error> {
        Ok(morph::ant::legs_of(m)?)
    }

    fn label(body: &AntLegs) -> Morphology {
        let (u, l) = body
            .as_symmetric()
            .unwrap_or_else(|| (mean(&body.upper), mean(&body.lower)));
        Morphology::new(u, l)
    }

    fn body_mjcf(body: &AntLegs, opts: &AntOptions) -> Result<String, Error> {
        legs_mjcf(body, opts)
    }

    fn mjcf(m: Morphology, opts: &AntOptions) -> Result<String, Error> {
        mjcf(m, opts)
    }

    fn prepare(model: &Model) -> Result<Self, String> {
        Ok(Ant {
            torso: body(model, "torso")?,
        })
    }

    fn terms(o: &AntOptions) -> RewardTerms {
        RewardTerms {
            forward_reward_weight: 1.0,
            healthy_reward: o.healthy_reward,
            ctrl_cost_weight: o.ctrl_cost_weight,
            rne_post_constraint: o.rne_post_constraint,
        }
    }

    fn seeded_noise(rng: &mut ChaCha8Rng, qpos: &mut [f64], qvel: &mut [f64]) {
        locomotion::uniform_normal_noise(rng, qpos, qvel, 0.1);
    }

    fn progress(&self, data: &Data) -> f64 {
        data.xpos()[3 * self.torso]
    }

    fn observe(&self, data: &Data, obs: &mut [f64]) {
        let (pos, vel) = obs.split_at_mut(13);
        pos.copy_from_slice(&data.qpos()[2..]);
        vel.copy_from_slice(data.qvel());
    }

    const POSE: &'static [&'static str] = &[
        "torso_x", "torso_y", "torso_z", "torso_qw", "torso_qx", "torso_qy", "torso_qz",
    ];

    /// The free joint's `qpos[0..7]`: the torso's world position and quaternion.
    fn pose(&self, _model: &Model, data: &Data, out: &mut [f64]) {
        out[..7].copy_from_slice(&data.qpos()[..7]);
    }

    fn healthy(&self, data: &Data, o: &AntOptions) -> bool {
        let z = data.qpos()[2];
        let [lo, hi] = o.healthy_z_range;
        locomotion::state_finite(data) && lo <= z && z <= hi
    }
}

/// The Ant compiled for one morphology, shared read-only between workers.
pub type AntModel = LocomotionModel<Ant>;

impl AntModel {
    /// Generate and compile the per-leg body `legs` ([`LocomotionModel::from_body`]).
    ///
    /// # Errors
    /// [`Error::Morph`] for an impossible leg (the message names it), [`Error::Model`] when
    /// MuJoCo rejects the body.
    pub fn from_legs(legs: &AntLegs, opts: &AntOptions) -> Result<Self, Error> {
        Self::from_body(legs, opts)
    }
}

/// An Ant episode in progress.
pub type AntEnv = LocomotionEnv<Ant>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Env, Reset};
    use std::sync::Arc;

    #[test]
    fn default_body_compiles_with_the_authors_start_height() {
        let m = Arc::new(AntModel::new(Morphology::new(0.2, 0.4), &AntOptions::default()).unwrap());
        assert_eq!(m.init_qpos()[..4], [0.0, 0.0, 2.0, 1.0]);
        assert!((m.dt() - 0.05).abs() < 1e-15);
        let mut env = m.make_env().unwrap();
        let mut obs = [0.0; OBS_DIM];
        env.reset(Reset::Reference, &mut obs).unwrap();
        assert_eq!(obs[0], 2.0 + REFERENCE_QPOS_NOISE[2]);
        assert_eq!(obs[13..], REFERENCE_QVEL);
    }

    #[test]
    fn seeded_resets_follow_the_seed() {
        let m = Arc::new(AntModel::new(Morphology::new(0.2, 0.4), &AntOptions::default()).unwrap());
        let mut env = m.make_env().unwrap();
        let (mut a, mut b) = ([0.0; OBS_DIM], [0.0; OBS_DIM]);
        env.reset(Reset::Seeded(3), &mut a).unwrap();
        env.reset(Reset::Seeded(3), &mut b).unwrap();
        assert_eq!(a, b);
        assert!((a[0] - 2.0).abs() <= 0.1);
        env.reset(Reset::Seeded(4), &mut b).unwrap();
        assert_ne!(a, b);
    }

    #[test]
    fn non_finite_action_is_unstable_not_an_error() {
        let m = Arc::new(AntModel::new(Morphology::new(0.2, 0.4), &AntOptions::default()).unwrap());
        let mut env = m.make_env().unwrap();
        let mut obs = [0.0; OBS_DIM];
        env.reset(Reset::Reference, &mut obs).unwrap();
        let mut act = [0.0; ACT_DIM];
        act[3] = f64::NAN;
        assert!(env.step(&act, &mut obs).unwrap().unstable);
        assert!(!env.step(&[0.0; ACT_DIM], &mut obs).unwrap().unstable);
    }
}
