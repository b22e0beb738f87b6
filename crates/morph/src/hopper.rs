//! The Hopper body: gym 0.26.2's `hopper.xml` in local coordinates (MuJoCo ≥ 2.3.4 rejects
//! gym's global ones) with the thigh length `T`, leg (shin) length `L` and foot length `F`
//! placed the way gym's file places its 0.45, 0.5 and 0.39:
//!
//! - thigh body `pos="0 0 -0.2"` (the torso's bottom end), its geom `fromto="0 0 0 0 0 -T"`;
//! - leg body `pos="0 0 -(T + L/2)"` (the shin's centre, as in gym), knee joint `pos="0 0 L/2"`,
//!   geom `fromto="0 0 L/2 0 0 −L/2"`;
//! - foot body `pos="F/3 0 −(L/2 + 0.1)"` (gym's frame: `0.13` ahead of the ankle, at floor
//!   level), ankle joint `pos="−F/3 0 0.1"`, geom `fromto="−2F/3 0 0.1 F/3 0 0.1"`: the foot
//!   keeps gym's 1 : 2 split of heel (0.13) and toe (0.26) around the ankle;
//! - torso `z = 0.3 + T + L` (1.25 for gym's body: the foot capsule's bottom stays 0.04 above
//!   the floor), `rootz ref="1.25"` kept so that qpos z is relative to the start, as in the
//!   Walker2d body (`walker2d.rs`).
//!
//! Everything else is gym's file: capsule radii 0.05 / 0.05 / 0.04 / 0.06, density 1000, the
//! default class (armature 1, damping 1, `condim="1"`, margin 0.001, `solimp=".8 .8 .01"`,
//! `solref=".02 1"`, every geom colliding with every other except parent and child), frictions
//! 0.9 and 2.0 (foot), gear 200, RK4 with timestep 0.002.
//!
//! The body space of the registry is two-dimensional (thigh, leg) with gym's foot
//! ([`GYM_FOOT`]); [`HopperBody`] already takes the foot as well.

use serde::{Deserialize, Serialize};

use registry::HOPPER;

use crate::mjcf::{
    c_render_head, check, check_look, check_size, gym_assets, gym_light, planar_root, render_light,
    size_el, torso_body, v, DataSize, El, RenderLook, MAX_PARAMETER,
};
use crate::{Error, Morphology};

/// gym's thigh length (`fromto="0 0 1.05 0 0 0.6"`).
pub const GYM_THIGH: f64 = 0.45;
/// gym's leg (shin) length (`fromto="0 0 0.6 0 0 0.1"`).
pub const GYM_LEG: f64 = 0.5;
/// gym's foot length (`fromto="-0.13 0 0.1 0.26 0 0.1"`).
pub const GYM_FOOT: f64 = 0.39;

/// A hopper's segment lengths (m), capsule end to end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopperBody {
    /// Thigh length (gym: 0.45).
    pub thigh: f64,
    /// Leg (shin) length (gym: 0.5).
    pub leg: f64,
    /// Foot length (gym: 0.39).
    pub foot: f64,
}

impl std::fmt::Display for HopperBody {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "(thigh {}, leg {}, foot {})",
            self.thigh, self.leg, self.foot
        )
    }
}

impl HopperBody {
    /// gym 0.26.2's hopper.
    pub const GYM: HopperBody = HopperBody {
        thigh: GYM_THIGH,
        leg: GYM_LEG,
        foot: GYM_FOOT,
    };

    /// The body of a morphology of either of Hopper's spaces: `paper` (thigh, leg; gym's
    /// foot) or `thigh-leg-foot`. The only place that reads a [`Morphology`] for Hopper.
    ///
    /// # Errors
    /// [`Error::BadBody`] for a body of another space or size.
    pub fn of(m: Morphology) -> Result<Self, Error> {
        match (m.space(), m.values()) {
            (0, &[thigh, leg]) => Ok(HopperBody {
                thigh,
                leg,
                foot: GYM_FOOT,
            }),
            (1, &[thigh, leg, foot]) => Ok(HopperBody { thigh, leg, foot }),
            _ => {
                m.check(registry::HOPPER)?;
                Err(Error::BadBody(format!(
                    "hopper cannot build the body {m:?}"
                )))
            }
        }
    }

    /// The torso's starting height: hip 0.2 below its centre, then thigh and leg, then the
    /// ankle 0.1 above the floor.
    pub fn torso_z(&self) -> f64 {
        0.3 + self.thigh + self.leg
    }
}

/// How the Hopper MJCF is written, apart from the segment lengths.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HopperSpec {
    /// `<size njmax nconmax>`; `None` leaves MuJoCo's defaults, as gym's file does.
    pub size: Option<DataSize>,
    /// Also write gym's render-only elements (textures, materials, colours, light, camera).
    pub gym_extras: bool,
    /// Also write the render look (offscreen size, floor, light, colours). Physics is the same
    /// either way. Left out of serialised specs when `None`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub render: Option<RenderLook>,
}

impl Default for HopperSpec {
    fn default() -> Self {
        HopperSpec {
            size: Some(DataSize::default()),
            gym_extras: false,
            render: None,
        }
    }
}

impl HopperSpec {
    /// Gym 0.26.2's `hopper.xml` as shipped (in local coordinates): default buffers, render
    /// elements.
    pub fn gym() -> Self {
        HopperSpec {
            size: None,
            gym_extras: true,
            render: None,
        }
    }
}

/// The Hopper MJCF for thigh length `m[0]` and leg length `m[1]` with gym's foot: the
/// registry's two-parameter body space. The default body is (0.45, 0.5), gym's.
///
/// # Errors
/// See [`hopper_body`].
pub fn hopper(m: Morphology, spec: &HopperSpec) -> Result<String, Error> {
    hopper_body(HopperBody::of(m)?, spec)
}

/// The Hopper MJCF for the segment lengths `b`.
///
/// # Errors
/// [`Error::BadParameter`] for a non-finite, non-positive or absurd (> [`MAX_PARAMETER`])
/// length or spec value.
pub fn hopper_body(b: HopperBody, spec: &HopperSpec) -> Result<String, Error> {
    let HopperBody { thigh, leg, foot } = b;
    check(HOPPER, "thigh length", thigh, MAX_PARAMETER)?;
    check(HOPPER, "leg length", leg, MAX_PARAMETER)?;
    check(HOPPER, "foot length", foot, MAX_PARAMETER)?;
    check_size(HOPPER, &spec.size)?;
    check_look(HOPPER, &spec.render)?;
    let x = spec.gym_extras;
    let r = spec.render.as_ref();
    let coloured = x || r.is_some();
    let torso_z = b.torso_z();
    // The standing height, torso top to floor.
    let extent = torso_z + 0.2;
    // gym's heel and toe around the ankle: 0.13 and 0.26 of 0.39.
    let heel = foot / 3.0;
    let toe = foot - heel;

    let foot_body = El::new("body")
        .a("name", "foot")
        .a("pos", v(&[heel, 0.0, -(leg / 2.0 + 0.1)]))
        .c(El::new("joint")
            .a("axis", "0 -1 0")
            .a("name", "foot_joint")
            .a("pos", v(&[-heel, 0.0, 0.1]))
            .a("range", "-45 45")
            .a("type", "hinge"))
        .c(El::new("geom")
            .a("friction", "2.0")
            .a(
                "fromto",
                v(&[-(heel + heel), 0.0, 0.1, toe - heel, 0.0, 0.1]),
            )
            .a("name", "foot_geom")
            .a("size", "0.06")
            .a("type", "capsule"));
    let leg_body = El::new("body")
        .a("name", "leg")
        .a("pos", v(&[0.0, 0.0, -(thigh + leg / 2.0)]))
        .c(El::new("joint")
            .a("axis", "0 -1 0")
            .a("name", "leg_joint")
            .a("pos", v(&[0.0, 0.0, leg / 2.0]))
            .a("range", "-150 0")
            .a("type", "hinge"))
        .c(El::new("geom")
            .a("friction", "0.9")
            .a("fromto", v(&[0.0, 0.0, leg / 2.0, 0.0, 0.0, -leg / 2.0]))
            .a("name", "leg_geom")
            .a("size", "0.04")
            .a("type", "capsule"))
        .c(foot_body);
    let thigh_body = El::new("body")
        .a("name", "thigh")
        .a("pos", "0 0 -0.2")
        .c(El::new("joint")
            .a("axis", "0 -1 0")
            .a("name", "thigh_joint")
            .a("pos", "0 0 0")
            .a("range", "-150 0")
            .a("type", "hinge"))
        .c(El::new("geom")
            .a("friction", "0.9")
            .a("fromto", v(&[0.0, 0.0, 0.0, 0.0, 0.0, -thigh]))
            .a("name", "thigh_geom")
            .a("size", "0.05")
            .a("type", "capsule"))
        .c(leg_body);
    // The world origin, as in gym's global-coordinate file (no effect on a slide); `rootz`
    // keeps gym's 1.25 as its reference, so that qpos z is relative to the start.
    let torso = planar_root(
        torso_body(torso_z, "0 -3 -0.25", x),
        [0.0, 0.0, -torso_z],
        Some("1.25"),
    )
    .c(El::new("geom")
        .a("friction", "0.9")
        .a("fromto", "0 0 0.2 0 0 -0.2")
        .a("name", "torso_geom")
        .a("size", "0.05")
        .a("type", "capsule"))
    .c(thigh_body);

    let mut geom_default = El::new("geom")
        .a("conaffinity", "1")
        .a("condim", "1")
        .a("contype", "1")
        .a("margin", "0.001")
        .a("solimp", ".8 .8 .01")
        .a("solref", ".02 1");
    if x {
        geom_default = geom_default.a("material", "geom");
    }
    if coloured {
        geom_default = geom_default.a("rgba", "0.8 0.6 .4 1");
    }
    let floor = {
        let g = El::new("geom")
            .a("conaffinity", "1")
            .a("condim", "3")
            .a("name", "floor")
            .a("pos", "0 0 0");
        // A plane's size only matters for drawing; gym's is "20 20 .125".
        if r.is_some() {
            // See `mjcf::floor`: a 1 km floor drawn in 50 m quads.
            g.a("size", "500 500 50")
                .a("type", "plane")
                .a("material", "render_floor")
                .a("rgba", "1 1 1 1")
        } else if x {
            g.a("rgba", "0.8 0.9 0.8 1")
                .a("size", "20 20 .125")
                .a("type", "plane")
                .a("material", "MatPlane")
        } else {
            g.a("size", "20 20 .125").a("type", "plane")
        }
    };
    let mut actuator = El::new("actuator");
    for joint in ["thigh_joint", "leg_joint", "foot_joint"] {
        actuator = actuator.c(El::new("motor")
            .a("ctrllimited", "true")
            .a("ctrlrange", "-1.0 1.0")
            .a("gear", "200.0")
            .a("joint", joint));
    }
    let root = El::new("mujoco")
        .a("model", "hopper")
        .c(El::new("compiler")
            .a("angle", "degree")
            .a("inertiafromgeom", "true"))
        .c_if(spec.size.is_some(), || {
            size_el(&spec.size.unwrap_or_default())
        })
        .c(El::new("default")
            .c(El::new("joint")
                .a("armature", "1")
                .a("damping", "1")
                .a("limited", "true"))
            .c(geom_default)
            .c(El::new("motor")
                .a("ctrllimited", "true")
                .a("ctrlrange", "-.4 .4")))
        .c(El::new("option")
            .a("integrator", "RK4")
            .a("timestep", "0.002"))
        .c_if(x && r.is_none(), || {
            El::new("visual").c(El::new("map").a("znear", "0.02"))
        })
        .c_if(x, || gym_assets(".4 .5 .6"));
    let root = c_render_head(root, r, extent)
        .c(El::new("worldbody")
            .c_if(x, gym_light)
            .c_if(r.is_some(), render_light)
            .c(floor)
            .c(torso))
        .c(actuator);
    root.into_string()
}
