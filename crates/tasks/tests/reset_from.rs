//! `Env::reset_from`: an episode started from gym's own random draws. Given the draws gym's
//! `reset(seed=0)` makes (the reference constants), every task starts exactly where
//! `Reset::Reference` starts it; given the draws of our seeded generator, exactly where
//! `Reset::Seeded` does; and draws gym could not have made are refused by position.

use morph::Morphology;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use registry::Task;
use tasks::biped::{self, TerrainDraw, INITIAL_RANDOM};
use tasks::{ant, cartpole, hopper, walker2d, Env, Error, Reset, TaskEnv, TaskModel, TaskOptions};

fn env(task: &str, opts: &TaskOptions) -> TaskEnv {
    let task = Task::parse(task).expect("task");
    let [p1, p2] = task.info().default_body();
    TaskModel::build(task, Morphology::new(p1, p2), opts)
        .expect("model")
        .make_env()
        .expect("env")
}

/// The observations of `steps` steps of a fixed action sequence after the start `start`.
fn trace(
    env: &mut TaskEnv,
    start: impl FnOnce(&mut TaskEnv, &mut [f64]),
    steps: usize,
) -> Vec<u64> {
    let mut obs = vec![0.0; env.obs_dim()];
    start(env, &mut obs);
    let mut out: Vec<u64> = obs.iter().map(|v| v.to_bits()).collect();
    let mut act = vec![0.0; env.act_dim()];
    for t in 0..steps {
        for (i, a) in act.iter_mut().enumerate() {
            *a = (0.1 * t as f64 + i as f64).sin();
        }
        let s = env.step(&act, &mut obs).expect("step");
        out.extend(obs.iter().map(|v| v.to_bits()));
        out.push(s.reward.to_bits());
        if s.terminated {
            break;
        }
    }
    out
}

fn same_start(task: &str, draws: &[f64], reset: Reset, opts: &TaskOptions) {
    let mut a = env(task, opts);
    let mut b = env(task, opts);
    let from = trace(
        &mut a,
        |e, o| e.reset_from(draws, o).expect("reset_from"),
        60,
    );
    let reference = trace(&mut b, |e, o| e.reset(reset, o).expect("reset"), 60);
    assert_eq!(from, reference, "{task}: reset_from differs from {reset:?}");
}

#[test]
fn the_seed_0_draws_start_every_task_where_the_reference_reset_does() {
    let opts = TaskOptions::default();
    same_start(
        "cartpole",
        &cartpole::REFERENCE_START,
        Reset::Reference,
        &opts,
    );
    let mujoco: [(&str, &[f64], &[f64]); 3] = [
        ("ant", &ant::REFERENCE_QPOS_NOISE, &ant::REFERENCE_QVEL),
        (
            "walker2d",
            &walker2d::REFERENCE_QPOS_NOISE,
            &walker2d::REFERENCE_QVEL,
        ),
        (
            "hopper",
            &hopper::REFERENCE_QPOS_NOISE,
            &hopper::REFERENCE_QVEL,
        ),
    ];
    for (task, qpos, qvel) in mujoco {
        let draws: Vec<f64> = qpos.iter().chain(qvel).copied().collect();
        same_start(task, &draws, Reset::Reference, &opts);
    }
}

/// The draws of our seeded Biped reset, recorded in gym's order.
fn biped_draws(seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draws = Vec::new();
    let mut y = [0.0; morph::biped::TERRAIN_LENGTH];
    biped::terrain_from(
        |d| {
            let v = match d {
                TerrainDraw::Kick => rng.gen_range(-1.0..1.0),
                TerrainDraw::Counter => rng.gen_range(5_i64..10) as f64,
            };
            draws.push(v);
            Ok::<f64, ()>(v)
        },
        &mut y,
    )
    .expect("terrain");
    draws.push(rng.gen_range(-INITIAL_RANDOM..INITIAL_RANDOM));
    draws
}

#[test]
fn the_biped_started_from_its_draws_walks_the_seeded_episode() {
    for opts in [TaskOptions::default(), TaskOptions::gymnasium()] {
        for seed in [0, 7] {
            same_start("biped", &biped_draws(seed), Reset::Seeded(seed), &opts);
        }
    }
}

#[test]
fn draws_gym_could_not_make_are_refused_by_position() {
    let opts = TaskOptions::default();
    let mut obs = vec![0.0; 24];
    let mut e = env("biped", &opts);
    let good = biped_draws(3);
    let cases: Vec<(Vec<f64>, &str)> = vec![
        (vec![], "none given"),
        (good[..good.len() - 5].to_vec(), "needs more than"),
        ([&good[..], &[0.5]].concat(), "given before the push"),
        (
            [&good[..good.len() - 1], &[0.0, 1.0]].concat(),
            "the terrain took",
        ),
        (
            {
                let mut d = good.clone();
                *d.last_mut().expect("push") = 9.0;
                d
            },
            "the hull push (the last value) is 9",
        ),
    ];
    for (draws, says) in cases {
        let err = e.reset_from(&draws, &mut obs).expect_err("refused");
        assert!(matches!(err, Error::Draws { .. }), "{err:?}");
        assert!(
            err.to_string().contains(says),
            "`{err}` should say `{says}`"
        );
    }
    // What each draw is: gym draws the first grass counter before the first kick.
    let mut kinds = Vec::new();
    let mut y = [0.0; morph::biped::TERRAIN_LENGTH];
    biped::terrain_from(
        |t| {
            kinds.push(t);
            Ok::<f64, ()>(good[kinds.len() - 1])
        },
        &mut y,
    )
    .expect("terrain");
    assert_eq!(kinds[0], TerrainDraw::Counter);
    let kick = kinds
        .iter()
        .position(|k| *k == TerrainDraw::Kick)
        .expect("a kick");
    for (k, v, says) in [
        (
            0,
            5.5,
            "value 0 is 5.5, drawn as a grass counter, an integer of [5, 10)",
        ),
        (0, 10.0, "value 0 is 10, drawn as a grass counter"),
        (kick, 1.0, "drawn as a velocity kick in [-1, 1)"),
    ] {
        let mut d = good.clone();
        d[k] = v;
        let err = e.reset_from(&d, &mut obs).expect_err("refused");
        assert!(
            err.to_string().contains(says),
            "`{err}` should say `{says}`"
        );
    }

    let mut cp = env("cartpole", &opts);
    let mut obs = vec![0.0; 4];
    let err = cp
        .reset_from(&[0.0, f64::NAN, 0.0, 0.0], &mut obs)
        .expect_err("nan");
    assert!(err.to_string().contains("value 1 is NaN"), "{err}");
    let mut ant = env("ant", &opts);
    let mut obs = vec![0.0; ant.obs_dim()];
    let err = ant.reset_from(&[0.0; 3], &mut obs).expect_err("short");
    assert!(
        err.to_string().contains("3 values given, 29 expected"),
        "{err}"
    );
    // A body of another space takes the same draws.
    let per_leg = TaskModel::build(
        registry::ANT,
        Morphology::checked(
            registry::ANT,
            registry::ANT.info().space("per-leg").expect("space").0,
            &[0.2, 0.4, 0.2, 0.4, 0.2, 0.4, 0.2, 0.4],
        )
        .expect("body"),
        &opts,
    )
    .expect("model");
    let mut e = per_leg.make_env().expect("env");
    let draws: Vec<f64> = ant::REFERENCE_QPOS_NOISE
        .iter()
        .chain(&ant::REFERENCE_QVEL)
        .copied()
        .collect();
    e.reset_from(&draws, &mut obs).expect("per-leg body");
}

/// 30 steps of a fixed action after `Reset::Seeded(1)`.
fn biped_episode(env: &mut TaskEnv) -> Vec<u64> {
    trace(env, |e, o| e.reset(Reset::Seeded(1), o).expect("reset"), 30)
}

#[test]
fn a_reused_biped_world_is_fresh_at_first_and_gyms_after() {
    let fresh_opts = TaskOptions::default();
    let mut reused_opts = TaskOptions::default();
    reused_opts.biped.world = biped::BipedWorld::Reused;
    let mut fresh = env("biped", &fresh_opts);
    let mut reused = env("biped", &reused_opts);
    let f: Vec<Vec<u64>> = (0..4).map(|_| biped_episode(&mut fresh)).collect();
    let r: Vec<Vec<u64>> = (0..4).map(|_| biped_episode(&mut reused)).collect();
    assert!(
        f.windows(2).all(|w| w[0] == w[1]),
        "a fresh world repeats its episode"
    );
    assert_eq!(
        r[0], f[0],
        "the first episode of a reused world is a fresh world's"
    );
    // gym destroys the last walker and terrain in the same world: Box2D reuses their proxy
    // ids, so later episodes of the same seed differ (crates/python's tests hold this equal
    // to Gymnasium's own env, reset after reset).
    assert!(
        r.iter().any(|e| *e != f[0]),
        "reusing the world changed nothing"
    );
    // The default is not written into configurations, so theirs read and hash as before.
    let text = serde_json::to_string(&fresh_opts.biped).expect("json");
    assert!(!text.contains("world"), "{text}");
    let text = serde_json::to_string(&TaskOptions::gymnasium().biped).expect("json");
    assert!(text.contains(r#""world":"reused""#), "{text}");
}
