//! Hopper against gym 0.26.2's `Hopper-v4` (fixture from `fixtures/gen_hopper_fixtures.py`,
//! run with mujoco 2.3.3), and its determinism, threading, error and trimming guarantees.

use std::sync::Arc;

use morph::mjcf::{HopperBody, HopperSpec};
use morph::{GridSpec, Morphology};
use registry::{GridPreset, HOPPER};
use serde_json::Value;
use tasks::hopper::{HopperModel, HopperOptions, REFERENCE_QPOS_NOISE, REFERENCE_QVEL};
use tasks::{Env, Reset, TaskEnv, TaskModel, TaskOptions};

mod common;
use common::*;

const DEFAULT: Morphology = Morphology::new(0.45, 0.5);

/// Largest deviation from the python oracle allowed over the whole episodes, for observations
/// and rewards alike (see `tests/mujoco.rs`: a modelling error shows up at 1e-3 or more within
/// a few steps). Measured with Debian's MuJoCo 2.2.2: printed by the test.
const ORACLE_TOL: f64 = 1e-9;

fn fixture() -> Value {
    serde_json::from_str(include_str!("fixtures/hopper_gym.json")).expect("fixture parses")
}

fn assert_matches_gym(ours: &mujoco::Model, gym: &Value) {
    common::assert_matches_gym(ours, gym, vec![], (1, "RK4"));
}

#[test]
fn compiled_models_match_gym() {
    let fx = fixture();
    // gym's own file, rebuilt, and our default body (no difference in the physics: only the
    // render-only elements and the buffer sizes are left out).
    for spec in [HopperSpec::gym(), HopperSpec::default()] {
        let m = compile(&morph::mjcf::hopper(DEFAULT, &spec).unwrap());
        assert_matches_gym(&m, &fx["model"]);
    }
    let ours = compile(&tasks::hopper::mjcf(DEFAULT, &HopperOptions::default()).unwrap());
    assert_eq!((ours.njmax(), ours.nconmax()), (150, 50));
    // The 3-D builder at gym's lengths is the same body.
    let b = compile(&tasks::hopper::mjcf_body(HopperBody::GYM, &HopperOptions::default()).unwrap());
    assert_matches_gym(&b, &fx["model"]);
}

#[test]
fn the_reset_draws_are_gyms() {
    let fx = fixture();
    assert_reset_draws_are_gyms(&fx, &REFERENCE_QPOS_NOISE, &REFERENCE_QVEL);
}

/// Replay the fixture's episodes; `reward_key` names the expected rewards.
fn check_against_oracle(mut env: TaskEnv, fx: &Value, reward_key: &str) -> f64 {
    replay_oracle(&mut env, fx, |env, ro, amp, obs, act| {
        let rewards = nums(&ro[reward_key]);
        let steps = ro["obs"].as_array().unwrap();
        let terminated = ro["terminated"].as_array().unwrap();
        // Whole episodes: each ends on a termination.
        assert_eq!(terminated.last().and_then(Value::as_bool), Some(true));
        let mut worst = 0.0_f64;
        for (t, expected) in steps.iter().enumerate() {
            action(t, amp, act);
            let s = env.step(act, obs).unwrap();
            assert!(!s.unstable);
            let d = max_abs_diff(obs, &nums(expected)).max((s.reward - rewards[t]).abs());
            worst = worst.max(d);
            assert!(d <= ORACLE_TOL, "amp {amp} step {t}: deviation {d}");
            assert_eq!(
                s.terminated,
                terminated[t].as_bool().unwrap(),
                "amp {amp} step {t}"
            );
        }
        worst
    })
}

fn env_with(opts: HopperOptions) -> TaskEnv {
    let m = Arc::new(HopperModel::new(DEFAULT, &opts).unwrap());
    TaskEnv::new(m.make_env().unwrap())
}

#[test]
fn reset_and_whole_episodes_match_the_gym_oracle() {
    let fx = fixture();
    let e = &fx["env"];
    let d = check_against_oracle(env_with(HopperOptions::default()), e, "reward");
    eprintln!("hopper: largest deviation from gym + mujoco 2.3.3: {d:e}");
    // gym's defaults (healthy reward 1, its file, mj_rnePostConstraint): gym's rewards.
    let d = check_against_oracle(env_with(HopperOptions::gym()), e, "reward_gym");
    eprintln!("hopper (gym options): largest deviation: {d:e}");
    // The reset state itself is gym's reset(seed=0) state.
    let m = Arc::new(HopperModel::new(DEFAULT, &HopperOptions::default()).unwrap());
    assert_reset_state_is_gyms(&m, e);
}

#[test]
fn every_global_cell_compiles_and_stands() {
    let opts = TaskOptions::default();
    let grid = GridSpec::new(HOPPER, GridPreset::Reference).global();
    assert_eq!(grid.len(), 324);
    for p in grid {
        let model = TaskModel::build(HOPPER, p.morph, &opts)
            .unwrap_or_else(|e| panic!("hopper {}: {e}", p.morph));
        let mut env = model.make_env().unwrap();
        let mut obs = vec![0.0; env.obs_dim()];
        env.reset(Reset::Reference, &mut obs).unwrap();
        // Zero torque: the body settles on its foot for a while before it topples.
        for t in 0..5 {
            let s = env.step(&[0.0; 3], &mut obs).unwrap();
            assert!(!s.unstable, "{} unstable", p.morph);
            assert!(!s.terminated, "{} fell at step {t}", p.morph);
        }
    }
    let mass = |p1, p2| {
        let m = TaskModel::build(HOPPER, Morphology::new(p1, p2), &opts).unwrap();
        m.mujoco().expect("a MuJoCo task").total_mass()
    };
    // gym's 15.82 kg; the largest body about 1.7 times as heavy.
    assert!((mass(0.45, 0.5) - 15.820013405927003).abs() < 1e-12);
    let big = mass(1.3, 1.35);
    assert!((big - 26.7685).abs() < 5e-4, "{big}");
}

#[test]
fn resets_and_threads_give_identical_rollouts() {
    check_two_resets(HOPPER, DEFAULT);
    check_threads(HOPPER, DEFAULT);
}

#[test]
fn trimming_and_rne_leave_trajectories_bit_identical() {
    let mut full = TaskOptions::default();
    full.hopper.spec.size = None;
    full.hopper.spec.gym_extras = true;
    full.hopper.rne_post_constraint = true;
    check_trimming(
        HOPPER,
        "hopper",
        &[DEFAULT, Morphology::new(1.3, 1.35)],
        &full,
    );
}

#[test]
fn errors_say_what_went_wrong() {
    check_errors(
        HOPPER,
        "hopper",
        DEFAULT,
        &[0.0; 4],
        &[f64::NAN, 0.0, 0.0],
        &[
            Morphology::new(-0.45, 0.5),
            Morphology::new(0.45, f64::NAN),
            Morphology::new(0.0, 0.5),
            Morphology::new(0.45, 50.0),
        ],
    );
}

#[test]
fn committed_default_model_is_the_generated_one() {
    // Regenerate with `generalist model --task hopper --morph 0.45,0.5 > models/hopper.xml`.
    let xml = tasks::hopper::mjcf(DEFAULT, &HopperOptions::default()).unwrap();
    assert_eq!(xml, include_str!("../../../models/hopper.xml"));
}
