//! HalfCheetah against gym 0.26.2's `HalfCheetah-v4` (fixture from
//! `fixtures/gen_halfcheetah_fixtures.py`, run with the mujoco 2.2.2 wheel), and its
//! determinism, threading, error, reset and trimming guarantees.

use std::sync::Arc;

use morph::mjcf::{CheetahLimbs, HalfCheetahSpec};
use morph::{GridSpec, Morphology};
use registry::{GridPreset, HALFCHEETAH};
use serde_json::Value;
use tasks::halfcheetah::{
    HalfCheetahModel, HalfCheetahOptions, REFERENCE_QPOS_NOISE, REFERENCE_QVEL,
};
use tasks::{Env, Reset, TaskEnv, TaskModel, TaskOptions};

mod common;
use common::*;

const DEFAULT: Morphology = Morphology::new(1.0, 1.0);

/// Largest deviation from the python oracle allowed over the whole episodes, for observations,
/// rewards and x positions alike (a modelling error shows up at 1e-3 or more within a few
/// steps). Measured with Debian's MuJoCo 2.2.2: printed by the test.
const ORACLE_TOL: f64 = 1e-9;

fn fixture() -> Value {
    serde_json::from_str(include_str!("fixtures/halfcheetah_gym.json")).expect("fixture parses")
}

fn assert_matches_gym(ours: &mujoco::Model, gym: &Value) {
    let extra = vec![
        ("jnt_stiffness", ours.jnt_stiffness().to_vec()),
        ("jnt_solref", ours.jnt_solref().to_vec()),
        ("jnt_solimp", ours.jnt_solimp().to_vec()),
        ("gravity", ours.gravity().to_vec()),
    ];
    common::assert_matches_gym(ours, gym, extra, (0, "Euler"));
}

#[test]
fn compiled_models_match_gym() {
    let fx = fixture();
    // gym's own file, rebuilt (its settotalmass), and our default body (gym's density instead,
    // no render-only elements, smaller buffers): the same compiled body.
    for spec in [HalfCheetahSpec::gym(), HalfCheetahSpec::default()] {
        let m = compile(&morph::mjcf::halfcheetah(DEFAULT, &spec).unwrap());
        assert_matches_gym(&m, &fx["model"]);
    }
    let ours = compile(&tasks::halfcheetah::mjcf(DEFAULT, &HalfCheetahOptions::default()).unwrap());
    assert_eq!((ours.njmax(), ours.nconmax()), (150, 50));
    // The per-segment builder at gym's factors is the same body.
    let b = compile(
        &tasks::halfcheetah::limbs_mjcf(&CheetahLimbs::GYM, &HalfCheetahOptions::default())
            .unwrap(),
    );
    assert_matches_gym(&b, &fx["model"]);
}

#[test]
fn the_reset_draws_are_gyms() {
    let fx = fixture();
    assert_reset_draws_are_gyms(&fx, &REFERENCE_QPOS_NOISE, &REFERENCE_QVEL);
}

/// Replay the fixture's episodes: every step's reward and x position, and the observations
/// the fixture kept. Returns the largest deviation.
fn check_against_oracle(mut env: TaskEnv, fx: &Value, max_steps: usize) -> f64 {
    replay_oracle(&mut env, fx, |env, ro, amp, obs, act| {
        let rewards = nums(&ro["reward"]);
        let xs = nums(&ro["x"]);
        // Whole episodes: every step of the reference code's episode, none terminated.
        assert_eq!(rewards.len(), max_steps);
        let mut worst = 0.0_f64;
        let mut compared = 0;
        for t in 0..max_steps {
            action(t, amp, act);
            let s = env.step(act, obs).unwrap();
            assert!(!s.unstable && !s.terminated, "amp {amp} step {t}");
            let x = env.mujoco_data().expect("MuJoCo").qpos()[0];
            let mut d = (s.reward - rewards[t]).abs().max((x - xs[t]).abs());
            if let Some(expected) = ro["obs"].get(t.to_string()) {
                d = d.max(max_abs_diff(obs, &nums(expected)));
                compared += 1;
            }
            worst = worst.max(d);
            assert!(d <= ORACLE_TOL, "amp {amp} step {t}: deviation {d}");
        }
        assert_eq!(compared, ro["obs"].as_object().unwrap().len());
        worst
    })
}

fn env_with(opts: HalfCheetahOptions) -> TaskEnv {
    let m = Arc::new(HalfCheetahModel::new(DEFAULT, &opts).unwrap());
    TaskEnv::new(m.make_env().unwrap())
}

#[test]
fn reset_and_whole_episodes_match_the_gym_oracle() {
    let fx = fixture();
    let e = &fx["env"];
    let steps = fx["max_steps"].as_u64().unwrap() as usize;
    assert_eq!(steps, HALFCHEETAH.info().max_steps());
    let d = check_against_oracle(env_with(HalfCheetahOptions::default()), e, steps);
    eprintln!("halfcheetah: largest deviation from gym + mujoco 2.2.2: {d:e}");
    // gym's options (gym's file with its settotalmass, mj_rnePostConstraint): the same.
    let d = check_against_oracle(env_with(HalfCheetahOptions::gym()), e, steps);
    eprintln!("halfcheetah (gym options): largest deviation: {d:e}");
    // The reset state itself is gym's reset(seed=0) state.
    let m = Arc::new(HalfCheetahModel::new(DEFAULT, &HalfCheetahOptions::default()).unwrap());
    assert_reset_state_is_gyms(&m, e);
}

#[test]
fn the_forward_weight_and_the_control_cost_are_gyms_terms() {
    let mut obs = [0.0; 17];
    let base = HalfCheetahOptions::default();
    let twice = HalfCheetahOptions {
        forward_reward_weight: 2.0,
        ..base.clone()
    };
    let free = HalfCheetahOptions {
        ctrl_cost_weight: 0.0,
        ..base.clone()
    };
    let mut envs = [base, twice, free].map(env_with);
    for e in envs.iter_mut() {
        e.reset(Reset::Reference, &mut obs).unwrap();
    }
    let mut act = [0.0; 6];
    for t in 0..50 {
        action(t, 0.7, &mut act);
        let [r1, r2, r0] = [0, 1, 2].map(|k| envs[k].step(&act, &mut obs).unwrap().reward);
        let cost = 0.1 * act.iter().map(|a| a * a).sum::<f64>();
        // The same trajectory under each: the forward term doubles, the cost goes.
        assert!((r0 - r1 - cost).abs() < 1e-12, "step {t}");
        assert!((r2 - (2.0 * r0 - cost)).abs() < 1e-9, "step {t}");
    }
}

#[test]
fn every_global_cell_compiles_and_steps() {
    let opts = TaskOptions::default();
    let grid = GridSpec::new(HALFCHEETAH, GridPreset::Reference).global();
    assert_eq!(grid.len(), 324);
    for p in grid {
        let model = TaskModel::build(HALFCHEETAH, p.morph, &opts)
            .unwrap_or_else(|e| panic!("halfcheetah {}: {e}", p.morph));
        let mut env = model.make_env().unwrap();
        let mut obs = vec![0.0; env.obs_dim()];
        env.reset(Reset::Reference, &mut obs).unwrap();
        for _ in 0..5 {
            let s = env.step(&[0.0; 6], &mut obs).unwrap();
            assert!(!s.unstable && !s.terminated, "{}", p.morph);
        }
    }
    let mass = |p1, p2, opts: &TaskOptions| {
        let m = TaskModel::build(HALFCHEETAH, Morphology::new(p1, p2), opts).unwrap();
        m.mujoco().expect("a MuJoCo task").total_mass()
    };
    // gym's 14 kg; the largest body heavier by its longer legs (at gym's density) ...
    assert!((mass(1.0, 1.0, &opts) - 14.0).abs() < 1e-12);
    let big = mass(2.7, 2.7, &opts);
    assert!((big - 21.9765).abs() < 1e-4, "{big}");
    // ... unless the total is fixed, as gym's file does.
    let mut fixed = TaskOptions::default();
    fixed.halfcheetah.spec.total_mass = Some(14.0);
    assert!((mass(2.7, 2.7, &fixed) - 14.0).abs() < 1e-9);
}

fn env_of(m: Morphology, opts: &TaskOptions) -> TaskEnv {
    common::env_of(HALFCHEETAH, m, opts)
}

#[test]
fn resets_and_threads_give_identical_rollouts() {
    check_two_resets(HALFCHEETAH, DEFAULT);
    check_threads(HALFCHEETAH, DEFAULT);
}

#[test]
fn the_seed_0_draws_start_where_the_reference_reset_does() {
    let opts = TaskOptions::default();
    let draws: Vec<f64> = REFERENCE_QPOS_NOISE
        .iter()
        .chain(&REFERENCE_QVEL)
        .copied()
        .collect();
    let (mut a, mut b) = (env_of(DEFAULT, &opts), env_of(DEFAULT, &opts));
    let (mut oa, mut ob) = ([0.0; 17], [0.0; 17]);
    a.reset_from(&draws, &mut oa).unwrap();
    b.reset(Reset::Reference, &mut ob).unwrap();
    assert_eq!(oa, ob);
    let act = [0.3; 6];
    for _ in 0..60 {
        let (sa, sb) = (
            a.step(&act, &mut oa).unwrap(),
            b.step(&act, &mut ob).unwrap(),
        );
        assert_eq!((oa, sa.reward.to_bits()), (ob, sb.reward.to_bits()));
    }
    assert!(a.reset_from(&draws[1..], &mut oa).is_err());
    // gym's reset draws: uniform on qpos, then normal on qvel, as Ant's.
    assert_eq!(
        a.start_draws(),
        vec![
            tasks::StartDraw::Uniform {
                low: -0.1,
                high: 0.1,
                n: 9
            },
            tasks::StartDraw::Normal { scale: 0.1, n: 9 }
        ]
    );
}

#[test]
fn trimming_and_rne_leave_trajectories_bit_identical() {
    let mut full = TaskOptions::default();
    full.halfcheetah.spec.size = None;
    full.halfcheetah.spec.gym_extras = true;
    full.halfcheetah.rne_post_constraint = true;
    check_trimming(
        HALFCHEETAH,
        "halfcheetah",
        &[DEFAULT, Morphology::new(2.7, 2.7)],
        &full,
    );
}

#[test]
fn errors_say_what_went_wrong() {
    check_errors(
        HALFCHEETAH,
        "halfcheetah",
        DEFAULT,
        &[0.0; 7],
        &[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0],
        &[
            Morphology::new(-1.0, 1.0),
            Morphology::new(1.0, f64::NAN),
            Morphology::new(0.0, 1.0),
            Morphology::new(1.0, 50.0),
        ],
    );
}

#[test]
fn committed_default_model_is_the_generated_one() {
    // Regenerate with `generalist model --task halfcheetah --morph 1,1 > models/halfcheetah.xml`.
    let xml = tasks::halfcheetah::mjcf(DEFAULT, &HalfCheetahOptions::default()).unwrap();
    assert_eq!(xml, include_str!("../../../models/halfcheetah.xml"));
}
