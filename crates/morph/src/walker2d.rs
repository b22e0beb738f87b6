//! The Walker2d body: gym 0.26.2's `walker2d.xml` in local coordinates (MuJoCo ≥ 2.3.4 rejects
//! gym's global ones) with the thigh half-length `t` and leg half-length `l` placed as in the
//! authors' files (reference report §4.4): thigh geom `size="0.05 t" pos="0 0 -t"`, leg body
//! `pos="0 0 -(2t+l)"`, knee joint `pos="0 0 l"`, leg geom `size="0.04 l"`, foot body
//! `pos="0.2 0 -(l+0.1)"`, torso `z = 1.25 + 2(t−0.225) + 2(l−0.25)` (feet stay 0.04 above the
//! floor), `rootz ref="1.25"` kept so that qpos z is relative to the start.

use serde::{Deserialize, Serialize};

use registry::WALKER2D;

use crate::mjcf::{
    c_render_head, check, check_look, check_size, floor, gym_assets, gym_light, render_light,
    size_el, v, DataSize, El, RenderLook, MAX_PARAMETER,
};
use crate::{Error, Morphology};

/// How the Walker2d MJCF is written, apart from the two leg parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WalkerSpec {
    /// Sliding friction of the left foot. The authors' files: **0.9** (like every other geom);
    /// gym 0.26.2's `walker2d.xml`: 1.9.
    pub left_foot_friction: f64,
    /// `<size njmax nconmax>`; `None` leaves MuJoCo's defaults, as gym's file does.
    pub size: Option<DataSize>,
    /// Also write gym's render-only elements (textures, materials, colours, light, camera).
    pub gym_extras: bool,
    /// Also write the render look (offscreen size, floor, light, colours). Physics is the same
    /// either way. Left out of serialised specs when `None`, so configurations written before
    /// it existed read and compare the same.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub render: Option<RenderLook>,
}

impl Default for WalkerSpec {
    fn default() -> Self {
        WalkerSpec {
            left_foot_friction: 0.9,
            size: Some(DataSize::default()),
            gym_extras: false,
            render: None,
        }
    }
}

impl WalkerSpec {
    /// Gym 0.26.2's `walker2d.xml` as shipped (in local coordinates): left-foot friction 1.9,
    /// default buffers, render elements.
    pub fn gym() -> Self {
        WalkerSpec {
            left_foot_friction: 1.9,
            size: None,
            gym_extras: true,
            render: None,
        }
    }
}

/// The Walker2d MJCF for thigh half-length `m[0]` and leg (shin) half-length `m[1]`. The
/// default body is (0.225, 0.25), gym's thigh 0.45 and shin 0.5 long.
///
/// # Errors
/// [`Error::BadParameter`] for a non-finite, non-positive or absurd (> [`MAX_PARAMETER`])
/// parameter or spec value.
pub fn walker2d(m: Morphology, spec: &WalkerSpec) -> Result<String, Error> {
    let (t, l) = (m[0], m[1]);
    check(WALKER2D, "thigh half-length", t, MAX_PARAMETER)?;
    check(WALKER2D, "leg half-length", l, MAX_PARAMETER)?;
    check(
        WALKER2D,
        "left-foot friction",
        spec.left_foot_friction,
        100.0,
    )?;
    check_size(WALKER2D, &spec.size)?;
    check_look(WALKER2D, &spec.render)?;
    let x = spec.gym_extras;
    let r = spec.render.as_ref();
    let torso_z = 1.25 + 2.0 * (t - 0.225) + 2.0 * (l - 0.25);
    // The standing height, torso top to floor.
    let extent = torso_z + 0.2;

    let leg = |suffix: &str, foot_friction: f64, rgba: Option<&str>| {
        let named = |part: &str| format!("{part}{suffix}");
        let colour = |g: El| match rgba {
            Some(c) if x || r.is_some() => g.a("rgba", c),
            _ => g,
        };
        let foot = El::new("body")
            .a("name", named("foot"))
            .a("pos", v(&[0.2, 0.0, -(l + 0.1)]))
            .c(El::new("joint")
                .a("axis", "0 -1 0")
                .a("name", format!("{}_joint", named("foot")))
                .a("pos", "-0.2 0 0.1")
                .a("range", "-45 45")
                .a("type", "hinge"))
            .c(colour(
                El::new("geom")
                    .a("friction", v(&[foot_friction]))
                    .a("fromto", "-0.2 0 0.1 0 0 0.1")
                    .a("name", format!("{}_geom", named("foot")))
                    .a("size", "0.06")
                    .a("type", "capsule"),
            ));
        let shin = El::new("body")
            .a("name", named("leg"))
            .a("pos", v(&[0.0, 0.0, -(2.0 * t + l)]))
            .c(El::new("joint")
                .a("axis", "0 -1 0")
                .a("name", format!("{}_joint", named("leg")))
                .a("pos", v(&[0.0, 0.0, l]))
                .a("range", "-150 0")
                .a("type", "hinge"))
            .c(colour(
                El::new("geom")
                    .a("friction", "0.9")
                    .a("name", format!("{}_geom", named("leg")))
                    .a("pos", "0 0 0")
                    .a("size", v(&[0.04, l]))
                    .a("type", "capsule"),
            ))
            .c(foot);
        El::new("body")
            .a("name", named("thigh"))
            .a("pos", "0 0 -0.2")
            .c(El::new("joint")
                .a("axis", "0 -1 0")
                .a("name", format!("{}_joint", named("thigh")))
                .a("pos", "0 0 0")
                .a("range", "-150 0")
                .a("type", "hinge"))
            .c(colour(
                El::new("geom")
                    .a("friction", "0.9")
                    .a("name", format!("{}_geom", named("thigh")))
                    .a("pos", v(&[0.0, 0.0, -t]))
                    .a("size", v(&[0.05, t]))
                    .a("type", "capsule"),
            ))
            .c(shin)
    };
    let slide = |name: &str, axis: &str| {
        let j = El::new("joint")
            .a("armature", "0")
            .a("axis", axis)
            .a("damping", "0")
            .a("limited", "false")
            .a("name", name)
            // The world origin, as in gym's global-coordinate file (no effect on a slide).
            .a("pos", v(&[0.0, 0.0, -torso_z]));
        let j = if name == "rootz" {
            j.a("ref", "1.25")
        } else {
            j
        };
        j.a("stiffness", "0").a("type", "slide")
    };
    let torso = El::new("body")
        .a("name", "torso")
        .a("pos", v(&[0.0, 0.0, torso_z]))
        .c_if(x, || {
            El::new("camera")
                .a("name", "track")
                .a("mode", "trackcom")
                .a("pos", "0 -3 -0.25")
                .a("xyaxes", "1 0 0 0 0 1")
        })
        .c(slide("rootx", "1 0 0"))
        .c(slide("rootz", "0 0 1"))
        .c(El::new("joint")
            .a("armature", "0")
            .a("axis", "0 1 0")
            .a("damping", "0")
            .a("limited", "false")
            .a("name", "rooty")
            .a("pos", "0 0 0")
            .a("stiffness", "0")
            .a("type", "hinge"))
        .c(El::new("geom")
            .a("friction", "0.9")
            .a("fromto", "0 0 0.2 0 0 -0.2")
            .a("name", "torso_geom")
            .a("size", "0.05")
            .a("type", "capsule"))
        .c(leg("", 0.9, None))
        .c(leg("_left", spec.left_foot_friction, Some(".7 .3 .6 1")));

    let mut geom_default = El::new("geom")
        .a("conaffinity", "0")
        .a("condim", "3")
        .a("contype", "1")
        .a("density", "1000")
        .a("friction", ".7 .1 .1");
    if x || r.is_some() {
        geom_default = geom_default.a("rgba", "0.8 0.6 .4 1");
    }
    let mut actuator = El::new("actuator");
    for joint in [
        "thigh_joint",
        "leg_joint",
        "foot_joint",
        "thigh_left_joint",
        "leg_left_joint",
        "foot_left_joint",
    ] {
        actuator = actuator.c(El::new("motor")
            .a("ctrllimited", "true")
            .a("ctrlrange", "-1.0 1.0")
            .a("gear", "100")
            .a("joint", joint));
    }
    let root = El::new("mujoco")
        .a("model", "walker2d")
        .c(El::new("compiler")
            .a("angle", "degree")
            .a("inertiafromgeom", "true"))
        .c(El::new("option")
            .a("integrator", "RK4")
            .a("timestep", "0.002"))
        .c_if(spec.size.is_some(), || {
            size_el(&spec.size.unwrap_or_default())
        })
        .c(El::new("default")
            .c(El::new("joint")
                .a("armature", "0.01")
                .a("damping", ".1")
                .a("limited", "true"))
            .c(geom_default))
        .c_if(x, || gym_assets(".4 .5 .6"));
    let root = c_render_head(root, r, extent)
        .c(El::new("worldbody")
            .c_if(x, gym_light)
            .c_if(r.is_some(), render_light)
            .c(floor(x, r.is_some()))
            .c(torso))
        .c(actuator);
    root.into_string()
}
