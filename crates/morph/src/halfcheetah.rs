//! The HalfCheetah body: gym 0.26.2's `half_cheetah.xml` with each leg segment's capsule
//! scaled along its own axis ([`CheetahLimbs`]: one factor per segment, 1 = gym's; the
//! paper-style two-parameter body scales both thighs by one factor and both shins by
//! another, gym's feet).
//!
//! Gym's segments are capsules placed by a centre `c`, a half-length `h` and a tilt `θ` about
//! y (`axisangle="0 1 0 θ"`, axis `u = (sin θ, 0, cos θ)`), their child body at `p`; the
//! capsule's near end (the one by the segment's joint) is `a = c − σ·h·u`, σ = ±1. A segment
//! scaled by `s` keeps its near end and its tilt and grows along its axis: half-length `s·h`,
//! centre `c + (s − 1)·σ·h·u`; its child moves with the far end, to `p + 2(s − 1)·σ·h·u`. So
//! every joint sits where gym's sits relative to the capsule ends around it (the links meet
//! as in gym's file, whatever the factors), and at `s = 1` every number is gym's, bit for bit.
//!
//! - Torso: gym's capsule from x = −0.5 to 0.5 and its head; the hips at its ends. It starts at
//!   `z = 0.7 + (d − d₀)`, `d` the depth of the body's lowest point below the torso at the
//!   start pose and `d₀` gym's (0.624, the back foot): the lowest point keeps gym's clearance
//!   of 7.6 cm above the floor. `rootz` has no `ref` (as gym), so `qpos[1]` starts at 0 for every body.
//! - Mass: gym's file fixes the total at 14 kg (`settotalmass`), which would make a
//!   long-legged cheetah's torso lighter; by default we use the density that gives gym's
//!   body its 14 kg ([`gym_density`]), so the mass grows with the limbs as for the other
//!   tasks ([`HalfCheetahSpec::total_mass`] writes gym's `settotalmass` instead).
//!
//! Everything else is gym's file: radii 0.046, each joint's stiffness, damping and range, the
//! default class (armature 0.1, damping 0.01, stiffness 8, `solimplimit`, `solreflimit`,
//! friction 0.4, `solimp`, `solref`, body geoms colliding with the floor only), gears 120, 90,
//! 60, 120, 60, 30, Euler with timestep 0.01.

use serde::{Deserialize, Serialize};

use registry::HALFCHEETAH;

use crate::mjcf::{
    c_render_head, check, check_look, check_size, floor, gym_assets, gym_light, planar_root,
    render_light, size_el, torso_body, v, DataSize, El, RenderLook, MAX_PARAMETER,
};
use crate::{Error, Morphology};

/// Gym's capsule radius (every geom).
const RADIUS: f64 = 0.046;
/// Gym's torso height at the start.
const GYM_TORSO_Z: f64 = 0.7;
/// Gym's total mass (kg, `settotalmass="14"`).
pub const GYM_TOTAL_MASS: f64 = 14.0;

/// One of gym's six leg segments as `half_cheetah.xml` writes it.
struct Segment {
    /// Body, joint, geom and motor name.
    name: &'static str,
    /// The joint's `damping`, `range` and `stiffness`, as gym writes them.
    damping: &'static str,
    range: &'static str,
    stiffness: &'static str,
    /// The capsule's tilt θ about y (rad), as gym writes it, and its value.
    tilt: &'static str,
    theta: f64,
    /// The capsule's centre and half-length.
    centre: [f64; 3],
    half: f64,
    /// gym's pink shins and feet (`rgba="0.9 0.6 0.6 1"`); the thighs take the default colour.
    pink: bool,
    /// The child body's position (`None` for a foot).
    child: Option<[f64; 3]>,
    /// The motor's gear.
    gear: &'static str,
}

/// The back leg's thigh, shin and foot, then the front leg's, as in gym's file.
const SEGMENTS: [Segment; 6] = [
    Segment {
        name: "bthigh",
        damping: "6",
        range: "-.52 1.05",
        stiffness: "240",
        tilt: "0 1 0 -3.8",
        theta: -3.8,
        centre: [0.1, 0.0, -0.13],
        half: 0.145,
        pink: false,
        child: Some([0.16, 0.0, -0.25]),
        gear: "120",
    },
    Segment {
        name: "bshin",
        damping: "4.5",
        range: "-.785 .785",
        stiffness: "180",
        tilt: "0 1 0 -2.03",
        theta: -2.03,
        centre: [-0.14, 0.0, -0.07],
        half: 0.15,
        pink: true,
        child: Some([-0.28, 0.0, -0.14]),
        gear: "90",
    },
    Segment {
        name: "bfoot",
        damping: "3",
        range: "-.4 .785",
        stiffness: "120",
        tilt: "0 1 0 -.27",
        theta: -0.27,
        centre: [0.03, 0.0, -0.097],
        half: 0.094,
        pink: true,
        child: None,
        gear: "60",
    },
    Segment {
        name: "fthigh",
        damping: "4.5",
        range: "-1 .7",
        stiffness: "180",
        tilt: "0 1 0 .52",
        theta: 0.52,
        centre: [-0.07, 0.0, -0.12],
        half: 0.133,
        pink: false,
        child: Some([-0.14, 0.0, -0.24]),
        gear: "120",
    },
    Segment {
        name: "fshin",
        damping: "3",
        range: "-1.2 .87",
        stiffness: "120",
        tilt: "0 1 0 -.6",
        theta: -0.6,
        centre: [0.065, 0.0, -0.09],
        half: 0.106,
        pink: true,
        child: Some([0.13, 0.0, -0.18]),
        gear: "60",
    },
    Segment {
        name: "ffoot",
        damping: "1.5",
        range: "-.5 .5",
        stiffness: "60",
        tilt: "0 1 0 -.6",
        theta: -0.6,
        centre: [0.045, 0.0, -0.07],
        half: 0.07,
        pink: true,
        child: None,
        gear: "30",
    },
];

/// The hips: the back and front thighs' bodies on the torso.
const HIPS: [[f64; 3]; 2] = [[-0.5, 0.0, 0.0], [0.5, 0.0, 0.0]];

/// Gym's head capsule: centre, half-length, tilt θ about y.
const HEAD: ([f64; 3], f64, f64) = ([0.6, 0.0, 0.1], 0.15, 0.87);

impl Segment {
    /// `σ·h·u`: from the capsule's centre to its far end (the one away from the joint).
    fn to_far_end(&self) -> [f64; 3] {
        let u = [self.theta.sin(), 0.0, self.theta.cos()];
        let plus = norm(add(self.centre, scale(u, self.half)));
        let minus = norm(add(self.centre, scale(u, -self.half)));
        let sigma = if plus >= minus { 1.0 } else { -1.0 };
        scale(u, sigma * self.half)
    }

    /// The capsule's centre, half-length and the child's position at scale `s`.
    fn scaled(&self, s: f64) -> ([f64; 3], f64, Option<[f64; 3]>) {
        let far = self.to_far_end();
        let centre = add(self.centre, scale(far, s - 1.0));
        let child = self.child.map(|p| add(p, scale(far, 2.0 * (s - 1.0))));
        (centre, s * self.half, child)
    }

    /// Volume of gym's capsule at scale `s`, as MuJoCo computes it (`π r² · 2h + 4/3 π r³`).
    fn volume(&self, s: f64) -> f64 {
        capsule_volume(s * self.half)
    }
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: [f64; 3], k: f64) -> [f64; 3] {
    [a[0] * k, a[1] * k, a[2] * k]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn capsule_volume(half: f64) -> f64 {
    std::f64::consts::PI * (RADIUS * RADIUS * 2.0 * half + 4.0 / 3.0 * RADIUS.powi(3))
}

/// The density (kg/m³) at which gym's body weighs gym's 14 kg: what `settotalmass` makes of
/// MuJoCo's default density for the default body.
pub fn gym_density() -> f64 {
    let torso = capsule_volume(0.5);
    let head = capsule_volume(HEAD.1);
    let legs: f64 = SEGMENTS.iter().map(|s| s.volume(1.0)).sum();
    GYM_TOTAL_MASS / (torso + head + legs)
}

/// Segment names for error messages, naming the body: back thigh, shin, foot, then the front's.
const PARAMETER_NAMES: [&str; 6] = [
    "bthigh scale (back thigh, body bthigh)",
    "bshin scale (back shin, body bshin)",
    "bfoot scale (back foot, body bfoot)",
    "fthigh scale (front thigh, body fthigh)",
    "fshin scale (front shin, body fshin)",
    "ffoot scale (front foot, body ffoot)",
];

/// A HalfCheetah body segment by segment: the factor each capsule's length is scaled by
/// against gym's (1 = gym's), `[thigh, shin, foot]` per leg, the back leg first as in gym's
/// file (bodies `bthigh, bshin, bfoot` and `fthigh, fshin, ffoot`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheetahLimbs {
    /// The back leg's thigh, shin and foot factors.
    pub back: [f64; 3],
    /// The front leg's thigh, shin and foot factors.
    pub front: [f64; 3],
}

impl CheetahLimbs {
    /// Gym's cheetah.
    pub const GYM: CheetahLimbs = CheetahLimbs {
        back: [1.0; 3],
        front: [1.0; 3],
    };

    /// Both thighs scaled by `thigh`, both shins by `shin`, gym's feet: the two-parameter body.
    pub fn symmetric(thigh: f64, shin: f64) -> Self {
        CheetahLimbs {
            back: [thigh, shin, 1.0],
            front: [thigh, shin, 1.0],
        }
    }

    /// `Some((thigh, shin))` when both legs share their thigh and their shin factor and the
    /// feet are gym's: a point of the two-parameter space.
    pub fn as_symmetric(&self) -> Option<(f64, f64)> {
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        let gym_feet = same(self.back[2], 1.0) && same(self.front[2], 1.0);
        (same(self.back[0], self.front[0]) && same(self.back[1], self.front[1]) && gym_feet)
            .then_some((self.back[0], self.back[1]))
    }

    /// The six factors in gym's order (bthigh, bshin, bfoot, fthigh, fshin, ffoot).
    pub fn factors(&self) -> [f64; 6] {
        let [a, b, c] = self.back;
        let [d, e, f] = self.front;
        [a, b, c, d, e, f]
    }

    /// Check every segment: [`Error::BadParameter`] naming it.
    ///
    /// # Errors
    /// A non-finite, non-positive or absurd (> [`MAX_PARAMETER`]) factor.
    pub fn check(&self) -> Result<(), Error> {
        for (s, name) in self.factors().into_iter().zip(PARAMETER_NAMES) {
            check(HALFCHEETAH, name, s, MAX_PARAMETER)?;
        }
        Ok(())
    }

    /// The lowest point of the body below the torso's centre at the start pose (every joint at
    /// 0), in metres: the deepest capsule end less its radius, torso and head included.
    pub fn depth(&self) -> f64 {
        let (hc, hh, ht) = HEAD;
        // The torso capsule, the head, then every segment.
        let lowest = self.placed_segments().fold(
            (-RADIUS).min(hc[2] - hh * ht.cos().abs() - RADIUS),
            |lowest, (seg, at, half)| lowest.min(at[2] - half * seg.theta.cos().abs() - RADIUS),
        );
        -lowest
    }

    /// Every segment at the start pose, back leg first: the segment, its centre in the torso's
    /// frame and its half-length, each scaled by its factor.
    fn placed_segments(&self) -> impl Iterator<Item = (&'static Segment, [f64; 3], f64)> {
        let factors = self.factors();
        HIPS.iter().enumerate().flat_map(move |(leg, hip)| {
            let mut origin = *hip;
            (3 * leg..3 * leg + 3).map(move |k| {
                let seg = &SEGMENTS[k];
                let (centre, half, child) = seg.scaled(factors[k]);
                let at = add(origin, centre);
                if let Some(p) = child {
                    origin = add(origin, p);
                }
                (seg, at, half)
            })
        })
    }

    /// The torso's start height: gym's 0.7, raised (or lowered) by how much deeper (or
    /// shallower) this body reaches than gym's, so its lowest point keeps gym's clearance.
    pub fn torso_z(&self) -> f64 {
        GYM_TORSO_Z + (self.depth() - CheetahLimbs::GYM.depth())
    }

    /// The height of the body standing at the start: the torso's height plus the head's top.
    pub fn standing_height(&self) -> f64 {
        let (hc, hh, ht) = HEAD;
        self.torso_z() + hc[2] + hh * ht.cos().abs() + RADIUS
    }

    /// The body's length from the back leg's rearmost point to the front of the head, at the
    /// start pose (m).
    pub fn length(&self) -> f64 {
        let (hc, hh, ht) = HEAD;
        let front = hc[0] + hh * ht.sin().abs() + RADIUS;
        let rear = self
            .placed_segments()
            .fold(-0.5 - RADIUS, |rear, (seg, at, half)| {
                rear.min(at[0] - half * seg.theta.sin().abs() - RADIUS)
            });
        front - rear
    }
}

impl std::fmt::Display for CheetahLimbs {
    /// `(t, s)` for a two-parameter body (as [`Morphology`] prints), else every segment.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.as_symmetric() {
            Some((t, s)) => write!(f, "({t}, {s})"),
            None => write!(f, "back {:?} front {:?}", self.back, self.front),
        }
    }
}

/// The limbs of a body of either of HalfCheetah's spaces: `paper` (thigh and shin factors on
/// both legs, gym's feet) or `per-segment` (bthigh, bshin, bfoot, fthigh, fshin, ffoot).
///
/// # Errors
/// [`Error::BadParameter`] for an impossible paper parameter; [`Error::BadBody`] for a body
/// of another space or size.
pub fn limbs_of(m: Morphology) -> Result<CheetahLimbs, Error> {
    match (m.space(), m.values()) {
        (0, &[t, s]) => {
            // The paper's parameter names first (a per-segment check would name the back leg).
            check(HALFCHEETAH, "thigh scale", t, MAX_PARAMETER)?;
            check(HALFCHEETAH, "shin scale", s, MAX_PARAMETER)?;
            Ok(CheetahLimbs::symmetric(t, s))
        }
        (1, &[a, b, c, d, e, f]) => Ok(CheetahLimbs {
            back: [a, b, c],
            front: [d, e, f],
        }),
        _ => {
            m.check(HALFCHEETAH)?;
            Err(Error::BadBody(format!(
                "halfcheetah cannot build the body {m:?}"
            )))
        }
    }
}

/// How the HalfCheetah MJCF is written, apart from the segment factors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HalfCheetahSpec {
    /// Every body's total mass in kg (MuJoCo's `settotalmass`, as gym's file: 14), or `None`
    /// (default): gym's density at the default body ([`gym_density`]), so that the default
    /// body weighs gym's 14 kg and a longer-legged one more.
    pub total_mass: Option<f64>,
    /// `<size njmax nconmax>`; `None` writes gym's `<size nstack="300000" nuser_geom="1"/>`.
    pub size: Option<DataSize>,
    /// Also write gym's render-only elements (textures, materials, colours, light, camera).
    pub gym_extras: bool,
    /// Also write the render look (offscreen size, floor, light, colours). Physics is the same
    /// either way. Left out of serialised specs when `None`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub render: Option<RenderLook>,
}

impl Default for HalfCheetahSpec {
    fn default() -> Self {
        HalfCheetahSpec {
            total_mass: None,
            size: Some(DataSize::default()),
            gym_extras: false,
            render: None,
        }
    }
}

impl HalfCheetahSpec {
    /// Gym 0.26.2's `half_cheetah.xml` as shipped: the total mass fixed at 14 kg, gym's
    /// `<size>`, render elements.
    pub fn gym() -> Self {
        HalfCheetahSpec {
            total_mass: Some(GYM_TOTAL_MASS),
            size: None,
            gym_extras: true,
            render: None,
        }
    }
}

/// The HalfCheetah MJCF for thigh factor `m[0]` and shin factor `m[1]` on both legs, with
/// gym's feet. The default body is (1, 1), gym's. The same text as [`halfcheetah_limbs`] with
/// [`CheetahLimbs::symmetric`].
///
/// # Errors
/// [`Error::BadParameter`] for a non-finite, non-positive or absurd (> [`MAX_PARAMETER`])
/// factor or spec value.
pub fn halfcheetah(m: Morphology, spec: &HalfCheetahSpec) -> Result<String, Error> {
    halfcheetah_limbs(&limbs_of(m)?, spec)
}

/// The HalfCheetah MJCF with each segment's own factor ([`CheetahLimbs`]).
///
/// # Errors
/// [`Error::BadParameter`] for a non-finite, non-positive or absurd (> [`MAX_PARAMETER`])
/// factor (the message names the segment) or spec value.
pub fn halfcheetah_limbs(limbs: &CheetahLimbs, spec: &HalfCheetahSpec) -> Result<String, Error> {
    limbs.check()?;
    if let Some(mass) = spec.total_mass {
        check(HALFCHEETAH, "total mass", mass, 1e6)?;
    }
    check_size(HALFCHEETAH, &spec.size)?;
    check_look(HALFCHEETAH, &spec.render)?;
    let x = spec.gym_extras;
    let r = spec.render.as_ref();
    let coloured = x || r.is_some();
    let torso_z = limbs.torso_z();
    let factors = limbs.factors();

    // Each leg from its foot up: a segment's body holds its joint, its capsule and its child.
    let leg = |first: usize| {
        let mut child: Option<El> = None;
        let mut positions = [[0.0; 3]; 3];
        // Body positions: the hip, then each parent's scaled child offset.
        positions[0] = HIPS[first / 3];
        for k in 0..2 {
            let (_, _, p) = SEGMENTS[first + k].scaled(factors[first + k]);
            positions[k + 1] = p.unwrap_or_default();
        }
        for k in (0..3).rev() {
            let seg = &SEGMENTS[first + k];
            let (centre, half, _) = seg.scaled(factors[first + k]);
            let mut geom = El::new("geom")
                .a("axisangle", seg.tilt)
                .a("name", seg.name)
                .a("pos", v(&centre));
            if seg.pink && coloured {
                geom = geom.a("rgba", "0.9 0.6 0.6 1");
            }
            let geom = geom.a("size", v(&[RADIUS, half])).a("type", "capsule");
            let mut body = El::new("body")
                .a("name", seg.name)
                .a("pos", v(&positions[k]))
                .c(El::new("joint")
                    .a("axis", "0 1 0")
                    .a("damping", seg.damping)
                    .a("name", seg.name)
                    .a("pos", "0 0 0")
                    .a("range", seg.range)
                    .a("stiffness", seg.stiffness)
                    .a("type", "hinge"))
                .c(geom);
            if let Some(c) = child.take() {
                body = body.c(c);
            }
            child = Some(body);
        }
        child.unwrap_or_else(|| El::new("body"))
    };

    let torso = planar_root(torso_body(torso_z, "0 -3 0.3", x), [0.0; 3], None)
        .c(El::new("geom")
            .a("fromto", "-.5 0 0 .5 0 0")
            .a("name", "torso")
            .a("size", v(&[RADIUS]))
            .a("type", "capsule"))
        .c(El::new("geom")
            .a("axisangle", "0 1 0 .87")
            .a("name", "head")
            .a("pos", v(&HEAD.0))
            .a("size", v(&[RADIUS, HEAD.1]))
            .a("type", "capsule"))
        .c(leg(0))
        .c(leg(3));

    let mut compiler = El::new("compiler")
        .a("angle", "radian")
        .a("inertiafromgeom", "true");
    if let Some(mass) = spec.total_mass {
        compiler = compiler.a("settotalmass", v(&[mass]));
    }
    let mut geom_default = El::new("geom")
        .a("conaffinity", "0")
        .a("condim", "3")
        .a("contype", "1");
    if spec.total_mass.is_none() {
        geom_default = geom_default.a("density", v(&[gym_density()]));
    }
    geom_default = geom_default.a("friction", ".4 .1 .1");
    if coloured {
        geom_default = geom_default.a("rgba", "0.8 0.6 .4 1");
    }
    let geom_default = geom_default
        .a("solimp", "0.0 0.8 0.01")
        .a("solref", "0.02 1");
    let size = match &spec.size {
        Some(s) => size_el(s),
        None => El::new("size").a("nstack", "300000").a("nuser_geom", "1"),
    };
    let mut actuator = El::new("actuator");
    for seg in &SEGMENTS {
        actuator = actuator.c(El::new("motor")
            .a("gear", seg.gear)
            .a("joint", seg.name)
            .a("name", seg.name));
    }
    let root = El::new("mujoco")
        .a("model", "cheetah")
        .c(compiler)
        .c(El::new("default")
            .c(El::new("joint")
                .a("armature", ".1")
                .a("damping", ".01")
                .a("limited", "true")
                .a("solimplimit", "0 .8 .03")
                .a("solreflimit", ".02 1")
                .a("stiffness", "8"))
            .c(geom_default)
            .c(El::new("motor")
                .a("ctrllimited", "true")
                .a("ctrlrange", "-1 1")))
        .c(size)
        .c(El::new("option")
            .a("gravity", "0 0 -9.81")
            .a("timestep", "0.01"))
        .c_if(x, || gym_assets("1 1 1"));
    let root = c_render_head(root, r, limbs.standing_height())
        .c(El::new("worldbody")
            .c_if(x, gym_light)
            .c_if(r.is_some(), render_light)
            .c(floor(x, r.is_some()))
            .c(torso))
        .c(actuator);
    root.into_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mjcf::testxml::{assert_look_keeps_the_body, close, parse, Node};
    use crate::GridSpec;
    use registry::GridPreset;

    /// A capsule of the parsed file: its ends (in its body's frame) and half-length.
    fn capsule(doc: &Node, name: &str) -> ([f64; 3], [f64; 3], f64) {
        let g = doc.named("geom", name);
        let c = g.nums("pos");
        let aa = g.nums("axisangle");
        assert_eq!(aa[..3], [0.0, 1.0, 0.0], "{name} tilts about y");
        let h = g.nums("size")[1];
        let u = [aa[3].sin(), 0.0, aa[3].cos()];
        let end = |k: f64| [c[0] + k * h * u[0], c[1], c[2] + k * h * u[2]];
        (end(1.0), end(-1.0), h)
    }

    fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
        norm(add(a, scale(b, -1.0)))
    }

    /// Gym's offsets, from gym's own body: for each segment the distance from its joint to the
    /// nearer end of its capsule, and from the far end to the child's joint.
    fn gym_offsets() -> [(f64, f64); 6] {
        let doc =
            parse(&halfcheetah_limbs(&CheetahLimbs::GYM, &HalfCheetahSpec::default()).unwrap());
        offsets(&doc)
    }

    fn offsets(doc: &Node) -> [(f64, f64); 6] {
        std::array::from_fn(|k| {
            let seg = &SEGMENTS[k];
            let body = doc.named("body", seg.name);
            // The joint is at the body's origin.
            assert!(close(&body.child("joint").nums("pos"), &[0.0; 3]));
            let (a, b, _) = capsule(doc, seg.name);
            let o = [0.0; 3];
            let (near, far) = if dist(a, o) < dist(b, o) {
                (a, b)
            } else {
                (b, a)
            };
            let child = match body.children.iter().find(|c| c.name == "body") {
                Some(c) => {
                    let p = c.nums("pos");
                    dist(far, [p[0], p[1], p[2]])
                }
                None => 0.0,
            };
            (dist(near, o), child)
        })
    }

    /// Every joint sits where gym's sits relative to the capsule ends around it, each capsule
    /// is gym's scaled by its factor, and the lowest point keeps gym's clearance.
    fn check_links(doc: &Node, limbs: &CheetahLimbs, what: &str) {
        let gym = gym_offsets();
        let mine = offsets(doc);
        for (k, seg) in SEGMENTS.iter().enumerate() {
            assert!(
                (mine[k].0 - gym[k].0).abs() < 1e-12 && (mine[k].1 - gym[k].1).abs() < 1e-12,
                "{what}: {} {:?} vs gym's {:?}",
                seg.name,
                mine[k],
                gym[k]
            );
            // Both offsets lie inside the capsules' end caps: the links meet.
            assert!(
                mine[k].0 < RADIUS && mine[k].1 < RADIUS,
                "{what}: {}",
                seg.name
            );
            let (_, _, h) = capsule(doc, seg.name);
            assert!((h - limbs.factors()[k] * seg.half).abs() < 1e-12, "{what}");
            assert_eq!(
                doc.named("geom", seg.name).attr("axisangle"),
                Some(seg.tilt)
            );
        }
        let torso_z = doc.named("body", "torso").nums("pos")[2];
        let clearance = torso_z - limbs.depth();
        let gym_clearance = GYM_TORSO_Z - CheetahLimbs::GYM.depth();
        assert!(
            (clearance - gym_clearance).abs() < 1e-12,
            "{what}: {clearance}"
        );
        assert!((gym_clearance - 0.0764).abs() < 1e-4, "{gym_clearance}");
    }

    #[test]
    fn links_meet_on_the_whole_global_grid() {
        let grid = GridSpec::new(HALFCHEETAH, GridPreset::Reference).global();
        assert_eq!(grid.len(), 324);
        for p in grid {
            let limbs = CheetahLimbs::symmetric(p.morph[0], p.morph[1]);
            let doc = parse(&halfcheetah(p.morph, &HalfCheetahSpec::default()).unwrap());
            check_links(&doc, &limbs, &format!("{p:?}"));
        }
    }

    #[test]
    fn links_meet_on_unequal_segments() {
        for n in 0..40 {
            let f = |k: usize| 0.5 + 0.1 * ((n * 7 + k * 5) % 23) as f64;
            let limbs = CheetahLimbs {
                back: [f(0), f(1), f(2)],
                front: [f(3), f(4), f(5)],
            };
            let doc = parse(&halfcheetah_limbs(&limbs, &HalfCheetahSpec::default()).unwrap());
            check_links(&doc, &limbs, &format!("{limbs}"));
            if n == 1 {
                // Checking against the wrong body fails: the check sees each segment.
                let wrong =
                    std::panic::catch_unwind(|| check_links(&doc, &CheetahLimbs::GYM, "gym"));
                assert!(wrong.is_err());
            }
        }
        // One long back foot: only its capsule and the torso's height change.
        let foot = CheetahLimbs {
            back: [1.0, 1.0, 2.0],
            ..CheetahLimbs::GYM
        };
        let a = halfcheetah_limbs(&CheetahLimbs::GYM, &HalfCheetahSpec::default()).unwrap();
        let b = halfcheetah_limbs(&foot, &HalfCheetahSpec::default()).unwrap();
        let diff: Vec<(&str, &str)> = a.lines().zip(b.lines()).filter(|(x, y)| x != y).collect();
        assert_eq!(diff.len(), 2, "{diff:?}");
        assert!(diff[0].1.contains("<body name=\"torso\""), "{diff:?}");
        assert!(diff[1].1.contains("name=\"bfoot\" pos=\""), "{diff:?}");
    }

    #[test]
    fn the_default_body_is_gyms_file() {
        let xml = halfcheetah(Morphology::new(1.0, 1.0), &HalfCheetahSpec::default()).unwrap();
        assert_eq!(
            xml,
            halfcheetah_limbs(&CheetahLimbs::GYM, &HalfCheetahSpec::default()).unwrap()
        );
        assert!(xml.starts_with("<mujoco model=\"cheetah\">\n  <compiler angle=\"radian\""));
        assert!(xml.contains("<size njmax=\"150\" nconmax=\"50\"/>"));
        assert!(xml.contains("<option gravity=\"0 0 -9.81\" timestep=\"0.01\"/>"));
        assert!(xml.contains("<body name=\"torso\" pos=\"0 0 0.7\">"));
        for line in [
            "<geom axisangle=\"0 1 0 -3.8\" name=\"bthigh\" pos=\"0.1 0 -0.13\" size=\"0.046 0.145\" type=\"capsule\"/>",
            "<body name=\"bshin\" pos=\"0.16 0 -0.25\">",
            "<body name=\"bfoot\" pos=\"-0.28 0 -0.14\">",
            "<geom axisangle=\"0 1 0 -.27\" name=\"bfoot\" pos=\"0.03 0 -0.097\" size=\"0.046 0.094\" type=\"capsule\"/>",
            "<body name=\"fshin\" pos=\"-0.14 0 -0.24\">",
            "<body name=\"ffoot\" pos=\"0.13 0 -0.18\">",
            "<geom axisangle=\"0 1 0 -.6\" name=\"ffoot\" pos=\"0.045 0 -0.07\" size=\"0.046 0.07\" type=\"capsule\"/>",
            "<joint axis=\"0 1 0\" damping=\"6\" name=\"bthigh\" pos=\"0 0 0\" range=\"-.52 1.05\" stiffness=\"240\" type=\"hinge\"/>",
            "<motor gear=\"30\" joint=\"ffoot\" name=\"ffoot\"/>",
        ] {
            assert!(xml.contains(line), "{line}");
        }
        assert!(xml.contains(&format!("density=\"{}\"", gym_density())));
        assert!(!xml.contains("settotalmass") && !xml.contains("texture") && !xml.contains("rgba"));
        let doc = parse(&xml);
        assert_eq!(doc.count("motor"), 6 + 1); // 6 actuators + the <default> one
        assert_eq!(doc.count("joint"), 9 + 1); // 3 root + 6 hinges + the <default> one
        assert_eq!(doc.named("joint", "rootz").attr("ref"), None);
        // gym's own file: its total mass, its <size>, its render elements.
        let gym = halfcheetah(Morphology::new(1.0, 1.0), &HalfCheetahSpec::gym()).unwrap();
        for part in [
            "settotalmass=\"14\"",
            "<size nstack=\"300000\" nuser_geom=\"1\"/>",
            "texture",
            "name=\"track\"",
            "rgba=\"0.9 0.6 0.6 1\"",
        ] {
            assert!(gym.contains(part), "{part}");
        }
        assert!(!gym.contains("density"));
        // gym's 14 kg over its capsules' 0.0212 m³: about 661 kg/m³.
        assert!((gym_density() - 660.885).abs() < 1e-3, "{}", gym_density());
        // The largest global-grid cheetah stands its torso higher.
        let big =
            parse(&halfcheetah(Morphology::new(2.7, 2.7), &HalfCheetahSpec::default()).unwrap());
        let z = big.named("body", "torso").nums("pos")[2];
        assert!(z > 1.2, "{z}");
        let look = HalfCheetahSpec {
            render: Some(RenderLook {
                width: 64,
                height: 48,
            }),
            ..HalfCheetahSpec::default()
        };
        let doc = parse(&halfcheetah(Morphology::new(1.0, 1.0), &look).unwrap());
        assert_look_keeps_the_body(&doc, &parse(&xml));
    }

    #[test]
    fn impossible_cheetahs_are_rejected() {
        for (a, b) in [
            (0.0, 1.0),
            (-1.0, 1.0),
            (1.0, f64::NAN),
            (f64::INFINITY, 1.0),
            (1.0, 10.5),
        ] {
            let m = Morphology::new(a, b);
            assert!(
                matches!(
                    halfcheetah(m, &HalfCheetahSpec::default()),
                    Err(Error::BadParameter {
                        task: "halfcheetah",
                        ..
                    })
                ),
                "{m}"
            );
        }
        let err = halfcheetah_limbs(
            &CheetahLimbs {
                front: [1.0, 1.0, 0.0],
                ..CheetahLimbs::GYM
            },
            &HalfCheetahSpec::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("ffoot scale (front foot, body ffoot) = 0"),
            "{err}"
        );
        for bad in [
            HalfCheetahSpec {
                total_mass: Some(0.0),
                ..HalfCheetahSpec::default()
            },
            HalfCheetahSpec {
                size: Some(DataSize {
                    njmax: 0,
                    nconmax: 50,
                }),
                ..HalfCheetahSpec::default()
            },
        ] {
            assert!(
                halfcheetah(Morphology::new(1.0, 1.0), &bad).is_err(),
                "{bad:?}"
            );
        }
        assert!(halfcheetah(Morphology::new(0.123, 3.7), &HalfCheetahSpec::default()).is_ok());
        let s: HalfCheetahSpec = serde_json::from_str("{}").unwrap();
        assert_eq!(s, HalfCheetahSpec::default());
        assert!(serde_json::from_str::<HalfCheetahSpec>("{\"legs\": 1}").is_err());
        let j = serde_json::to_string(&HalfCheetahSpec::gym()).unwrap();
        assert_eq!(
            serde_json::from_str::<HalfCheetahSpec>(&j).unwrap(),
            HalfCheetahSpec::gym()
        );
    }

    #[test]
    fn a_symmetric_point_of_the_per_segment_space_is_the_paper_body() {
        let paper = halfcheetah(Morphology::new(1.3, 2.1), &HalfCheetahSpec::default()).unwrap();
        let six = Morphology::in_space(1, &[1.3, 2.1, 1.0, 1.3, 2.1, 1.0]).unwrap();
        assert_eq!(
            halfcheetah(six, &HalfCheetahSpec::default()).unwrap(),
            paper
        );
        assert_eq!(limbs_of(six).unwrap().as_symmetric(), Some((1.3, 2.1)));
        assert!(limbs_of(Morphology::in_space(1, &[1.0; 3]).unwrap()).is_err());
    }
}
