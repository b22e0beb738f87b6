//! Per-limb bodies (issue 18): at a symmetric point every per-limb builder equals the
//! two-parameter builder of before the per-limb descriptions existed, bit for bit — MJCF text,
//! compiled model arrays, Box2D body numbers and 300-step rollouts — and an unequal body is
//! really unequal.
//!
//! The `RECORDED_*` digests were computed with these same digest functions from the
//! two-parameter builders at commit `19626e1`, before the per-limb descriptions existed (the
//! paper-space constructors now call the per-limb ones, so comparing the two paths at run time
//! alone could not catch a drift): a per-limb builder that differs by one bit from the bodies
//! of before fails here. A deliberate change of a body updates them.

use std::sync::Arc;

use box2d::{Backend, BackendExt};
use morph::biped::{BipedLegs, BipedSpec, HipAnchor, TERRAIN_HEIGHT};
use morph::mjcf::{AntLegs, AntSpec, WalkerLimbs, WalkerSpec, ANT_LEG_NAMES};
use morph::{GridSpec, Morphology};
use mujoco::ObjType;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use registry::{GridPreset, Task, ANT, BIPED, CARTPOLE, WALKER2D};
use tasks::ant::{AntModel, AntOptions};
use tasks::biped::{BipedModel, BipedOptions};
use tasks::cartpole::{CartPoleBody, CartPoleModel};
use tasks::walker2d::{WalkerModel, WalkerOptions};
use tasks::{Env, Reset, TaskModel, TaskOptions};

/// FNV-1a over 64-bit words.
#[derive(Clone, Copy)]
struct Digest(u64);

impl Digest {
    fn new() -> Self {
        Digest(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn f(&mut self, x: f64) {
        self.word(x.to_bits());
    }
    fn all(&mut self, xs: &[f64]) {
        self.word(xs.len() as u64);
        for &x in xs {
            self.f(x);
        }
    }
    fn text(&mut self, s: &str) {
        self.word(s.len() as u64);
        for b in s.bytes() {
            self.word(u64::from(b));
        }
    }
}

/// The grid cells every check runs on: of the reference grid, cell (0, 0) (the default body
/// of every task), two interior cells and the far corner.
fn points(task: Task) -> Vec<Morphology> {
    let g = GridSpec::new(task, GridPreset::Reference);
    let v: Vec<Morphology> = [(0, 0), (4, 11), (17, 17), (13, 2)]
        .iter()
        .map(|&(i, j)| g.point(i, j).morph)
        .collect();
    assert_eq!(v[0], morph::default_body(task));
    v
}

/// A fixed action sequence (ChaCha8, seed 7), 300 steps, resetting on termination; the digest
/// of every observation, reward and flag, bit for bit.
fn rollout_digest(env: &mut dyn Env) -> u64 {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut obs = vec![0.0; env.obs_dim()];
    let mut act = vec![0.0; env.act_dim()];
    let mut d = Digest::new();
    env.reset(Reset::Reference, &mut obs).unwrap();
    d.all(&obs);
    for _ in 0..300 {
        for a in act.iter_mut() {
            *a = rng.gen_range(-1.0..1.0);
        }
        let s = env.step(&act, &mut obs).unwrap();
        d.all(&obs);
        d.f(s.reward);
        d.word(u64::from(s.terminated) | u64::from(s.unstable) << 1);
        if s.terminated || s.unstable {
            env.reset(Reset::Reference, &mut obs).unwrap();
            d.all(&obs);
        }
    }
    d.0
}

fn model_digest(m: &mujoco::Model) -> u64 {
    let mut d = Digest::new();
    for a in [
        m.body_mass(),
        m.body_pos(),
        m.body_quat(),
        m.body_inertia(),
        m.geom_size(),
        m.geom_pos(),
        m.geom_friction(),
        m.jnt_pos(),
        m.jnt_range(),
        m.qpos0(),
        m.actuator_gear(),
        m.actuator_ctrlrange(),
    ] {
        d.all(a);
    }
    d.0
}

fn opts_on(b: Backend) -> TaskOptions {
    let mut o = TaskOptions::default();
    o.biped.box2d = b;
    o
}

/// `(task, [p1, p2], MJCF text (default then gym spec), compiled arrays, rollout)`.
const RECORDED_MUJOCO: [(&str, [f64; 2], u64, u64, u64); 8] = [
    (
        "ant",
        [0.2, 0.4],
        0x711de886f251c8f3,
        0x9272cb9b28be9312,
        0x40af47efe66e51bc,
    ),
    (
        "ant",
        [0.6, 1.5],
        0x48447c49053e87f3,
        0x732d61a05e75065a,
        0xe8cafa32287828c3,
    ),
    (
        "ant",
        [1.9, 2.1],
        0x496ddcddf5f137f3,
        0xd299fb2f0e855a52,
        0x11c685352f32e48a,
    ),
    (
        "ant",
        [1.5, 0.6],
        0xf553dc2b5ca1a5f3,
        0x90223e447b79d20a,
        0x28e7460d7bcba128,
    ),
    (
        "walker2d",
        [0.225, 0.25],
        0x90698c56051bef0b,
        0x3fea40f9209df0d0,
        0x07be47508ab72755,
    ),
    (
        "walker2d",
        [0.325, 0.8],
        0xda23847575cad863,
        0xa8d0a80eea5a4591,
        0xf9b32ba87a932f75,
    ),
    (
        "walker2d",
        [0.65, 1.1],
        0x98171552c7b8d27f,
        0x7ff00c68965900ba,
        0x9fd201f32d5514a2,
    ),
    (
        "walker2d",
        [0.55, 0.35],
        0x4b2036f5d073bccb,
        0x7e1a223666d62b40,
        0x69c8363131458a28,
    ),
];

/// `(task, Box2D backend, [p1, p2], rollout)` (CartPole ignores the backend).
const RECORDED_STEPPED: [(&str, &str, [f64; 2], u64); 16] = [
    ("cartpole", "pybox2d", [0.1, 0.5], 0xcb6fe0ab8017be17),
    ("cartpole", "pybox2d", [0.5, 1.6], 0xa7ab88f9848bbd5b),
    ("cartpole", "pybox2d", [1.8, 2.2], 0x2a09fdb2ddd12f9d),
    ("cartpole", "pybox2d", [1.4, 0.7], 0x33188cd2e2826d61),
    ("cartpole", "debian", [0.1, 0.5], 0xcb6fe0ab8017be17),
    ("cartpole", "debian", [0.5, 1.6], 0xa7ab88f9848bbd5b),
    ("cartpole", "debian", [1.8, 2.2], 0x2a09fdb2ddd12f9d),
    ("cartpole", "debian", [1.4, 0.7], 0x33188cd2e2826d61),
    ("biped", "pybox2d", [8.0, 34.0], 0x5259064b1629f66e),
    ("biped", "pybox2d", [12.0, 56.0], 0xafc8f8abb151ca34),
    ("biped", "pybox2d", [25.0, 68.0], 0x98d4dbd0c5f07791),
    ("biped", "pybox2d", [21.0, 38.0], 0xa9dba8641cbe1a12),
    ("biped", "debian", [8.0, 34.0], 0x3b1b367a0caa9592),
    ("biped", "debian", [12.0, 56.0], 0x4be031e45e9fa854),
    ("biped", "debian", [25.0, 68.0], 0x89e9d2a086fd733a),
    ("biped", "debian", [21.0, 38.0], 0x0df22f1bf46126a9),
];

/// `([w, h] px, hip anchor, every number the Box2D builder reads)`.
const RECORDED_BIPED_SPEC: [([f64; 2], HipAnchor, u64); 8] = [
    ([8.0, 34.0], HipAnchor::Reference, 0x87211ff4e660a06e),
    ([8.0, 34.0], HipAnchor::Gym, 0xf1d6b30cd5cffe4e),
    ([12.0, 56.0], HipAnchor::Reference, 0xf569c322fecf9fac),
    ([12.0, 56.0], HipAnchor::Gym, 0x4b14cf4c2a217d34),
    ([25.0, 68.0], HipAnchor::Reference, 0xc3bf597c2f93a892),
    ([25.0, 68.0], HipAnchor::Gym, 0x2aba6c148d7aae1a),
    ([21.0, 38.0], HipAnchor::Reference, 0x926215d6430b4e66),
    ([21.0, 38.0], HipAnchor::Gym, 0x5858ec09afde70b2),
];

fn text_digest(a: &str, b: &str) -> u64 {
    let mut t = Digest::new();
    t.text(a);
    t.text(b);
    t.0
}

#[test]
fn the_recorded_points_are_the_test_points() {
    for task in [ANT, WALKER2D] {
        let rec: Vec<[f64; 2]> = RECORDED_MUJOCO
            .iter()
            .filter(|r| r.0 == task.name())
            .map(|r| r.1)
            .collect();
        let pts: Vec<[f64; 2]> = points(task).iter().map(|m| [m[0], m[1]]).collect();
        assert_eq!(rec, pts, "{task}");
    }
    for task in [CARTPOLE, BIPED] {
        for b in ["pybox2d", "debian"] {
            let rec: Vec<[f64; 2]> = RECORDED_STEPPED
                .iter()
                .filter(|r| r.0 == task.name() && r.1 == b)
                .map(|r| r.2)
                .collect();
            let pts: Vec<[f64; 2]> = points(task).iter().map(|m| [m[0], m[1]]).collect();
            assert_eq!(rec, pts, "{task} {b}");
        }
    }
}

#[test]
fn symmetric_ant_and_walker_are_the_two_parameter_bodies_bit_for_bit() {
    let gym = TaskOptions {
        ant: AntOptions {
            spec: AntSpec::gym(),
            ..AntOptions::default()
        },
        walker2d: WalkerOptions {
            spec: WalkerSpec::gym(),
            ..WalkerOptions::default()
        },
        ..TaskOptions::default()
    };
    let opts = TaskOptions::default();
    for &(name, [p1, p2], text, arrays, run) in &RECORDED_MUJOCO {
        let m = Morphology::new(p1, p2);
        let (xml, xml_gym, model, by_morph) = if name == "ant" {
            let legs = AntLegs::symmetric(p1, p2);
            assert_eq!(legs.as_symmetric(), Some((p1, p2)));
            let model = Arc::new(AntModel::from_legs(&legs, &opts.ant).unwrap());
            assert_eq!(model.body(), &legs);
            assert_eq!(model.morphology(), m);
            (
                tasks::ant::legs_mjcf(&legs, &opts.ant).unwrap(),
                tasks::ant::legs_mjcf(&legs, &gym.ant).unwrap(),
                TaskModel::new(Arc::try_unwrap(model).unwrap()),
                tasks::ant::mjcf(m, &opts.ant).unwrap(),
            )
        } else {
            let limbs = WalkerLimbs::symmetric(p1, p2);
            assert_eq!(limbs.foot, [0.1, 0.1]);
            let model = WalkerModel::from_limbs(&limbs, &opts.walker2d).unwrap();
            assert_eq!(model.body(), &limbs);
            assert_eq!(model.morphology(), m);
            (
                tasks::walker2d::limbs_mjcf(&limbs, &opts.walker2d).unwrap(),
                tasks::walker2d::limbs_mjcf(&limbs, &gym.walker2d).unwrap(),
                TaskModel::new(model),
                tasks::walker2d::mjcf(m, &opts.walker2d).unwrap(),
            )
        };
        let what = format!("{name} ({p1}, {p2})");
        // Identical text to the paper-space builder, and to the one of before.
        assert_eq!(xml, by_morph, "{what}");
        assert_eq!(
            text_digest(&xml, &xml_gym),
            text,
            "{what}: MJCF text changed"
        );
        let mj = model.mujoco().unwrap();
        assert_eq!(model_digest(mj), arrays, "{what}: compiled arrays changed");
        assert_eq!(model.morphology(), m);
        let mut env = model.make_env().unwrap();
        assert_eq!(rollout_digest(&mut env), run, "{what}: rollout changed");
        let task = if name == "ant" { ANT } else { WALKER2D };
        let mut by_morph = TaskModel::build(task, m, &opts)
            .unwrap()
            .make_env()
            .unwrap();
        assert_eq!(
            rollout_digest(&mut by_morph),
            run,
            "{what}: paper-space rollout"
        );
    }
    // The committed default models are still the generated ones, from the per-limb builders.
    let ant = tasks::ant::legs_mjcf(&AntLegs::symmetric(0.2, 0.4), &AntOptions::default());
    assert_eq!(ant.unwrap(), include_str!("../../../models/ant.xml"));
    let walker = WalkerLimbs::symmetric(0.225, 0.25);
    let walker = tasks::walker2d::limbs_mjcf(&walker, &WalkerOptions::default());
    assert_eq!(
        walker.unwrap(),
        include_str!("../../../models/walker2d.xml")
    );
}

#[test]
fn symmetric_cartpole_and_biped_are_the_two_parameter_bodies_bit_for_bit() {
    let mut checked_biped = 0;
    for &(name, backend, [p1, p2], run) in &RECORDED_STEPPED {
        let Some(&b) = Backend::available().iter().find(|b| b.name() == backend) else {
            continue;
        };
        let what = format!("{name} {backend} ({p1}, {p2})");
        let m = Morphology::new(p1, p2);
        if name == "cartpole" {
            let opts = Default::default();
            let from_body = CartPoleModel::from_body(&CartPoleBody::paper(p1, p2), &opts).unwrap();
            let with_cart = CartPoleModel::with_cart_mass(m, 1.0, &opts).unwrap();
            assert_eq!(from_body, with_cart);
            assert_eq!(from_body.morphology(), m);
            for model in [from_body, with_cart] {
                assert_eq!(rollout_digest(&mut model.make_env()), run, "{what}");
            }
        } else {
            let opts = BipedOptions {
                box2d: b,
                ..BipedOptions::default()
            };
            let legs = BipedLegs::symmetric(p1, p2);
            let model = Arc::new(BipedModel::from_legs(&legs, &opts).unwrap());
            assert_eq!(model.legs(), &legs);
            assert_eq!(model.morphology(), m);
            assert_eq!(model.spec(), BipedModel::new(m, &opts).unwrap().spec());
            assert_eq!(
                rollout_digest(&mut model.make_env().unwrap()),
                run,
                "{what}"
            );
            checked_biped += 1;
        }
        let mut by_morph = TaskModel::build(Task::parse(name).unwrap(), m, &opts_on(b))
            .unwrap()
            .make_env()
            .unwrap();
        assert_eq!(
            rollout_digest(&mut by_morph),
            run,
            "{what}: paper-space rollout"
        );
    }
    assert!(checked_biped >= 4, "no Box2D backend checked");
    for &([w, h], hip, numbers) in &RECORDED_BIPED_SPEC {
        let s = BipedSpec::from_legs(&BipedLegs::symmetric(w, h), hip).unwrap();
        assert_eq!(
            biped_numbers(&s),
            numbers,
            "({w}, {h}) {hip:?}: Box2D bodies changed"
        );
        assert_eq!(s, BipedSpec::new(Morphology::new(w, h), hip).unwrap());
    }
}

/// Every number the Box2D builder reads from a spec, in build order (the order of the
/// recording, when the box sizes and joints were shared by both legs).
fn biped_numbers(s: &BipedSpec) -> u64 {
    let mut d = Digest::new();
    d.all(&s.hull_position);
    for v in s.hull_vertices {
        d.all(&v);
    }
    for f in [&s.hull_fixture, &s.leg_fixture] {
        d.all(&[f.density, f.friction, f.restitution]);
        d.word(u64::from(f.category_bits) << 16 | u64::from(f.mask_bits));
    }
    for leg in &s.legs {
        d.all(&leg.upper);
        d.all(&[leg.angle]);
        d.all(&leg.upper_half);
        for j in [&leg.hip, &leg.knee] {
            d.all(&j.anchor_parent);
            d.all(&j.anchor_child);
            d.all(&[j.lower_angle, j.upper_angle, j.max_motor_torque]);
        }
        d.all(&[leg.hip_motor_speed, leg.knee_motor_speed]);
        d.all(&leg.lower);
        d.all(&leg.lower_half);
    }
    d.0
}

fn geom(m: &mujoco::Model, name: &str) -> [f64; 3] {
    let id = m
        .id(ObjType::Geom, name)
        .unwrap_or_else(|| panic!("no geom {name}"));
    m.geom_size()[3 * id..3 * id + 3].try_into().unwrap()
}

const ANT_GEOMS: [[&str; 2]; 4] = [
    ["left_leg_geom", "left_ankle_geom"],
    ["right_leg_geom", "right_ankle_geom"],
    ["back_leg_geom", "third_ankle_geom"],
    ["rightback_leg_geom", "fourth_ankle_geom"],
];

#[test]
fn an_ant_with_a_short_and_a_long_leg_has_those_and_moves_differently() {
    let opts = AntOptions::default();
    let sym = AntModel::from_legs(&AntLegs::symmetric(0.2, 0.4), &opts).unwrap();
    for k in 0..4 {
        let mut legs = AntLegs::symmetric(0.2, 0.4);
        legs.lower[k] = 0.1;
        legs.upper[(k + 1) % 4] = 0.35;
        assert_eq!(legs.as_symmetric(), None);
        let model = AntModel::from_legs(&legs, &opts).unwrap();
        let (a, b) = (model.mujoco(), sym.mujoco());
        for (j, names) in ANT_GEOMS.iter().enumerate() {
            for (s, name) in names.iter().enumerate() {
                // A capsule's half-length is half its fromto: √2·extent/2.
                let extent = if s == 0 { legs.upper[j] } else { legs.lower[j] };
                let [r, half, _] = geom(a, name);
                assert_eq!(r, 0.08);
                assert!((half - extent * std::f64::consts::SQRT_2 / 2.0).abs() < 1e-12);
                let changed = (s == 1 && j == k) || (s == 0 && j == (k + 1) % 4);
                assert_eq!(geom(a, name) != geom(b, name), changed, "leg {k}: {name}");
            }
        }
        // The lower leg body sits at the end of its own upper leg.
        let body = a
            .id(ObjType::Body, &format!("aux_{}", (k + 1) % 4 + 1))
            .unwrap()
            + 1;
        let pos = &a.body_pos()[3 * body..3 * body + 3];
        assert!((pos[0].abs() - 0.35).abs() < 1e-15 && (pos[1].abs() - 0.35).abs() < 1e-15);
        assert_ne!(a.body_mass(), b.body_mass());
        assert!(model.morphology()[1] < 0.4 && model.morphology()[0] > 0.2);
        let mut e1 = Arc::new(model).make_env().unwrap();
        let mut e0 = Arc::new(AntModel::from_legs(&AntLegs::symmetric(0.2, 0.4), &opts).unwrap())
            .make_env()
            .unwrap();
        assert_ne!(rollout_digest(&mut e1), rollout_digest(&mut e0), "leg {k}");
    }
    assert_eq!(ANT_LEG_NAMES[2], "back_leg");
}

/// The bottom of a Walker2d foot capsule (world z) after the reset: the foot body's frame
/// plus the capsule's z (0.1) minus its radius (0.06), the tilt of the reset noise ignored.
fn foot_bottom(env: &tasks::walker2d::WalkerEnv, foot: &str) -> f64 {
    let m = env.model().mujoco();
    let id = m.body_id(foot).unwrap();
    env.data().body_xpos(id).unwrap()[2] + 0.1 - 0.06
}

#[test]
fn a_walker_with_a_short_left_leg_stands_on_its_right_foot() {
    let opts = WalkerOptions::default();
    let limbs = WalkerLimbs {
        thigh: [0.225, 0.175],
        leg: [0.25, 0.2],
        foot: [0.1, 0.07],
    };
    let model = Arc::new(WalkerModel::from_limbs(&limbs, &opts).unwrap());
    // The longer (right) leg decides the standing height: gym's 1.25.
    let torso = model.mujoco().body_id("torso").unwrap();
    assert_eq!(model.mujoco().body_pos()[3 * torso + 2], 1.25);
    let env = model.make_env().unwrap();
    let (right, left) = (foot_bottom(&env, "foot"), foot_bottom(&env, "foot_left"));
    // Gym's clearance 0.04 (the reset noise moves it by a few mm), the left foot 0.2 higher.
    assert!((right - 0.04).abs() < 0.01, "right foot at {right}");
    assert!(
        (left - right - 2.0 * (0.05 + 0.05)).abs() < 0.01,
        "left foot at {left}"
    );
    let default = WalkerModel::from_limbs(&WalkerLimbs::symmetric(0.225, 0.25), &opts).unwrap();
    assert!(model.mujoco().total_mass() < default.mujoco().total_mass());
    // The left foot is 0.14 long (gym's 0.2), from the ankle forward.
    let [r, half, _] = geom(model.mujoco(), "foot_left_geom");
    assert_eq!(r, 0.06);
    assert!((half - 0.07).abs() < 1e-12);
    // Mirrored: the right leg short, the left one stands.
    let mirrored = WalkerLimbs {
        thigh: [0.175, 0.225],
        leg: [0.2, 0.25],
        foot: [0.07, 0.1],
    };
    let env = Arc::new(WalkerModel::from_limbs(&mirrored, &opts).unwrap())
        .make_env()
        .unwrap();
    let (right, left) = (foot_bottom(&env, "foot"), foot_bottom(&env, "foot_left"));
    assert!(
        (left - 0.04).abs() < 0.01 && right > left + 0.19,
        "{right} {left}"
    );
    // And a body whose legs stand equally tall but differ moves differently from the default.
    let mut a = Arc::new(WalkerModel::from_limbs(&limbs, &opts).unwrap())
        .make_env()
        .unwrap();
    let mut b = Arc::new(WalkerModel::new(Morphology::new(0.225, 0.25), &opts).unwrap())
        .make_env()
        .unwrap();
    assert_ne!(rollout_digest(&mut a), rollout_digest(&mut b));
}

#[test]
fn biped_legs_get_their_own_boxes_and_joints() {
    for &b in Backend::available() {
        let opts = BipedOptions {
            box2d: b,
            ..BipedOptions::default()
        };
        let legs = BipedLegs {
            width: [8.0, 20.0],
            height: [34.0, 50.0],
        };
        let model = Arc::new(BipedModel::from_legs(&legs, &opts).unwrap());
        let s = model.spec();
        let [l, r] = &s.legs;
        assert_eq!(l.upper_half, [8.0 / 30.0 / 2.0, 34.0 / 30.0 / 2.0]);
        assert_eq!(r.upper_half, [20.0 / 30.0 / 2.0, 50.0 / 30.0 / 2.0]);
        assert_eq!(l.lower_half, [0.8 * (8.0 / 30.0) / 2.0, 34.0 / 30.0 / 2.0]);
        assert_eq!(r.lower_half, [0.8 * (20.0 / 30.0) / 2.0, 50.0 / 30.0 / 2.0]);
        assert_eq!(
            (l.leg_down, r.leg_down),
            (-8.0 / 30.0 / 30.0, -20.0 / 30.0 / 30.0)
        );
        assert_eq!(l.hip.anchor_parent, [0.0, l.leg_down]);
        assert_eq!(r.knee.anchor_parent, [0.0, -50.0 / 30.0 / 2.0]);
        assert_eq!(r.knee.anchor_child, [0.0, 50.0 / 30.0 / 2.0]);
        // The longer (right) leg decides the hull's spawn height; each leg hangs below its hip
        // (its top at `hull − LEG_DOWN`, 2·|LEG_DOWN| below the anchor, as in gym).
        assert_eq!(s.hull_position[1], TERRAIN_HEIGHT + 2.0 * (50.0 / 30.0));
        for leg in [l, r] {
            let top = leg.upper[1] + leg.upper_half[1];
            assert!((top - (s.hull_position[1] - leg.leg_down)).abs() < 1e-12);
            assert!((leg.upper[1] - leg.lower[1] - 2.0 * leg.upper_half[1]).abs() < 1e-12);
        }
        assert!((s.foot_clearance() + r.leg_down).abs() < 1e-12);
        // After the reset step each upper leg hangs from its own hip anchor.
        let mut env = model.make_env().unwrap();
        let st = env.body_states().unwrap();
        for (leg, upper) in [(l, st[1]), (r, st[3])] {
            let top = upper.y as f64 + leg.upper_half[1] * (upper.angle as f64).cos();
            let anchor = st[0].y as f64 + leg.leg_down;
            assert!((top - anchor).abs() < 0.02, "{b}: {top} vs {anchor}");
        }
        let sym = Arc::new(BipedModel::new(Morphology::new(8.0, 34.0), &opts).unwrap());
        assert_ne!(
            rollout_digest(&mut env),
            rollout_digest(&mut sym.make_env().unwrap()),
            "{b}"
        );
        assert_eq!(model.morphology(), Morphology::new(14.0, 42.0));
    }
}

#[test]
fn a_heavier_cart_changes_the_dynamics() {
    let opts = Default::default();
    let light = CartPoleModel::new(Morphology::new(0.1, 0.5), &opts).unwrap();
    let heavy = CartPoleModel::with_cart_mass(Morphology::new(0.1, 0.5), 3.0, &opts).unwrap();
    assert_eq!(heavy.body().masscart, 3.0);
    assert_eq!(heavy.morphology(), light.morphology());
    assert_ne!(
        rollout_digest(&mut light.make_env()),
        rollout_digest(&mut heavy.make_env())
    );
}

#[test]
fn impossible_limbs_are_rejected_naming_the_limb() {
    let msg = |e: tasks::Error| e.to_string();
    for (k, name) in ANT_LEG_NAMES.iter().enumerate() {
        let mut legs = AntLegs::symmetric(0.2, 0.4);
        legs.lower[k] = -0.1;
        let e = msg(AntModel::from_legs(&legs, &AntOptions::default()).unwrap_err());
        assert!(
            e.contains(&format!("lower leg of {name}")) && e.contains("-0.1"),
            "{e}"
        );
        let mut legs = AntLegs::symmetric(0.2, 0.4);
        legs.upper[k] = f64::NAN;
        let e = msg(AntModel::from_legs(&legs, &AntOptions::default()).unwrap_err());
        assert!(e.contains(&format!("upper leg of {name}")), "{e}");
    }
    for (s, side) in ["right", "left"].iter().enumerate() {
        for part in ["thigh", "leg", "foot"] {
            let mut limbs = WalkerLimbs::symmetric(0.225, 0.25);
            match part {
                "thigh" => limbs.thigh[s] = 0.0,
                "leg" => limbs.leg[s] = 11.0,
                _ => limbs.foot[s] = f64::INFINITY,
            }
            let e = msg(WalkerModel::from_limbs(&limbs, &WalkerOptions::default()).unwrap_err());
            assert!(
                e.contains(&format!("{part} half-length of the {side} leg")),
                "{e}"
            );
        }
    }
    for (s, side) in ["left", "right"].iter().enumerate() {
        let mut legs = BipedLegs::symmetric(8.0, 34.0);
        legs.width[s] = 0.5;
        let opts = BipedOptions {
            box2d: Backend::available()[0],
            ..BipedOptions::default()
        };
        let e = msg(BipedModel::from_legs(&legs, &opts).unwrap_err());
        assert!(e.contains(&format!("{side} leg width")), "{e}");
        let mut legs = BipedLegs::symmetric(8.0, 34.0);
        legs.height[s] = 500.0;
        let e = msg(BipedModel::from_legs(&legs, &opts).unwrap_err());
        assert!(e.contains(&format!("{side} leg height")), "{e}");
    }
    let e = CartPoleModel::with_cart_mass(Morphology::new(0.1, 0.5), 0.0, &Default::default());
    let e = msg(e.unwrap_err());
    assert!(e.contains("cart mass"), "{e}");
    // The paper-space constructors keep the paper's parameter names.
    let e = msg(AntModel::new(Morphology::new(-1.0, 0.4), &AntOptions::default()).unwrap_err());
    assert!(
        e.contains("upper leg =") && !e.contains("front_left"),
        "{e}"
    );
}

/// A body of a per-limb space at a symmetric point (every limb the paper's pair, the quantities
/// the paper does not vary at their defaults) builds through `TaskModel::build` the model of
/// the paper's body and runs the same rollout, bit for bit, for every task's every space; and
/// moving one limb off the symmetric point changes the rollout.
#[test]
fn a_symmetric_point_of_every_space_is_the_papers_body_bit_for_bit() {
    let opts = TaskOptions::default();
    let mut checked = 0;
    for task in Task::all() {
        let info = task.info();
        for (k, space) in info.spaces.iter().enumerate().skip(1) {
            for m in points(task) {
                let v = space.embed(&info.spaces[0], [m[0], m[1]]);
                let body = Morphology::checked(task, k, &v[..space.params.len()]).unwrap();
                let paper = TaskModel::build(task, m, &opts).unwrap();
                let limbs = TaskModel::build(task, body, &opts).unwrap();
                assert_eq!(limbs.morphology(), body, "{task} {}", space.name);
                if let (Some(a), Some(b)) = (paper.mujoco(), limbs.mujoco()) {
                    assert_eq!(
                        model_digest(a),
                        model_digest(b),
                        "{task} {} {m}",
                        space.name
                    );
                }
                let (mut a, mut b) = (paper.make_env().unwrap(), limbs.make_env().unwrap());
                let same = rollout_digest(&mut a);
                assert_eq!(same, rollout_digest(&mut b), "{task} {} {m}", space.name);
                // One limb (the last parameter) 10 % longer is another body.
                let mut w = v;
                w[space.params.len() - 1] *= 1.1;
                let other = Morphology::checked(task, k, &w[..space.params.len()]).unwrap();
                let mut c = TaskModel::build(task, other, &opts)
                    .unwrap()
                    .make_env()
                    .unwrap();
                assert_ne!(same, rollout_digest(&mut c), "{task} {} {m}", space.name);
                checked += 1;
            }
        }
    }
    assert!(checked >= 16, "{checked}");
    // A body of the wrong size for its space is refused, naming the space.
    let e = TaskModel::build(
        registry::ANT,
        Morphology::in_space(1, &[0.2, 0.4, 0.2]).unwrap(),
        &opts,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("space `per-leg` has 8 values"), "{e}");
}
