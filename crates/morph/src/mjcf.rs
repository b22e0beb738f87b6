//! MJCF text for the MuJoCo bodies generated from their limb parameters (the paper's two, or
//! one set per limb): the shared writer (a typed element tree written with quick-xml, the
//! number format, parameter checks, buffer sizes, gym's planar root, gym's render-only blocks
//! and the render look) and, re-exported here, the bodies, each in its own file (`ant.rs`,
//! `walker2d.rs`, …), whose module docs say how it places the limbs.
//!
//! The generators rebuild gym 0.26.2's files (for Ant and Walker2d the files the authors
//! started from) with the limb segments following the morphology. Any positive parameter
//! works, not only the authors' 18×18 files.
//!
//! By default the render-only parts of gym's files (textures, materials, colours, light,
//! camera, the unused `init_qpos` numeric) are left out and a `<size>` element shrinks MuJoCo's
//! per-state buffers; neither changes a trajectory (tested bit-for-bit in
//! `crates/tasks/tests/mujoco.rs`). [`AntSpec::gym_extras`] / [`DataSize`] switch them back.
//! [`RenderLook`] (`AntSpec::render`, `WalkerSpec::render`) adds what offscreen pictures need
//! instead: the offscreen buffer size, a tiled floor, a light and body colours (physics again
//! unchanged, tested bit-for-bit in `crates/render/tests/`).
//!
//! This module only writes text; compiling it is the `tasks` crate's job.

use std::fmt::Write as _;

use quick_xml::events::{BytesEnd, BytesStart, Event};
use quick_xml::Writer;
use serde::{Deserialize, Serialize};

use registry::Task;

use crate::Error;

/// Largest leg parameter accepted (metres); the global grids end at 2.1 (Ant) and 1.1 (Walker).
pub const MAX_PARAMETER: f64 = 10.0;

/// MuJoCo's per-state buffer sizes (`<size njmax nconmax>`).
///
/// Both bodies touch only the floor (every body geom has `conaffinity="0"`), and a
/// capsule–plane pair makes at most 2 contacts, so Ant has at most 1 + 12·2 = 25 contacts and
/// Walker2d 7·2 = 14; with 4 pyramid rows per contact plus the joint limits that is at most
/// 108 (Ant) and 62 (Walker2d) constraint rows. The defaults therefore never overflow, and they
/// make a state about 0.4 MB instead of 3.3 MB, so a reset costs about 8 µs instead of 100 µs
/// (native.md §1, §3). Overflow would not be silent anyway: MuJoCo counts a warning and the
/// environments report the step as unstable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DataSize {
    /// Maximum number of constraint rows (MuJoCo 2.2.2's default: 500).
    pub njmax: u32,
    /// Maximum number of contacts (MuJoCo 2.2.2's default: 100).
    pub nconmax: u32,
}

impl Default for DataSize {
    fn default() -> Self {
        DataSize {
            njmax: 150,
            nconmax: 50,
        }
    }
}

/// Render-only additions for offscreen pictures (what the `render` crate compiles): the
/// offscreen buffer size (`<visual><global offwidth offheight>`), a headlight and a directional
/// light, a checkered floor 1 km wide, gym's body colours. None of it reaches the
/// physics: no body, joint, geom or option changes, only visual attributes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RenderLook {
    /// Offscreen buffer width (pixels): at least the widest picture rendered from the model.
    pub width: u32,
    /// Offscreen buffer height (pixels).
    pub height: u32,
}

/// `<visual>`: the offscreen size and a brighter headlight than MuJoCo's default.
pub(crate) fn render_visual(look: &RenderLook) -> El {
    El::new("visual")
        .c(El::new("global")
            .a("offwidth", look.width.to_string())
            .a("offheight", look.height.to_string()))
        .c(El::new("headlight")
            .a("ambient", "0.35 0.35 0.35")
            .a("diffuse", "0.5 0.5 0.5")
            .a("specular", "0.1 0.1 0.1"))
        .c(El::new("rgba")
            .a("haze", "0.55 0.7 0.85 1")
            .a("fog", "0.55 0.7 0.85 1"))
}

/// The skybox, the floor's checker texture and its material (the skybox and the reflection are
/// drawn only when the renderer turns them on; both are off by default: costly).
pub(crate) fn render_assets() -> El {
    El::new("asset")
        .c(El::new("texture")
            .a("builtin", "gradient")
            .a("height", "256")
            .a("rgb1", "0.6 0.75 0.9")
            .a("rgb2", "0.15 0.2 0.3")
            .a("type", "skybox")
            .a("width", "256"))
        .c(El::new("texture")
            .a("builtin", "checker")
            .a("height", "256")
            .a("mark", "edge")
            .a("markrgb", "0.6 0.65 0.7")
            .a("name", "render_grid")
            .a("rgb1", "0.45 0.5 0.55")
            .a("rgb2", "0.35 0.4 0.45")
            .a("type", "2d")
            .a("width", "256"))
        .c(El::new("material")
            .a("name", "render_floor")
            .a("reflectance", "0.2")
            .a("texrepeat", "1 1")
            .a("texture", "render_grid")
            .a("texuniform", "true"))
}

pub(crate) fn render_light() -> El {
    // Casts a shadow only when the renderer turns shadows on (off by default: costly).
    El::new("light")
        .a("castshadow", "true")
        .a("diffuse", "0.6 0.6 0.6")
        .a("dir", "0 0.3 -1")
        .a("directional", "true")
        .a("name", "render_light")
        .a("pos", "0 0 10")
        .a("specular", "0.2 0.2 0.2")
}

/// One XML element of the body tree.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct El {
    name: &'static str,
    attrs: Vec<(&'static str, String)>,
    children: Vec<El>,
}

impl El {
    pub(crate) fn new(name: &'static str) -> Self {
        El {
            name,
            attrs: Vec::new(),
            children: Vec::new(),
        }
    }
    pub(crate) fn a(mut self, key: &'static str, value: impl Into<String>) -> Self {
        self.attrs.push((key, value.into()));
        self
    }
    pub(crate) fn c(mut self, child: El) -> Self {
        self.children.push(child);
        self
    }
    pub(crate) fn c_if(self, cond: bool, child: impl FnOnce() -> El) -> Self {
        if cond {
            self.c(child())
        } else {
            self
        }
    }
    pub(crate) fn write(&self, w: &mut Writer<Vec<u8>>) -> Result<(), Error> {
        let mut start = BytesStart::new(self.name);
        for (k, v) in &self.attrs {
            start.push_attribute((*k, v.as_str()));
        }
        let xml = |e: quick_xml::Error| Error::Xml(e.to_string());
        if self.children.is_empty() {
            w.write_event(Event::Empty(start)).map_err(xml)?;
        } else {
            w.write_event(Event::Start(start)).map_err(xml)?;
            for c in &self.children {
                c.write(w)?;
            }
            w.write_event(Event::End(BytesEnd::new(self.name)))
                .map_err(xml)?;
        }
        Ok(())
    }
    pub(crate) fn into_string(self) -> Result<String, Error> {
        let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
        self.write(&mut w)?;
        let mut s = String::from_utf8(w.into_inner()).map_err(|e| Error::Xml(e.to_string()))?;
        s.push('\n');
        Ok(s)
    }
}

/// Numbers as MJCF text: shortest round-trip decimal, space separated.
pub(crate) fn v(values: &[f64]) -> String {
    let mut s = String::new();
    for (i, x) in values.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        // Writing to a String cannot fail.
        let _ = write!(s, "{}", x + 0.0); // + 0.0 turns -0 into 0
    }
    s
}

/// Reject parameters no body can have.
pub(crate) fn check(task: Task, name: &'static str, value: f64, max: f64) -> Result<(), Error> {
    if value.is_finite() && value > 0.0 && value <= max {
        Ok(())
    } else {
        Err(Error::BadParameter {
            task: task.name(),
            name,
            value,
            reason: format!("must be a finite number in (0, {max}]"),
        })
    }
}

pub(crate) fn size_el(size: &DataSize) -> El {
    El::new("size")
        .a("njmax", size.njmax.to_string())
        .a("nconmax", size.nconmax.to_string())
}

/// The widest and tallest picture a model is rendered at (its offscreen buffer).
pub const MAX_RENDER_PIXELS: u32 = 16_384;

pub(crate) fn check_look(task: Task, look: &Option<RenderLook>) -> Result<(), Error> {
    if let Some(l) = look {
        for (name, value) in [("width", l.width), ("height", l.height)] {
            if value == 0 || value > MAX_RENDER_PIXELS {
                return Err(Error::BadRenderSize(format!(
                    "cannot render {task} at {}×{} pixels: the {name} must be 1 to \
                     {MAX_RENDER_PIXELS} pixels; give a smaller --width or --height",
                    l.width, l.height
                )));
            }
        }
    }
    Ok(())
}

pub(crate) fn check_size(task: Task, size: &Option<DataSize>) -> Result<(), Error> {
    if let Some(s) = size {
        for (name, value) in [("njmax", s.njmax), ("nconmax", s.nconmax)] {
            if value == 0 || value > 1_000_000 {
                return Err(Error::BadParameter {
                    task: task.name(),
                    name,
                    value: f64::from(value),
                    reason: "must be in 1..=1000000".into(),
                });
            }
        }
    }
    Ok(())
}

/// Gym's texture/material block (render-only).
pub(crate) fn gym_assets(skybox_rgb1: &str) -> El {
    El::new("asset")
        .c(El::new("texture")
            .a("builtin", "gradient")
            .a("height", "100")
            .a("rgb1", skybox_rgb1)
            .a("rgb2", "0 0 0")
            .a("type", "skybox")
            .a("width", "100"))
        .c(El::new("texture")
            .a("builtin", "flat")
            .a("height", "1278")
            .a("mark", "cross")
            .a("markrgb", "1 1 1")
            .a("name", "texgeom")
            .a("random", "0.01")
            .a("rgb1", "0.8 0.6 0.4")
            .a("rgb2", "0.8 0.6 0.4")
            .a("type", "cube")
            .a("width", "127"))
        .c(El::new("texture")
            .a("builtin", "checker")
            .a("height", "100")
            .a("name", "texplane")
            .a("rgb1", "0 0 0")
            .a("rgb2", "0.8 0.8 0.8")
            .a("type", "2d")
            .a("width", "100"))
        .c(El::new("material")
            .a("name", "MatPlane")
            .a("reflectance", "0.5")
            .a("shininess", "1")
            .a("specular", "1")
            .a("texrepeat", "60 60")
            .a("texture", "texplane"))
        .c(El::new("material")
            .a("name", "geom")
            .a("texture", "texgeom")
            .a("texuniform", "true"))
}

pub(crate) fn gym_light() -> El {
    El::new("light")
        .a("cutoff", "100")
        .a("diffuse", "1 1 1")
        .a("dir", "-0 0 -1.3")
        .a("directional", "true")
        .a("exponent", "1")
        .a("pos", "0 0 1.3")
        .a("specular", ".1 .1 .1")
}

pub(crate) fn floor(extras: bool, render: bool) -> El {
    let g = El::new("geom")
        .a("conaffinity", "1")
        .a("condim", "3")
        .a("name", "floor")
        .a("pos", "0 0 0");
    if render {
        // A 1 km floor drawn in 50 m quads: a few vertices for the software rasteriser (an
        // unbounded plane, size 0, is drawn in many small quads and costs a third more per
        // frame). Planes collide without bounds whatever their size.
        g.a("size", "500 500 50")
            .a("type", "plane")
            .a("material", "render_floor")
            .a("rgba", "1 1 1 1")
    } else if extras {
        g.a("size", "40 40 40")
            .a("type", "plane")
            .a("material", "MatPlane")
            .a("rgba", "0.8 0.9 0.8 1")
    } else {
        g.a("size", "40 40 40").a("type", "plane")
    }
}

/// Gym's `torso` body at height `z` above the world origin, with gym's tracking camera
/// (`trackcom`, looking along +y from `camera_pos`) where `gym_extras` asks for the render-only
/// elements. Its geoms, joints and limbs are the caller's.
pub(crate) fn torso_body(z: f64, camera_pos: &str, gym_extras: bool) -> El {
    El::new("body")
        .a("name", "torso")
        .a("pos", v(&[0.0, 0.0, z]))
        .c_if(gym_extras, || {
            El::new("camera")
                .a("name", "track")
                .a("mode", "trackcom")
                .a("pos", camera_pos)
                .a("xyaxes", "1 0 0 0 0 1")
        })
}

/// Gym's root of a planar body appended to `torso`: the slides `rootx` and `rootz` at
/// `slide_pos` (`rootz` with `ref = rootz_ref` where given) and the hinge `rooty` at the body's
/// origin, all unlimited, without armature, damping or stiffness.
pub(crate) fn planar_root(torso: El, slide_pos: [f64; 3], rootz_ref: Option<&str>) -> El {
    let slide = |name: &'static str, axis: &'static str| {
        let j = El::new("joint")
            .a("armature", "0")
            .a("axis", axis)
            .a("damping", "0")
            .a("limited", "false")
            .a("name", name)
            .a("pos", v(&slide_pos));
        let j = match rootz_ref {
            Some(r) if name == "rootz" => j.a("ref", r),
            _ => j,
        };
        j.a("stiffness", "0").a("type", "slide")
    };
    torso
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
}

/// Append the render look's `<statistic>`, `<visual>` and `<asset>` to the root element.
///
/// `extent` (m) is the body's size: MuJoCo scales the camera's near and far planes and the
/// shadow map with `stat.extent`, which it would otherwise compute from the 1 km floor. Of the
/// model statistics only `meaninertia` enters the physics (the solver's tolerance scale); it
/// is left to MuJoCo.
pub(crate) fn c_render_head(root: El, look: Option<&RenderLook>, extent: f64) -> El {
    match look {
        Some(l) => root
            .c(El::new("statistic").a("extent", v(&[extent])))
            .c(render_visual(l))
            .c(render_assets()),
        None => root,
    }
}

pub use crate::ant::{ant, ant_legs, AntLegs, AntSpec, ANT_LEG_NAMES};
pub use crate::halfcheetah::{halfcheetah, halfcheetah_limbs, CheetahLimbs, HalfCheetahSpec};
pub use crate::hopper::{hopper, hopper_body, HopperBody, HopperSpec};
pub use crate::walker2d::{
    walker2d, walker2d_limbs, WalkerLimbs, WalkerSpec, GYM_FOOT_HALF_LENGTH,
};

/// A small MJCF reader for the body builders' tests (every body file's own tests use it).
#[cfg(test)]
pub(crate) mod testxml {
    use quick_xml::events::{BytesStart, Event};
    use quick_xml::Reader;

    /// A parsed element: name, attributes, children.
    #[derive(Debug)]
    pub(crate) struct Node {
        pub(crate) name: String,
        pub(crate) attrs: Vec<(String, String)>,
        pub(crate) children: Vec<Node>,
    }

    impl Node {
        pub(crate) fn attr(&self, k: &str) -> Option<&str> {
            self.attrs
                .iter()
                .find(|(a, _)| a == k)
                .map(|(_, v)| v.as_str())
        }
        pub(crate) fn nums(&self, k: &str) -> Vec<f64> {
            self.attr(k)
                .unwrap_or_else(|| panic!("<{}> has no {k}", self.name))
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect()
        }
        pub(crate) fn child(&self, name: &str) -> &Node {
            self.children
                .iter()
                .find(|c| c.name == name)
                .unwrap_or_else(|| panic!("<{}> has no <{name}>", self.name))
        }
        fn find<'a>(&'a self, tag: &str, name: &str, out: &mut Vec<&'a Node>) {
            if self.name == tag && self.attr("name") == Some(name) {
                out.push(self);
            }
            for c in &self.children {
                c.find(tag, name, out);
            }
        }
        pub(crate) fn named(&self, tag: &str, name: &str) -> &Node {
            let mut out = Vec::new();
            self.find(tag, name, &mut out);
            assert_eq!(
                out.len(),
                1,
                "<{tag} name={name}> found {} times",
                out.len()
            );
            out[0]
        }
        pub(crate) fn count(&self, tag: &str) -> usize {
            usize::from(self.name == tag)
                + self.children.iter().map(|c| c.count(tag)).sum::<usize>()
        }
    }

    pub(crate) fn parse(xml: &str) -> Node {
        let mut r = Reader::from_str(xml);
        let mut stack: Vec<Node> = vec![Node {
            name: "#doc".into(),
            attrs: vec![],
            children: vec![],
        }];
        let node = |e: &BytesStart<'_>| Node {
            name: String::from_utf8(e.name().as_ref().to_vec()).unwrap(),
            attrs: e
                .attributes()
                .map(|a| {
                    let a = a.unwrap();
                    (
                        String::from_utf8(a.key.as_ref().to_vec()).unwrap(),
                        a.unescape_value().unwrap().into_owned(),
                    )
                })
                .collect(),
            children: vec![],
        };
        loop {
            match r.read_event().unwrap() {
                Event::Start(e) => stack.push(node(&e)),
                Event::Empty(e) => {
                    let n = node(&e);
                    stack.last_mut().unwrap().children.push(n);
                }
                Event::End(_) => {
                    let n = stack.pop().unwrap();
                    stack.last_mut().unwrap().children.push(n);
                }
                Event::Eof => break,
                _ => {}
            }
        }
        assert_eq!(stack.len(), 1, "unbalanced XML");
        stack.pop().unwrap().children.pop().unwrap()
    }

    /// `doc`, a body written with a render look, lays the look's floor and has the same bodies,
    /// joints, geoms and actuators as `plain`, the same body without the look.
    pub(crate) fn assert_look_keeps_the_body(doc: &Node, plain: &Node) {
        assert_eq!(
            doc.named("geom", "floor").attr("material"),
            Some("render_floor")
        );
        for tag in ["body", "joint", "geom", "motor"] {
            assert_eq!(doc.count(tag), plain.count(tag), "{tag}");
        }
    }

    pub(crate) fn close(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_render_size_out_of_bounds_is_named_as_the_render_size() {
        let look = |width, height| Some(RenderLook { width, height });
        assert!(check_look(registry::HOPPER, &look(640, 480)).is_ok());
        for (w, h, bad) in [(100_000, 480, "width"), (640, 0, "height")] {
            let e = check_look(registry::HOPPER, &look(w, h)).unwrap_err();
            let text = e.to_string();
            assert!(matches!(e, Error::BadRenderSize(_)), "{text}");
            assert!(
                text.contains(&format!("{w}×{h} pixels"))
                    && text.contains(&format!("the {bad} must be 1 to 16384"))
                    && !text.contains("morphology"),
                "{text}"
            );
        }
        // A parameter out of range, as a person writes it.
        let e = check(registry::HOPPER, "thigh length", 1e308, 10.0).unwrap_err();
        assert!(e.to_string().contains("= 1e308 "), "{e}");
    }
    use crate::GridSpec;
    use crate::Morphology;
    use registry::GridPreset;
    use registry::{ANT, HOPPER, WALKER2D};

    use super::testxml::{assert_look_keeps_the_body, close, parse, Node};

    /// The Ant's links meet leg by leg: each hip socket ends where its aux body starts, each
    /// lower-leg body sits at the end of its own upper capsule, with that leg's lengths.
    fn check_ant_links(doc: &Node, legs: &AntLegs, what: &str) {
        for (k, upper, lower) in [
            (1, "left_leg_geom", "left_ankle_geom"),
            (2, "right_leg_geom", "right_ankle_geom"),
            (3, "back_leg_geom", "third_ankle_geom"),
            (4, "rightback_leg_geom", "fourth_ankle_geom"),
        ] {
            let (u, l) = (legs.upper[k - 1], legs.lower[k - 1]);
            let leg = doc.named("body", ANT_LEG_NAMES[k - 1]);
            let aux = leg.child("body");
            assert_eq!(aux.attr("name"), Some(format!("aux_{k}").as_str()));
            let aux_geom = doc.named("geom", &format!("aux_{k}_geom")).nums("fromto");
            // The hip socket ends where the aux body starts.
            assert!(close(&aux_geom[3..], &aux.nums("pos")), "{what} leg {k}");
            let up = aux.child("geom");
            assert_eq!(up.attr("name"), Some(upper));
            let up = up.nums("fromto");
            let foot = aux.child("body");
            // The lower leg body sits at the upper capsule's end …
            assert!(close(&up[3..], &foot.nums("pos")), "{what} leg {k}");
            assert!(
                close(&[up[3].abs(), up[4].abs()], &[u, u]),
                "{what} leg {k}"
            );
            let low = foot.child("geom");
            assert_eq!(low.attr("name"), Some(lower));
            let low = low.nums("fromto");
            // … and both capsules start at their body's origin.
            assert_eq!(&up[..3], &[0.0; 3]);
            assert_eq!(&low[..3], &[0.0; 3]);
            assert!(
                close(&[low[3].abs(), low[4].abs()], &[l, l]),
                "{what} leg {k}"
            );
            // Same diagonal direction for aux, upper and lower segment.
            assert_eq!(up[3].signum(), aux_geom[3].signum());
            assert_eq!(low[4].signum(), aux_geom[4].signum());
        }
    }

    #[test]
    fn ant_leg_links_meet_on_the_whole_global_grid() {
        let grid = GridSpec::new(ANT, GridPreset::Reference).global();
        assert_eq!(grid.len(), 324);
        for p in grid {
            let legs = AntLegs::symmetric(p.morph[0], p.morph[1]);
            let doc = parse(&ant(p.morph, &AntSpec::default()).unwrap());
            check_ant_links(&doc, &legs, &format!("{p:?}"));
        }
    }

    /// Per-limb bodies drawn from a task's global grid: limb `s` of body `n` takes its values
    /// from a different cell than the other limbs (a fixed scramble, so every leg differs).
    fn scrambled<const N: usize>(task: registry::Task, n: usize) -> ([f64; N], [f64; N]) {
        let g = GridSpec::new(task, GridPreset::Reference);
        let a = std::array::from_fn(|s| g.point((n * 7 + s * 5) % 18, 0).morph[0]);
        let b = std::array::from_fn(|s| g.point(0, (n * 11 + s * 13 + 3) % 18).morph[1]);
        (a, b)
    }

    #[test]
    fn ant_leg_links_meet_on_unequal_legs() {
        let plain = AntLegs::symmetric(0.2, 0.4);
        for n in 0..40 {
            let (upper, lower) = scrambled::<4>(ANT, n);
            let legs = AntLegs { upper, lower };
            let doc = parse(&ant_legs(&legs, &AntSpec::default()).unwrap());
            check_ant_links(&doc, &legs, &format!("{legs}"));
            if n == 1 {
                // Checking against the wrong body fails: the check sees each leg.
                let wrong = std::panic::catch_unwind(|| check_ant_links(&doc, &plain, "plain"));
                assert!(wrong.is_err());
            }
        }
        // One short leg: only its lower capsule changes, the other legs' text is unchanged.
        let mut short = plain;
        short.lower[2] = 0.1;
        let a = ant_legs(&plain, &AntSpec::default()).unwrap();
        let b = ant_legs(&short, &AntSpec::default()).unwrap();
        let diff: Vec<(&str, &str)> = a.lines().zip(b.lines()).filter(|(x, y)| x != y).collect();
        assert_eq!(diff.len(), 1, "{diff:?}");
        assert!(diff[0]
            .1
            .contains("fromto=\"0 0 0 -0.1 -0.1 0\" name=\"third_ankle_geom\""));
        let err = ant_legs(
            &AntLegs {
                upper: [0.2, 0.2, 0.2, -1.0],
                ..plain
            },
            &AntSpec::default(),
        );
        assert!(err
            .unwrap_err()
            .to_string()
            .contains("upper leg of right_back_leg = -1"),);
    }

    /// The Walker2d's links meet limb by limb, and the longer leg's foot stands at gym's
    /// 0.04 above the floor while the shorter one hangs higher by the difference.
    fn check_walker_links(doc: &Node, limbs: &WalkerLimbs, what: &str) {
        let torso = doc.named("body", "torso");
        let torso_z = torso.nums("pos")[2];
        let mut lowest = f64::INFINITY;
        for (s, side) in ["", "_left"].into_iter().enumerate() {
            let (t, l, f) = (limbs.thigh[s], limbs.leg[s], limbs.foot[s]);
            let thigh = doc.named("body", &format!("thigh{side}"));
            let tg = thigh.child("geom");
            let (tz, th) = (tg.nums("pos")[2], tg.nums("size")[1]);
            assert!(close(&[th], &[t]), "{what}");
            // The thigh hangs from the hip (its body origin) down to 2t.
            assert!(close(&[tz + th], &[0.0]), "{what}");
            let knee_in_thigh = tz - th;
            let shin = thigh.child("body");
            let sz = shin.nums("pos")[2];
            let sg = shin.child("geom");
            let (sgz, sh) = (sg.nums("pos")[2], sg.nums("size")[1]);
            assert!(close(&[sh], &[l]), "{what}");
            // The shin's top and the knee joint are at the thigh's bottom end.
            assert!(close(&[sz + sgz + sh], &[knee_in_thigh]), "{what}");
            assert!(close(
                &[sz + shin.child("joint").nums("pos")[2]],
                &[knee_in_thigh]
            ));
            // The foot capsule runs along the shin's bottom end, from the ankle 2f forward.
            let foot = shin.child("body");
            let fp = foot.nums("pos");
            let fg = foot.child("geom").nums("fromto");
            assert!(close(&[fp[2] + fg[2]], &[sgz - sh]), "{what}");
            let ankle = foot.child("joint").nums("pos");
            assert!(close(&[ankle[2]], &[fg[2]]), "{what}");
            assert!(
                close(&[fp[0] + ankle[0], fp[0] + fg[0]], &[0.0, 0.0]),
                "{what}"
            );
            assert!(close(&[fg[3] - fg[0]], &[2.0 * f]), "{what}");
            // This leg alone would stand with its foot at 0.04.
            let foot_world = torso_z - 0.2 + sz + fp[2] + fg[2] - 0.06;
            let own = 1.25 + 2.0 * (t - 0.225) + 2.0 * (l - 0.25);
            assert!(
                (foot_world - (0.04 + torso_z - own)).abs() < 1e-9,
                "{what}: {foot_world}"
            );
            lowest = lowest.min(foot_world);
        }
        // The longer leg stands at gym's clearance.
        assert!((lowest - 0.04).abs() < 1e-9, "{what}: {lowest}");
        // qpos z stays relative: rootz keeps ref 1.25 whatever the torso height.
        assert_eq!(doc.named("joint", "rootz").attr("ref"), Some("1.25"));
    }

    #[test]
    fn walker_links_meet_on_the_whole_global_grid() {
        let grid = GridSpec::new(WALKER2D, GridPreset::Reference).global();
        assert_eq!(grid.len(), 324);
        for p in grid {
            let limbs = WalkerLimbs::symmetric(p.morph[0], p.morph[1]);
            let doc = parse(&walker2d(p.morph, &WalkerSpec::default()).unwrap());
            check_walker_links(&doc, &limbs, &format!("{p:?}"));
        }
    }

    #[test]
    fn walker_links_meet_on_unequal_legs() {
        for n in 0..40 {
            let (thigh, leg) = scrambled::<2>(WALKER2D, n);
            let foot = [0.05 + 0.01 * (n % 7) as f64, 0.1 + 0.02 * (n % 5) as f64];
            let limbs = WalkerLimbs { thigh, leg, foot };
            let doc = parse(&walker2d_limbs(&limbs, &WalkerSpec::default()).unwrap());
            check_walker_links(&doc, &limbs, &format!("{limbs}"));
            let z = doc.named("body", "torso").nums("pos")[2];
            assert_eq!(z, limbs.torso_z());
        }
        // The standing rule: a short left leg leaves the torso where the right leg puts it.
        let short = WalkerLimbs {
            thigh: [0.225, 0.1],
            leg: [0.25, 0.1],
            foot: [0.1, 0.1],
        };
        assert_eq!(short.torso_z(), 1.25);
        let mirrored = WalkerLimbs {
            thigh: [0.1, 0.225],
            leg: [0.1, 0.25],
            ..short
        };
        assert_eq!(mirrored.torso_z(), 1.25);
        let err = walker2d_limbs(
            &WalkerLimbs {
                foot: [0.1, 0.0],
                ..short
            },
            &WalkerSpec::default(),
        );
        assert!(err
            .unwrap_err()
            .to_string()
            .contains("foot half-length of the left leg (body foot_left) = 0"));
    }

    #[test]
    fn ant_default_snapshot() {
        let xml = ant(Morphology::new(0.2, 0.4), &AntSpec::default()).unwrap();
        assert!(xml.starts_with("<mujoco model=\"ant\">\n  <compiler angle=\"degree\""));
        assert!(xml.contains("<size njmax=\"150\" nconmax=\"50\"/>"));
        assert!(xml.contains("<body name=\"torso\" pos=\"0 0 2\">"));
        assert!(xml.contains(
            "<geom fromto=\"0 0 0 -0.2 0.2 0\" name=\"right_leg_geom\" size=\"0.08\" type=\"capsule\"/>"
        ));
        assert!(xml.contains(
            "<geom fromto=\"0 0 0 0.4 -0.4 0\" name=\"fourth_ankle_geom\" size=\"0.08\" type=\"capsule\"/>"
        ));
        assert!(!xml.contains("texture") && !xml.contains("rgba") && !xml.contains("camera"));
        let doc = parse(&xml);
        assert_eq!(doc.count("motor"), 8);
        assert_eq!(doc.count("joint"), 1 + 8 + 1); // root + 8 hinges + the <default> one
        let gym = ant(Morphology::new(0.2, 0.4), &AntSpec::gym()).unwrap();
        assert!(gym.contains("pos=\"0 0 0.75\"") && gym.contains("texture"));
        assert!(!gym.contains("<size"));
        // Non-default legs move with the parameters.
        let big = ant(Morphology::new(1.9, 2.1), &AntSpec::default()).unwrap();
        assert!(big.contains("fromto=\"0 0 0 -1.9 -1.9 0\" name=\"back_leg_geom\""));
        assert!(big.contains("<body pos=\"-1.9 -1.9 0\">"));
        assert!(big.contains("fromto=\"0 0 0 -2.1 -2.1 0\" name=\"third_ankle_geom\""));
    }

    #[test]
    fn walker_default_snapshot() {
        let xml = walker2d(Morphology::new(0.225, 0.25), &WalkerSpec::default()).unwrap();
        assert!(xml.contains("<body name=\"torso\" pos=\"0 0 1.25\">"));
        assert!(xml.contains("name=\"thigh_geom\" pos=\"0 0 -0.225\" size=\"0.05 0.225\""));
        assert!(xml.contains("<body name=\"leg_left\" pos=\"0 0 -0.7\">"));
        assert!(xml.contains("<body name=\"foot\" pos=\"0.2 0 -0.35\">"));
        assert!(xml.contains("ref=\"1.25\""));
        let doc = parse(&xml);
        assert_eq!(
            doc.named("geom", "foot_left_geom").attr("friction"),
            Some("0.9")
        );
        assert_eq!(doc.named("geom", "foot_geom").attr("friction"), Some("0.9"));
        assert_eq!(doc.count("motor"), 6);
        assert!(!xml.contains("gravcomp") && !xml.contains("actdim") && !xml.contains("global"));
        let gym = parse(&walker2d(Morphology::new(0.225, 0.25), &WalkerSpec::gym()).unwrap());
        assert_eq!(
            gym.named("geom", "foot_left_geom").attr("friction"),
            Some("1.9")
        );
        // The largest walker's torso starts 2.55 m higher, its qpos z still at 1.25.
        let big = parse(&walker2d(Morphology::new(0.65, 1.1), &WalkerSpec::default()).unwrap());
        let z = big.named("body", "torso").nums("pos")[2];
        assert!((z - 3.8).abs() < 1e-12, "{z}");
    }

    #[test]
    fn render_look_adds_only_visual_elements() {
        let look = RenderLook {
            width: 320,
            height: 240,
        };
        let plain = parse(&ant(Morphology::new(0.2, 0.4), &AntSpec::default()).unwrap());
        let spec = AntSpec {
            render: Some(look),
            ..AntSpec::default()
        };
        let xml = ant(Morphology::new(0.2, 0.4), &spec).unwrap();
        assert!(
            xml.contains("<global offwidth=\"320\" offheight=\"240\"/>"),
            "{xml}"
        );
        assert!(xml.contains("<statistic extent=\"2.922"), "{xml}");
        let doc = parse(&xml);
        assert_eq!(
            doc.named("geom", "floor").attr("material"),
            Some("render_floor")
        );
        assert_eq!(
            doc.named("light", "render_light").attr("castshadow"),
            Some("true")
        );
        // The same bodies, joints, geoms and actuators.
        for tag in ["body", "joint", "geom", "motor"] {
            assert_eq!(doc.count(tag), plain.count(tag), "{tag}");
        }
        // With gym's extras as well, still one colour attribute per element and two assets.
        let both = AntSpec {
            render: Some(look),
            ..AntSpec::gym()
        };
        let doc = parse(&ant(Morphology::new(0.2, 0.4), &both).unwrap());
        assert_eq!(doc.count("asset"), 2);
        let w = WalkerSpec {
            render: Some(look),
            ..WalkerSpec::gym()
        };
        let doc = parse(&walker2d(Morphology::new(0.225, 0.25), &w).unwrap());
        assert_eq!(
            doc.named("geom", "floor").attr("material"),
            Some("render_floor")
        );
        assert_eq!(
            doc.named("geom", "thigh_left_geom").attr("rgba"),
            Some(".7 .3 .6 1")
        );
        let bad = AntSpec {
            render: Some(RenderLook {
                width: 0,
                height: 240,
            }),
            ..AntSpec::default()
        };
        assert!(ant(Morphology::new(0.2, 0.4), &bad).is_err());
    }

    #[test]
    fn impossible_bodies_are_rejected() {
        for (a, b) in [
            (0.0, 0.4),
            (-0.2, 0.4),
            (0.2, f64::NAN),
            (f64::INFINITY, 0.4),
            (0.2, 10.5),
        ] {
            let m = Morphology::new(a, b);
            assert!(
                matches!(
                    ant(m, &AntSpec::default()),
                    Err(Error::BadParameter { task: "ant", .. })
                ),
                "ant {m}"
            );
            assert!(
                matches!(
                    walker2d(m, &WalkerSpec::default()),
                    Err(Error::BadParameter {
                        task: "walker2d",
                        ..
                    })
                ),
                "walker {m}"
            );
        }
        let bad = AntSpec {
            size: Some(DataSize {
                njmax: 0,
                nconmax: 50,
            }),
            ..AntSpec::default()
        };
        assert!(ant(Morphology::new(0.2, 0.4), &bad).is_err());
        let bad = WalkerSpec {
            left_foot_friction: -1.0,
            ..WalkerSpec::default()
        };
        assert!(walker2d(Morphology::new(0.225, 0.25), &bad).is_err());
        // Any reasonable off-grid value works.
        assert!(ant(Morphology::new(0.123, 3.7), &AntSpec::default()).is_ok());
    }

    #[test]
    fn hopper_links_meet_on_the_whole_global_grid() {
        let grid = GridSpec::new(HOPPER, GridPreset::Reference).global();
        assert_eq!(grid.len(), 324);
        let mut bodies: Vec<HopperBody> = grid
            .iter()
            .map(|p| HopperBody::of(p.morph).unwrap())
            .collect();
        // The foot the 3-D space will vary, at both ends of a plausible range.
        bodies.push(HopperBody {
            foot: 0.2,
            ..HopperBody::GYM
        });
        bodies.push(HopperBody {
            thigh: 1.3,
            leg: 1.35,
            foot: 1.2,
        });
        for b in bodies {
            let doc = parse(&hopper_body(b, &HopperSpec::default()).unwrap());
            let torso = doc.named("body", "torso");
            let torso_z = torso.nums("pos")[2];
            let tg = doc.named("geom", "torso_geom").nums("fromto");
            let thigh = doc.named("body", "thigh");
            let hip = thigh.nums("pos");
            // The thigh hangs from the torso's bottom end, where the hip joint is.
            assert!(close(&hip, &[0.0, 0.0, tg[5]]), "{b:?}");
            assert!(close(&thigh.child("joint").nums("pos"), &[0.0; 3]), "{b:?}");
            let t = thigh.child("geom").nums("fromto");
            assert!(close(&t, &[0.0, 0.0, 0.0, 0.0, 0.0, -b.thigh]), "{b:?}");
            // The shin's top and the knee joint are at the thigh's bottom end.
            let shin = thigh.child("body");
            let sp = shin.nums("pos");
            let s = shin.child("geom").nums("fromto");
            assert!(close(&[sp[2] + s[2]], &[t[5]]), "{b:?}");
            assert!(close(
                &[sp[2] + shin.child("joint").nums("pos")[2]],
                &[t[5]]
            ));
            assert!(close(&[s[2] - s[5]], &[b.leg]), "{b:?}");
            // The ankle joint and the foot capsule's axis are at the shin's bottom end.
            let foot = shin.child("body");
            let fp = foot.nums("pos");
            let ankle = foot.child("joint").nums("pos");
            assert!(
                close(&[fp[0] + ankle[0], fp[2] + ankle[2]], &[0.0, s[5]]),
                "{b:?}"
            );
            let f = foot.child("geom").nums("fromto");
            assert!(close(&[f[2], f[5]], &[ankle[2], ankle[2]]), "{b:?}");
            // Heel a third, toe two thirds of the foot, as gym's 0.13 and 0.26.
            let (heel, toe) = (ankle[0] - f[0], f[3] - ankle[0]);
            assert!(
                close(&[heel, toe], &[b.foot / 3.0, 2.0 * b.foot / 3.0]),
                "{b:?}"
            );
            // The foot starts at gym's height: bottom of the capsule 0.04 above the floor.
            let foot_world = torso_z + hip[2] + sp[2] + fp[2] + f[2] - 0.06;
            assert!((foot_world - 0.04).abs() < 1e-9, "{b:?}: {foot_world}");
            // qpos z stays relative: rootz keeps ref 1.25 whatever the torso height.
            assert_eq!(doc.named("joint", "rootz").attr("ref"), Some("1.25"));
            assert_eq!(doc.count("motor"), 3 + 1); // 3 actuators + the <default> one
        }
    }

    #[test]
    fn hopper_default_snapshot() {
        let xml = hopper(Morphology::new(0.45, 0.5), &HopperSpec::default()).unwrap();
        assert_eq!(
            xml,
            hopper_body(HopperBody::GYM, &HopperSpec::default()).unwrap()
        );
        assert!(xml.starts_with("<mujoco model=\"hopper\">\n  <compiler angle=\"degree\""));
        assert!(xml.contains("<size njmax=\"150\" nconmax=\"50\"/>"));
        assert!(xml.contains("<body name=\"torso\" pos=\"0 0 1.25\">"));
        assert!(xml.contains("fromto=\"0 0 0 0 0 -0.45\" name=\"thigh_geom\""));
        assert!(xml.contains("<body name=\"leg\" pos=\"0 0 -0.7\">"));
        assert!(xml.contains("<body name=\"foot\" pos=\"0.13 0 -0.35\">"));
        assert!(xml.contains("pos=\"-0.13 0 0.1\" range=\"-45 45\""));
        assert!(xml.contains(
            "<geom friction=\"2.0\" fromto=\"-0.26 0 0.1 0.13 0 0.1\" name=\"foot_geom\""
        ));
        assert!(xml.contains("solimp=\".8 .8 .01\" solref=\".02 1\""));
        assert!(!xml.contains("texture") && !xml.contains("rgba") && !xml.contains("camera"));
        assert!(!xml.contains("global"));
        let doc = parse(&xml);
        assert_eq!(doc.count("motor"), 3 + 1); // 3 actuators + the <default> one
        assert_eq!(doc.count("joint"), 6 + 1); // 3 root + 3 hinges + the <default> one
        let gym = hopper(Morphology::new(0.45, 0.5), &HopperSpec::gym()).unwrap();
        assert!(gym.contains("texture") && gym.contains("camera") && gym.contains("znear"));
        assert!(!gym.contains("<size"));
        // The largest global-grid hopper's torso starts 1.7 m higher, its qpos z still 1.25.
        let big = parse(&hopper(Morphology::new(1.3, 1.35), &HopperSpec::default()).unwrap());
        let z = big.named("body", "torso").nums("pos")[2];
        assert!((z - 2.95).abs() < 1e-12, "{z}");
        let look = HopperSpec {
            render: Some(RenderLook {
                width: 64,
                height: 48,
            }),
            ..HopperSpec::default()
        };
        let doc = parse(&hopper(Morphology::new(0.45, 0.5), &look).unwrap());
        assert_look_keeps_the_body(&doc, &parse(&xml));
    }

    #[test]
    fn impossible_hoppers_are_rejected() {
        for (a, b) in [
            (0.0, 0.5),
            (-0.45, 0.5),
            (0.45, f64::NAN),
            (f64::INFINITY, 0.5),
            (0.45, 10.5),
        ] {
            let m = Morphology::new(a, b);
            assert!(
                matches!(
                    hopper(m, &HopperSpec::default()),
                    Err(Error::BadParameter { task: "hopper", .. })
                ),
                "hopper {m}"
            );
        }
        for foot in [0.0, -0.39, f64::NAN, 11.0] {
            let b = HopperBody {
                foot,
                ..HopperBody::GYM
            };
            assert!(
                matches!(
                    hopper_body(b, &HopperSpec::default()),
                    Err(Error::BadParameter {
                        task: "hopper",
                        name: "foot length",
                        ..
                    })
                ),
                "{b:?}"
            );
        }
        let bad = HopperSpec {
            size: Some(DataSize {
                njmax: 0,
                nconmax: 50,
            }),
            ..HopperSpec::default()
        };
        assert!(hopper(Morphology::new(0.45, 0.5), &bad).is_err());
        assert!(hopper(Morphology::new(0.123, 3.7), &HopperSpec::default()).is_ok());
        let h: HopperSpec = serde_json::from_str("{}").unwrap();
        assert_eq!(h, HopperSpec::default());
        assert!(serde_json::from_str::<HopperSpec>("{\"foot\": 1}").is_err());
    }

    #[test]
    fn specs_round_trip_through_serde() {
        let s = AntSpec::gym();
        let j = serde_json::to_string(&s).unwrap();
        assert_eq!(serde_json::from_str::<AntSpec>(&j).unwrap(), s);
        let w: WalkerSpec = serde_json::from_str("{}").unwrap();
        assert_eq!(w, WalkerSpec::default());
        // No render look, no `render` key: the serialised default is what it was before.
        assert!(!serde_json::to_string(&AntSpec::default())
            .unwrap()
            .contains("render"));
        let looked = WalkerSpec {
            render: Some(RenderLook {
                width: 8,
                height: 6,
            }),
            ..WalkerSpec::default()
        };
        let j = serde_json::to_string(&looked).unwrap();
        assert_eq!(serde_json::from_str::<WalkerSpec>(&j).unwrap(), looked);
    }
}
