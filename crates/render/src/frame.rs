//! The picture type every drawer and encoder shares.

/// One RGBA picture, rows top-down, 4 bytes a pixel (alpha always 255).
#[derive(Clone, PartialEq, Eq)]
pub struct Frame {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// `width × height × 4` bytes.
    pub rgba: Vec<u8>,
}

impl std::fmt::Debug for Frame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Frame({}×{})", self.width, self.height)
    }
}

impl Frame {
    /// A frame filled with `rgba`.
    pub fn filled(width: u32, height: u32, rgba: [u8; 4]) -> Frame {
        Frame {
            width,
            height,
            rgba: rgba.repeat(width as usize * height as usize),
        }
    }

    /// The pixel at `(x, y)`.
    ///
    /// # Panics
    /// Outside the frame.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        assert!(x < self.width && y < self.height, "({x}, {y}) is outside");
        let i = 4 * (y as usize * self.width as usize + x as usize);
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// The `w × h` region at `(x, y)` as a new frame.
    ///
    /// # Panics
    /// When the region leaves the frame.
    pub fn crop(&self, x: u32, y: u32, w: u32, h: u32) -> Frame {
        assert!(
            x + w <= self.width && y + h <= self.height,
            "crop leaves the frame"
        );
        let mut rgba = Vec::with_capacity(4 * w as usize * h as usize);
        for row in y..y + h {
            let start = 4 * (row as usize * self.width as usize + x as usize);
            rgba.extend_from_slice(&self.rgba[start..start + 4 * w as usize]);
        }
        Frame {
            width: w,
            height: h,
            rgba,
        }
    }
}
