//! Helpers shared by the task tests.
#![allow(dead_code, unused_imports)]

/// Whether a test that needs the pybox2d backend runs: without it the test prints `SKIPPED:`
/// and returns, except under CI or `cargo xtask test` (which sets `GENERALIST_REQUIRE_PYBOX2D`,
/// having fetched the archive), where a missing backend fails it. The rule lives in `box2d`,
/// shared with that crate's own tests.
pub use box2d::pybox2d_or_skip;

use std::sync::Arc;

use morph::mjcf::DataSize;
use morph::Morphology;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use registry::Task;
use serde_json::Value;
use tasks::locomotion::{Locomotion, LocomotionModel};
use tasks::{Env, Error, Reset, TaskEnv, TaskModel, TaskOptions};

/// A fixture's array of numbers.
pub fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

pub fn compile(xml: &str) -> mujoco::Model {
    mujoco::Model::from_xml_str(xml).expect("compiles")
}

pub fn ints<T: Copy + Into<f64>>(a: &[T]) -> Vec<f64> {
    a.iter().map(|&x| x.into()).collect()
}

/// The compiled-model arrays every per-task fixture (`hopper_gym.json`, …) holds, ours.
pub fn model_arrays(m: &mujoco::Model) -> Vec<(&'static str, Vec<f64>)> {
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

/// `ours` against a per-task fixture's compiled model: [`model_arrays`] and the task's `extra`
/// arrays within 1e-12, the sizes, the timestep, the `integrator` (number, name) and the total
/// mass.
pub fn assert_matches_gym(
    ours: &mujoco::Model,
    gym: &Value,
    extra: Vec<(&'static str, Vec<f64>)>,
    integrator: (i32, &str),
) {
    for (name, mine) in model_arrays(ours).into_iter().chain(extra) {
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
    assert_eq!(ours.integrator(), integrator.0, "{}", integrator.1);
    assert!((ours.total_mass() - gym["total_mass"].as_f64().unwrap()).abs() < 1e-12);
}

/// The fixture's reset draws are the task's reference ones.
pub fn assert_reset_draws_are_gyms(fx: &Value, qpos_noise: &[f64], qvel: &[f64]) {
    assert_eq!(qpos_noise.to_vec(), nums(&fx["reset_draws"]["qpos"]));
    assert_eq!(qvel.to_vec(), nums(&fx["reset_draws"]["qvel"]));
}

/// The fixed test action of the fixture generators.
pub fn action(t: usize, amp: f64, out: &mut [f64]) {
    for (i, a) in out.iter_mut().enumerate() {
        *a = amp * (0.07 * t as f64 * (i + 1) as f64 + i as f64).sin();
    }
}

/// Replay a per-task fixture's episodes: the reference reset's observation (within 1e-15), then
/// for each rollout a reference reset and `episode(env, rollout, amplitude, obs, act)`, which
/// steps the episode and returns its largest deviation. Returns the largest of all.
pub fn replay_oracle(
    env: &mut TaskEnv,
    fx: &Value,
    mut episode: impl FnMut(&mut TaskEnv, &Value, f64, &mut [f64], &mut [f64]) -> f64,
) -> f64 {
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
        env.reset(Reset::Reference, &mut obs).unwrap();
        worst = worst.max(episode(env, ro, amp, &mut obs, &mut act));
    }
    worst
}

/// The reset state of `m`'s env is gym's reset(seed=0) state, and its `init_qpos` and `dt` are
/// gym's.
pub fn assert_reset_state_is_gyms<L: Locomotion>(m: &Arc<LocomotionModel<L>>, e: &Value) {
    let env = m.make_env().unwrap();
    assert!(max_abs_diff(env.data().qpos(), &nums(&e["reset_qpos"])) < 1e-15);
    assert!(max_abs_diff(env.data().qvel(), &nums(&e["reset_qvel"])) < 1e-15);
    assert_eq!(m.init_qpos(), nums(&e["init_qpos"]));
    assert_eq!(m.dt(), e["dt"].as_f64().unwrap());
}

pub fn env_of(task: Task, m: Morphology, opts: &TaskOptions) -> TaskEnv {
    TaskModel::build(task, m, opts).unwrap().make_env().unwrap()
}

/// Roll out `steps` random actions (seeded), resetting on termination; returns every
/// observation and reward, plus (peak ncon, peak nefc, unstable steps).
pub fn rollout(
    env: &mut TaskEnv,
    reset: Reset,
    steps: usize,
    seed: u64,
) -> (Vec<f64>, (usize, usize, usize)) {
    let mut r = Rollout::start(env, reset, seed);
    r.steps(env, steps);
    (r.trace, (r.ncon, r.nefc, r.unstable))
}

/// A [`rollout`] under way: it can go on with the same env in another thread.
pub struct Rollout {
    pub reset: Reset,
    pub rng: ChaCha8Rng,
    pub obs: Vec<f64>,
    pub act: Vec<f64>,
    pub trace: Vec<f64>,
    pub ncon: usize,
    pub nefc: usize,
    pub unstable: usize,
}

impl Rollout {
    pub fn start(env: &mut TaskEnv, reset: Reset, seed: u64) -> Self {
        let mut obs = vec![0.0; env.obs_dim()];
        env.reset(reset, &mut obs).unwrap();
        Rollout {
            reset,
            rng: ChaCha8Rng::seed_from_u64(seed),
            obs,
            act: vec![0.0; env.act_dim()],
            trace: Vec::new(),
            ncon: 0,
            nefc: 0,
            unstable: 0,
        }
    }

    pub fn steps(&mut self, env: &mut TaskEnv, steps: usize) {
        for _ in 0..steps {
            for a in self.act.iter_mut() {
                *a = self.rng.gen_range(-1.0..1.0);
            }
            let s = env.step(&self.act, &mut self.obs).unwrap();
            self.trace.extend_from_slice(&self.obs);
            self.trace.push(s.reward);
            let d = env.mujoco_data().expect("a MuJoCo task");
            self.ncon = self.ncon.max(d.ncon());
            self.nefc = self.nefc.max(d.nefc());
            self.unstable += usize::from(s.unstable);
            if s.terminated || s.unstable {
                env.reset(self.reset, &mut self.obs).unwrap();
            }
        }
    }
}

/// Two resets of one env give identical rollouts (under the reference reset and a seeded one),
/// and the seed matters.
pub fn check_two_resets(task: Task, m: Morphology) {
    let opts = TaskOptions::default();
    let mut env = env_of(task, m, &opts);
    for reset in [Reset::Reference, Reset::Seeded(11)] {
        let (a, _) = rollout(&mut env, reset, 300, 5);
        let (b, _) = rollout(&mut env, reset, 300, 5);
        assert!(a == b, "{task:?} {reset:?}: rollouts differ");
    }
    let (a, _) = rollout(&mut env, Reset::Seeded(11), 50, 5);
    let (b, _) = rollout(&mut env, Reset::Seeded(12), 50, 5);
    assert!(a != b, "{task:?}: the seed is ignored");
}

/// Threads sharing one model match sequential runs.
pub fn check_threads(task: Task, m: Morphology) {
    let model = TaskModel::build(task, m, &TaskOptions::default()).unwrap();
    let run = |seed: u64| {
        let mut env = model.make_env().unwrap();
        rollout(&mut env, Reset::Seeded(seed), 400, seed).0
    };
    let sequential: Vec<_> = (0..2).map(run).collect();
    let parallel: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..2).map(|i| s.spawn(move || run(i))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(
        sequential == parallel,
        "{task:?}: threads changed the result"
    );
}

/// For each of `bodies`: the default (trimmed) options and `full` (untrimmed, with
/// mj_rnePostConstraint) give bit-identical 1000-step trajectories, within the default buffer
/// sizes and without an unstable step. `name` labels the printed peaks.
pub fn check_trimming(task: Task, name: &str, bodies: &[Morphology], full: &TaskOptions) {
    let trimmed = TaskOptions::default();
    for &m in bodies {
        let (a, (ncon, nefc, unstable)) =
            rollout(&mut env_of(task, m, &trimmed), Reset::Seeded(1), 1000, 9);
        let (b, _) = rollout(&mut env_of(task, m, full), Reset::Seeded(1), 1000, 9);
        assert!(a == b, "{m}: trimming changed the trajectory");
        eprintln!("{name} {m}: peak ncon {ncon}, peak nefc {nefc}");
        let size = DataSize::default();
        assert!(ncon < size.nconmax as usize && nefc < size.njmax as usize);
        assert_eq!(unstable, 0);
    }
}

/// An action of the wrong length is a `BufferLength` error, `nan_action` an unstable step, and
/// each of `bad` bodies a `BadParameter` error naming `name`.
pub fn check_errors(
    task: Task,
    name: &str,
    default: Morphology,
    wrong_length: &[f64],
    nan_action: &[f64],
    bad: &[Morphology],
) {
    let opts = TaskOptions::default();
    let mut env = env_of(task, default, &opts);
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(Reset::Reference, &mut obs).unwrap();
    assert!(matches!(
        env.step(wrong_length, &mut obs),
        Err(Error::BufferLength { what: "action", .. })
    ));
    assert!(env.step(nan_action, &mut obs).unwrap().unstable);
    for &b in bad {
        let e = TaskModel::build(task, b, &opts).err().expect("rejected");
        assert!(
            matches!(e, Error::Morph(morph::Error::BadParameter { .. })),
            "{e}"
        );
        assert!(e.to_string().contains(name), "{e}");
    }
}
