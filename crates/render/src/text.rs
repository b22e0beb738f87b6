//! Panel labels: DejaVu Sans (the font the report crate ships, embedded here at build time)
//! rasterised with ab_glyph and blended onto RGBA pixels.

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};

use crate::Error;

/// DejaVu Sans, from `crates/report/assets` (its licence file sits next to it).
static FONT_BYTES: &[u8] = include_bytes!("../../report/assets/DejaVuSans.ttf");

/// Draws single lines of text.
#[derive(Clone, Debug)]
pub struct Labeller {
    font: FontRef<'static>,
}

/// A straight-alpha RGBA colour.
pub type Rgba = [u8; 4];

impl Labeller {
    /// Load the embedded font.
    ///
    /// # Errors
    /// [`Error::Encode`] if the embedded font cannot be parsed (a broken build).
    pub fn new() -> Result<Labeller, Error> {
        let font = FontRef::try_from_slice(FONT_BYTES).map_err(|e| Error::Encode {
            format: "text",
            message: format!("the embedded DejaVu Sans font does not parse: {e}"),
        })?;
        Ok(Labeller { font })
    }

    /// Width and height in pixels of `text` at `size` px.
    pub fn measure(&self, text: &str, size: f32) -> (f32, f32) {
        let f = self.font.as_scaled(PxScale::from(size));
        let mut width = 0.0;
        let mut prev = None;
        for c in text.chars() {
            let id = f.glyph_id(c);
            if let Some(p) = prev {
                width += f.kern(p, id);
            }
            width += f.h_advance(id);
            prev = Some(id);
        }
        (width, f.ascent() - f.descent())
    }

    /// Draw `text` at `size` px with its top-left corner at `(x, y)` into `rgba` (`w × h`,
    /// rows top-down), over a box of `background` padded by a fifth of the size. Pixels
    /// outside the picture are skipped.
    #[allow(clippy::too_many_arguments)]
    pub fn draw(
        &self,
        rgba: &mut [u8],
        w: u32,
        h: u32,
        (x, y): (f32, f32),
        size: f32,
        text: &str,
        colour: Rgba,
        background: Option<Rgba>,
    ) {
        let (tw, th) = self.measure(text, size);
        if let Some(bg) = background {
            let pad = size / 5.0;
            let x0 = (x - pad).floor().max(0.0) as u32;
            let y0 = (y - pad).floor().max(0.0) as u32;
            let x1 = ((x + tw + pad).ceil().max(0.0) as u32).min(w);
            let y1 = ((y + th + pad).ceil().max(0.0) as u32).min(h);
            for py in y0..y1 {
                for px in x0..x1 {
                    blend(rgba, w, px, py, bg, 1.0);
                }
            }
        }
        let f = self.font.as_scaled(PxScale::from(size));
        let mut caret = point(x, y + f.ascent());
        let mut prev = None;
        for c in text.chars() {
            let id = f.glyph_id(c);
            if let Some(p) = prev {
                caret.x += f.kern(p, id);
            }
            let glyph = id.with_scale_and_position(size, caret);
            caret.x += f.h_advance(id);
            prev = Some(id);
            let Some(outlined) = self.font.outline_glyph(glyph) else {
                continue;
            };
            let bounds = outlined.px_bounds();
            outlined.draw(|gx, gy, coverage| {
                let px = bounds.min.x as i64 + i64::from(gx);
                let py = bounds.min.y as i64 + i64::from(gy);
                if px >= 0 && py >= 0 && px < i64::from(w) && py < i64::from(h) {
                    blend(rgba, w, px as u32, py as u32, colour, coverage);
                }
            });
        }
    }
}

/// Blend `c` with opacity `alpha·coverage` over the pixel at `(x, y)`.
fn blend(rgba: &mut [u8], w: u32, x: u32, y: u32, c: Rgba, coverage: f32) {
    let i = 4 * (y as usize * w as usize + x as usize);
    let Some(px) = rgba.get_mut(i..i + 4) else {
        return;
    };
    let a = f32::from(c[3]) / 255.0 * coverage.clamp(0.0, 1.0);
    for k in 0..3 {
        let v = f32::from(px[k]) * (1.0 - a) + f32::from(c[k]) * a;
        px[k] = v.round().clamp(0.0, 255.0) as u8;
    }
    px[3] = 255;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_marks_pixels_inside_its_box_only() {
        let l = Labeller::new().unwrap();
        let (w, h) = (80u32, 20u32);
        let mut px = vec![255u8; (4 * w * h) as usize];
        l.draw(
            &mut px,
            w,
            h,
            (2.0, 2.0),
            12.0,
            "R 12.5",
            [0, 0, 0, 255],
            None,
        );
        let (tw, _) = l.measure("R 12.5", 12.0);
        assert!(tw > 20.0 && tw < 60.0, "{tw}");
        let dark = |x: u32, y: u32| px[(4 * (y * w + x)) as usize] < 128;
        let inside = (0..h).flat_map(|y| (0..w).map(move |x| (x, y)));
        let marked: Vec<_> = inside.filter(|&(x, y)| dark(x, y)).collect();
        assert!(marked.len() > 20);
        assert!(marked
            .iter()
            .all(|&(x, y)| x < 2 + tw.ceil() as u32 + 1 && y < 18));
    }
}
