use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use registry::{GridPreset, Task};

use crate::{Error, Morphology};

/// Side of the global variation grid (18 × 18 = 324 cells, the authors' MJCF file sets).
pub const GLOBAL_SIDE: usize = 18;

/// How far (in grid steps, Chebyshev distance) the local set reaches beyond the learning set.
pub const LOCAL_RADIUS: usize = 6;
// `SetKind::Local` states the radius in words, for the command-line help.
const _: () = assert!(LOCAL_RADIUS == 6, "update the doc of SetKind::Local");

/// The default body of `task` (its registry `default_body`: the gym default).
pub fn default_body(task: Task) -> Morphology {
    let [p1, p2] = task.info().default_body();
    Morphology::new(p1, p2)
}

/// A cell of a task's grid: integer indices and the morphology they stand for.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridPoint {
    /// Index along parameter 1.
    pub i: usize,
    /// Index along parameter 2.
    pub j: usize,
    /// The body at this cell.
    pub morph: Morphology,
}

/// The named morphology sets of the paper (§4.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum SetKind {
    /// The gym default body alone.
    Default,
    /// The k×k learning set M.
    Learning,
    /// Unseen cells within 6 grid steps (`LOCAL_RADIUS`) of the learning set.
    Local,
    /// The whole 18×18 grid.
    Global,
}

impl SetKind {
    /// The test sets of the paper, in its order.
    pub const TEST_SETS: [SetKind; 3] = [SetKind::Default, SetKind::Local, SetKind::Global];

    /// The name used on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            SetKind::Default => "default",
            SetKind::Learning => "learning",
            SetKind::Local => "local",
            SetKind::Global => "global",
        }
    }
}

impl FromStr for SetKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        match s.to_ascii_lowercase().as_str() {
            "default" => Ok(SetKind::Default),
            "learning" | "train" => Ok(SetKind::Learning),
            "local" => Ok(SetKind::Local),
            "global" => Ok(SetKind::Global),
            _ => Err(Error::UnknownSet(s.to_string())),
        }
    }
}

impl fmt::Display for SetKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Round a grid value to 9 decimals so that `start + i·step` prints as the decimal it means
/// (0.30000000000000004 → 0.3). Every grid in the paper has at most 3 decimals.
pub(crate) fn clean(v: f64) -> f64 {
    (v * 1e9).round() / 1e9
}

/// A task's morphology grid: cell (i, j) is `(start₁ + i·step₁, start₂ + j·step₂)`.
///
/// Grids are built from integer indices, never from float ranges, so no cell appears or
/// vanishes through rounding (the reference code's `np.arange` does both).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridSpec {
    /// The task this grid varies.
    pub task: Task,
    /// Which start values were chosen.
    pub preset: GridPreset,
    /// Values at cell (0, 0).
    pub start: [f64; 2],
    /// Increments per cell.
    pub step: [f64; 2],
}

impl GridSpec {
    /// The grid of `task` under `preset` (the registry's axes; `docs/fidelity.md`).
    pub fn new(task: Task, preset: GridPreset) -> Self {
        let axes = task.info().grid(preset);
        GridSpec {
            task,
            preset,
            start: axes.start,
            step: axes.step,
        }
    }

    /// The body at cell (i, j).
    pub fn point(&self, i: usize, j: usize) -> GridPoint {
        GridPoint {
            i,
            j,
            morph: Morphology::new(
                clean(self.start[0] + i as f64 * self.step[0]),
                clean(self.start[1] + j as f64 * self.step[1]),
            ),
        }
    }

    /// The task's default body (the registry's `default_body`: the gym default), placed on
    /// this grid: the grid cell when the body is one, else the body itself at the indices of
    /// its nearest cell (the Biped's `paper` grid starts at a width of 22 px, beyond the
    /// default's 8).
    pub fn default_point(&self) -> GridPoint {
        let [p1, p2] = self.task.info().default_body();
        let (i, j) = self.nearest_cell(Morphology::new(p1, p2));
        let cell = self.point(i, j);
        let close = |a: f64, b: f64, step: f64| (a - b).abs() <= 1e-9 * step.abs();
        if close(cell.morph[0], p1, self.step[0]) && close(cell.morph[1], p2, self.step[1]) {
            cell
        } else {
            GridPoint {
                morph: Morphology::new(p1, p2),
                ..cell
            }
        }
    }

    /// The grid cell nearest to `m` (clamped to non-negative indices).
    pub fn nearest_cell(&self, m: Morphology) -> (usize, usize) {
        let idx = |v: f64, a: usize| ((v - self.start[a]) / self.step[a]).round().max(0.0) as usize;
        (idx(m[0], 0), idx(m[1], 1))
    }

    /// Side k of a k×k learning set of `size` morphologies.
    ///
    /// # Errors
    /// [`Error::BadSetSize`] unless `size` is a square of 1..=18.
    pub fn side(size: usize) -> Result<usize, Error> {
        let k = (size as f64).sqrt().round() as usize;
        if k == 0 || k * k != size || k > GLOBAL_SIDE {
            return Err(Error::BadSetSize(size));
        }
        Ok(k)
    }

    /// The k×k learning set of `size` morphologies, in the reference code's order
    /// (parameter 1 outer, parameter 2 inner — the incremental schedule's order).
    ///
    /// # Errors
    /// [`Error::BadSetSize`] unless `size` is a square of 1..=18.
    pub fn learning(&self, size: usize) -> Result<Vec<GridPoint>, Error> {
        let k = Self::side(size)?;
        Ok(self.block(0..k, 0..k))
    }

    /// The global set: every cell of the 18×18 grid, parameter 1 outer.
    pub fn global(&self) -> Vec<GridPoint> {
        self.block(0..GLOBAL_SIDE, 0..GLOBAL_SIDE)
    }

    /// The local set of a learning set of `size`: every grid cell within [`LOCAL_RADIUS`] steps
    /// (Chebyshev distance) of a learning cell that is not itself a learning cell, clipped to
    /// the global grid. Learning sets start at the grid origin, so this is the L-shaped band
    /// `[0, k+6)² \ [0, k)²`: 48 cells for k = 1, 132 for k = 8 (the paper's "at least 36").
    ///
    /// # Errors
    /// [`Error::BadSetSize`] unless `size` is a square of 1..=18.
    pub fn local(&self, size: usize) -> Result<Vec<GridPoint>, Error> {
        let k = Self::side(size)?;
        let outer = (k + LOCAL_RADIUS).min(GLOBAL_SIDE);
        Ok(self
            .block(0..outer, 0..outer)
            .into_iter()
            .filter(|p| p.i >= k || p.j >= k)
            .collect())
    }

    /// A named set for a learning set of `size`.
    ///
    /// # Errors
    /// [`Error::BadSetSize`] unless `size` is a square of 1..=18.
    pub fn set(&self, kind: SetKind, size: usize) -> Result<Vec<GridPoint>, Error> {
        match kind {
            SetKind::Default => Ok(vec![self.default_point()]),
            SetKind::Learning => self.learning(size),
            SetKind::Local => self.local(size),
            SetKind::Global => Ok(self.global()),
        }
    }

    /// The set `kind` (for learning-set size `size`) as `generalist grid` lists it: a CSV of
    /// each cell's indices `i,j` and its two parameters, their units in the header.
    ///
    /// # Errors
    /// As [`set`](Self::set).
    pub fn set_csv(&self, kind: SetKind, size: usize) -> Result<String, Error> {
        let [n1, n2] = self.task.info().params();
        let mut out = format!("i,j,{},{}\n", n1.column_with_unit(), n2.column_with_unit());
        for p in self.set(kind, size)? {
            out.push_str(&format!("{},{},{},{}\n", p.i, p.j, p.morph[0], p.morph[1]));
        }
        Ok(out)
    }

    fn block(&self, is: std::ops::Range<usize>, js: std::ops::Range<usize>) -> Vec<GridPoint> {
        is.flat_map(|i| js.clone().map(move |j| (i, j)))
            .map(|(i, j)| self.point(i, j))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn learning_sets_have_the_paper_sizes_and_order() {
        let g = GridSpec::new(registry::ANT, GridPreset::Reference);
        for (size, k) in [(1, 1), (16, 4), (25, 5), (49, 7), (64, 8)] {
            let set = g.learning(size).unwrap();
            assert_eq!(set.len(), size);
            assert_eq!(set.last().unwrap().i, k - 1);
        }
        let set = g.learning(16).unwrap();
        // parameter 2 varies fastest
        assert_eq!((set[1].i, set[1].j), (0, 1));
        assert_eq!((set[4].i, set[4].j), (1, 0));
        assert_eq!(set[5].morph, Morphology::new(0.3, 0.5));
    }

    #[test]
    fn grid_values_are_clean_decimals() {
        let g = GridSpec::new(registry::ANT, GridPreset::Reference);
        let last = g.point(17, 17).morph;
        assert_eq!(last, Morphology::new(1.9, 2.1));
        let w = GridSpec::new(registry::WALKER2D, GridPreset::Reference)
            .point(17, 17)
            .morph;
        assert_eq!(w, Morphology::new(0.65, 1.1));
        assert_eq!(g.point(2, 0).morph[0].to_string(), "0.4");
    }

    #[test]
    fn bad_sizes_are_rejected() {
        let g = GridSpec::new(registry::CARTPOLE, GridPreset::Reference);
        for bad in [0, 2, 15, 17, 361, 400] {
            assert_eq!(g.learning(bad), Err(Error::BadSetSize(bad)));
        }
        assert_eq!(g.learning(324).unwrap().len(), 324);
    }

    #[test]
    fn local_set_is_the_unseen_band_around_the_learning_set() {
        let g = GridSpec::new(registry::BIPED, GridPreset::Reference);
        assert_eq!(g.local(1).unwrap().len(), 48);
        assert_eq!(g.local(64).unwrap().len(), 14 * 14 - 64);
        assert_eq!(g.local(144).unwrap().len(), 18 * 18 - 144);
        let learn = g.learning(16).unwrap();
        let local = g.local(16).unwrap();
        assert!(local.iter().all(|p| !learn.contains(p)));
        assert!(local.iter().all(|p| p.i < 10 && p.j < 10));
    }

    #[test]
    fn global_set_is_18_by_18_and_contains_the_default() {
        for task in Task::all() {
            for preset in GridPreset::ALL {
                let g = GridSpec::new(task, preset);
                let global = g.global();
                assert_eq!(global.len(), 324);
                let on_grid = !(task == registry::BIPED && preset == GridPreset::Paper);
                assert_eq!(
                    global.contains(&g.default_point()),
                    on_grid,
                    "{task} {preset}"
                );
                // Where the default point sits, checked against the registry's own axes (not
                // against what `default_point` started from, which it returns when it finds no
                // cell): on the grid, the cell at its indices holds the default body; off it,
                // those indices are the nearest cell's, which holds another body.
                let d = g.default_point();
                let body = task.info().default_body();
                let axes = task.info().grid(preset);
                let value = |k: usize, n: usize| axes.start[k] + n as f64 * axes.step[k];
                let off = |k: usize, n: usize| (value(k, n) - body[k]).abs() / axes.step[k].abs();
                if on_grid {
                    assert!(
                        off(0, d.i) < 1e-9 && off(1, d.j) < 1e-9,
                        "{task} {preset}: {d:?} is not the cell of the default body {body:?}"
                    );
                    assert_eq!(d, g.point(d.i, d.j), "{task} {preset}");
                } else {
                    assert_eq!([d.morph[0], d.morph[1]], body, "{task} {preset}");
                    assert_ne!(d.morph, g.point(d.i, d.j).morph, "{task} {preset}");
                    for (k, n) in [(0, d.i), (1, d.j)] {
                        // The nearest index: half a step away at most, or the first one for a
                        // value below the grid's start.
                        let below = n == 0 && (body[k] - axes.start[k]) / axes.step[k] < 0.0;
                        assert!(
                            off(k, n) <= 0.5 || below,
                            "{task} {preset}: index {n} of parameter {k} is not the nearest"
                        );
                        assert!(off(k, n + 1) >= 0.5, "{task} {preset}: {d:?}");
                        assert!(n == 0 || off(k, n - 1) >= 0.5, "{task} {preset}: {d:?}");
                    }
                }
            }
        }
        let g = GridSpec::new(registry::CARTPOLE, GridPreset::Paper);
        assert_eq!((g.default_point().i, g.default_point().j), (0, 4));
        // The paper's text: leg height from 5 px by 2, width from 22 px by 1.
        let g = GridSpec::new(registry::BIPED, GridPreset::Paper);
        assert_eq!(
            (g.point(0, 0).morph[0], g.point(0, 0).morph[1]),
            (22.0, 5.0)
        );
        assert_eq!(
            (g.point(1, 1).morph[0], g.point(1, 1).morph[1]),
            (23.0, 7.0)
        );
        // The default (8, 34) px lies off that grid: its width is below the first column.
        assert_eq!((g.default_point().i, g.default_point().j), (0, 15));
        let g = GridSpec::new(registry::BIPED, GridPreset::PaperSwapped);
        assert_eq!(
            (g.point(0, 0).morph[0], g.point(0, 0).morph[1]),
            (5.0, 22.0)
        );
        assert_eq!((g.default_point().i, g.default_point().j), (3, 6));
    }

    #[test]
    fn default_is_first_cell_of_reference_grids() {
        for task in Task::all() {
            let g = GridSpec::new(task, GridPreset::Reference);
            assert_eq!(g.learning(1).unwrap()[0], g.default_point());
        }
    }
}
