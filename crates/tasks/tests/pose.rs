//! Every task's pose: the absolute positions a replay needs, after a reset and after each step
//! of a traced episode.
use morph::Morphology;
use registry::Task;
use tasks::{run_episode, Env, Mlp, NetworkVariant, Reset, Scratch, TaskModel, TaskOptions};

use morph::default_body;

fn pose_after_reset(task: Task, body: Morphology) -> Vec<f64> {
    let model = TaskModel::build(task, body, &TaskOptions::default()).unwrap();
    let mut env = model.make_env().unwrap();
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(Reset::Reference, &mut obs).unwrap();
    let mut out = [0.0; tasks::MAX_POSE];
    let n = env.pose_columns().len();
    env.pose(&mut out[..n]);
    assert!(out[..n].iter().all(|v| v.is_finite()), "{task}");
    out[..n].to_vec()
}

#[test]
fn poses_are_absolute() {
    let s = tasks::cartpole::REFERENCE_START;
    assert_eq!(
        pose_after_reset(registry::CARTPOLE, default_body(registry::CARTPOLE)),
        [s[0], s[2]]
    );
    // The hull starts over the start pad, legs' length above the terrain.
    let hull = pose_after_reset(registry::BIPED, default_body(registry::BIPED));
    assert!((hull[0] - 4.67).abs() < 0.05 && hull[1] > 5.0, "{hull:?}");
    let ant = pose_after_reset(registry::ANT, default_body(registry::ANT));
    assert!((ant[2] - 2.0).abs() < 0.11, "{ant:?}");
    let norm: f64 = ant[3..7].iter().map(|q| q * q).sum();
    assert!((norm - 1.0).abs() < 1e-9);
    // The torso's own height (1.25 for the default body), not the rootz coordinate…
    let w = pose_after_reset(registry::WALKER2D, default_body(registry::WALKER2D));
    assert!(w[0].abs() < 0.01 && (w[1] - 1.25).abs() < 0.01, "{w:?}");
    // …so a bigger Walker2d stands higher although its rootz starts at 1.25 too.
    let big = pose_after_reset(registry::WALKER2D, Morphology::new(0.45, 0.5));
    assert!((big[1] - 2.2).abs() < 0.01, "{big:?}");
}

#[test]
fn traced_episodes_carry_a_moving_pose_and_equal_untraced_ones() {
    for task in Task::all() {
        let mlp = Mlp::new(task.info().network, NetworkVariant::Reference);
        let params: Vec<f64> = (0..mlp.n_params())
            .map(|k| ((k * 7919) % 200) as f64 / 100.0 - 1.0)
            .collect();
        let model = TaskModel::build(task, default_body(task), &TaskOptions::default()).unwrap();
        let mut env = model.make_env().unwrap();
        let mut scratch = Scratch::new(&mlp);
        let columns = env.pose_columns().len();
        let mut poses: Vec<Vec<f64>> = Vec::new();
        let mut row = |r: &tasks::TraceRow<'_>| {
            assert_eq!(r.pose.len(), columns);
            poses.push(r.pose.to_vec());
            true
        };
        let traced = run_episode(
            &mut env,
            &mlp,
            &params,
            Reset::Reference,
            60,
            &mut scratch,
            Some(&mut row),
        )
        .unwrap();
        let plain = run_episode(
            &mut env,
            &mlp,
            &params,
            Reset::Reference,
            60,
            &mut scratch,
            None,
        )
        .unwrap();
        assert_eq!(traced, plain, "{task}");
        assert_eq!(poses.len(), traced.steps, "{task}");
        assert_ne!(
            poses.first(),
            poses.last(),
            "{task}: the body does not move"
        );
    }
}
