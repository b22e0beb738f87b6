//! Hopper as gym 0.26.2's `Hopper-v4`, on a body generated from the morphology's thigh and leg
//! lengths with gym's foot (`morph::mjcf::hopper`).
//!
//! - Observation (11): `qpos[1..]` (z relative to the start, torso angle, 3 joint angles) then
//!   `clip(qvel, −10, 10)` (6).
//! - Action (3): written to `ctrl`; MuJoCo clamps it to the `ctrlrange` ±1 (`ctrllimited`),
//!   gear 200.
//! - Step: frame skip 4 × RK4 `mj_step` with timestep 0.002, so `dt` = 0.008.
//! - Reward: `(qpos[0]_after − qpos[0]_before)/dt + healthy_reward − 1e-3·Σa²`, the control
//!   cost on the unclamped action, as gym. `healthy_reward` is **0** by default, the way the
//!   authors configured Ant and Walker2d (gym's default: 1, [`HopperOptions::gym`]).
//! - Termination: not healthy, gym's rule: every value of `(qpos[2..], qvel)` (unclipped)
//!   inside `(−100, 100)`, `0.7 < z` (gym's `z < ∞` is written `z < f64::MAX`: JSON has no
//!   ∞), `−0.2 < angle < 0.2` with `z = qpos[1]`,
//!   `angle = qpos[2]`, all bounds exclusive. Because the generated body keeps
//!   `rootz ref="1.25"`, `qpos[1]` starts at 1.25 for every body (as for Walker2d): the hopper
//!   falls when its torso drops by more than 0.55.
//! - Reset: `mj_resetData`, `qpos = qpos0 + noise`, `qvel = noise`, `mj_forward`. With
//!   [`Reset::Reference`] the noise is gym's `reset(seed=0)` draw; with [`Reset::Seeded`] it is
//!   gym's distribution, U(±5e-3) on both.
//! - Instability: see `locomotion` (non-finite state or a MuJoCo warning ends the episode).
//!
//! [`Reset::Reference`]: crate::Reset::Reference
//! [`Reset::Seeded`]: crate::Reset::Seeded

pub use config::options::HopperOptions;
use morph::mjcf::HopperBody;
use morph::Morphology;
use mujoco::{Data, Model};
use rand_chacha::ChaCha8Rng;

use crate::locomotion::planar;
use crate::locomotion::{body, Locomotion, LocomotionEnv, LocomotionModel, RewardTerms};
use crate::Error;

/// Observation length.
pub const OBS_DIM: usize = 11;
/// Action length.
pub const ACT_DIM: usize = 3;
/// `mj_step`s per environment step.
pub const FRAME_SKIP: usize = 4;
/// gym 0.26.2 `Hopper-v4` `reset(seed=0)`: the raw draws `np_random.uniform(-5e-3, 5e-3, 6)`
/// added to `init_qpos` (`fixtures/gen_hopper_fixtures.py` records and checks them).
pub const REFERENCE_QPOS_NOISE: [f64; 6] = [
    0.001369616873214543,
    -0.002302132862361297,
    -0.0045902647606380536,
    -0.0048347236447147095,
    0.003132702392002724,
    0.004127555772777218,
];

/// gym 0.26.2 `Hopper-v4` `reset(seed=0)`: `qvel`, the next 6 draws of the same distribution.
pub const REFERENCE_QVEL: [f64; 6] = [
    0.001066357757671799,
    0.0022949656098399844,
    0.00043624991465422876,
    0.004350724237877682,
    0.003158535541215322,
    -0.00497261499829852,
];

/// The MJCF text of the Hopper body `m` (thigh `m[0]`, leg `m[1]`, gym's foot) under `opts`
/// (what `generalist model --task hopper` prints).
///
/// # Errors
/// [`Error::Morph`] for an impossible body.
pub fn mjcf(m: Morphology, opts: &HopperOptions) -> Result<String, Error> {
    mjcf_body(HopperBody::of(m)?, opts)
}

/// The MJCF text of the Hopper with segment lengths `b` under `opts`.
///
/// # Errors
/// [`Error::Morph`] for an impossible body.
pub fn mjcf_body(b: HopperBody, opts: &HopperOptions) -> Result<String, Error> {
    Ok(morph::mjcf::hopper_body(b, &opts.spec)?)
}

/// Hopper's part of the locomotion scaffold (the rewarded coordinate is `qpos[0]`).
#[derive(Debug)]
pub struct Hopper {
    torso: usize,
}

impl Locomotion for Hopper {
    const TASK: registry::Task = registry::HOPPER;
    const OBS_DIM: usize = OBS_DIM;
    const ACT_DIM: usize = ACT_DIM;
    const QDIMS: (usize, usize) = (6, 6);
    const FRAME_SKIP: usize = FRAME_SKIP;
    const REFERENCE_QPOS_NOISE: &'static [f64] = &REFERENCE_QPOS_NOISE;
    const REFERENCE_QVEL: &'static [f64] = &REFERENCE_QVEL;
    const START_NOISE: [crate::StartDraw; 2] = planar::start_noise(Self::QDIMS);
    type Options = HopperOptions;
    type Body = HopperBody;

    fn body_of(m: Morphology) -> Result<HopperBody, Error> {
        Ok(HopperBody::of(m)?)
    }

    /// The (thigh, leg) point; the foot is not in the paper-style space.
    fn label(body: &HopperBody) -> Morphology {
        Morphology::new(body.thigh, body.leg)
    }

    fn body_mjcf(body: &HopperBody, opts: &HopperOptions) -> Result<String, Error> {
        mjcf_body(*body, opts)
    }

    fn mjcf(m: Morphology, opts: &HopperOptions) -> Result<String, Error> {
        mjcf(m, opts)
    }

    fn prepare(model: &Model) -> Result<Self, String> {
        Ok(Hopper {
            torso: body(model, "torso")?,
        })
    }

    fn terms(o: &HopperOptions) -> RewardTerms {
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
    /// (`rootz` starts at 1.25 for every body, the torso at its own height), and the hinge
    /// `qpos[2]`.
    fn pose(&self, model: &Model, data: &Data, out: &mut [f64]) {
        planar::pose(self.torso, model, data, out);
    }

    fn healthy(&self, data: &Data, o: &HopperOptions) -> bool {
        let (q, v) = (data.qpos(), data.qvel());
        let inside = |x: f64, [lo, hi]: [f64; 2]| lo < x && x < hi;
        let state = q[2..]
            .iter()
            .chain(v)
            .all(|&x| inside(x, o.healthy_state_range));
        state && inside(q[1], o.healthy_z_range) && inside(q[2], o.healthy_angle_range)
    }
}

/// The Hopper compiled for one morphology, shared read-only between workers.
pub type HopperModel = LocomotionModel<Hopper>;

/// A Hopper episode in progress.
pub type HopperEnv = LocomotionEnv<Hopper>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Env, Reset};
    use std::sync::Arc;

    fn env(opts: &HopperOptions) -> HopperEnv {
        Arc::new(HopperModel::new(Morphology::new(0.45, 0.5), opts).unwrap())
            .make_env()
            .unwrap()
    }

    #[test]
    fn qpos_z_starts_at_1_25_for_every_body() {
        for (t, l) in [(0.45, 0.5), (1.3, 1.35)] {
            let m = Arc::new(
                HopperModel::new(Morphology::new(t, l), &HopperOptions::default()).unwrap(),
            );
            let mut env = m.make_env().unwrap();
            let mut obs = [0.0; OBS_DIM];
            env.reset(Reset::Reference, &mut obs).unwrap();
            assert_eq!(obs[0], 1.25 + REFERENCE_QPOS_NOISE[1]);
            assert_eq!(obs[5..], REFERENCE_QVEL);
        }
    }

    #[test]
    fn each_health_bound_terminates() {
        let mut obs = [0.0; OBS_DIM];
        let base = HopperOptions::default();
        let mut e = env(&base);
        e.reset(Reset::Reference, &mut obs).unwrap();
        assert!(e.healthy());
        // Each rule alone, narrowed so that the reset state violates it.
        let narrowed = [
            HopperOptions {
                healthy_state_range: [-0.004, 100.0],
                ..base.clone()
            },
            HopperOptions {
                healthy_z_range: [1.3, f64::MAX],
                ..base.clone()
            },
            HopperOptions {
                healthy_angle_range: [-0.2, -0.01],
                ..base.clone()
            },
        ];
        for o in narrowed {
            let mut e = env(&o);
            e.reset(Reset::Reference, &mut obs).unwrap();
            assert!(!e.healthy(), "{o:?}");
            assert!(e.step(&[0.0; ACT_DIM], &mut obs).unwrap().terminated);
        }
    }

    #[test]
    fn healthy_reward_and_velocity_clip() {
        let mut obs = [0.0; OBS_DIM];
        let mut ours = env(&HopperOptions::default());
        let gym = HopperOptions {
            healthy_reward: 1.0,
            ..HopperOptions::default()
        };
        let mut theirs = env(&gym);
        ours.reset(Reset::Reference, &mut obs).unwrap();
        theirs.reset(Reset::Reference, &mut obs).unwrap();
        let mut peak = 0.0_f64;
        for t in 0..100 {
            let a = if t % 10 < 5 { 1.0 } else { -1.0 };
            let s = ours.step(&[a; ACT_DIM], &mut obs).unwrap();
            let g = theirs.step(&[a; ACT_DIM], &mut [0.0; OBS_DIM]).unwrap();
            assert!((g.reward - s.reward - 1.0).abs() < 1e-12);
            peak = obs[5..].iter().fold(peak, |p, v| p.max(v.abs()));
            assert!(obs[5..].iter().all(|v| v.abs() <= planar::QVEL_CLIP));
            if s.terminated {
                break;
            }
        }
        assert!(peak > 1.0, "the hopper barely moved");
    }
}
