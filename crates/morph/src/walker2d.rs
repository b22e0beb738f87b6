//! The Walker2d body: gym 0.26.2's `walker2d.xml` in local coordinates (MuJoCo ≥ 2.3.4 rejects
//! gym's global ones) with each leg's thigh half-length `t`, leg half-length `l` and foot
//! half-length `f` ([`WalkerLimbs`]; the paper's two-parameter body has both legs alike and
//! gym's f = 0.1) placed as in the authors' files (reference report §4.4): thigh geom
//! `size="0.05 t" pos="0 0 -t"`, leg body `pos="0 0 -(2t+l)"`, knee joint `pos="0 0 l"`, leg
//! geom `size="0.04 l"`, foot body `pos="2f 0 -(l+0.1)"`, torso
//! `z = 1.25 + 2(t−0.225) + 2(l−0.25)` of the longer leg (its foot stays 0.04 above the floor),
//! `rootz ref="1.25"` kept so that qpos z is relative to the start.

use serde::{Deserialize, Serialize};

use registry::WALKER2D;

use crate::mjcf::{
    c_render_head, check, check_look, check_size, floor, gym_assets, gym_light, planar_root,
    render_light, size_el, torso_body, v, DataSize, El, RenderLook, MAX_PARAMETER,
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

/// Gym's foot half-length (m): `walker2d.xml`'s foot capsules run 0.2 forward from the ankle.
/// The paper's two-parameter bodies keep it.
pub const GYM_FOOT_HALF_LENGTH: f64 = 0.1;

/// Parameter names for error messages, naming the limb: `[right, left]` per part.
const WALKER_PARAMETER_NAMES: [[&str; 2]; 3] = [
    [
        "thigh half-length of the right leg (body thigh)",
        "thigh half-length of the left leg (body thigh_left)",
    ],
    [
        "leg half-length of the right leg (body leg)",
        "leg half-length of the left leg (body leg_left)",
    ],
    [
        "foot half-length of the right leg (body foot)",
        "foot half-length of the left leg (body foot_left)",
    ],
];

/// A Walker2d body limb by limb (our extension: the paper varies both legs together), each
/// array `[right, left]` as in `walker2d.xml` (bodies `thigh, leg, foot` and
/// `thigh_left, leg_left, foot_left`). All lengths are half-lengths in metres.
///
/// - `thigh[s]` = t: thigh geom `size="0.05 t" pos="0 0 -t"`, and with it the leg body's
///   `pos="0 0 -(2t+l)"`.
/// - `leg[s]` = l: leg geom `size="0.04 l"`, knee joint `pos="0 0 l"`, leg body
///   `pos="0 0 -(2t+l)"`, foot body `pos="2f 0 -(l+0.1)"`.
/// - `foot[s]` = f: foot geom `fromto="-2f 0 0.1 0 0 0.1"` (from the ankle 2f forward), foot
///   body `pos="2f 0 -(l+0.1)"`, ankle joint `pos="-2f 0 0.1"`. Gym's f is
///   [`GYM_FOOT_HALF_LENGTH`].
///
/// **Standing height.** Each leg alone would put the torso at
/// `z_s = 1.25 + 2(t_s−0.225) + 2(l_s−0.25)` (its foot 0.04 above the floor, gym's clearance);
/// the torso starts at the larger `z_s`: the longer leg stands at gym's clearance and the
/// shorter one hangs above the floor by the difference. `rootz ref="1.25"` is kept, so
/// `qpos[1]` starts at 1.25 for every body.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WalkerLimbs {
    /// Thigh half-lengths `[right, left]` (m).
    pub thigh: [f64; 2],
    /// Leg (shin) half-lengths `[right, left]` (m).
    pub leg: [f64; 2],
    /// Foot half-lengths `[right, left]` (m).
    pub foot: [f64; 2],
}

impl WalkerLimbs {
    /// Both legs alike with gym's feet: the paper's two-parameter body (thigh, leg).
    pub fn symmetric(thigh: f64, leg: f64) -> Self {
        WalkerLimbs {
            thigh: [thigh; 2],
            leg: [leg; 2],
            foot: [GYM_FOOT_HALF_LENGTH; 2],
        }
    }

    /// `Some((thigh, leg))` when both legs are alike and the feet are gym's, i.e. the body is
    /// a point of the paper's two-parameter space.
    pub fn as_symmetric(&self) -> Option<(f64, f64)> {
        let same = |a: &[f64; 2]| a[0].to_bits() == a[1].to_bits();
        let gym_feet = self
            .foot
            .iter()
            .all(|f| f.to_bits() == GYM_FOOT_HALF_LENGTH.to_bits());
        (same(&self.thigh) && same(&self.leg) && gym_feet).then_some((self.thigh[0], self.leg[0]))
    }

    /// The torso height of leg `s` alone: `1.25 + 2(t−0.225) + 2(l−0.25)`.
    fn standing_z(&self, s: usize) -> f64 {
        1.25 + 2.0 * (self.thigh[s] - 0.225) + 2.0 * (self.leg[s] - 0.25)
    }

    /// The torso's start height: the larger of the two legs' (see the type's docs).
    pub fn torso_z(&self) -> f64 {
        self.standing_z(0).max(self.standing_z(1))
    }

    /// Check every limb: [`Error::BadParameter`] naming the limb.
    ///
    /// # Errors
    /// A non-finite, non-positive or absurd (> [`MAX_PARAMETER`]) half-length.
    pub fn check(&self) -> Result<(), Error> {
        for (part, names) in [&self.thigh, &self.leg, &self.foot]
            .into_iter()
            .zip(WALKER_PARAMETER_NAMES)
        {
            for s in 0..2 {
                check(WALKER2D, names[s], part[s], MAX_PARAMETER)?;
            }
        }
        Ok(())
    }
}

impl std::fmt::Display for WalkerLimbs {
    /// `(t, l)` for a two-parameter body (as [`Morphology`] prints), else every limb.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.as_symmetric() {
            Some((t, l)) => write!(f, "({t}, {l})"),
            None => write!(
                f,
                "thigh {:?} leg {:?} foot {:?}",
                self.thigh, self.leg, self.foot
            ),
        }
    }
}

/// The Walker2d MJCF for thigh half-length `m[0]` and leg (shin) half-length `m[1]` on both
/// legs, with gym's feet. The default body is (0.225, 0.25), gym's thigh 0.45 and shin 0.5
/// long. The same text as [`walker2d_limbs`] with [`WalkerLimbs::symmetric`].
///
/// # Errors
/// [`Error::BadParameter`] for a non-finite, non-positive or absurd (> [`MAX_PARAMETER`])
/// parameter or spec value.
pub fn walker2d(m: Morphology, spec: &WalkerSpec) -> Result<String, Error> {
    walker2d_limbs(&limbs_of(m)?, spec)
}

/// The limbs of a body of either of Walker2d's spaces: `paper` (thigh, leg on both legs, gym's
/// feet) or `left-right` (right thigh, leg, foot, then the left's).
///
/// # Errors
/// [`Error::BadParameter`] for an impossible paper parameter; [`Error::BadBody`] for a body
/// of another space or size.
pub fn limbs_of(m: Morphology) -> Result<WalkerLimbs, Error> {
    match (m.space(), m.values()) {
        (0, &[t, l]) => {
            // The paper's parameter names first (a per-limb check would name the right leg).
            check(WALKER2D, "thigh half-length", t, MAX_PARAMETER)?;
            check(WALKER2D, "leg half-length", l, MAX_PARAMETER)?;
            Ok(WalkerLimbs::symmetric(t, l))
        }
        (1, &[rt, rl, rf, lt, ll, lf]) => Ok(WalkerLimbs {
            thigh: [rt, lt],
            leg: [rl, ll],
            foot: [rf, lf],
        }),
        _ => {
            m.check(WALKER2D)?;
            Err(Error::BadBody(format!(
                "walker2d cannot build the body {m:?}"
            )))
        }
    }
}

/// The Walker2d MJCF with each leg's own thigh, leg and foot half-lengths ([`WalkerLimbs`]);
/// the torso starts at the longer leg's standing height.
///
/// # Errors
/// [`Error::BadParameter`] for a non-finite, non-positive or absurd (> [`MAX_PARAMETER`])
/// half-length (the message names the limb) or spec value.
pub fn walker2d_limbs(limbs: &WalkerLimbs, spec: &WalkerSpec) -> Result<String, Error> {
    limbs.check()?;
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
    let torso_z = limbs.torso_z();
    // The standing height, torso top to floor.
    let extent = torso_z + 0.2;

    let leg = |side: usize, suffix: &str, foot_friction: f64, rgba: Option<&str>| {
        let (t, l, f) = (limbs.thigh[side], limbs.leg[side], limbs.foot[side]);
        let named = |part: &str| format!("{part}{suffix}");
        let colour = |g: El| match rgba {
            Some(c) if x || r.is_some() => g.a("rgba", c),
            _ => g,
        };
        let foot = El::new("body")
            .a("name", named("foot"))
            .a("pos", v(&[2.0 * f, 0.0, -(l + 0.1)]))
            .c(El::new("joint")
                .a("axis", "0 -1 0")
                .a("name", format!("{}_joint", named("foot")))
                .a("pos", v(&[-2.0 * f, 0.0, 0.1]))
                .a("range", "-45 45")
                .a("type", "hinge"))
            .c(colour(
                El::new("geom")
                    .a("friction", v(&[foot_friction]))
                    .a("fromto", v(&[-2.0 * f, 0.0, 0.1, 0.0, 0.0, 0.1]))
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
    .c(leg(0, "", 0.9, None))
    .c(leg(1, "_left", spec.left_foot_friction, Some(".7 .3 .6 1")));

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
