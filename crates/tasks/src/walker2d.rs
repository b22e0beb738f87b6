//! Walker2d as gym 0.26.2's `Walker2d-v4` with the authors' settings, on a body generated from
//! the morphology's thigh and leg half-lengths (`morph::mjcf::walker2d`).
//!
//! - Observation (17): `qpos[1..]` (z relative to the start, torso angle, 6 joint angles) then
//!   `clip(qvel, −10, 10)` (9).
//! - Action (6): written to `ctrl`; MuJoCo clamps it to the `ctrlrange` ±1 (`ctrllimited`).
//! - Step: frame skip 4 × RK4 `mj_step` with timestep 0.002, so `dt` = 0.008.
//! - Reward: `(qpos[0]_after − qpos[0]_before)/dt + healthy_reward − 1e-3·Σa²`; the authors set
//!   `healthy_reward = 0`; the control cost uses the unclamped action, as gym does.
//! - Termination: not (`0.8 < z < 6.0` and `−1 < angle < 1`) with `z = qpos[1]` and
//!   `angle = qpos[2]` (the authors'; gym's default z range is `(0.8, 2.0)`, see
//!   [`WalkerOptions::gym`]). Because the generated body keeps `rootz ref="1.25"`, `qpos[1]`
//!   starts at 1.25 for every body: the walker falls when it drops by more than 0.45.
//! - Reset: `mj_resetData`, `qpos = qpos0 + noise`, `qvel = noise`, `mj_forward`. With
//!   [`Reset::Reference`] the noise is gym's `reset(seed=0)` draw (reference report,
//!   Appendix A); with [`Reset::Seeded`] it is gym's distribution, U(±5e-3) on both.
//! - Instability: see `locomotion` (non-finite state or a MuJoCo warning ends the episode).

pub use config::options::WalkerOptions;
use morph::mjcf::WalkerLimbs;
use morph::Morphology;
use mujoco::{Data, Model};
use rand_chacha::ChaCha8Rng;

use crate::locomotion::planar;
use crate::locomotion::{body, mean, Locomotion, LocomotionEnv, LocomotionModel, RewardTerms};
use crate::Error;

/// Observation length.
pub const OBS_DIM: usize = 17;
/// Action length.
pub const ACT_DIM: usize = 6;
/// `mj_step`s per environment step.
pub const FRAME_SKIP: usize = 4;
/// gym 0.26.2 `Walker2d-v4` `reset(seed=0)`: `qpos − init_qpos`, the raw draws
/// `np_random.uniform(-5e-3, 5e-3, 9)` (reference report, Appendix A, at full precision).
pub const REFERENCE_QPOS_NOISE: [f64; 9] = [
    0.001369616873214543,
    -0.002302132862361297,
    -0.0045902647606380536,
    -0.0048347236447147095,
    0.003132702392002724,
    0.004127555772777218,
    0.001066357757671799,
    0.0022949656098399844,
    0.00043624991465422876,
];

/// gym 0.26.2 `Walker2d-v4` `reset(seed=0)`: `qvel`, the next 9 draws of the same
/// distribution (reference report, Appendix A, at full precision).
pub const REFERENCE_QVEL: [f64; 9] = [
    0.004350724237877682,
    0.003158535541215322,
    -0.00497261499829852,
    0.003574042765875693,
    -0.004664144246945357,
    0.002296554464299441,
    -0.00324344379397441,
    0.003631789223498866,
    0.00041461220249091723,
];

/// The MJCF text of the Walker2d body `m` under `opts` (what `generalist model --task walker2d`
/// prints).
///
/// # Errors
/// [`Error::Morph`] for an impossible body.
pub fn mjcf(m: Morphology, opts: &WalkerOptions) -> Result<String, Error> {
    Ok(morph::mjcf::walker2d(m, &opts.spec)?)
}

/// The MJCF text of the per-limb Walker2d body `limbs` under `opts`.
///
/// # Errors
/// [`Error::Morph`] for an impossible limb (the message names it).
pub fn limbs_mjcf(limbs: &WalkerLimbs, opts: &WalkerOptions) -> Result<String, Error> {
    Ok(morph::mjcf::walker2d_limbs(limbs, &opts.spec)?)
}

/// Walker2d's part of the locomotion scaffold (the rewarded coordinate is `qpos[0]`).
#[derive(Debug)]
pub struct Walker2d {
    torso: usize,
}

impl Locomotion for Walker2d {
    const TASK: registry::Task = registry::WALKER2D;
    const OBS_DIM: usize = OBS_DIM;
    const ACT_DIM: usize = ACT_DIM;
    const QDIMS: (usize, usize) = (9, 9);
    const FRAME_SKIP: usize = FRAME_SKIP;
    const REFERENCE_QPOS_NOISE: &'static [f64] = &REFERENCE_QPOS_NOISE;
    const REFERENCE_QVEL: &'static [f64] = &REFERENCE_QVEL;
    const START_NOISE: [crate::StartDraw; 2] = planar::start_noise(Self::QDIMS);
    type Options = WalkerOptions;
    type Body = WalkerLimbs;

    fn body_of(m: Morphology) -> Result<WalkerLimbs, Error> {
        Ok(morph::walker2d::limbs_of(m)?)
    }

    /// The mean thigh and leg half-lengths (the feet are not in the paper's space).
    fn label(body: &WalkerLimbs) -> Morphology {
        let (t, l) = body
            .as_symmetric()
            .unwrap_or_else(|| (mean(&body.thigh), mean(&body.leg)));
        Morphology::new(t, l)
    }

    fn body_mjcf(body: &WalkerLimbs, opts: &WalkerOptions) -> Result<String, Error> {
        limbs_mjcf(body, opts)
    }

    fn mjcf(m: Morphology, opts: &WalkerOptions) -> Result<String, Error> {
        mjcf(m, opts)
    }

    fn prepare(model: &Model) -> Result<Self, String> {
        Ok(Walker2d {
            torso: body(model, "torso")?,
        })
    }

    fn terms(o: &WalkerOptions) -> RewardTerms {
        RewardTerms {
            forward_reward_weight: 1.0,
            healthy_reward: o.healthy_reward,
            ctrl_cost_weight: o.ctrl_cost_weight,
            rne_post_constraint: o.rne_post_constraint,
        }
    }

    fn seeded_noise(rng: &mut ChaCha8Rng, qpos: &mut [f64], qvel: &mut [f64]) {
        planar::seeded_noise(rng, qpos, qvel);
    }

    fn progress(&self, data: &Data) -> f64 {
        data.qpos()[0]
    }

    fn observe(&self, data: &Data, obs: &mut [f64]) {
        planar::observe(data, obs);
    }

    const POSE: &'static [&'static str] = planar::POSE;

    /// The torso's `body_pos` plus the slide joints' displacements from their reference
    /// (`qpos[0] − qpos0[0]`, `qpos[1] − qpos0[1]`: `rootz` starts at 1.25 for every body, the
    /// torso at its own height), and the hinge `qpos[2]`.
    fn pose(&self, model: &Model, data: &Data, out: &mut [f64]) {
        planar::pose(self.torso, model, data, out);
    }

    fn healthy(&self, data: &Data, o: &WalkerOptions) -> bool {
        let q = data.qpos();
        let (z, angle) = (q[1], q[2]);
        let inside = |x: f64, [lo, hi]: [f64; 2]| lo < x && x < hi;
        inside(z, o.healthy_z_range) && inside(angle, o.healthy_angle_range)
    }
}

/// The Walker2d compiled for one morphology, shared read-only between workers.
pub type WalkerModel = LocomotionModel<Walker2d>;

impl WalkerModel {
    /// Generate and compile the per-limb body `limbs` ([`LocomotionModel::from_body`]).
    ///
    /// # Errors
    /// [`Error::Morph`] for an impossible limb (the message names it), [`Error::Model`] when
    /// MuJoCo rejects the body.
    pub fn from_limbs(limbs: &WalkerLimbs, opts: &WalkerOptions) -> Result<Self, Error> {
        Self::from_body(limbs, opts)
    }
}

/// A Walker2d episode in progress.
pub type WalkerEnv = LocomotionEnv<Walker2d>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Env, Reset};
    use std::sync::Arc;

    #[test]
    fn qpos_z_starts_at_1_25_for_every_body() {
        for (t, l) in [(0.225, 0.25), (0.65, 1.1)] {
            let m = Arc::new(
                WalkerModel::new(Morphology::new(t, l), &WalkerOptions::default()).unwrap(),
            );
            let mut env = m.make_env().unwrap();
            let mut obs = [0.0; OBS_DIM];
            env.reset(Reset::Reference, &mut obs).unwrap();
            assert_eq!(obs[0], 1.25 + REFERENCE_QPOS_NOISE[1]);
            assert_eq!(obs[8..], REFERENCE_QVEL);
        }
    }

    #[test]
    fn velocities_are_clipped_in_the_observation() {
        let m = Arc::new(
            WalkerModel::new(Morphology::new(0.225, 0.25), &WalkerOptions::default()).unwrap(),
        );
        let mut env = m.make_env().unwrap();
        let mut obs = [0.0; OBS_DIM];
        env.reset(Reset::Reference, &mut obs).unwrap();
        let mut peak = 0.0_f64;
        for t in 0..200 {
            let a = if t % 10 < 5 { 1.0 } else { -1.0 };
            let s = env.step(&[a; ACT_DIM], &mut obs).unwrap();
            peak = obs[8..].iter().fold(peak, |p, v| p.max(v.abs()));
            assert!(obs[8..].iter().all(|v| v.abs() <= planar::QVEL_CLIP));
            if s.terminated {
                break;
            }
        }
        assert!(peak > 1.0, "the walker barely moved");
    }
}
