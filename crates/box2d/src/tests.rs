//! Unit tests, run on every backend this build has.
use super::*;

const GROUND: Material = Material {
    density: 0.0,
    friction: 2.5,
    restitution: 0.0,
    category_bits: 1,
    mask_bits: 0xffff,
};
const BOX: Material = Material {
    density: 1.0,
    friction: 0.2,
    restitution: 0.0,
    category_bits: 0x20,
    mask_bits: 1,
};

fn box_on_edge(backend: Backend) -> (World, BodyHandle) {
    let mut w = World::new(backend, [0.0, -10.0]).unwrap();
    w.create_static_edge([-5.0, 0.0], [5.0, 0.0], &GROUND)
        .unwrap();
    let b = w.create_dynamic_body([0.0, 2.0], 0.0, 4).unwrap();
    w.create_box_fixture(b, [0.5, 0.5], &BOX).unwrap();
    (w, b)
}

fn backends() -> &'static [Backend] {
    Backend::available()
}

#[test]
fn the_default_backend_is_the_papers_when_built() {
    assert!(Backend::Debian241.is_available());
    assert_eq!(Backend::available()[0], Backend::default());
    if ffi::PYBOX2D23.is_some() {
        assert_eq!(Backend::default(), Backend::Pybox2d23);
        let v = Backend::Pybox2d23.version().unwrap();
        assert!(v.starts_with("2.3.0"), "{v}");
        let api = Backend::Pybox2d23.sys_api().unwrap();
        let (mut a, mut b, mut c) = (0, 0, 0);
        // SAFETY: three valid, writable i32s.
        unsafe { (api.version)(&mut a, &mut b, &mut c) };
        assert_eq!((a, b, c), (2, 3, 0));
        // SAFETY: no arguments.
        assert_eq!(unsafe { (api.max_polygon_vertices)() }, 16);
    } else {
        assert_eq!(Backend::default(), Backend::Debian241);
        let e = World::new(Backend::Pybox2d23, [0.0, -10.0]).unwrap_err();
        assert!(e.to_string().contains("cargo xtask deps"), "{e}");
    }
    // SAFETY: no arguments.
    assert_eq!(unsafe { (ffi::DEBIAN241.max_polygon_vertices)() }, 8);
    for b in Backend::ALL {
        assert_eq!(b.name().parse::<Backend>(), Ok(b));
        let json = serde_json::to_string(&b).unwrap();
        assert_eq!(json, format!("\"{}\"", b.name()));
        assert_eq!(serde_json::from_str::<Backend>(&json).unwrap(), b);
    }
    assert!("box2d".parse::<Backend>().is_err());
}

#[test]
fn box_falls_and_rests_on_a_two_sided_edge_with_the_polygon_skin() {
    for &backend in backends() {
        let (mut w, b) = box_on_edge(backend);
        assert_eq!(backend.contact_registry_ready(), Ok(true));
        for _ in 0..200 {
            w.step(1.0 / 50.0, 8, 3).unwrap();
        }
        let s = w.body_state(b).unwrap();
        // Half-height 0.5 plus the 0.01 m polygon radius, within the linear slop.
        assert!((s.y - 0.51).abs() < 0.01, "{backend}: rest height {}", s.y);
        let c = w.contacts();
        assert_eq!(c.begun, 4);
        assert_eq!(c.touching, 4);
        w.clear_contacts();
        assert_eq!(w.contacts(), Contacts::default());
        assert_eq!(w.poisoned(), None);
    }
}

#[test]
fn the_backends_are_different_physics() {
    if !pybox2d_or_skip("the_backends_are_different_physics") {
        return;
    }
    let (a, b) = (Backend::Pybox2d23, Backend::Debian241);
    let run = |backend| {
        let (mut w, body) = box_on_edge(backend);
        w.apply_force_to_center(body, [40.0, 0.0], true).unwrap();
        let mut out = vec![];
        for _ in 0..60 {
            w.step(1.0 / 50.0, 8, 3).unwrap();
            out.push(w.body_state(body).unwrap());
        }
        out
    };
    let (ra, rb) = (run(a), run(b));
    // Same physics in kind (the box lands and slides), not in bits.
    assert!((ra[59].y - rb[59].y).abs() < 0.02);
    assert_ne!(ra, rb);
}

#[test]
fn rays_skip_filtered_categories_and_keep_the_closest_hit() {
    for &backend in backends() {
        let (w, _) = box_on_edge(backend);
        // Straight down through the box (category 0x20) to the edge (category 1) at y = 0.
        let ray = |x1, y1, x2, y2| Ray { x1, y1, x2, y2 };
        let rays = [
            ray(0.0, 4.0, 0.0, -4.0),
            ray(9.0, 4.0, 9.0, 3.0),
            ray(f32::NAN, 0.0, 0.0, 0.0),
            ray(1.0, 1.0, 1.0, 1.0),
            ray(1e30, 0.0, -1e30, 0.0),
            ray(1e-30, 0.0, 2e-30, 0.0),
        ];
        let mut f = [0.0; 6];
        w.ray_cast_closest(&rays, 1, &mut f).unwrap();
        assert!((f[0] - 0.5).abs() < 1e-6, "{f:?}");
        assert_eq!(f[1], 1.0);
        assert!(f[2..].iter().all(|v| v.is_nan()), "{f:?}");
        // Now accept the box's category: it is closer (top face at y = 2.5).
        w.ray_cast_closest(&rays[..1], 0x21, &mut f[..1]).unwrap();
        assert!((f[0] - 1.5 / 8.0).abs() < 1e-5, "{f:?}");
        assert!(w.ray_cast_closest(&rays, 1, &mut f[..2]).is_err());
    }
}

#[test]
fn destroyed_bodies_and_their_joints_give_bad_handle() {
    for &backend in backends() {
        let (mut w, b) = box_on_edge(backend);
        let c = w.create_dynamic_body([0.0, 3.0], 0.0, 0).unwrap();
        w.create_box_fixture(c, [0.1, 0.1], &BOX).unwrap();
        let def = hinge();
        let j = w.create_revolute_joint(b, c, &def).unwrap();
        assert!(w.joint_state(j).is_ok());
        assert_eq!(w.body_count(), 3);
        w.destroy_body(c).unwrap();
        assert_eq!(w.body_count(), 2);
        assert_eq!(w.joint_state(j), Err(Error::BadHandle("joint", j.0)));
        assert_eq!(w.destroy_body(c), Err(Error::BadHandle("body", c.0)));
        assert!(w.body_state(BodyHandle(99)).is_err());
        assert!(w.create_revolute_joint(b, b, &def).is_err());
        assert!(w.create_dynamic_body([f32::NAN, 0.0], 0.0, 0).is_err());
    }
}

#[test]
fn motors_drive_joints_and_set_motor_wakes_sleepers() {
    for &backend in backends() {
        let (mut w, b) = box_on_edge(backend);
        for _ in 0..200 {
            w.step(1.0 / 50.0, 8, 3).unwrap();
        }
        assert!(
            !w.is_awake(b).unwrap(),
            "{backend}: a resting box falls asleep"
        );
        let arm = w.create_dynamic_body([0.0, 1.5], 0.0, 0).unwrap();
        w.create_box_fixture(arm, [0.5, 0.05], &BOX).unwrap();
        let def = RevoluteDef {
            local_anchor_a: [0.0, 0.5],
            local_anchor_b: [0.0, 0.0],
            reference_angle: 0.0,
            enable_motor: true,
            motor_speed: 0.0,
            max_motor_torque: 0.0,
            enable_limit: false,
            lower_angle: 0.0,
            upper_angle: 0.0,
            collide_connected: false,
        };
        let j = w.create_revolute_joint(b, arm, &def).unwrap();
        w.set_motor(j, 2.0, 100.0).unwrap();
        assert!(w.is_awake(b).unwrap());
        for _ in 0..10 {
            w.step(1.0 / 50.0, 8, 3).unwrap();
        }
        let s = w.joint_state(j).unwrap();
        assert!((s.speed - 2.0).abs() < 0.1, "{backend}: {s:?}");
        assert!(s.angle > 0.2, "{backend}: {s:?}");
    }
}

#[test]
fn worlds_are_send_and_deterministic_across_threads() {
    for &backend in backends() {
        let run = move || {
            let (mut w, b) = box_on_edge(backend);
            w.apply_force_to_center(b, [30.0, 0.0], true).unwrap();
            for _ in 0..100 {
                w.step(1.0 / 50.0, 8, 3).unwrap();
            }
            w.body_state(b).unwrap().x
        };
        let seq = run();
        let (a, b) = std::thread::scope(|s| {
            let a = s.spawn(run);
            let b = s.spawn(run);
            (a.join().unwrap(), b.join().unwrap())
        });
        assert_eq!(seq.to_bits(), a.to_bits());
        assert_eq!(seq.to_bits(), b.to_bits());
        assert!(seq > 0.0);
    }
}

fn assert_bad<T: fmt::Debug>(r: Result<T, Error>, what: &str) {
    match r {
        Err(Error::BadArgument { what: w, reason }) => {
            assert_eq!(w, what, "{reason}");
            assert!(reason.contains("accepted"), "{w}: {reason}");
        }
        other => panic!("expected a bad {what}, got {other:?}"),
    }
}

/// Every shape Box2D 2.4.1 would abort on is refused before it gets there, on both backends.
#[test]
fn degenerate_and_absurd_shapes_are_errors_not_aborts() {
    for &backend in backends() {
        let (mut w, b) = box_on_edge(backend);
        for half in [
            [0.0, 1.0],
            [1e-4, 1e-4],
            [0.004, 0.5],
            [-0.5, 0.5],
            [f32::NAN, 0.5],
            [0.5, f32::INFINITY],
            [2e3, 0.5],
            [1e30, 1e30],
        ] {
            assert_bad(w.create_box_fixture(b, half, &BOX), "box half-extent");
        }
        let tri = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        for (verts, why) in [
            (vec![[0.0, 0.0]; 2], "too few"),
            (vec![[0.0, 0.0]; 9], "too many"),
            (vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], "collinear"),
            (vec![[0.0, 0.0], [1e-4, 0.0], [0.0, 1e-4]], "tiny"),
            (
                vec![[0.0, 0.0], [1.0, 0.0], [1.0, 0.001], [0.0, 0.001]],
                "welded",
            ),
            (
                vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]],
                "self-crossing",
            ),
            (
                (0..5)
                    .map(|k| {
                        let a = k as f32 * 4.0 * std::f32::consts::PI / 5.0;
                        [a.cos(), a.sin()]
                    })
                    .collect(),
                "pentagram",
            ),
            (
                vec![[0.0, 0.0], [1.0, 0.0], [0.5, 0.5], [1.0, 1.0], [0.0, 1.0]],
                "concave",
            ),
            (vec![[0.0, 0.0], [f32::NAN, 0.0], [0.0, 1.0]], "NaN"),
            (vec![[0.0, 0.0], [1e5, 0.0], [0.0, 1.0]], "far vertex"),
            (
                vec![[9000.0, 9000.0], [9000.01, 9000.0], [9000.0, 9000.01]],
                "small and far from the origin",
            ),
        ] {
            let r = w.create_polygon_fixture(b, &verts, &BOX);
            assert!(
                matches!(r, Err(Error::BadArgument { .. })),
                "{backend} {why}: {r:?}"
            );
        }
        let ok = w.create_polygon_fixture(b, &tri, &BOX);
        assert_eq!(ok, Ok(()), "{backend}");
        // Clockwise is fine too (gym's hull is given clockwise).
        let cw = [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]];
        assert_eq!(w.create_polygon_fixture(b, &cw, &BOX), Ok(()));
        for m in [
            Material {
                density: -1.0,
                ..BOX
            },
            Material {
                density: f32::NAN,
                ..BOX
            },
            Material {
                friction: -0.1,
                ..BOX
            },
            Material {
                restitution: 2.0,
                ..BOX
            },
        ] {
            assert!(w.create_box_fixture(b, [0.5, 0.5], &m).is_err(), "{m:?}");
        }
        assert_bad(
            w.create_static_edge([0.0, 0.0], [0.001, 0.0], &GROUND),
            "edge",
        );
        assert_bad(
            w.create_static_edge([0.0, f32::INFINITY], [1.0, 0.0], &GROUND),
            "edge end point",
        );
        assert_bad(w.create_dynamic_body([1e6, 0.0], 0.0, 0), "body position");
        assert_bad(w.create_dynamic_body([0.0, 0.0], f32::NAN, 0), "body angle");
        assert_bad(w.apply_force_to_center(b, [f32::NAN, 0.0], true), "force");
        assert_bad(w.step(0.0, 8, 3), "time step");
        assert_bad(w.step(f32::NAN, 8, 3), "time step");
        assert_bad(w.step(0.02, 0, 3), "solver iterations");
        let c = w.create_dynamic_body([0.0, 3.0], 0.0, 0).unwrap();
        w.create_box_fixture(c, [0.1, 0.1], &BOX).unwrap();
        let def = hinge();
        let flipped = RevoluteDef {
            lower_angle: 0.5,
            upper_angle: -0.5,
            ..def
        };
        assert_bad(w.create_revolute_joint(b, c, &flipped), "joint limits");
        let nan_speed = RevoluteDef {
            motor_speed: f32::NAN,
            ..def
        };
        assert_bad(w.create_revolute_joint(b, c, &nan_speed), "motor speed");
        let j = w.create_revolute_joint(b, c, &def).unwrap();
        assert_bad(w.set_motor(j, f32::NAN, 1.0), "motor speed");
        assert_bad(w.set_motor(j, 1.0, -1.0), "motor torque");
        assert_bad(w.set_motor(j, 1.0, f32::INFINITY), "motor torque");
        // The world is still fine after all that.
        for _ in 0..10 {
            w.step(1.0 / 50.0, 8, 3).unwrap();
        }
        assert_eq!(w.poisoned(), None);
    }
}

/// Box2D 2.3's assertions are exceptions: straight through the raw shim (past this crate's
/// checks), a box too small to have an area fails `area > b2_epsilon`, the shim returns an
/// assertion status, the world refuses further work and is dropped without aborting.
#[test]
fn a_failed_box2d23_assertion_is_an_error_and_poisons_the_world() {
    if !pybox2d_or_skip("a_failed_box2d23_assertion_is_an_error_and_poisons_the_world") {
        return;
    }
    let (mut w, b) = box_on_edge(Backend::Pybox2d23);
    let (raw, api) = w.as_raw();
    // SAFETY: `raw` is the live world of `w`, used on this thread only, while `w` is not
    // otherwise borrowed.
    let code = unsafe {
        (api.World_create_box_fixture)(raw, b.index(), 1e-5, 1e-5, 1.0, 0.2, 0.0, 0x20, 1)
    };
    assert_eq!(code, ffi::B2SHIM_ASSERTION);
    let expr = w.poisoned().expect("poisoned");
    assert!(expr.contains("b2_epsilon"), "{expr}");
    let e = w.step(1.0 / 50.0, 8, 3).unwrap_err();
    assert!(matches!(e, Error::Poisoned(_)), "{e:?}");
    assert!(e.to_string().contains("build a new world"), "{e}");
    assert!(w.body_state(b).is_err());
    drop(w);
    // Other worlds are unaffected.
    let (mut w2, b2) = box_on_edge(Backend::Pybox2d23);
    w2.step(1.0 / 50.0, 8, 3).unwrap();
    assert!(w2.body_state(b2).unwrap().y < 2.0);
}

/// A motored, limited hinge between a body and the one above it.
fn hinge() -> RevoluteDef {
    RevoluteDef {
        local_anchor_a: [0.0, 0.5],
        local_anchor_b: [0.0, -0.5],
        reference_angle: 0.0,
        enable_motor: true,
        motor_speed: 1.0,
        max_motor_torque: 10.0,
        enable_limit: true,
        lower_angle: -0.5,
        upper_angle: 0.5,
        collide_connected: false,
    }
}

#[test]
fn a_missing_pybox2d_skips_only_outside_ci_and_xtask() {
    use crate::test_support::{pybox2d_rule, Rule};
    // Built: every test runs, whatever the environment says.
    assert_eq!(pybox2d_rule(true, Some("true"), Some("1")), Rule::Run);
    assert_eq!(pybox2d_rule(true, None, None), Rule::Run);
    // Missing: a skip on a developer's machine…
    assert_eq!(pybox2d_rule(false, None, None), Rule::Skip);
    assert_eq!(pybox2d_rule(false, Some("false"), Some("0")), Rule::Skip);
    assert_eq!(pybox2d_rule(false, Some(""), Some("")), Rule::Skip);
    // …and a failure under CI or `cargo xtask test`.
    for ci in ["true", "TRUE", "True", "1"] {
        assert_eq!(
            pybox2d_rule(false, Some(ci), None),
            Rule::Fail("CI"),
            "{ci}"
        );
    }
    for req in ["1", "yes"] {
        assert_eq!(
            pybox2d_rule(false, None, Some(req)),
            Rule::Fail("GENERALIST_REQUIRE_PYBOX2D"),
            "{req}"
        );
    }
}
