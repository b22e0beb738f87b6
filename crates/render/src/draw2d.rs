//! The 2-D tasks drawn as Gymnasium's `render()` draws them (same colours, geometry, draw
//! order and camera), rasterised with tiny-skia.
//!
//! Gymnasium draws on a 600×400 screen. Here that screen is scaled uniformly to fit the
//! requested picture, centred horizontally and standing on the bottom edge; a picture with
//! another aspect ratio shows more of the world at the sides or above, never a distorted one.
//! Line widths scale with the screen (Gymnasium's 1 px lines become `scale` px, at least
//! half a pixel).

use morph::biped::{SCALE, TERRAIN_HEIGHT, TERRAIN_LENGTH, TERRAIN_STEP};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tiny_skia::{Color, FillRule, Paint, PathBuilder, PixmapMut, Stroke, Transform};

use tasks::biped::BipedEnv;

use crate::Error;

/// Gymnasium's screen width (both tasks).
pub const SCREEN_W: f64 = 600.0;
/// Gymnasium's screen height (both tasks).
pub const SCREEN_H: f64 = 400.0;

/// An RGB colour as Gymnasium writes it.
type Rgb = (u8, u8, u8);

const WHITE: Rgb = (255, 255, 255);
/// Gymnasium's cloud generator writes `3.14`, not π.
#[allow(clippy::approx_constant)]
const GYM_PI: f64 = 3.14;
const BLACK: Rgb = (0, 0, 0);

/// Gymnasium's screen placed in a picture.
#[derive(Clone, Copy, Debug)]
struct Screen {
    w: f64,
    h: f64,
    s: f64,
}

impl Screen {
    fn new(w: u32, h: u32) -> Screen {
        Screen::zoomed(w, h, 1.0)
    }

    /// The screen scaled by `zoom` more (at most 1: zooming out shows more world), about the
    /// bottom centre of the picture.
    fn zoomed(w: u32, h: u32, zoom: f64) -> Screen {
        let (w, h) = (f64::from(w), f64::from(h));
        Screen {
            w,
            h,
            s: (w / SCREEN_W).min(h / SCREEN_H) * zoom.clamp(1e-3, 1.0),
        }
    }

    /// A Gymnasium screen point (pixels, y up) in the picture (pixels, y down).
    fn map(&self, px: f64, py: f64) -> (f32, f32) {
        (
            (self.w / 2.0 + (px - SCREEN_W / 2.0) * self.s) as f32,
            (self.h - py * self.s) as f32,
        )
    }

    /// A Gymnasium line width in the picture.
    fn width(&self, px: f64) -> f32 {
        (px * self.s).max(0.5) as f32
    }
}

fn paint(c: Rgb) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(Color::from_rgba8(c.0, c.1, c.2, 255));
    p.anti_alias = true;
    p
}

fn fill_background(pm: &mut PixmapMut<'_>, c: Rgb) {
    pm.fill(Color::from_rgba8(c.0, c.1, c.2, 255));
}

/// Fill a polygon (points already in picture pixels), optionally outlined.
fn polygon(pm: &mut PixmapMut<'_>, pts: &[(f32, f32)], fill: Rgb, outline: Option<(Rgb, f32)>) {
    let mut pb = PathBuilder::new();
    let Some(&(x0, y0)) = pts.first() else {
        return;
    };
    pb.move_to(x0, y0);
    for &(x, y) in &pts[1..] {
        pb.line_to(x, y);
    }
    pb.close();
    let Some(path) = pb.finish() else {
        return;
    };
    pm.fill_path(
        &path,
        &paint(fill),
        FillRule::Winding,
        Transform::identity(),
        None,
    );
    if let Some((c, width)) = outline {
        let stroke = Stroke {
            width,
            ..Stroke::default()
        };
        pm.stroke_path(&path, &paint(c), &stroke, Transform::identity(), None);
    }
}

fn line(pm: &mut PixmapMut<'_>, a: (f32, f32), b: (f32, f32), c: Rgb, width: f32) {
    let mut pb = PathBuilder::new();
    pb.move_to(a.0, a.1);
    pb.line_to(b.0, b.1);
    if let Some(path) = pb.finish() {
        let stroke = Stroke {
            width,
            ..Stroke::default()
        };
        pm.stroke_path(&path, &paint(c), &stroke, Transform::identity(), None);
    }
}

fn circle(pm: &mut PixmapMut<'_>, centre: (f32, f32), r: f32, c: Rgb) {
    if let Some(path) = PathBuilder::from_circle(centre.0, centre.1, r.max(0.25)) {
        pm.fill_path(
            &path,
            &paint(c),
            FillRule::Winding,
            Transform::identity(),
            None,
        );
    }
}

/// Gymnasium's CartPole: the cart's top (y = 100 px) plus the axle's quarter cart height.
const CARTPOLE_PIVOT: f64 = 107.5;
/// Gymnasium's CartPole: pixels per metre (the 4.8 m track on the 600 px screen).
const CARTPOLE_SCALE: f64 = SCREEN_W / 4.8;

/// How far to zoom out (at most 1, Gymnasium's own view) so that an upright pole of
/// half-length `half_length` m ends `top_px` picture pixels below the top of a `w × h`
/// picture (the label band and a margin): the screen is scaled about its bottom centre, so
/// the cart sinks towards the bottom edge as the pole grows.
pub fn cartpole_zoom(w: u32, h: u32, half_length: f64, top_px: f64) -> f64 {
    let s = (f64::from(w) / SCREEN_W).min(f64::from(h) / SCREEN_H);
    // The pole's end in Gymnasium pixels above the bottom edge (its polygon stops half a pole
    // width short of `2·half_length`; the full length keeps a little room).
    let top = CARTPOLE_PIVOT + CARTPOLE_SCALE * 2.0 * half_length.max(0.0);
    let room = (f64::from(h) - top_px).max(0.25 * f64::from(h));
    (room / (top * s)).min(1.0)
}

/// CartPole as Gymnasium's `CartPoleEnv.render`: a 4.8 m wide world on the 600 px screen
/// (125 px/m), a black 50×30 px cart whose top is at y = 100 px, a 10 px wide pole of length
/// `2·half_length` m in (202, 152, 101) hinged a quarter cart height above the cart's top, the
/// axle in (129, 132, 203), the black track line, white background.
///
/// `state` is `[x, ẋ, θ, θ̇]`. `zoom` (at most 1; [`cartpole_zoom`]) shrinks the whole
/// screen about the picture's bottom centre so that a long pole fits; 1 is Gymnasium's view.
pub fn cartpole(pm: &mut PixmapMut<'_>, state: [f64; 4], half_length: f64, zoom: f64) {
    let sc = Screen::zoomed(pm.width(), pm.height(), zoom);
    let scale = CARTPOLE_SCALE;
    let polewidth = 10.0;
    let polelen = scale * (2.0 * half_length);
    let (cartwidth, cartheight) = (50.0, 30.0);
    fill_background(pm, WHITE);

    let (l, r, t, b) = (
        -cartwidth / 2.0,
        cartwidth / 2.0,
        cartheight / 2.0,
        -cartheight / 2.0,
    );
    let axleoffset = cartheight / 4.0;
    let cartx = state[0] * scale + SCREEN_W / 2.0;
    let carty = 100.0;
    let cart: Vec<(f32, f32)> = [(l, b), (l, t), (r, t), (r, b)]
        .iter()
        .map(|&(x, y)| sc.map(x + cartx, y + carty))
        .collect();
    polygon(pm, &cart, BLACK, None);

    let (l, r, t, b) = (
        -polewidth / 2.0,
        polewidth / 2.0,
        polelen - polewidth / 2.0,
        -polewidth / 2.0,
    );
    // pygame's Vector2.rotate_rad(−θ) in the y-up screen, before the final flip.
    let (sin, cos) = (-state[2]).sin_cos();
    let pole: Vec<(f32, f32)> = [(l, b), (l, t), (r, t), (r, b)]
        .iter()
        .map(|&(x, y)| {
            let (rx, ry) = (x * cos - y * sin, x * sin + y * cos);
            sc.map(rx + cartx, ry + carty + axleoffset)
        })
        .collect();
    polygon(pm, &pole, (202, 152, 101), None);
    // gfxdraw circles take integer centres and radius.
    let axle = sc.map(cartx.trunc(), (carty + axleoffset).trunc());
    circle(pm, axle, (polewidth / 2.0 * sc.s) as f32, (129, 132, 203));
    // The track: Gymnasium's hline at the cart's top, across the whole picture here.
    let (_, ty) = sc.map(0.0, carty);
    line(
        pm,
        (0.0, ty),
        (sc.w as f32, ty),
        BLACK,
        sc.width(1.0).max(1.0),
    );
}

/// Gymnasium's clouds for one episode: ten five-point polygons at 3/4 of the screen height,
/// drawn with half the walker's scroll (parallax). Drawn from a ChaCha RNG (Gymnasium draws
/// them from the episode's `np_random`), so they are the same for every body and every run.
#[derive(Clone, Debug)]
pub struct Clouds {
    polys: Vec<[(f64, f64); 5]>,
}

impl Clouds {
    /// The clouds of `seed`.
    pub fn new(seed: u64) -> Clouds {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let polys = (0..TERRAIN_LENGTH / 20)
            .map(|_| {
                let x = rng.gen_range(0.0..TERRAIN_LENGTH as f64) * TERRAIN_STEP;
                let y = SCREEN_H / SCALE * 3.0 / 4.0;
                std::array::from_fn(|a| {
                    let a = a as f64;
                    (
                        x + 15.0 * TERRAIN_STEP * (GYM_PI * 2.0 * a / 5.0).sin()
                            + rng.gen_range(0.0..5.0 * TERRAIN_STEP),
                        y + 5.0 * TERRAIN_STEP * (GYM_PI * 2.0 * a / 5.0).cos()
                            + rng.gen_range(0.0..5.0 * TERRAIN_STEP),
                    )
                })
            })
            .collect();
        Clouds { polys }
    }
}

/// Gymnasium's BipedalWalker colours: (fill, outline) of the legs on side −1 and +1.
fn leg_colours(side: f64) -> (Rgb, Rgb) {
    let i = side as i32;
    let c = |v: i32| (v - i * 25) as u8;
    ((c(153), c(76), c(127)), (c(102), c(51), c(76)))
}

/// BipedalWalker as Gymnasium's `BipedalWalker.render`: sky (215, 215, 255), clouds with
/// parallax, the terrain polygon (102, 153, 76) under its edge lines (alternating
/// (76, 255, 76) and (76, 204, 76)), the lidar, the far leg, the near leg and the hull
/// ((127, 51, 229) outlined (76, 76, 127)), and the start flag; the view scrolls with the
/// hull, `scroll = hull x − VIEWPORT_W/SCALE/5`.
///
/// Unlike Gymnasium, which shows one lidar ray at a time, all ten rays of the last step are
/// drawn, each up to its terrain hit.
///
/// # Errors
/// [`Error::Task`] when the walker has not been built.
pub fn biped(pm: &mut PixmapMut<'_>, env: &BipedEnv, clouds: &Clouds) -> Result<(), Error> {
    let sc = Screen::new(pm.width(), pm.height());
    let bodies = env.body_states()?;
    let hull = bodies[0];
    let scroll = f64::from(hull.x) - SCREEN_W / SCALE / 5.0;
    // World metres (y up) → picture pixels.
    let world = |x: f64, y: f64| sc.map((x - scroll) * SCALE, y * SCALE);
    // Horizontal extent of the picture in world metres, for culling.
    let half_view = sc.w / sc.s / SCALE / 2.0;
    let centre = scroll + SCREEN_W / SCALE / 2.0;
    let (view_lo, view_hi) = (centre - half_view, centre + half_view);

    fill_background(pm, (215, 215, 255));
    for poly in &clouds.polys {
        let pts: Vec<(f32, f32)> = poly
            .iter()
            .map(|&(x, y)| sc.map((x - scroll / 2.0) * SCALE, y * SCALE))
            .collect();
        polygon(pm, &pts, WHITE, None);
    }

    // Gymnasium fills one quad per terrain edge down to y = 0; the visible quads are filled
    // here as one polygon, which is the same area without anti-aliasing seams between them.
    let ty = env.terrain_y();
    let visible: Vec<usize> = (0..TERRAIN_LENGTH - 1)
        .filter(|&i| {
            let (x1, x2) = (i as f64 * TERRAIN_STEP, (i + 1) as f64 * TERRAIN_STEP);
            x2 >= view_lo && x1 <= view_hi
        })
        .collect();
    if let (Some(&first), Some(&last)) = (visible.first(), visible.last()) {
        let x = |i: usize| i as f64 * TERRAIN_STEP;
        let mut pts = vec![world(x(first), 0.0)];
        pts.extend((first..=last + 1).map(|i| world(x(i), ty[i])));
        pts.push(world(x(last + 1), 0.0));
        polygon(pm, &pts, (102, 153, 76), None);
    }
    let edge_w = sc.width(1.0);
    for i in 0..TERRAIN_LENGTH - 1 {
        let (x1, x2) = (i as f64 * TERRAIN_STEP, (i + 1) as f64 * TERRAIN_STEP);
        if x2 < view_lo || x1 > view_hi {
            continue;
        }
        let c = (76, if i % 2 == 0 { 255 } else { 204 }, 76);
        line(pm, world(x1, ty[i]), world(x2, ty[i + 1]), c, edge_w);
    }

    let (rays, fractions) = env.lidar();
    for (r, &f) in rays.iter().zip(fractions) {
        let (x1, y1) = (f64::from(r.x1), f64::from(r.y1));
        let f = f64::from(f);
        let x2 = x1 + f * (f64::from(r.x2) - x1);
        let y2 = y1 + f * (f64::from(r.y2) - y1);
        line(pm, world(x1, y1), world(x2, y2), (255, 0, 0), edge_w);
    }

    let spec = env.model().spec();
    let boxed = |half: [f64; 2]| {
        let [hw, hh] = half;
        [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)]
    };
    let placed = |b: &box2d::BodyState, v: &[(f64, f64)]| -> Vec<(f32, f32)> {
        let (sin, cos) = f64::from(b.angle).sin_cos();
        let (bx, by) = (f64::from(b.x), f64::from(b.y));
        v.iter()
            .map(|&(x, y)| world(bx + x * cos - y * sin, by + x * sin + y * cos))
            .collect()
    };
    // Gymnasium's drawlist: upper and lower leg of side −1, then of side +1, then the hull.
    for (k, leg) in spec.legs.iter().enumerate() {
        let (fill, outline) = leg_colours(leg.side);
        let (upper, lower) = (boxed(leg.upper_half), boxed(leg.lower_half));
        for (body, shape) in [(&bodies[1 + 2 * k], &upper), (&bodies[2 + 2 * k], &lower)] {
            polygon(pm, &placed(body, shape), fill, Some((outline, edge_w)));
        }
    }
    let hull_shape: Vec<(f64, f64)> = spec.hull_vertices.iter().map(|p| (p[0], p[1])).collect();
    polygon(
        pm,
        &placed(&hull, &hull_shape),
        (127, 51, 229),
        Some(((76, 76, 127), edge_w)),
    );

    // The start flag, in screen pixels of the unscrolled world.
    let flagy1 = TERRAIN_HEIGHT * SCALE;
    let flagy2 = flagy1 + 50.0;
    let x = TERRAIN_STEP * 3.0 * SCALE;
    let flag = |px: f64, py: f64| sc.map(px - scroll * SCALE, py);
    line(pm, flag(x, flagy1), flag(x, flagy2), BLACK, edge_w);
    let f = [
        flag(x, flagy2),
        flag(x, flagy2 - 10.0),
        flag(x + 25.0, flagy2 - 5.0),
    ];
    polygon(pm, &f, (230, 51, 0), Some((BLACK, edge_w)));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gym_screen_fits_and_stands_on_the_bottom() {
        let sc = Screen::new(600, 400);
        assert_eq!(sc.map(0.0, 0.0), (0.0, 400.0));
        assert_eq!(sc.map(600.0, 400.0), (600.0, 0.0));
        // A square picture: scaled to the width, the extra room is above.
        let sc = Screen::new(300, 300);
        assert_eq!(sc.map(0.0, 0.0), (0.0, 300.0));
        assert_eq!(sc.map(600.0, 400.0), (300.0, 100.0));
        // A tall-and-wide picture: scaled to the height, centred.
        let sc = Screen::new(900, 200);
        assert_eq!(sc.map(300.0, 0.0), (450.0, 200.0));
    }

    #[test]
    fn leg_colours_are_gymnasiums() {
        assert_eq!(leg_colours(-1.0), ((178, 101, 152), (127, 76, 101)));
        assert_eq!(leg_colours(1.0), ((128, 51, 102), (77, 26, 51)));
    }
}
