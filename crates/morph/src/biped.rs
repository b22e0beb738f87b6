//! Box2D body specs of the BipedalWalker generated from leg width and height, the same for
//! both legs (the paper's bodies) or per leg ([`BipedLegs`]).
//!
//! The numbers follow gym 0.26.2 `bipedal_walker.py` (BipedalWalker-v3) and the authors'
//! `bipedal_walker_modified.py`: the morphology is the leg box size in pixels, `p1` = leg width
//! and `p2` = leg height, divided by [`SCALE`] = 30 px/m. Gym's default body is (8, 34) px.
//! Every length below is computed in `f64` with the same operation order as the Python source,
//! so after the cast to Box2D's `f32` the bodies are bit-identical to gym's.
//!
//! Grids (see [`crate::GridSpec`]): the `reference` preset (the authors' configs) starts at
//! (8, 34) px, the `paper` preset (the paper's text as it pairs the numbers: width from 22,
//! height from 5) at (22, 5) px, `paper-swapped` at (5, 22) px; all step (1, 2) px over
//! 18 × 18 cells, so widths span 8–25 / 22–39 / 5–22 px and heights 34–68 / 5–39 / 22–56 px.
//!
//! This module only describes; the `tasks` crate builds the bodies in Box2D.

use serde::{Deserialize, Serialize};

use crate::{Error, Morphology};

/// Pixels per metre.
pub const SCALE: f64 = 30.0;
/// Hull outline in pixels, body frame (gym `HULL_POLY`).
pub const HULL_POLY_PX: [[f64; 2]; 5] = [
    [-30.0, 9.0],
    [6.0, 9.0],
    [34.0, 1.0],
    [34.0, -8.0],
    [-30.0, -8.0],
];
/// Horizontal distance between terrain points: 14 px.
pub const TERRAIN_STEP: f64 = 14.0 / SCALE;
/// Number of terrain points (199 edges).
pub const TERRAIN_LENGTH: usize = 200;
/// Mean terrain height: `VIEWPORT_H / SCALE / 4` with `VIEWPORT_H` = 400.
pub const TERRAIN_HEIGHT: f64 = 400.0 / SCALE / 4.0;
/// Flat start pad, in terrain steps.
pub const TERRAIN_STARTPAD: usize = 20;
/// Finish zone length, in terrain steps.
pub const TERRAIN_GRASS: usize = 10;
/// Terrain friction.
pub const TERRAIN_FRICTION: f64 = 2.5;
/// Largest leg width or height accepted, in pixels (the grids stay below 70 px; far larger
/// legs make bodies that start inside or far above the ground and mean a typo).
pub const MAX_LEG_PX: f64 = 200.0;
/// Smallest leg width or height accepted, in pixels (the grids start at 5 px). Box2D needs
/// every box half-extent above its 0.005 m collision slop — the narrowest, the lower leg's
/// `0.8·w/SCALE/2`, is 0.0133 m at 1 px — and Box2D 2.4.1 aborts the process on a box whose
/// area is below `FLT_EPSILON`, so smaller legs are refused here.
pub const MIN_LEG_PX: f64 = 1.0;
/// Collision category of the terrain (the lidar sees only fixtures with this bit).
pub const GROUND_CATEGORY: u16 = 0x0001;
/// Collision category of every walker fixture.
pub const WALKER_CATEGORY: u16 = 0x0020;
/// Walker fixtures collide only with the ground.
pub const WALKER_MASK: u16 = 0x0001;

/// Where the hip joints sit on the hull.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HipAnchor {
    /// The authors' code: `LEG_DOWN = −LEG_W/SCALE` with `LEG_W` already in metres, i.e.
    /// `−w_px/900` m (−0.00889 m for w = 8): the hips sit near the hull's centre.
    #[default]
    Reference,
    /// gym 0.26.2: the constant `LEG_DOWN = −8/SCALE` = −0.2667 m.
    Gym,
}

impl std::str::FromStr for HipAnchor {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "reference" | "code" => Ok(HipAnchor::Reference),
            "gym" => Ok(HipAnchor::Gym),
            _ => Err(format!(
                "unknown hip anchor `{s}`: expected `reference` or `gym`"
            )),
        }
    }
}

/// Material and collision filter of a fixture.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FixtureSpec {
    /// Density (kg/m²).
    pub density: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Restitution.
    pub restitution: f64,
    /// Collision category bits.
    pub category_bits: u16,
    /// Collision mask bits.
    pub mask_bits: u16,
}

/// A revolute joint with motor and limits; anchors in the bodies' local frames (m). The limits are
/// relative to the reference angle, which pybox2d sets to the child's minus the parent's spawn
/// angle (±0.05 rad at the hips, 0 at the knees).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointSpec {
    /// Anchor on the parent (hull or upper leg).
    pub anchor_parent: [f64; 2],
    /// Anchor on the child (upper or lower leg).
    pub anchor_child: [f64; 2],
    /// Lower angle limit (rad).
    pub lower_angle: f64,
    /// Upper angle limit (rad).
    pub upper_angle: f64,
    /// Maximum motor torque at creation (N·m), `MOTORS_TORQUE` = 80.
    pub max_motor_torque: f64,
}

/// A BipedalWalker body leg by leg, in pixels (our extension: the paper varies both legs
/// together). Arrays are `[left, right]` = gym's creation order `for i in [-1, +1]`: the left
/// leg is gym's first (`legs[0..2]`, `joints[0..2]`, observation slots 4–8, drawn behind the
/// hull), the right leg its second (slots 9–13, drawn in front; the walker faces +x, so the
/// viewer sees its right side).
///
/// Leg `s`'s `width[s]` = w px sets its upper box `(w/SCALE/2, ·)`, its lower box
/// `(0.8·w/SCALE/2, ·)` and, under [`HipAnchor::Reference`], its own hip anchor
/// `LEG_DOWN = −w/SCALE/SCALE`; `height[s]` = h px sets both boxes' half-height `h/SCALE/2`, the
/// hip and knee anchors `(0, ±h/SCALE/2)` and the leg's spawn centres below its hip. The hull
/// spawns at `TERRAIN_HEIGHT + 2·max(h/SCALE)`: the longer leg decides the standing height, as
/// gym's `2·LEG_H` does for two equal legs, and the shorter one hangs above the pad.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BipedLegs {
    /// Leg widths `[left, right]` (px).
    pub width: [f64; 2],
    /// Leg heights `[left, right]` (px), each segment's.
    pub height: [f64; 2],
}

const BIPED_PARAMETER_NAMES: [[&str; 2]; 2] = [
    ["left leg width (px)", "right leg width (px)"],
    ["left leg height (px)", "right leg height (px)"],
];

impl BipedLegs {
    /// Both legs alike: the paper's two-parameter body (width, height).
    pub fn symmetric(width: f64, height: f64) -> Self {
        BipedLegs {
            width: [width; 2],
            height: [height; 2],
        }
    }

    /// `Some((width, height))` when both legs are alike, i.e. the body is a point of the
    /// paper's two-parameter space.
    pub fn as_symmetric(&self) -> Option<(f64, f64)> {
        let same = |a: &[f64; 2]| a[0].to_bits() == a[1].to_bits();
        (same(&self.width) && same(&self.height)).then_some((self.width[0], self.height[0]))
    }

    /// Check both legs: [`Error::BadParameter`] naming the leg.
    ///
    /// # Errors
    /// A non-finite width or height or one outside [`MIN_LEG_PX`]..=[`MAX_LEG_PX`].
    pub fn check(&self) -> Result<(), Error> {
        for (part, names) in [&self.width, &self.height]
            .into_iter()
            .zip(BIPED_PARAMETER_NAMES)
        {
            for s in 0..2 {
                check(names[s], part[s])?;
            }
        }
        Ok(())
    }
}

impl std::fmt::Display for BipedLegs {
    /// `(w, h)` for a two-parameter body (as [`Morphology`] prints), else both legs.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.as_symmetric() {
            Some((w, h)) => write!(f, "({w}, {h})"),
            None => write!(f, "width {:?} height {:?} px", self.width, self.height),
        }
    }
}

/// One leg: its box sizes, joints and spawn pose. Lengths in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegSpec {
    /// Side: −1 for the first (left) leg, +1 for the second (right) (gym's `for i in [-1, +1]`).
    pub side: f64,
    /// Upper leg width `LEG_W = w/SCALE`.
    pub leg_w: f64,
    /// Leg height `LEG_H = h/SCALE` (both segments).
    pub leg_h: f64,
    /// `LEG_DOWN`: this leg's hip anchor y on the hull (see [`HipAnchor`]).
    pub leg_down: f64,
    /// Upper leg box half-extents `(LEG_W/2, LEG_H/2)`.
    pub upper_half: [f64; 2],
    /// Lower leg box half-extents `(0.8·LEG_W/2, LEG_H/2)`.
    pub lower_half: [f64; 2],
    /// Upper leg centre at spawn.
    pub upper: [f64; 2],
    /// Lower leg centre at spawn.
    pub lower: [f64; 2],
    /// Both segments' spawn angle, `side · 0.05` rad.
    pub angle: f64,
    /// Initial hip motor speed (gym: `motorSpeed = i`).
    pub hip_motor_speed: f64,
    /// Initial knee motor speed (gym: 1).
    pub knee_motor_speed: f64,
    /// Hip: hull `(0, LEG_DOWN)` to upper leg `(0, LEG_H/2)`, limits [−0.8, 1.1].
    pub hip: JointSpec,
    /// Knee: upper leg `(0, −LEG_H/2)` to lower leg `(0, LEG_H/2)`, limits [−1.6, −0.1].
    pub knee: JointSpec,
}

/// The BipedalWalker's Box2D bodies for one body. Plain data; lengths in metres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BipedSpec {
    /// The legs it was made from (pixels).
    pub body: BipedLegs,
    /// Which hip anchor rule was used.
    pub hip_anchor: HipAnchor,
    /// Hull polygon (body frame): [`HULL_POLY_PX`] / SCALE.
    pub hull_vertices: [[f64; 2]; 5],
    /// Hull material: density 5, friction 0.1.
    pub hull_fixture: FixtureSpec,
    /// Leg material: density 1, Box2D's default friction 0.2.
    pub leg_fixture: FixtureSpec,
    /// Hull spawn position `(TERRAIN_STEP·TERRAIN_STARTPAD/2, TERRAIN_HEIGHT + 2·max LEG_H)`.
    pub hull_position: [f64; 2],
    /// The two legs `[left, right]`, in gym's creation order.
    pub legs: [LegSpec; 2],
}

fn check(name: &'static str, value: f64) -> Result<(), Error> {
    if value.is_finite() && (MIN_LEG_PX..=MAX_LEG_PX).contains(&value) {
        Ok(())
    } else {
        Err(Error::BadParameter {
            task: registry::BIPED.name(),
            name,
            value,
            reason: format!("must be a finite number of pixels in [{MIN_LEG_PX}, {MAX_LEG_PX}]"),
        })
    }
}

/// The legs of a body of either of BipedalWalker's spaces: `paper` (width, height of both
/// legs) or `left-right` (left width, height, then the right's), in px.
///
/// # Errors
/// [`Error::BadParameter`] for an impossible paper parameter; [`Error::BadBody`] for a body
/// of another space or size.
pub fn legs_of(m: Morphology) -> Result<BipedLegs, Error> {
    match (m.space(), m.values()) {
        (0, &[w, h]) => {
            check("leg width (px)", w)?;
            check("leg height (px)", h)?;
            Ok(BipedLegs::symmetric(w, h))
        }
        (1, &[lw, lh, rw, rh]) => Ok(BipedLegs {
            width: [lw, rw],
            height: [lh, rh],
        }),
        _ => {
            m.check(registry::BIPED)?;
            Err(Error::BadBody(format!("biped cannot build the body {m:?}")))
        }
    }
}

impl BipedSpec {
    /// The walker with both legs `m[0]` px wide and `m[1]` px high: [`BipedSpec::from_legs`]
    /// with [`BipedLegs::symmetric`].
    ///
    /// # Errors
    /// [`Error::BadParameter`] when a parameter is non-finite or outside
    /// [`MIN_LEG_PX`]..=[`MAX_LEG_PX`].
    pub fn new(m: Morphology, hip_anchor: HipAnchor) -> Result<Self, Error> {
        Self::from_legs(&legs_of(m)?, hip_anchor)
    }

    /// The walker with each leg's own width and height ([`BipedLegs`]). For two equal legs
    /// every number is gym's (the same operations in the same order).
    ///
    /// # Errors
    /// [`Error::BadParameter`] naming the leg whose width or height is non-finite or outside
    /// [`MIN_LEG_PX`]..=[`MAX_LEG_PX`].
    pub fn from_legs(body: &BipedLegs, hip_anchor: HipAnchor) -> Result<Self, Error> {
        body.check()?;
        let leg_w = body.width.map(|w| w / SCALE);
        let leg_h = body.height.map(|h| h / SCALE);
        let init_x = TERRAIN_STEP * TERRAIN_STARTPAD as f64 / 2.0;
        let init_y = TERRAIN_HEIGHT + 2.0 * leg_h[0].max(leg_h[1]);
        let walker = |density: f64, friction: f64| FixtureSpec {
            density,
            friction,
            restitution: 0.0,
            category_bits: WALKER_CATEGORY,
            mask_bits: WALKER_MASK,
        };
        let leg = |s: usize, side: f64| {
            let (leg_w, leg_h) = (leg_w[s], leg_h[s]);
            let leg_down = match hip_anchor {
                HipAnchor::Reference => -leg_w / SCALE,
                HipAnchor::Gym => -8.0 / SCALE,
            };
            LegSpec {
                side,
                leg_w,
                leg_h,
                leg_down,
                upper_half: [leg_w / 2.0, leg_h / 2.0],
                lower_half: [0.8 * leg_w / 2.0, leg_h / 2.0],
                upper: [init_x, init_y - leg_h / 2.0 - leg_down],
                lower: [init_x, init_y - leg_h * 3.0 / 2.0 - leg_down],
                angle: side * 0.05,
                hip_motor_speed: side,
                knee_motor_speed: 1.0,
                hip: JointSpec {
                    anchor_parent: [0.0, leg_down],
                    anchor_child: [0.0, leg_h / 2.0],
                    lower_angle: -0.8,
                    upper_angle: 1.1,
                    max_motor_torque: 80.0,
                },
                knee: JointSpec {
                    anchor_parent: [0.0, -leg_h / 2.0],
                    anchor_child: [0.0, leg_h / 2.0],
                    lower_angle: -1.6,
                    upper_angle: -0.1,
                    max_motor_torque: 80.0,
                },
            }
        };
        Ok(BipedSpec {
            body: *body,
            hip_anchor,
            hull_vertices: HULL_POLY_PX.map(|[x, y]| [x / SCALE, y / SCALE]),
            hull_fixture: walker(5.0, 0.1),
            leg_fixture: walker(1.0, 0.2),
            hull_position: [init_x, init_y],
            legs: [leg(0, -1.0), leg(1, 1.0)],
        })
    }

    /// The lowest foot of the spawned walker above [`TERRAIN_HEIGHT`] (m), ignoring the small
    /// spawn tilt: `−LEG_DOWN` for two equal legs (positive: the feet spawn above the start
    /// pad).
    pub fn foot_clearance(&self) -> f64 {
        self.legs
            .iter()
            .map(|l| l.lower[1] - l.lower_half[1] - TERRAIN_HEIGHT)
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gym_default_body_matches_gym_constants() {
        let s = BipedSpec::new(Morphology::new(8.0, 34.0), HipAnchor::Gym).unwrap();
        assert_eq!(s.legs[0].leg_w, 8.0 / 30.0);
        assert_eq!(s.legs[0].leg_h, 34.0 / 30.0);
        assert_eq!(s.legs[0].leg_down, -8.0 / 30.0);
        assert_eq!(
            s.hull_position,
            [
                14.0 / 30.0 * 20.0 / 2.0,
                400.0 / 30.0 / 4.0 + 2.0 * 34.0 / 30.0
            ]
        );
        assert_eq!(s.hull_vertices[2], [34.0 / 30.0, 1.0 / 30.0]);
        assert_eq!(
            s.legs[0].lower_half,
            [0.8 * (8.0 / 30.0) / 2.0, 17.0 / 30.0]
        );
        assert_eq!(s.legs[0].hip.anchor_parent, [0.0, -8.0 / 30.0]);
        assert_eq!(
            (s.legs[0].hip.lower_angle, s.legs[0].hip.upper_angle),
            (-0.8, 1.1)
        );
        assert_eq!(
            (s.legs[0].knee.lower_angle, s.legs[0].knee.upper_angle),
            (-1.6, -0.1)
        );
        assert_eq!(s.legs[0].angle, -0.05);
        assert!((s.foot_clearance() - 8.0 / 30.0).abs() < 1e-12);
    }

    #[test]
    fn reference_hip_anchor_is_the_authors_quirk() {
        let r = BipedSpec::new(Morphology::new(8.0, 34.0), HipAnchor::Reference).unwrap();
        let g = BipedSpec::new(Morphology::new(8.0, 34.0), HipAnchor::Gym).unwrap();
        assert_eq!(r.legs[0].leg_down, -(8.0 / 30.0) / 30.0);
        assert!((r.legs[0].leg_down + 8.0 / 900.0).abs() < 1e-15);
        // Only the hip anchor and the leg spawn heights change.
        assert_eq!(r.legs[0].upper_half, g.legs[0].upper_half);
        assert_eq!(r.hull_position, g.hull_position);
        assert!(
            (r.legs[0].upper[1] - g.legs[0].upper[1] - (g.legs[0].leg_down - r.legs[0].leg_down))
                .abs()
                < 1e-12
        );
        let w20 = BipedSpec::new(Morphology::new(20.0, 34.0), HipAnchor::Reference).unwrap();
        assert!((w20.legs[0].leg_down + 20.0 / 900.0).abs() < 1e-15);
    }

    #[test]
    fn impossible_legs_are_rejected() {
        for (w, h) in [
            (0.0, 34.0),
            (-1.0, 34.0),
            (8.0, f64::NAN),
            (f64::INFINITY, 34.0),
            (8.0, 201.0),
            (0.01, 0.01),
            (0.99, 34.0),
            (8.0, 0.5),
        ] {
            let e = BipedSpec::new(Morphology::new(w, h), HipAnchor::Reference);
            assert!(
                matches!(e, Err(Error::BadParameter { task: "biped", .. })),
                "({w}, {h})"
            );
        }
        assert!(BipedSpec::new(Morphology::new(200.0, 200.0), HipAnchor::Gym).is_ok());
        assert!(BipedSpec::new(Morphology::new(1.0, 1.0), HipAnchor::Gym).is_ok());
        let e = BipedSpec::new(Morphology::new(0.01, 0.01), HipAnchor::Reference).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("leg width") && msg.contains("[1, 200]"),
            "{msg}"
        );
    }

    #[test]
    fn spec_round_trips_through_json() {
        let s = BipedSpec::new(Morphology::new(13.0, 50.0), HipAnchor::Reference).unwrap();
        let j = serde_json::to_string(&s).unwrap();
        assert_eq!(serde_json::from_str::<BipedSpec>(&j).unwrap(), s);
    }
}
