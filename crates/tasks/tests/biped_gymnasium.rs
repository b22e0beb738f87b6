//! Whole BipedalWalker episodes of an evolved controller against gymnasium: on pybox2d's Box2D
//! 2.3.0 backend every step equals gymnasium's (observation bits, reward, termination); on
//! Debian's Box2D 2.4.1 the episodes diverge, and the test records how far.
//!
//! Fixtures: `fixtures/biped_controller.json` (evolved with this code on the 2.3 backend; its
//! `how` field says how) and `fixtures/biped_gymnasium_episodes.json`, written by
//! `fixtures/gen_biped_episodes.py` from gymnasium's own BipedalWalker with the authors' leg size
//! and hip anchor, `reset(seed=0)` on a fresh env, up to 1601 steps, no TimeLimit.

mod common;
use common::pybox2d_or_skip;

use std::sync::Arc;

use box2d::Backend;
use morph::Morphology;
use serde::Deserialize;
use tasks::biped::{BipedModel, BipedOptions, REFERENCE_PUSH, REFERENCE_TERRAIN_Y};
use tasks::{run_episode, Env, Mlp, NetworkVariant, Reset, Scratch};

#[derive(Deserialize)]
struct Controller {
    layout: [usize; 3],
    variant: NetworkVariant,
    params: Vec<f64>,
}

#[derive(Deserialize)]
struct Episodes {
    gymnasium: String,
    box2d: String,
    max_steps: usize,
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    w: f64,
    h: f64,
    push: [f64; 2],
    terrain_y: Vec<f64>,
    /// 24 big-endian float32 bit patterns in hex.
    reset_obs: String,
    obs: Vec<String>,
    reward: Vec<f64>,
    terminated: Vec<bool>,
}

fn controller() -> Controller {
    serde_json::from_str(include_str!("fixtures/biped_controller.json")).expect("controller")
}

fn episodes() -> Episodes {
    serde_json::from_str(include_str!("fixtures/biped_gymnasium_episodes.json"))
        .expect("episodes fixture")
}

fn decode(hex: &str) -> Vec<f32> {
    assert_eq!(hex.len(), 24 * 8, "24 float32 per observation");
    (0..24)
        .map(|k| f32::from_bits(u32::from_str_radix(&hex[8 * k..8 * k + 8], 16).expect("hex")))
        .collect()
}

struct Rollout {
    reset_obs: Vec<f32>,
    obs: Vec<Vec<f32>>,
    reward: Vec<f64>,
    terminated: Vec<bool>,
}

fn model(backend: Backend, c: &Case) -> Arc<BipedModel> {
    let opts = BipedOptions {
        box2d: backend,
        ..Default::default()
    };
    Arc::new(BipedModel::new(Morphology::new(c.w, c.h), &opts).expect("model"))
}

/// The episode loop of `run_episode`, keeping every step.
fn rollout(backend: Backend, c: &Case, ctrl: &Controller, max_steps: usize) -> Rollout {
    let mlp = Mlp::new(ctrl.layout, ctrl.variant);
    let mut env = model(backend, c).make_env().expect("env");
    let mut obs = vec![0.0; 24];
    let (mut hidden, mut act) = (vec![0.0; ctrl.layout[1]], vec![0.0; 4]);
    env.reset(Reset::Reference, &mut obs).expect("reset");
    let f32s = |o: &[f64]| o.iter().map(|&v| v as f32).collect::<Vec<_>>();
    let mut r = Rollout {
        reset_obs: f32s(&obs),
        obs: vec![],
        reward: vec![],
        terminated: vec![],
    };
    for _ in 0..max_steps {
        mlp.forward(&ctrl.params, &obs, &mut hidden, &mut act);
        let s = env.step(&act, &mut obs).expect("step");
        assert!(!s.unstable);
        r.obs.push(f32s(&obs));
        r.reward.push(s.reward);
        r.terminated.push(s.terminated);
        if s.terminated {
            break;
        }
    }
    r
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Measured on this machine: (8, 34) 1601 steps (no termination), (20, 60) and (5, 22) see
/// `docs/fidelity.md`; every observation bit and every reward equal.
#[test]
fn pybox2d23_whole_episodes_equal_gymnasium_step_for_step() {
    if !pybox2d_or_skip("pybox2d23_whole_episodes_equal_gymnasium_step_for_step") {
        return;
    }
    let fx = episodes();
    let ctrl = controller();
    eprintln!(
        "fixture: gymnasium {}, box2d {}, {} steps at most",
        fx.gymnasium, fx.box2d, fx.max_steps
    );
    for c in &fx.cases {
        let name = format!("({}, {})", c.w, c.h);
        assert_eq!(c.terrain_y, REFERENCE_TERRAIN_Y.to_vec(), "{name}: terrain");
        assert_eq!(c.push, REFERENCE_PUSH, "{name}: hull push");
        let r = rollout(Backend::Pybox2d23, c, &ctrl, fx.max_steps);
        assert_eq!(
            bits(&r.reset_obs),
            bits(&decode(&c.reset_obs)),
            "{name}: reset"
        );
        for (t, (ours, gym)) in r.obs.iter().zip(&c.obs).enumerate() {
            assert_eq!(
                bits(ours),
                bits(&decode(gym)),
                "{name}: observation of step {t}"
            );
        }
        for (t, (ours, gym)) in r.reward.iter().zip(&c.reward).enumerate() {
            assert!(
                (ours - gym).abs() <= 1e-12,
                "{name}: reward of step {t}: {ours} vs {gym}"
            );
        }
        assert_eq!(r.obs.len(), c.obs.len(), "{name}: episode length");
        assert_eq!(r.terminated, c.terminated, "{name}: termination");
        // The evolution's own loop gives the same episode.
        let mlp = Mlp::new(ctrl.layout, ctrl.variant);
        let mut env = model(Backend::Pybox2d23, c).make_env().unwrap();
        let ep = run_episode(
            &mut env,
            &mlp,
            &ctrl.params,
            Reset::Reference,
            fx.max_steps,
            &mut Scratch::new(&mlp),
            None,
        )
        .unwrap();
        let gym_return: f64 = c.reward.iter().sum();
        assert_eq!(ep.steps, c.obs.len(), "{name}");
        assert!((ep.reward - gym_return).abs() < 1e-9, "{name}: return");
        eprintln!(
            "{name}: {} steps, return {:.4}, equal to gymnasium",
            ep.steps, ep.reward
        );
    }
}

/// Debian's Box2D 2.4.1 runs the same bodies and controller into different episodes (its
/// revolute joint solver differs). Printed: the first step whose observation differs, the
/// largest |Δobs| over the first 10 steps (contact flags excluded), both lengths and returns (values measured on this
/// machine are in `docs/fidelity.md`). Asserted: only that they differ, and that the reset
/// observations agree to the lidar's round-off.
#[test]
fn debian241_whole_episodes_diverge_from_gymnasium() {
    let fx = episodes();
    let ctrl = controller();
    let mut any_differs = false;
    for c in &fx.cases {
        let name = format!("({}, {})", c.w, c.h);
        let r = rollout(Backend::Debian241, c, &ctrl, fx.max_steps);
        let gym: Vec<Vec<f32>> = c.obs.iter().map(|h| decode(h)).collect();
        let first = r.obs.iter().zip(&gym).position(|(a, b)| bits(a) != bits(b));
        let early = r
            .obs
            .iter()
            .zip(&gym)
            .take(10)
            .flat_map(|(a, b)| {
                // Contact flags (8, 13) are 0/1 and may flip a step early or late.
                a.iter()
                    .zip(b)
                    .enumerate()
                    .filter(|(k, _)| *k != 8 && *k != 13)
                    .map(|(_, (x, y))| (x - y).abs())
            })
            .fold(0.0_f32, f32::max);
        let (ours, theirs): (f64, f64) = (r.reward.iter().sum(), c.reward.iter().sum());
        eprintln!(
            "{name}: first differing step {first:?}; max |Δobs| over 10 steps {early:.3e}; \
             steps ours {} gymnasium {}; return ours {ours:.4} gymnasium {theirs:.4}",
            r.obs.len(),
            gym.len()
        );
        // The lidar of the reset step sees the same terrain from nearly the same place.
        let reset = decode(&c.reset_obs);
        for (k, (ours, gym)) in r.reset_obs.iter().zip(&reset).enumerate().skip(14) {
            assert!((ours - gym).abs() < 0.01, "{name}: lidar {}", k - 14);
        }
        any_differs |= first.is_some() || r.obs.len() != gym.len();
    }
    assert!(
        any_differs,
        "2.4.1 now equals gymnasium: update docs/fidelity.md"
    );
}
