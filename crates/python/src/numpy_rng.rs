//! numpy's `PCG64` bit generator and the two `Generator` methods Gymnasium's resets call
//! (`uniform`, `integers`), bit for bit, so that an env's start draws are made natively — in
//! the worker threads of a vector env — from the state of the env's own `np_random`, which the
//! Python side hands over and takes back (`bit_generator.state`).
//!
//! numpy's `standard_normal` (a ziggurat over numpy's own tables) is not reproduced: a task
//! whose reset draws normals (Ant's velocity noise) has its draws made by numpy in Python.

use ::tasks::biped::{terrain_from, TerrainDraw};
use ::tasks::StartDraw;
use morph::biped::TERRAIN_LENGTH;

/// PCG's 128-bit LCG multiplier, as numpy's `PCG64` uses it.
const MULTIPLIER: u128 = 0x2360_ED05_1FC6_5DA4_4385_DF64_9FCC_F645;

/// The state of a numpy `PCG64` bit generator: the 128-bit LCG state and increment, and the
/// buffered upper half of a 64-bit output that numpy keeps for its next 32-bit draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct NumpyPcg64 {
    state: u128,
    inc: u128,
    has_uint32: bool,
    uinteger: u32,
}

/// [`NumpyPcg64`] as the Python side passes it: `(state, inc, has_uint32, uinteger)`, the
/// fields of numpy's `PCG64.state` dict.
pub(crate) type Pcg64Parts = (u128, u128, bool, u32);

impl NumpyPcg64 {
    /// The generator whose `bit_generator.state` has these fields.
    pub(crate) fn from_parts((state, inc, has_uint32, uinteger): Pcg64Parts) -> Self {
        NumpyPcg64 {
            state,
            inc,
            has_uint32,
            uinteger,
        }
    }

    /// The fields to set back into numpy's `bit_generator.state`.
    pub(crate) fn parts(&self) -> Pcg64Parts {
        (self.state, self.inc, self.has_uint32, self.uinteger)
    }

    /// numpy's `next_uint64`: advance the LCG, then the XSL-RR output of the new state.
    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_mul(MULTIPLIER).wrapping_add(self.inc);
        // Truncations by design: the high and low halves of the 128-bit state.
        let folded = ((self.state >> 64) as u64) ^ (self.state as u64);
        folded.rotate_right((self.state >> 122) as u32)
    }

    /// numpy's `next_uint32`: the low half of a fresh 64-bit output, keeping the high half for
    /// the next call.
    fn next_u32(&mut self) -> u32 {
        if self.has_uint32 {
            self.has_uint32 = false;
            return self.uinteger;
        }
        let next = self.next_u64();
        self.has_uint32 = true;
        self.uinteger = (next >> 32) as u32;
        next as u32
    }

    /// numpy's `next_double`: 53 random bits in `[0, 1)`.
    fn next_double(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// `Generator.uniform(low, high)`: `low + (high - low) * next_double`.
    pub(crate) fn uniform(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.next_double()
    }

    /// `Generator.integers(low, high)` for a span below 2³² (Gymnasium's draws): numpy's
    /// Lemire rejection over 32-bit draws.
    pub(crate) fn integers(&mut self, low: i64, high: i64) -> i64 {
        debug_assert!(high > low && high - low <= 1 << 32);
        // The inclusive span, as numpy computes it (`high - 1 - low`).
        let span = (high - 1 - low) as u32;
        if span == 0 {
            return low;
        }
        if span == u32::MAX {
            return low + i64::from(self.next_u32());
        }
        let exclusive = span + 1;
        let mut m = u64::from(self.next_u32()) * u64::from(exclusive);
        if (m as u32) < exclusive {
            let threshold = (u32::MAX - span) % exclusive;
            while (m as u32) < threshold {
                m = u64::from(self.next_u32()) * u64::from(exclusive);
            }
        }
        low + (m >> 32) as i64
    }

    /// Whether every group of `groups` can be drawn here (none is a normal draw).
    pub(crate) fn can_draw(groups: &[StartDraw]) -> bool {
        !groups.iter().any(|g| matches!(g, StartDraw::Normal { .. }))
    }

    /// Draw one episode's start, as Gymnasium's `reset` draws it from `np_random`, into `out`
    /// (cleared first) in the layout `Env::reset_from` takes; the generator moves on as numpy's
    /// would. `groups` must pass [`Self::can_draw`] (a normal group draws nothing here).
    pub(crate) fn draw_start(&mut self, groups: &[StartDraw], out: &mut Vec<f64>) {
        out.clear();
        for g in groups {
            match *g {
                StartDraw::Uniform { low, high, n } => {
                    out.extend((0..n).map(|_| self.uniform(low, high)));
                }
                StartDraw::Skip { n } => {
                    for _ in 0..n {
                        self.next_double();
                    }
                }
                StartDraw::Terrain {
                    length,
                    startpad: _,
                    grass,
                } => {
                    debug_assert_eq!(length, TERRAIN_LENGTH);
                    let grass = i64::try_from(grass).unwrap_or(i64::MAX);
                    let mut heights = [0.0; TERRAIN_LENGTH];
                    let Ok(()) = terrain_from(
                        |d| {
                            let v = match d {
                                TerrainDraw::Kick => self.uniform(-1.0, 1.0),
                                TerrainDraw::Counter => self.integers(grass / 2, grass) as f64,
                            };
                            out.push(v);
                            Ok::<f64, std::convert::Infallible>(v)
                        },
                        &mut heights,
                    );
                }
                StartDraw::Normal { .. } => debug_assert!(false, "normal draws are numpy's"),
            }
        }
    }
}
