//! The Ant body: gym 0.26.2's `ant.xml` rebuilt as a typed element tree with each leg
//! following its own upper and lower extent ([`AntLegs`]; the paper's two-parameter body moves
//! all four together) (upper-leg capsule `fromto="0 0 0 ±u ±u 0"`, its child body at
//! `pos="±u ±u 0"`, lower-leg capsule `0 0 0 ±l ±l 0`; reference report §4.3). Everything else is
//! gym's file: hip sockets 0.2, capsule radius 0.08, density 5, gear 150, RK4 at 0.01 s.

use serde::{Deserialize, Serialize};

use registry::ANT;

use crate::mjcf::{
    c_render_head, check, check_look, check_size, floor, gym_assets, gym_light, render_light,
    size_el, torso_body, v, DataSize, El, RenderLook, MAX_PARAMETER,
};
use crate::{Error, Morphology};

/// How the Ant MJCF is written, apart from the two leg parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AntSpec {
    /// Torso start height, i.e. `qpos0` z of the free joint. The authors' files: **2.0**
    /// (the ant drops about 1.6 m at the start of every episode); gym's `ant.xml`: 0.75.
    pub torso_z: f64,
    /// `<size njmax nconmax>`; `None` leaves MuJoCo's defaults, as gym's file does.
    pub size: Option<DataSize>,
    /// Also write gym's render-only and unused elements (textures, materials, colours, light,
    /// camera, the `init_qpos` custom numeric). Physics is the same either way.
    pub gym_extras: bool,
    /// Also write the render look (offscreen size, floor, light, colours). Physics is the same
    /// either way. Left out of serialised specs when `None`, so configurations written before
    /// it existed read and compare the same.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub render: Option<RenderLook>,
}

impl Default for AntSpec {
    fn default() -> Self {
        AntSpec {
            torso_z: 2.0,
            size: Some(DataSize::default()),
            gym_extras: false,
            render: None,
        }
    }
}

impl AntSpec {
    /// Gym 0.26.2's `ant.xml` as shipped: torso at 0.75, default buffers, render elements.
    pub fn gym() -> Self {
        AntSpec {
            torso_z: 0.75,
            size: None,
            gym_extras: true,
            render: None,
        }
    }
}

/// One of gym's four Ant legs: body name, index, (upper, lower) geom names, the x/y signs of
/// its diagonal, and the ankle joint's (axis, range).
struct AntLeg {
    body: &'static str,
    k: usize,
    geoms: [&'static str; 2],
    signs: [f64; 2],
    ankle: [&'static str; 2],
}

impl AntLeg {
    fn new(
        body: &'static str,
        k: usize,
        geoms: [&'static str; 2],
        signs: [f64; 2],
        ankle: [&'static str; 2],
    ) -> Self {
        AntLeg {
            body,
            k,
            geoms,
            signs,
            ankle,
        }
    }
}

/// The names of gym's four Ant legs, in `ant.xml`'s body order (the order of [`AntLegs`]'s
/// arrays and of the hinge joints in `qpos`; the actuators run `hip_4, ankle_4, hip_1, …`).
pub const ANT_LEG_NAMES: [&str; 4] = [
    "front_left_leg",
    "front_right_leg",
    "back_leg",
    "right_back_leg",
];

/// Parameter names for error messages, naming the leg: `[upper, lower]` per leg.
const ANT_PARAMETER_NAMES: [[&str; 2]; 4] = [
    ["upper leg of front_left_leg", "lower leg of front_left_leg"],
    [
        "upper leg of front_right_leg",
        "lower leg of front_right_leg",
    ],
    ["upper leg of back_leg", "lower leg of back_leg"],
    ["upper leg of right_back_leg", "lower leg of right_back_leg"],
];

/// An Ant body leg by leg (our extension: the paper varies all four legs together). Each entry
/// is the x/y extent of a segment (its length is √2 times that), indexed in `ant.xml`'s body
/// order [`ANT_LEG_NAMES`]: front_left, front_right, back, right_back.
///
/// Leg `k`'s `upper[k]` sets its upper capsule `fromto="0 0 0 ±u ±u 0"` (`*_leg_geom`) and the
/// `pos="±u ±u 0"` of the body below it; `lower[k]` sets its lower capsule
/// `fromto="0 0 0 ±l ±l 0"` (`*_ankle_geom`). The hip sockets (`aux_*`, 0.2) and the torso are
/// gym's whatever the legs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AntLegs {
    /// Upper-leg x/y extent of each leg (m).
    pub upper: [f64; 4],
    /// Lower-leg x/y extent of each leg (m).
    pub lower: [f64; 4],
}

impl AntLegs {
    /// All four legs alike: the paper's two-parameter body (upper, lower).
    pub fn symmetric(upper: f64, lower: f64) -> Self {
        AntLegs {
            upper: [upper; 4],
            lower: [lower; 4],
        }
    }

    /// `Some((upper, lower))` when all four legs are alike, i.e. the body is a point of the
    /// paper's two-parameter space.
    pub fn as_symmetric(&self) -> Option<(f64, f64)> {
        let same = |a: &[f64; 4]| a.iter().all(|&x| x.to_bits() == a[0].to_bits());
        (same(&self.upper) && same(&self.lower)).then_some((self.upper[0], self.lower[0]))
    }

    /// Check every leg: [`Error::BadParameter`] naming the leg and the segment.
    ///
    /// # Errors
    /// A non-finite, non-positive or absurd (> [`MAX_PARAMETER`]) extent.
    pub fn check(&self) -> Result<(), Error> {
        for (k, names) in ANT_PARAMETER_NAMES.iter().enumerate() {
            check(ANT, names[0], self.upper[k], MAX_PARAMETER)?;
            check(ANT, names[1], self.lower[k], MAX_PARAMETER)?;
        }
        Ok(())
    }
}

impl std::fmt::Display for AntLegs {
    /// `(u, l)` for a symmetric body (as [`Morphology`] prints), else
    /// `upper [u1, u2, u3, u4] lower [l1, l2, l3, l4]`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.as_symmetric() {
            Some((u, l)) => write!(f, "({u}, {l})"),
            None => write!(f, "upper {:?} lower {:?}", self.upper, self.lower),
        }
    }
}

/// The Ant MJCF for upper-leg extent `m[0]` and lower-leg extent `m[1]` on all four legs (both
/// the x/y extent of the segment; its length is √2 times that). The default body is (0.2, 0.4).
/// The same text as [`ant_legs`] with [`AntLegs::symmetric`].
///
/// # Errors
/// [`Error::BadParameter`] for a non-finite, non-positive or absurd (> [`MAX_PARAMETER`])
/// parameter or spec value.
pub fn ant(m: Morphology, spec: &AntSpec) -> Result<String, Error> {
    ant_legs(&legs_of(m)?, spec)
}

/// The legs of a body of either of Ant's spaces: `paper` (upper, lower on all four legs) or
/// `per-leg` (upper, lower of each leg in [`ANT_LEG_NAMES`]'s order).
///
/// # Errors
/// [`Error::BadParameter`] for an impossible paper parameter; [`Error::BadBody`] for a body
/// of another space or size.
pub fn legs_of(m: Morphology) -> Result<AntLegs, Error> {
    match (m.space(), m.values()) {
        (0, &[u, l]) => {
            // The paper's parameter names first (a per-leg check would name the first leg).
            check(ANT, "upper leg", u, MAX_PARAMETER)?;
            check(ANT, "lower leg", l, MAX_PARAMETER)?;
            Ok(AntLegs::symmetric(u, l))
        }
        (1, v) if v.len() == 8 => Ok(AntLegs {
            upper: [v[0], v[2], v[4], v[6]],
            lower: [v[1], v[3], v[5], v[7]],
        }),
        _ => {
            m.check(ANT)?;
            Err(Error::BadBody(format!("ant cannot build the body {m:?}")))
        }
    }
}

/// The Ant MJCF with each leg's own upper and lower extents ([`AntLegs`]).
///
/// # Errors
/// [`Error::BadParameter`] for a non-finite, non-positive or absurd (> [`MAX_PARAMETER`]) leg
/// extent (the message names the leg) or spec value.
pub fn ant_legs(limbs: &AntLegs, spec: &AntSpec) -> Result<String, Error> {
    limbs.check()?;
    check(ANT, "torso start height", spec.torso_z, 100.0)?;
    check_size(ANT, &spec.size)?;
    check_look(ANT, &spec.render)?;
    let x = spec.gym_extras;
    let r = spec.render.as_ref();
    // Twice the reach from the torso's centre to the farthest leg tip.
    let reach = (0..4)
        .map(|k| 0.2 + limbs.upper[k] + limbs.lower[k])
        .fold(f64::NEG_INFINITY, f64::max);
    let extent = 2.0 * (0.25 + reach * std::f64::consts::SQRT_2 + 0.08);

    let legs = [
        AntLeg::new(
            "front_left_leg",
            1,
            ["left_leg_geom", "left_ankle_geom"],
            [1.0, 1.0],
            ["-1 1 0", "30 70"],
        ),
        AntLeg::new(
            "front_right_leg",
            2,
            ["right_leg_geom", "right_ankle_geom"],
            [-1.0, 1.0],
            ["1 1 0", "-70 -30"],
        ),
        AntLeg::new(
            "back_leg",
            3,
            ["back_leg_geom", "third_ankle_geom"],
            [-1.0, -1.0],
            ["-1 1 0", "-70 -30"],
        ),
        AntLeg::new(
            "right_back_leg",
            4,
            ["rightback_leg_geom", "fourth_ankle_geom"],
            [1.0, -1.0],
            ["1 1 0", "30 70"],
        ),
    ];
    let capsule = |from_to: [f64; 2], name: &str| {
        El::new("geom")
            .a("fromto", v(&[0.0, 0.0, 0.0, from_to[0], from_to[1], 0.0]))
            .a("name", name)
            .a("size", "0.08")
            .a("type", "capsule")
    };
    let mut torso = torso_body(spec.torso_z, "0 -3 0.3", x)
        .c(El::new("geom")
            .a("name", "torso_geom")
            .a("pos", "0 0 0")
            .a("size", "0.25")
            .a("type", "sphere"))
        .c(El::new("joint")
            .a("armature", "0")
            .a("damping", "0")
            .a("limited", "false")
            .a("margin", "0.01")
            .a("name", "root")
            .a("pos", "0 0 0")
            .a("type", "free"));
    for AntLeg {
        body,
        k,
        geoms: [upper_geom, lower_geom],
        signs: [sx, sy],
        ankle: [ankle_axis, ankle_range],
    } in legs
    {
        let aux = [0.2 * sx, 0.2 * sy];
        // Each leg from its own extents (k is gym's 1-based leg number).
        let (u, l) = (limbs.upper[k - 1], limbs.lower[k - 1]);
        let upper = [u * sx, u * sy];
        let lower = [l * sx, l * sy];
        let foot = El::new("body")
            .a("pos", v(&[upper[0], upper[1], 0.0]))
            .c(El::new("joint")
                .a("axis", ankle_axis)
                .a("name", format!("ankle_{k}"))
                .a("pos", "0 0 0")
                .a("range", ankle_range)
                .a("type", "hinge"))
            .c(capsule(lower, lower_geom));
        let hip = El::new("body")
            .a("name", format!("aux_{k}"))
            .a("pos", v(&[aux[0], aux[1], 0.0]))
            .c(El::new("joint")
                .a("axis", "0 0 1")
                .a("name", format!("hip_{k}"))
                .a("pos", "0 0 0")
                .a("range", "-30 30")
                .a("type", "hinge"))
            .c(capsule(upper, upper_geom))
            .c(foot);
        torso = torso.c(El::new("body")
            .a("name", body)
            .a("pos", "0 0 0")
            .c(capsule(aux, &format!("aux_{k}_geom")))
            .c(hip));
    }

    let mut geom_default = El::new("geom")
        .a("conaffinity", "0")
        .a("condim", "3")
        .a("density", "5.0")
        .a("friction", "1 0.5 0.5")
        .a("margin", "0.01");
    if x || r.is_some() {
        geom_default = geom_default.a("rgba", "0.8 0.6 0.4 1");
    }
    let mut actuator = El::new("actuator");
    for joint in [
        "hip_4", "ankle_4", "hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3",
    ] {
        actuator = actuator.c(El::new("motor")
            .a("ctrllimited", "true")
            .a("ctrlrange", "-1.0 1.0")
            .a("joint", joint)
            .a("gear", "150"));
    }
    let root = El::new("mujoco")
        .a("model", "ant")
        .c(El::new("compiler")
            .a("angle", "degree")
            .a("inertiafromgeom", "true"))
        .c(El::new("option")
            .a("integrator", "RK4")
            .a("timestep", "0.01"))
        .c_if(spec.size.is_some(), || {
            size_el(&spec.size.unwrap_or_default())
        })
        .c_if(x, || {
            El::new("custom").c(El::new("numeric")
                .a(
                    "data",
                    "0.0 0.0 0.55 1.0 0.0 0.0 0.0 0.0 1.0 0.0 -1.0 0.0 -1.0 0.0 1.0",
                )
                .a("name", "init_qpos"))
        })
        .c(El::new("default")
            .c(El::new("joint")
                .a("armature", "1")
                .a("damping", "1")
                .a("limited", "true"))
            .c(geom_default))
        .c_if(x, || gym_assets("1 1 1"));
    let root = c_render_head(root, r, extent)
        .c(El::new("worldbody")
            .c_if(x, gym_light)
            .c_if(r.is_some(), render_light)
            .c(floor(x, r.is_some()))
            .c(torso))
        .c(actuator);
    root.into_string()
}
