//! Hopper against gym 0.26.2's `Hopper-v4` (fixture from `fixtures/gen_hopper_fixtures.py`,
//! run with mujoco 2.3.3), and its determinism, threading, error and trimming guarantees.

use std::sync::Arc;

use morph::mjcf::{DataSize, HopperBody, HopperSpec};
use morph::{GridSpec, Morphology};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use registry::{GridPreset, HOPPER};
use serde_json::Value;
use tasks::hopper::{HopperModel, HopperOptions, REFERENCE_QPOS_NOISE, REFERENCE_QVEL};
use tasks::{Env, Error, Reset, TaskEnv, TaskModel, TaskOptions};

const DEFAULT: Morphology = Morphology::new(0.45, 0.5);

/// Largest deviation from the python oracle allowed over the whole episodes, for observations
/// and rewards alike (see `tests/mujoco.rs`: a modelling error shows up at 1e-3 or more within
/// a few steps). Measured with Debian's MuJoCo 2.2.2: printed by the test.
const ORACLE_TOL: f64 = 1e-9;

fn fixture() -> Value {
    serde_json::from_str(include_str!("fixtures/hopper_gym.json")).expect("fixture parses")
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn compile(xml: &str) -> mujoco::Model {
    mujoco::Model::from_xml_str(xml).expect("compiles")
}

fn ints<T: Copy + Into<f64>>(a: &[T]) -> Vec<f64> {
    a.iter().map(|&x| x.into()).collect()
}

/// Every compiled-model array the fixture holds, ours.
fn arrays(m: &mujoco::Model) -> Vec<(&'static str, Vec<f64>)> {
    vec![
        ("body_mass", m.body_mass().to_vec()),
        ("body_pos", m.body_pos().to_vec()),
        ("body_quat", m.body_quat().to_vec()),
        ("body_ipos", m.body_ipos().to_vec()),
        ("body_iquat", m.body_iquat().to_vec()),
        ("body_inertia", m.body_inertia().to_vec()),
        ("geom_size", m.geom_size().to_vec()),
        ("geom_pos", m.geom_pos().to_vec()),
        ("geom_quat", m.geom_quat().to_vec()),
        ("geom_friction", m.geom_friction().to_vec()),
        ("geom_margin", m.geom_margin().to_vec()),
        ("geom_condim", ints(m.geom_condim())),
        ("geom_contype", ints(m.geom_contype())),
        ("geom_conaffinity", ints(m.geom_conaffinity())),
        ("geom_solref", m.geom_solref().to_vec()),
        ("geom_solimp", m.geom_solimp().to_vec()),
        ("jnt_pos", m.jnt_pos().to_vec()),
        ("jnt_axis", m.jnt_axis().to_vec()),
        ("jnt_range", m.jnt_range().to_vec()),
        ("jnt_limited", ints(m.jnt_limited())),
        ("dof_armature", m.dof_armature().to_vec()),
        ("dof_damping", m.dof_damping().to_vec()),
        ("qpos0", m.qpos0().to_vec()),
        ("actuator_gear", m.actuator_gear().to_vec()),
        ("actuator_ctrlrange", m.actuator_ctrlrange().to_vec()),
    ]
}

fn assert_matches_gym(ours: &mujoco::Model, gym: &Value) {
    for (name, mine) in arrays(ours) {
        let theirs = nums(&gym[name]);
        let d = max_abs_diff(&mine, &theirs);
        assert!(
            d < 1e-12,
            "{name} differs by {d}: ours {mine:?}, gym {theirs:?}"
        );
    }
    for (k, n) in [
        ("nq", ours.nq()),
        ("nv", ours.nv()),
        ("nu", ours.nu()),
        ("nbody", ours.nbody()),
        ("ngeom", ours.ngeom()),
    ] {
        assert_eq!(n as u64, gym[k].as_u64().unwrap(), "{k}");
    }
    assert_eq!(ours.timestep(), gym["timestep"].as_f64().unwrap());
    assert_eq!(ours.integrator(), 1, "RK4");
    assert!((ours.total_mass() - gym["total_mass"].as_f64().unwrap()).abs() < 1e-12);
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
    assert_eq!(
        REFERENCE_QPOS_NOISE.to_vec(),
        nums(&fx["reset_draws"]["qpos"])
    );
    assert_eq!(REFERENCE_QVEL.to_vec(), nums(&fx["reset_draws"]["qvel"]));
}

/// The fixed test action of the fixture generator.
fn action(t: usize, amp: f64, out: &mut [f64]) {
    for (i, a) in out.iter_mut().enumerate() {
        *a = amp * (0.07 * t as f64 * (i + 1) as f64 + i as f64).sin();
    }
}

/// Replay the fixture's episodes; `reward_key` names the expected rewards.
fn check_against_oracle(mut env: TaskEnv, fx: &Value, reward_key: &str) -> f64 {
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(Reset::Reference, &mut obs).unwrap();
    let reset_obs = nums(&fx["reset_obs"]);
    assert!(
        max_abs_diff(&obs, &reset_obs) < 1e-15,
        "{obs:?} vs {reset_obs:?}"
    );
    let mut worst = 0.0_f64;
    let mut act = vec![0.0; env.act_dim()];
    for ro in fx["rollouts"].as_array().unwrap() {
        let amp = ro["amplitude"].as_f64().unwrap();
        let rewards = nums(&ro[reward_key]);
        let steps = ro["obs"].as_array().unwrap();
        let terminated = ro["terminated"].as_array().unwrap();
        // Whole episodes: each ends on a termination.
        assert_eq!(terminated.last().and_then(Value::as_bool), Some(true));
        env.reset(Reset::Reference, &mut obs).unwrap();
        for (t, expected) in steps.iter().enumerate() {
            action(t, amp, &mut act);
            let s = env.step(&act, &mut obs).unwrap();
            assert!(!s.unstable);
            let d = max_abs_diff(&obs, &nums(expected)).max((s.reward - rewards[t]).abs());
            worst = worst.max(d);
            assert!(d <= ORACLE_TOL, "amp {amp} step {t}: deviation {d}");
            assert_eq!(
                s.terminated,
                terminated[t].as_bool().unwrap(),
                "amp {amp} step {t}"
            );
        }
    }
    worst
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
    let env = m.make_env().unwrap();
    assert!(max_abs_diff(env.data().qpos(), &nums(&e["reset_qpos"])) < 1e-15);
    assert!(max_abs_diff(env.data().qvel(), &nums(&e["reset_qvel"])) < 1e-15);
    assert_eq!(m.init_qpos(), nums(&e["init_qpos"]));
    assert_eq!(m.dt(), e["dt"].as_f64().unwrap());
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

/// Roll out `steps` random actions (seeded), resetting on termination; returns every
/// observation and reward, plus (peak ncon, peak nefc, unstable steps).
fn rollout(
    env: &mut TaskEnv,
    reset: Reset,
    steps: usize,
    seed: u64,
) -> (Vec<f64>, (usize, usize, usize)) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obs = vec![0.0; env.obs_dim()];
    let mut act = vec![0.0; env.act_dim()];
    let mut trace = Vec::new();
    let (mut ncon, mut nefc, mut unstable) = (0, 0, 0);
    env.reset(reset, &mut obs).unwrap();
    for _ in 0..steps {
        for a in act.iter_mut() {
            *a = rng.gen_range(-1.0..1.0);
        }
        let s = env.step(&act, &mut obs).unwrap();
        trace.extend_from_slice(&obs);
        trace.push(s.reward);
        let d = env.mujoco_data().expect("a MuJoCo task");
        ncon = ncon.max(d.ncon());
        nefc = nefc.max(d.nefc());
        unstable += usize::from(s.unstable);
        if s.terminated || s.unstable {
            env.reset(reset, &mut obs).unwrap();
        }
    }
    (trace, (ncon, nefc, unstable))
}

fn env_of(m: Morphology, opts: &TaskOptions) -> TaskEnv {
    TaskModel::build(HOPPER, m, opts)
        .unwrap()
        .make_env()
        .unwrap()
}

#[test]
fn resets_and_threads_give_identical_rollouts() {
    let opts = TaskOptions::default();
    let mut env = env_of(DEFAULT, &opts);
    for reset in [Reset::Reference, Reset::Seeded(11)] {
        let (a, _) = rollout(&mut env, reset, 300, 5);
        let (b, _) = rollout(&mut env, reset, 300, 5);
        assert!(a == b, "{reset:?}: rollouts differ");
    }
    let (a, _) = rollout(&mut env, Reset::Seeded(11), 50, 5);
    let (b, _) = rollout(&mut env, Reset::Seeded(12), 50, 5);
    assert!(a != b, "the seed is ignored");

    let model = TaskModel::build(HOPPER, DEFAULT, &opts).unwrap();
    let run = |seed: u64| {
        let mut env = model.make_env().unwrap();
        rollout(&mut env, Reset::Seeded(seed), 400, seed).0
    };
    let sequential: Vec<_> = (0..2).map(run).collect();
    let parallel: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..2).map(|i| s.spawn(move || run(i))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(sequential == parallel, "threads changed the result");
}

#[test]
fn trimming_and_rne_leave_trajectories_bit_identical() {
    let trimmed = TaskOptions::default();
    let mut full = TaskOptions::default();
    full.hopper.spec.size = None;
    full.hopper.spec.gym_extras = true;
    full.hopper.rne_post_constraint = true;
    for m in [DEFAULT, Morphology::new(1.3, 1.35)] {
        let (a, (ncon, nefc, unstable)) =
            rollout(&mut env_of(m, &trimmed), Reset::Seeded(1), 1000, 9);
        let (b, _) = rollout(&mut env_of(m, &full), Reset::Seeded(1), 1000, 9);
        assert!(a == b, "{m}: trimming changed the trajectory");
        eprintln!("hopper {m}: peak ncon {ncon}, peak nefc {nefc}");
        let size = DataSize::default();
        assert!(ncon < size.nconmax as usize && nefc < size.njmax as usize);
        assert_eq!(unstable, 0);
    }
}

#[test]
fn errors_say_what_went_wrong() {
    let opts = TaskOptions::default();
    let mut env = env_of(DEFAULT, &opts);
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(Reset::Reference, &mut obs).unwrap();
    assert!(matches!(
        env.step(&[0.0; 4], &mut obs),
        Err(Error::BufferLength { what: "action", .. })
    ));
    assert!(env.step(&[f64::NAN, 0.0, 0.0], &mut obs).unwrap().unstable);
    for bad in [
        Morphology::new(-0.45, 0.5),
        Morphology::new(0.45, f64::NAN),
        Morphology::new(0.0, 0.5),
        Morphology::new(0.45, 50.0),
    ] {
        let e = TaskModel::build(HOPPER, bad, &opts)
            .err()
            .expect("rejected");
        assert!(
            matches!(e, Error::Morph(morph::Error::BadParameter { .. })),
            "{e}"
        );
        assert!(e.to_string().contains("hopper"), "{e}");
    }
}

#[test]
fn committed_default_model_is_the_generated_one() {
    // Regenerate with `generalist model --task hopper --morph 0.45,0.5 > models/hopper.xml`.
    let xml = tasks::hopper::mjcf(DEFAULT, &HopperOptions::default()).unwrap();
    assert_eq!(xml, include_str!("../../../models/hopper.xml"));
}
