//! HalfCheetah against gym 0.26.2's `HalfCheetah-v4` (fixture from
//! `fixtures/gen_halfcheetah_fixtures.py`, run with the mujoco 2.2.2 wheel), and its
//! determinism, threading, error, reset and trimming guarantees.

use std::sync::Arc;

use morph::mjcf::{CheetahLimbs, DataSize, HalfCheetahSpec};
use morph::{GridSpec, Morphology};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use registry::{GridPreset, HALFCHEETAH};
use serde_json::Value;
use tasks::halfcheetah::{
    HalfCheetahModel, HalfCheetahOptions, REFERENCE_QPOS_NOISE, REFERENCE_QVEL,
};
use tasks::{Env, Error, Reset, TaskEnv, TaskModel, TaskOptions};

const DEFAULT: Morphology = Morphology::new(1.0, 1.0);

/// Largest deviation from the python oracle allowed over the whole episodes, for observations,
/// rewards and x positions alike (a modelling error shows up at 1e-3 or more within a few
/// steps). Measured with Debian's MuJoCo 2.2.2: printed by the test.
const ORACLE_TOL: f64 = 1e-9;

fn fixture() -> Value {
    serde_json::from_str(include_str!("fixtures/halfcheetah_gym.json")).expect("fixture parses")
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
        ("jnt_stiffness", m.jnt_stiffness().to_vec()),
        ("jnt_solref", m.jnt_solref().to_vec()),
        ("jnt_solimp", m.jnt_solimp().to_vec()),
        ("dof_armature", m.dof_armature().to_vec()),
        ("dof_damping", m.dof_damping().to_vec()),
        ("qpos0", m.qpos0().to_vec()),
        ("actuator_gear", m.actuator_gear().to_vec()),
        ("actuator_ctrlrange", m.actuator_ctrlrange().to_vec()),
        ("gravity", m.gravity().to_vec()),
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
    assert_eq!(ours.integrator(), 0, "Euler");
    assert!((ours.total_mass() - gym["total_mass"].as_f64().unwrap()).abs() < 1e-12);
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

/// Replay the fixture's episodes: every step's reward and x position, and the observations
/// the fixture kept. Returns the largest deviation.
fn check_against_oracle(mut env: TaskEnv, fx: &Value, max_steps: usize) -> f64 {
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
        let rewards = nums(&ro["reward"]);
        let xs = nums(&ro["x"]);
        // Whole episodes: every step of the reference code's episode, none terminated.
        assert_eq!(rewards.len(), max_steps);
        env.reset(Reset::Reference, &mut obs).unwrap();
        let mut compared = 0;
        for t in 0..max_steps {
            action(t, amp, &mut act);
            let s = env.step(&act, &mut obs).unwrap();
            assert!(!s.unstable && !s.terminated, "amp {amp} step {t}");
            let x = env.mujoco_data().expect("MuJoCo").qpos()[0];
            let mut d = (s.reward - rewards[t]).abs().max((x - xs[t]).abs());
            if let Some(expected) = ro["obs"].get(t.to_string()) {
                d = d.max(max_abs_diff(&obs, &nums(expected)));
                compared += 1;
            }
            worst = worst.max(d);
            assert!(d <= ORACLE_TOL, "amp {amp} step {t}: deviation {d}");
        }
        assert_eq!(compared, ro["obs"].as_object().unwrap().len());
    }
    worst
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
    let env = m.make_env().unwrap();
    assert!(max_abs_diff(env.data().qpos(), &nums(&e["reset_qpos"])) < 1e-15);
    assert!(max_abs_diff(env.data().qvel(), &nums(&e["reset_qvel"])) < 1e-15);
    assert_eq!(m.init_qpos(), nums(&e["init_qpos"]));
    assert_eq!(m.dt(), e["dt"].as_f64().unwrap());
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

/// Roll out `steps` random actions (seeded); returns every observation and reward, plus
/// (peak ncon, peak nefc, unstable steps).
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
    TaskModel::build(HALFCHEETAH, m, opts)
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

    let model = TaskModel::build(HALFCHEETAH, DEFAULT, &opts).unwrap();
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
    let trimmed = TaskOptions::default();
    let mut full = TaskOptions::default();
    full.halfcheetah.spec.size = None;
    full.halfcheetah.spec.gym_extras = true;
    full.halfcheetah.rne_post_constraint = true;
    for m in [DEFAULT, Morphology::new(2.7, 2.7)] {
        let (a, (ncon, nefc, unstable)) =
            rollout(&mut env_of(m, &trimmed), Reset::Seeded(1), 1000, 9);
        let (b, _) = rollout(&mut env_of(m, &full), Reset::Seeded(1), 1000, 9);
        assert!(a == b, "{m}: trimming changed the trajectory");
        eprintln!("halfcheetah {m}: peak ncon {ncon}, peak nefc {nefc}");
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
        env.step(&[0.0; 7], &mut obs),
        Err(Error::BufferLength { what: "action", .. })
    ));
    assert!(
        env.step(&[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0], &mut obs)
            .unwrap()
            .unstable
    );
    for bad in [
        Morphology::new(-1.0, 1.0),
        Morphology::new(1.0, f64::NAN),
        Morphology::new(0.0, 1.0),
        Morphology::new(1.0, 50.0),
    ] {
        let e = TaskModel::build(HALFCHEETAH, bad, &opts)
            .err()
            .expect("rejected");
        assert!(
            matches!(e, Error::Morph(morph::Error::BadParameter { .. })),
            "{e}"
        );
        assert!(e.to_string().contains("halfcheetah"), "{e}");
    }
}

#[test]
fn committed_default_model_is_the_generated_one() {
    // Regenerate with `generalist model --task halfcheetah --morph 1,1 > models/halfcheetah.xml`.
    let xml = tasks::halfcheetah::mjcf(DEFAULT, &HalfCheetahOptions::default()).unwrap();
    assert_eq!(xml, include_str!("../../../models/halfcheetah.xml"));
}
