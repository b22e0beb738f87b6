//! BipedalWalker: agreement with gym 0.26.2 (pybox2d 2.3.10) fixtures, determinism, threads,
//! parameter checks, the hip-anchor switch and the whole 18×18 grids — on both Box2D backends
//! this build has (pybox2d's 2.3.0 must equal gym exactly; Debian's 2.4.1 only approximately).
//! Whole evolved-controller episodes against gymnasium are in `biped_gymnasium.rs`.
//!
//! The fixtures come from `tests/fixtures/gen_biped_fixtures.py` (gym's own class with the
//! authors' leg size and `LEG_DOWN` quirk, `reset(seed=0)` on a fresh env).

mod common;
use common::pybox2d_or_skip;

use std::sync::Arc;

use box2d::{Backend, BackendExt};
use morph::biped::HipAnchor;
use morph::{GridSpec, Morphology, GLOBAL_SIDE};
use registry::GridPreset;
use serde::Deserialize;
use tasks::biped::{BipedEnv, BipedModel, BipedOptions, BipedTerrain, REFERENCE_TERRAIN_Y};
use tasks::{Env, Reset, Step};

#[derive(Deserialize)]
struct Fixture {
    actions: Vec<[f64; 4]>,
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    w: f64,
    h: f64,
    hip: String,
    #[serde(default)]
    actions: Option<String>,
    reset_obs: Vec<f64>,
    terrain_y: Vec<f64>,
    obs: Vec<Vec<f64>>,
    reward: Vec<f64>,
    terminated: Vec<bool>,
}

fn fixture() -> Fixture {
    let text = include_str!("fixtures/biped_gym.json");
    serde_json::from_str(text).expect("fixture parses")
}

fn env_on(box2d: Backend, w: f64, h: f64, hip: HipAnchor) -> BipedEnv {
    let opts = BipedOptions {
        hip_anchor: hip,
        box2d,
        ..Default::default()
    };
    Arc::new(BipedModel::new(Morphology::new(w, h), &opts).unwrap())
        .make_env()
        .unwrap()
}

struct Rollout {
    reset_obs: Vec<f64>,
    obs: Vec<Vec<f64>>,
    reward: Vec<f64>,
    terminated: Vec<bool>,
}

fn rollout(env: &mut BipedEnv, reset: Reset, actions: &[[f64; 4]]) -> Rollout {
    let mut obs = vec![0.0; 24];
    env.reset(reset, &mut obs).unwrap();
    let mut r = Rollout {
        reset_obs: obs.clone(),
        obs: vec![],
        reward: vec![],
        terminated: vec![],
    };
    for a in actions {
        let s: Step = env.step(a, &mut obs).unwrap();
        assert!(!s.unstable);
        r.obs.push(obs.clone());
        r.reward.push(s.reward);
        r.terminated.push(s.terminated);
        if s.terminated {
            break;
        }
    }
    r
}

fn max_abs(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn hip_of(c: &Case) -> HipAnchor {
    if c.hip == "gym" {
        HipAnchor::Gym
    } else {
        HipAnchor::Reference
    }
}

/// Measured on this machine against pybox2d 2.3.10 (Box2D 2.3.x) with Debian's Box2D 2.4.1:
/// gym hip anchor 1.1e-6 (float32 noise); the authors' anchor 6.3e-4 to 2.0e-2 (8×34: 3.4e-3), because their hip anchor
/// and the leg top start 2·|LEG_DOWN| apart and the joint snaps together in the reset step, where
/// 2.3's and 2.4's joint solvers differ.
const RESET_TOL_GYM: f64 = 1e-5;
const RESET_TOL_REFERENCE: f64 = 5e-2;

#[test]
fn debian241_reset_observation_is_close_to_gym() {
    let fx = fixture();
    for c in &fx.cases {
        assert_eq!(
            c.terrain_y,
            REFERENCE_TERRAIN_Y.to_vec(),
            "seed-0 terrain constant"
        );
        let mut e = env_on(Backend::Debian241, c.w, c.h, hip_of(c));
        let r = rollout(&mut e, Reset::Reference, &[]);
        let d = max_abs(&r.reset_obs, &c.reset_obs);
        eprintln!("reset ({}, {}, {}): max |Δobs| = {d:.3e}", c.w, c.h, c.hip);
        let tol = match hip_of(c) {
            HipAnchor::Gym => RESET_TOL_GYM,
            HipAnchor::Reference => RESET_TOL_REFERENCE,
        };
        assert!(
            d < tol,
            "({}, {}, {}) reset obs off by {d}",
            c.w,
            c.h,
            c.hip
        );
    }
}

/// Rollouts agree in kind only: Box2D 2.4 rewrote the revolute joint's limit/motor solver, so
/// trajectories separate once a joint hits a limit (with gym's anchor already on the first
/// driven step: 2.3 throws the first knee 0.6 rad past its upper limit, 2.4 does not). What
/// stays close: the first steps under the authors' anchor, the episode length and the return.
/// Observed max |Δobs| over the first 10 steps (contact flags excluded), |Δreturn|, |Δlength|:
/// (8,34) ref 0.043, 0.21, 0; (8,34) gym 1.3, 0.16, 1; (15,50) 0.029, 0.14, 0 (200 steps);
/// (5,22) 0.21, 0.51, 1; (25,68) 0.061, 7.2, 28; (8,34) zero action 0.012, 0.10, 2.
/// Asserted: < 0.5 (authors' anchor), < 15, ≤ 40.
#[test]
fn debian241_fixed_action_rollouts_track_gym() {
    let fx = fixture();
    for c in &fx.cases {
        let acts = case_actions(&fx, c);
        let mut e = env_on(Backend::Debian241, c.w, c.h, hip_of(c));
        let r = rollout(&mut e, Reset::Reference, &acts);
        let early = (0..10.min(r.obs.len()).min(c.obs.len()))
            .map(|t| {
                // Contact flags (8, 13) are 0/1 and may flip a step early or late.
                (0..24)
                    .filter(|&k| k != 8 && k != 13)
                    .map(|k| (r.obs[t][k] - c.obs[t][k]).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        let ret: f64 = r.reward.iter().sum();
        let gym_ret: f64 = c.reward.iter().sum();
        let dlen = r.obs.len().abs_diff(c.obs.len());
        eprintln!(
            "({}, {}, {}, {:?}): steps ours {} gym {}, max |Δobs| over 10 steps {early:.3e}, \
             return ours {ret:.4} gym {gym_ret:.4}",
            c.w,
            c.h,
            c.hip,
            c.actions,
            r.obs.len(),
            c.obs.len()
        );
        assert_eq!(r.terminated.last(), c.terminated.last(), "same ending");
        assert!(
            (ret - gym_ret).abs() < 15.0,
            "return {ret} vs gym {gym_ret}"
        );
        assert!(
            dlen <= 40,
            "episode length {} vs gym {}",
            r.obs.len(),
            c.obs.len()
        );
        if hip_of(c) == HipAnchor::Reference {
            assert!(early < 0.5, "first 10 steps off by {early}");
        }
        // Every step's reward matches gym's formula applied to our own trajectory: checked
        // indirectly by the return; the −100 lands on the last step in both.
        if c.terminated.last() == Some(&true) {
            assert_eq!(*r.reward.last().unwrap(), -100.0);
            assert_eq!(*c.reward.last().unwrap(), -100.0);
        }
    }
}

fn case_actions(fx: &Fixture, c: &Case) -> Vec<[f64; 4]> {
    match c.actions.as_deref() {
        Some("zero") => vec![[0.0; 4]; fx.actions.len()],
        _ => fx.actions.clone(),
    }
}

/// On pybox2d's Box2D 2.3.0 every fixture rollout (both hip anchors, five bodies, 200 steps
/// or until termination) equals gym 0.26.2 with the `box2d` 2.3.10 wheel: the same f32
/// observation bits at reset and at every step, rewards to 1e-12 (gym sums them in the same
/// f64 order; the slack only covers libm), the same last step.
#[test]
fn pybox2d23_fixed_action_rollouts_equal_gym() {
    if !pybox2d_or_skip("pybox2d23_fixed_action_rollouts_equal_gym") {
        return;
    }
    let fx = fixture();
    for c in &fx.cases {
        let name = format!("({}, {}, {}, {:?})", c.w, c.h, c.hip, c.actions);
        let mut e = env_on(Backend::Pybox2d23, c.w, c.h, hip_of(c));
        let r = rollout(&mut e, Reset::Reference, &case_actions(&fx, c));
        assert_eq!(r.reset_obs, c.reset_obs, "{name}: reset observation");
        assert_eq!(r.obs.len(), c.obs.len(), "{name}: episode length");
        for (t, (ours, gym)) in r.obs.iter().zip(&c.obs).enumerate() {
            assert_eq!(ours, gym, "{name}: observation of step {t}");
        }
        for (t, (ours, gym)) in r.reward.iter().zip(&c.reward).enumerate() {
            assert!(
                (ours - gym).abs() <= 1e-12,
                "{name}: reward of step {t}: {ours} vs {gym}"
            );
        }
        assert_eq!(r.terminated, c.terminated, "{name}: terminations");
    }
}

fn zero_rollout(env: &mut BipedEnv, reset: Reset, steps: usize) -> Vec<(Vec<f64>, f64)> {
    let mut obs = vec![0.0; 24];
    env.reset(reset, &mut obs).unwrap();
    let mut out = vec![(obs.clone(), 0.0)];
    for t in 0..steps {
        let a = [(t as f64 * 0.3).sin(), -0.5, 0.8, (t as f64 * 0.1).cos()];
        let s = env.step(&a, &mut obs).unwrap();
        out.push((obs.clone(), s.reward));
        if s.terminated || s.unstable {
            break;
        }
    }
    out
}

#[test]
fn two_resets_give_identical_rollouts_and_match_a_fresh_env() {
    for &b in Backend::available() {
        let mut e = env_on(b, 10.0, 40.0, HipAnchor::Reference);
        for reset in [Reset::Reference, Reset::Seeded(3)] {
            let first = zero_rollout(&mut e, reset, 150);
            let again = zero_rollout(&mut e, reset, 150);
            let fresh = zero_rollout(&mut env_on(b, 10.0, 40.0, HipAnchor::Reference), reset, 150);
            assert_eq!(first, again, "{b} {reset:?}");
            assert_eq!(
                first, fresh,
                "{b} {reset:?}: reused env differs from a fresh one"
            );
        }
        // A different episode in between changes nothing either.
        let a = zero_rollout(&mut e, Reset::Reference, 100);
        let _ = zero_rollout(&mut e, Reset::Seeded(11), 60);
        assert_eq!(a, zero_rollout(&mut e, Reset::Reference, 100), "{b}");
    }
}

#[test]
fn seeded_resets_draw_gym_like_terrain_and_push() {
    for &b in Backend::available() {
        let mut e = env_on(b, 8.0, 34.0, HipAnchor::Reference);
        let mut obs = vec![0.0; 24];
        e.reset(Reset::Seeded(5), &mut obs).unwrap();
        let t5 = *e.terrain_y();
        e.reset(Reset::Seeded(6), &mut obs).unwrap();
        assert_ne!(&t5, e.terrain_y());
        // Flat start pad (points 0..=20), then a random walk that stays near TERRAIN_HEIGHT.
        let h = morph::biped::TERRAIN_HEIGHT;
        assert!(t5[..21].iter().all(|&y| y == h));
        assert!(t5[21..].iter().any(|&y| y != h));
        assert!(t5.iter().all(|&y| (y - h).abs() < 1.5), "{t5:?}");
        // The reference-terrain switch keeps the seed-0 heights under seeded resets.
        let opts = BipedOptions {
            terrain: BipedTerrain::Reference,
            box2d: b,
            ..Default::default()
        };
        let model = Arc::new(BipedModel::new(Morphology::new(8.0, 34.0), &opts).unwrap());
        let mut r = model.make_env().unwrap();
        r.reset(Reset::Seeded(5), &mut obs).unwrap();
        assert_eq!(r.terrain_y(), &REFERENCE_TERRAIN_Y);
        let a = zero_rollout(&mut r, Reset::Seeded(5), 20);
        let c = zero_rollout(&mut r, Reset::Seeded(6), 20);
        assert_ne!(a, c, "{b}: the hull push comes from the seed");
    }
}

#[test]
fn worlds_in_two_threads_match_sequential_runs() {
    for &b in Backend::available() {
        let run = |w: f64, h: f64| {
            zero_rollout(
                &mut env_on(b, w, h, HipAnchor::Reference),
                Reset::Seeded(9),
                300,
            )
        };
        let seq = [run(8.0, 34.0), run(20.0, 60.0)];
        let par = std::thread::scope(|s| {
            let x = s.spawn(|| run(8.0, 34.0));
            let y = s.spawn(|| run(20.0, 60.0));
            [x.join().unwrap(), y.join().unwrap()]
        });
        assert_eq!(seq, par, "{b}");
    }
}

#[test]
fn the_two_backends_run_different_physics_from_the_same_bodies() {
    if !pybox2d_or_skip("the_two_backends_run_different_physics_from_the_same_bodies") {
        return;
    }
    let a = zero_rollout(
        &mut env_on(Backend::Pybox2d23, 8.0, 34.0, HipAnchor::Reference),
        Reset::Reference,
        100,
    );
    let b = zero_rollout(
        &mut env_on(Backend::Debian241, 8.0, 34.0, HipAnchor::Reference),
        Reset::Reference,
        100,
    );
    assert_ne!(a, b);
    // The same body and terrain: the lidar of the reset step differs only in round-off.
    assert!(max_abs(&a[0].0[14..], &b[0].0[14..]) < 0.01);
}

#[test]
fn impossible_parameters_are_rejected() {
    for &b in Backend::available() {
        let opts = BipedOptions {
            box2d: b,
            ..Default::default()
        };
        for (w, h) in [
            (0.0, 34.0),
            (-3.0, 34.0),
            (8.0, f64::NAN),
            (8.0, f64::INFINITY),
            (8.0, 1e4),
        ] {
            let e = BipedModel::new(Morphology::new(w, h), &opts);
            let msg = e.err().map(|e| e.to_string()).unwrap_or_default();
            assert!(
                msg.contains("biped"),
                "{b} ({w}, {h}) accepted or unclear: {msg}"
            );
        }
        let mut e = env_on(b, 8.0, 34.0, HipAnchor::Reference);
        let mut obs = vec![0.0; 24];
        assert!(e.step(&[0.0; 3], &mut obs).is_err());
        assert!(e.reset(Reset::Reference, &mut obs[..5]).is_err());
        // A non-finite action (a non-finite controller) ends the episode as unstable without
        // reaching Box2D; the next reset is clean.
        e.reset(Reset::Reference, &mut obs).unwrap();
        let s = e.step(&[f64::NAN, 0.0, 0.0, 0.0], &mut obs).unwrap();
        assert!(s.unstable && s.reward == 0.0, "{b}: {s:?}");
        let s = e.step(&[f64::INFINITY; 4], &mut obs).unwrap();
        assert!(s.unstable, "{b}: {s:?}");
        e.reset(Reset::Reference, &mut obs).unwrap();
        assert!(!e.step(&[0.5; 4], &mut obs).unwrap().unstable);
    }
}

/// Tiny, huge and odd legs never reach Box2D (whose 2.4.1 build would abort on a box without
/// area): each is an `Err` naming the parameter and the range, on every backend. `cargo run
/// -p generalist-cli -- rollout --task biped --morph 0.01,0.01 --zero` once aborted this way.
#[test]
fn tiny_huge_and_odd_legs_are_errors_never_aborts() {
    let odd = [
        0.0,
        -0.0,
        1e-300,
        1e-30,
        0.001,
        0.01,
        0.1,
        0.5,
        0.999,
        200.001,
        250.0,
        1e4,
        1e30,
        f64::MAX,
        f64::MIN_POSITIVE,
        -8.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for &b in Backend::available() {
        for hip_anchor in [HipAnchor::Reference, HipAnchor::Gym] {
            let opts = BipedOptions {
                box2d: b,
                hip_anchor,
                ..Default::default()
            };
            for &bad in &odd {
                for (w, h) in [(bad, 34.0), (8.0, bad), (bad, bad)] {
                    let e = BipedModel::new(Morphology::new(w, h), &opts);
                    let msg = e.err().map(|e| e.to_string()).unwrap_or_default();
                    assert!(
                        msg.contains("biped") && msg.contains("[1, 200]"),
                        "{b} ({w}, {h}): accepted or unclear: {msg}"
                    );
                }
            }
            // The edges of the accepted range build, reset and step.
            for (w, h) in [(1.0, 1.0), (1.0, 200.0), (200.0, 1.0), (200.0, 200.0)] {
                let model = Arc::new(BipedModel::new(Morphology::new(w, h), &opts).unwrap());
                let mut e = model.make_env().unwrap();
                let mut obs = vec![0.0; 24];
                for _ in 0..20 {
                    let s = e.step(&[1.0, -1.0, 1.0, -1.0], &mut obs).unwrap();
                    if s.terminated || s.unstable {
                        break;
                    }
                }
            }
        }
    }
    if !Backend::Pybox2d23.is_available() {
        let opts = BipedOptions {
            box2d: Backend::Pybox2d23,
            ..Default::default()
        };
        let e = BipedModel::new(Morphology::new(8.0, 34.0), &opts).unwrap_err();
        assert!(e.to_string().contains("cargo xtask deps"), "{e}");
    }
}

#[test]
fn hip_anchor_switch_moves_the_hips_as_documented() {
    for &b in Backend::available() {
        for (w, h) in [(8.0, 34.0), (20.0, 50.0)] {
            let leg_h = h / 30.0;
            for (hip, leg_down) in [
                (HipAnchor::Reference, -w / 900.0),
                (HipAnchor::Gym, -8.0 / 30.0),
            ] {
                let mut e = env_on(b, w, h, hip);
                let mut obs = vec![0.0; 24];
                e.reset(Reset::Reference, &mut obs).unwrap();
                assert!((e.model().spec().legs[0].leg_down - leg_down).abs() < 1e-15);
                // After the reset step the upper legs hang from the hip anchor (hull y +
                // LEG_DOWN).
                let s = e.body_states().unwrap();
                for upper in [s[1], s[3]] {
                    let top = upper.y as f64 + leg_h / 2.0 * (upper.angle as f64).cos();
                    let anchor = s[0].y as f64 + leg_down;
                    assert!(
                        (top - anchor).abs() < 0.02,
                        "{b} {hip:?} ({w},{h}): {top} vs {anchor}"
                    );
                }
            }
        }
        let x = zero_rollout(
            &mut env_on(b, 8.0, 34.0, HipAnchor::Reference),
            Reset::Reference,
            50,
        );
        let y = zero_rollout(
            &mut env_on(b, 8.0, 34.0, HipAnchor::Gym),
            Reset::Reference,
            50,
        );
        assert_ne!(x, y, "{b}");
    }
}

#[test]
fn every_grid_cell_builds_and_survives_a_zero_action_rollout() {
    for &b in Backend::available() {
        let opts = BipedOptions {
            box2d: b,
            ..Default::default()
        };
        for preset in GridPreset::ALL {
            let g = GridSpec::new(registry::BIPED, preset);
            for i in 0..GLOBAL_SIDE {
                for j in 0..GLOBAL_SIDE {
                    let m = g.point(i, j).morph;
                    let model = Arc::new(BipedModel::new(m, &opts).unwrap());
                    let mut e = model.make_env().unwrap();
                    let mut obs = vec![0.0; 24];
                    e.reset(Reset::Reference, &mut obs).unwrap();
                    for _ in 0..30 {
                        let s = e.step(&[0.0; 4], &mut obs).unwrap();
                        assert!(!s.unstable, "{b} {preset:?} {m}");
                        assert!(obs.iter().all(|v| v.is_finite()), "{b} {preset:?} {m}");
                        if s.terminated {
                            break;
                        }
                    }
                    let hull = e.body_states().unwrap()[0];
                    assert!(
                        hull.y > 3.0 && hull.y < 8.0,
                        "{b} {preset:?} {m}: hull at {}",
                        hull.y
                    );
                }
            }
        }
    }
}
