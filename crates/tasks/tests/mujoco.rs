//! The MuJoCo tasks against gym 0.26.2 (fixtures from `fixtures/gen_mujoco_fixtures.py`, run
//! with mujoco 2.3.3), and their determinism, threading, error and trimming guarantees. The
//! tasks added after the paper's check their models and episodes against their own fixtures
//! (`tests/hopper.rs`, …); every other guarantee here holds for each of the registry's MuJoCo
//! tasks ([`mujoco_tasks`]).

use std::sync::Arc;

use morph::mjcf::{AntSpec, DataSize, WalkerSpec};
use morph::{GridSpec, Morphology};
use registry::{GridPreset, Task, ANT, HOPPER, WALKER2D};
use serde_json::Value;
use tasks::ant::{AntModel, AntOptions};
use tasks::hopper::{HopperModel, HopperOptions};
use tasks::walker2d::{WalkerModel, WalkerOptions};
use tasks::{Env, Error, Reset, TaskEnv, TaskModel, TaskOptions};

mod common;
use common::{
    action, check_threads, check_two_resets, compile, env_of, max_abs_diff, nums, replay_oracle,
    rollout, Rollout,
};

const ANT_DEFAULT: Morphology = Morphology::new(0.2, 0.4);
const WALKER_DEFAULT: Morphology = Morphology::new(0.225, 0.25);
const HOPPER_DEFAULT: Morphology = Morphology::new(0.45, 0.5);

/// Every MuJoCo task of the registry (`simulator: "MuJoCo"`) with its default body: a new
/// MuJoCo task is held to every guarantee below without being named here.
fn mujoco_tasks() -> Vec<(Task, Morphology)> {
    Task::all()
        .filter(|t| t.info().simulator == "MuJoCo")
        .map(|t| (t, morph::default_body(t)))
        .collect()
}

#[test]
fn the_mujoco_tasks_are_the_registrys_tasks_with_a_mujoco_model() {
    let opts = TaskOptions::default();
    let simulated_by_mujoco: Vec<(Task, Morphology)> = Task::all()
        .filter(|&t| {
            TaskModel::build(t, morph::default_body(t), &opts)
                .unwrap()
                .mujoco()
                .is_some()
        })
        .map(|t| (t, morph::default_body(t)))
        .collect();
    assert_eq!(mujoco_tasks(), simulated_by_mujoco);
    for t in [ANT, WALKER2D, HOPPER] {
        assert!(mujoco_tasks().iter().any(|&(m, _)| m == t), "{t:?}");
    }
}

/// Largest deviation from the python oracle (gym 0.26.2 + mujoco 2.3.3) allowed in the short
/// rollouts, for observations and rewards alike. Measured with Debian's MuJoCo 2.2.2: 4.4e-16
/// (Ant, 2 × 150 steps) and 1.1e-13 (Walker2d, 13 + 48 steps until it falls); the bound leaves
/// room for the chaotic growth of such differences, while any modelling error (a wrong length,
/// friction, reward term) shows up at 1e-3 or more within a few steps.
const ORACLE_TOL: f64 = 1e-9;

fn fixture() -> Value {
    let text = include_str!("fixtures/mujoco_gym.json");
    serde_json::from_str(text).expect("fixture parses")
}

/// The compiled-model arrays compared with gym's.
fn arrays(m: &mujoco::Model) -> Vec<(&'static str, Vec<f64>)> {
    vec![
        ("body_mass", m.body_mass().to_vec()),
        ("body_pos", m.body_pos().to_vec()),
        ("body_quat", m.body_quat().to_vec()),
        ("body_inertia", m.body_inertia().to_vec()),
        ("geom_size", m.geom_size().to_vec()),
        ("geom_pos", m.geom_pos().to_vec()),
        ("geom_friction", m.geom_friction().to_vec()),
        ("jnt_pos", m.jnt_pos().to_vec()),
        ("jnt_range", m.jnt_range().to_vec()),
        ("qpos0", m.qpos0().to_vec()),
        ("actuator_gear", m.actuator_gear().to_vec()),
    ]
}

/// Compare `ours` with gym's arrays after applying the documented `patches`
/// (`(array, index, our value)`).
fn assert_matches_gym(ours: &mujoco::Model, gym: &Value, patches: &[(&str, usize, f64)]) {
    for (name, mine) in arrays(ours) {
        let mut theirs = nums(&gym[name]);
        for &(n, i, value) in patches {
            if n == name {
                assert_ne!(theirs[i], value, "{name}[{i}] is no difference");
                theirs[i] = value;
            }
        }
        let d = max_abs_diff(&mine, &theirs);
        assert!(
            d < 1e-12,
            "{name} differs by {d}: ours {mine:?}, gym {theirs:?}"
        );
    }
    assert_eq!(ours.timestep(), gym["timestep"].as_f64().unwrap());
    assert_eq!(ours.integrator(), 1, "RK4");
}

#[test]
fn compiled_models_match_gym_except_the_documented_differences() {
    let fx = fixture();
    // Our rebuild of gym's own files matches them exactly.
    let ant_gym = compile(&morph::mjcf::ant(ANT_DEFAULT, &AntSpec::gym()).unwrap());
    assert_matches_gym(&ant_gym, &fx["model"]["ant"], &[]);
    let walker_gym = compile(&morph::mjcf::walker2d(WALKER_DEFAULT, &WalkerSpec::gym()).unwrap());
    assert_matches_gym(&walker_gym, &fx["model"]["walker2d"], &[]);

    // The authors' default bodies differ only where documented.
    let ant = compile(&tasks::ant::mjcf(ANT_DEFAULT, &AntOptions::default()).unwrap());
    let torso = ant.body_id("torso").unwrap();
    assert_matches_gym(
        &ant,
        &fx["model"]["ant"],
        &[("body_pos", 3 * torso + 2, 2.0), ("qpos0", 2, 2.0)],
    );
    let walker =
        compile(&tasks::walker2d::mjcf(WALKER_DEFAULT, &WalkerOptions::default()).unwrap());
    let left_foot = walker.id(mujoco::ObjType::Geom, "foot_left_geom").unwrap();
    assert_matches_gym(
        &walker,
        &fx["model"]["walker2d"],
        &[("geom_friction", 3 * left_foot, 0.9)],
    );
    // The trimmed buffers are the ones asked for.
    assert_eq!((ant.njmax(), ant.nconmax()), (150, 50));
    assert_eq!((ant_gym.njmax(), ant_gym.nconmax()), (500, 100));
}

#[test]
fn every_global_cell_compiles_with_the_reference_masses() {
    let opts = TaskOptions::default();
    for (task, _) in mujoco_tasks() {
        for p in GridSpec::new(task, GridPreset::Reference).global() {
            let model = TaskModel::build(task, p.morph, &opts)
                .unwrap_or_else(|e| panic!("{task:?} {}: {e}", p.morph));
            let mut env = model.make_env().unwrap();
            let mut obs = vec![0.0; env.obs_dim()];
            env.reset(Reset::Reference, &mut obs).unwrap();
            let act = vec![0.0; env.act_dim()];
            for _ in 0..5 {
                let s = env.step(&act, &mut obs).unwrap();
                assert!(!s.unstable, "{task:?} {} unstable", p.morph);
            }
        }
    }
    let mass = |task, p1, p2| {
        let m = TaskModel::build(task, Morphology::new(p1, p2), &opts).unwrap();
        m.mujoco().expect("a MuJoCo task").total_mass()
    };
    for (task, p1, p2, expected) in [
        (ANT, 0.2, 0.4, 0.9109),
        (ANT, 0.9, 1.1, 1.7070),
        (WALKER2D, 0.225, 0.25, 23.6771),
        (WALKER2D, 0.4, 0.6, 36.2121),
        (HOPPER, 0.45, 0.5, 15.8200),
        (HOPPER, 1.3, 1.35, 26.7685),
    ] {
        let m = mass(task, p1, p2);
        assert!((m - expected).abs() < 5e-5, "{task:?} ({p1}, {p2}): {m}");
    }
}

fn check_against_oracle(mut env: TaskEnv, fx: &Value) -> f64 {
    replay_oracle(&mut env, fx, |env, ro, amp, obs, act| {
        let rewards = nums(&ro["reward"]);
        let steps = ro["obs"].as_array().unwrap();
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
                ro["terminated"][t].as_bool().unwrap(),
                "step {t}"
            );
        }
        worst
    })
}

#[test]
fn reset_and_rollouts_match_the_gym_oracle() {
    let fx = fixture();
    let ant = Arc::new(AntModel::new(ANT_DEFAULT, &AntOptions::default()).unwrap());
    let d = check_against_oracle(TaskEnv::new(ant.make_env().unwrap()), &fx["env"]["ant"]);
    eprintln!("ant: largest deviation from gym + mujoco 2.3.3: {d:e}");
    let walker = Arc::new(WalkerModel::new(WALKER_DEFAULT, &WalkerOptions::default()).unwrap());
    let d = check_against_oracle(
        TaskEnv::new(walker.make_env().unwrap()),
        &fx["env"]["walker2d"],
    );
    eprintln!("walker2d: largest deviation from gym + mujoco 2.3.3: {d:e}");
    // The reset state itself is gym's reset(seed=0) state (the quaternion normalised by
    // mj_forward in both).
    let ant_env = ant.make_env().unwrap();
    let walker_env = walker.make_env().unwrap();
    for (task, data) in [("ant", ant_env.data()), ("walker2d", walker_env.data())] {
        let e = &fx["env"][task];
        assert!(
            max_abs_diff(data.qpos(), &nums(&e["reset_qpos"])) < 1e-15,
            "{task}"
        );
        assert!(
            max_abs_diff(data.qvel(), &nums(&e["reset_qvel"])) < 1e-15,
            "{task}"
        );
    }
}

#[test]
fn two_resets_give_identical_rollouts() {
    for (task, m) in mujoco_tasks() {
        check_two_resets(task, m);
    }
}

#[test]
fn threads_sharing_one_model_match_sequential_runs() {
    for (task, m) in mujoco_tasks() {
        check_threads(task, m);
    }
}

#[test]
fn errors_say_what_went_wrong() {
    // Bad XML: MuJoCo's own message comes through.
    match mujoco::Model::from_xml_str(
        "<mujoco><worldbody><body><geom size=\"1\" type=\"nonsense\"/></body></worldbody></mujoco>",
    ) {
        Err(mujoco::MjError::Compile(msg)) => assert!(msg.contains("nonsense"), "{msg}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        mujoco::Model::from_xml_str("").unwrap_err(),
        mujoco::MjError::EmptyXml
    );
    let opts = TaskOptions::default();
    for (task, m) in mujoco_tasks() {
        let mut env = env_of(task, m, &opts);
        let mut obs = vec![0.0; env.obs_dim()];
        env.reset(Reset::Reference, &mut obs).unwrap();
        let act = vec![0.0; env.act_dim() + 1];
        assert!(matches!(
            env.step(&act, &mut obs),
            Err(Error::BufferLength { what: "action", .. })
        ));
        let act = vec![0.0; env.act_dim()];
        assert!(matches!(
            env.step(&act, &mut obs[1..]),
            Err(Error::BufferLength {
                what: "observation",
                ..
            })
        ));
        assert!(matches!(
            env.reset(Reset::Reference, &mut []),
            Err(Error::BufferLength { .. })
        ));
        for bad in [
            Morphology::new(-0.2, 0.4),
            Morphology::new(0.2, f64::NAN),
            Morphology::new(0.0, 0.4),
            Morphology::new(0.2, 50.0),
        ] {
            let e = TaskModel::build(task, bad, &opts).err().expect("rejected");
            assert!(
                matches!(e, Error::Morph(morph::Error::BadParameter { .. })),
                "{e}"
            );
        }
    }
}

#[test]
fn trimming_and_rne_leave_trajectories_bit_identical() {
    let trimmed = TaskOptions::default();
    let mut full = TaskOptions::default();
    full.ant.spec.size = None;
    full.ant.spec.gym_extras = true;
    full.ant.rne_post_constraint = true;
    full.walker2d.spec.size = None;
    full.walker2d.spec.gym_extras = true;
    full.walker2d.rne_post_constraint = true;
    full.hopper.spec.size = None;
    full.hopper.spec.gym_extras = true;
    full.hopper.rne_post_constraint = true;
    for (task, m) in [
        (ANT, ANT_DEFAULT),
        (ANT, Morphology::new(1.9, 2.1)),
        (WALKER2D, WALKER_DEFAULT),
        (WALKER2D, Morphology::new(0.65, 1.1)),
        (HOPPER, HOPPER_DEFAULT),
        (HOPPER, Morphology::new(1.3, 1.35)),
    ] {
        let (a, (ncon, nefc, unstable)) =
            rollout(&mut env_of(task, m, &trimmed), Reset::Seeded(1), 1000, 9);
        let (b, _) = rollout(&mut env_of(task, m, &full), Reset::Seeded(1), 1000, 9);
        assert!(a == b, "{task:?} {m}: trimming changed the trajectory");
        eprintln!("{task:?} {m}: peak ncon {ncon}, peak nefc {nefc}");
        let size = DataSize::default();
        assert!(ncon < size.nconmax as usize && nefc < size.njmax as usize);
        assert_eq!(unstable, 0);
    }
}

#[test]
fn overflowing_buffers_count_as_unstable() {
    // A contact buffer of 1 overflows as soon as two feet touch the floor: the step is unstable.
    let mut opts = TaskOptions::default();
    opts.ant.spec.size = Some(DataSize {
        njmax: 150,
        nconmax: 1,
    });
    let mut env = env_of(ANT, ANT_DEFAULT, &opts);
    let (_, (_, _, unstable)) = rollout(&mut env, Reset::Reference, 300, 2);
    assert!(unstable > 0);
}

#[test]
fn committed_default_models_are_the_generated_ones() {
    // models/*.xml are the default bodies as generated; regenerate them with
    // `generalist model --task ant --morph 0.2,0.4 > models/ant.xml` (and walker2d 0.225,0.25,
    // hopper 0.45,0.5).
    let ant = tasks::ant::mjcf(ANT_DEFAULT, &AntOptions::default()).unwrap();
    assert_eq!(ant, include_str!("../../../models/ant.xml"));
    let walker = tasks::walker2d::mjcf(WALKER_DEFAULT, &WalkerOptions::default()).unwrap();
    assert_eq!(walker, include_str!("../../../models/walker2d.xml"));
    let hopper = tasks::hopper::mjcf(HOPPER_DEFAULT, &HopperOptions::default()).unwrap();
    assert_eq!(hopper, include_str!("../../../models/hopper.xml"));
}

#[test]
fn models_are_shared_and_envs_move_between_threads() {
    // The types allow it (checked when this compiles) ...
    fn send_sync<T: Send + Sync>() {}
    fn send<T: Send>() {}
    send_sync::<AntModel>();
    send_sync::<WalkerModel>();
    send_sync::<HopperModel>();
    send::<tasks::ant::AntEnv>();
    send::<tasks::walker2d::WalkerEnv>();
    send::<tasks::hopper::HopperEnv>();
    send_sync::<TaskModel>();
    send::<TaskEnv>();
    // ... and it works: one model in use by two threads at once, and an episode whose env
    // moves to another thread half-way and back, give what this thread alone gives.
    let opts = TaskOptions::default();
    for (task, m) in mujoco_tasks() {
        let model = TaskModel::build(task, m, &opts).unwrap();
        let (whole, _) = rollout(&mut model.make_env().unwrap(), Reset::Seeded(3), 400, 3);
        assert_eq!(whole.len(), 400 * (model.make_env().unwrap().obs_dim() + 1));
        let (moved, beside) = std::thread::scope(|s| {
            // Another thread steps its own env of the same model meanwhile.
            let beside =
                s.spawn(|| rollout(&mut model.make_env().unwrap(), Reset::Seeded(3), 400, 3).0);
            let mut env = model.make_env().unwrap();
            let mut r = Rollout::start(&mut env, Reset::Seeded(3), 3);
            r.steps(&mut env, 150);
            let (mut env, mut r) = s
                .spawn(move || {
                    r.steps(&mut env, 150);
                    (env, r)
                })
                .join()
                .unwrap();
            r.steps(&mut env, 100);
            (r.trace, beside.join().unwrap())
        });
        assert!(
            beside == whole,
            "{task:?}: a second thread on the same model changed its rollout"
        );
        assert!(
            moved == whole,
            "{task:?}: an env moved to another thread and back ended elsewhere"
        );
    }
}
