//! A deterministic median-cut palette for GIF frames.
//!
//! Colours are binned at 5 bits per channel (32768 bins, each remembering the exact mean colour
//! of its pixels); boxes of bins are split, the most populous-and-widest first, at the weighted
//! median of their longest channel until there are as many boxes as palette entries; each box's
//! entry is the mean colour of its pixels, and each pixel takes its bin's box. No randomness and
//! no floating-point accumulation order issues: the same frame always gives the same palette and
//! indices, and a frame with few colours (the 2-D tasks' flat fills) keeps them exactly.

/// A palette and the bin → entry table for one frame.
#[derive(Clone, Debug)]
pub struct Palette {
    colours: Vec<[u8; 3]>,
    lut: Vec<u8>,
}

const BINS: usize = 1 << 15;

fn key(p: &[u8]) -> usize {
    (usize::from(p[0] >> 3) << 10) | (usize::from(p[1] >> 3) << 5) | usize::from(p[2] >> 3)
}

fn channel(k: usize, c: usize) -> usize {
    (k >> (10 - 5 * c)) & 31
}

/// One occupied bin: its key, pixel count and the sums of its exact colours.
#[derive(Clone, Copy, Debug)]
struct Bin {
    key: usize,
    count: u64,
    sum: [u64; 3],
}

impl Palette {
    /// The palette of at most `max` (≤ 256) colours for `rgba` (alpha ignored).
    pub fn median_cut(rgba: &[u8], max: usize) -> Palette {
        let max = max.clamp(1, 256);
        let mut count = vec![0u64; BINS];
        let mut sum = vec![[0u64; 3]; BINS];
        for p in rgba.chunks_exact(4) {
            let k = key(p);
            count[k] += 1;
            for c in 0..3 {
                sum[k][c] += u64::from(p[c]);
            }
        }
        let mut bins: Vec<Bin> = (0..BINS)
            .filter(|&k| count[k] > 0)
            .map(|k| Bin {
                key: k,
                count: count[k],
                sum: sum[k],
            })
            .collect();
        // Boxes are ranges of `bins`; splitting reorders inside a range only.
        let mut boxes: Vec<(usize, usize)> = if bins.is_empty() {
            Vec::new()
        } else {
            vec![(0, bins.len())]
        };
        while boxes.len() < max {
            // The box to split: most pixels × widest channel range, first on ties.
            let mut best: Option<(usize, u64, usize)> = None;
            for (i, &(a, b)) in boxes.iter().enumerate() {
                if b - a < 2 {
                    continue;
                }
                let (axis, range) = longest_axis(&bins[a..b]);
                let pop: u64 = bins[a..b].iter().map(|x| x.count).sum();
                let score = pop * range as u64;
                if best.is_none_or(|(_, s, _)| score > s) {
                    best = Some((i, score, axis));
                }
            }
            let Some((i, _, axis)) = best else {
                break;
            };
            let (a, b) = boxes[i];
            let part = &mut bins[a..b];
            part.sort_by_key(|x| (channel(x.key, axis), x.key));
            let total: u64 = part.iter().map(|x| x.count).sum();
            let mut acc = 0;
            let mut cut = 1;
            for (j, x) in part.iter().enumerate() {
                acc += x.count;
                if 2 * acc >= total {
                    cut = (j + 1).clamp(1, part.len() - 1);
                    break;
                }
            }
            boxes[i] = (a, a + cut);
            boxes.push((a + cut, b));
        }
        let mut lut = vec![0u8; BINS];
        let colours = boxes
            .iter()
            .enumerate()
            .map(|(i, &(a, b))| {
                let mut s = [0u64; 3];
                let mut n = 0;
                for x in &bins[a..b] {
                    lut[x.key] = i as u8;
                    n += x.count;
                    for (t, v) in s.iter_mut().zip(x.sum) {
                        *t += v;
                    }
                }
                // Rounded integer mean.
                s.map(|v| ((2 * v + n) / (2 * n)) as u8)
            })
            .collect::<Vec<_>>();
        let colours = if colours.is_empty() {
            vec![[0, 0, 0]]
        } else {
            colours
        };
        Palette { colours, lut }
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.colours.len()
    }

    /// Whether the palette is empty (never: an empty frame gets one black entry).
    pub fn is_empty(&self) -> bool {
        self.colours.is_empty()
    }

    /// The entries as `r, g, b, r, g, b, …`.
    pub fn rgb(&self) -> Vec<u8> {
        self.colours.iter().flatten().copied().collect()
    }

    /// Each pixel's entry, written into `out` (resized to the pixel count).
    pub fn index(&self, rgba: &[u8], out: &mut Vec<u8>) {
        out.clear();
        out.extend(rgba.chunks_exact(4).map(|p| self.lut[key(p)]));
    }
}

fn longest_axis(bins: &[Bin]) -> (usize, usize) {
    let mut lo = [31usize; 3];
    let mut hi = [0usize; 3];
    for b in bins {
        for c in 0..3 {
            let v = channel(b.key, c);
            lo[c] = lo[c].min(v);
            hi[c] = hi[c].max(v);
        }
    }
    let mut axis = 0;
    for c in 1..3 {
        if hi[c] - lo[c] > hi[axis] - lo[axis] {
            axis = c;
        }
    }
    (axis, hi[axis] - lo[axis])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn few_colours_are_kept_exactly() {
        let colours = [[215u8, 215, 255], [102, 153, 76], [127, 51, 229], [0, 0, 0]];
        let rgba: Vec<u8> = (0..1000)
            .flat_map(|i| {
                let c = colours[i % 4];
                [c[0], c[1], c[2], 255]
            })
            .collect();
        let p = Palette::median_cut(&rgba, 256);
        assert_eq!(p.len(), 4);
        let mut idx = Vec::new();
        p.index(&rgba, &mut idx);
        for (i, &k) in idx.iter().enumerate() {
            assert_eq!(p.colours[k as usize], colours[i % 4]);
        }
    }

    #[test]
    fn gradients_get_the_full_palette_deterministically() {
        let rgba: Vec<u8> = (0..256 * 256)
            .flat_map(|i| [(i % 256) as u8, (i / 256) as u8, 128, 255])
            .collect();
        let a = Palette::median_cut(&rgba, 256);
        let b = Palette::median_cut(&rgba, 256);
        assert_eq!(a.len(), 256);
        assert_eq!(a.rgb(), b.rgb());
        let mut idx = Vec::new();
        a.index(&rgba, &mut idx);
        // Every pixel lands within a few levels of its colour.
        let worst = rgba
            .chunks_exact(4)
            .zip(&idx)
            .map(|(p, &k)| {
                let c = a.colours[k as usize];
                (0..3)
                    .map(|j| (i32::from(p[j]) - i32::from(c[j])).abs())
                    .max()
                    .unwrap()
            })
            .max()
            .unwrap();
        assert!(worst <= 16, "{worst}");
    }
}
