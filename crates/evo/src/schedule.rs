//! Training schedules: which morphology of the current learning set M the population is
//! evaluated on in each generation (paper §4.3).

use std::fmt;
use std::str::FromStr;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The four schedules of the paper.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScheduleKind {
    /// Cycle through M in grid order (parameter 2 fastest), as the reference code does.
    #[default]
    Incremental,
    /// A uniformly random cell of M each generation.
    Random,
    /// A random walk with step 1: start at a random cell, then move to a uniformly chosen
    /// cell among the up to 8 cells one step away (compass directions) that belong to M.
    Walk1,
    /// The same walk with step 5: moves of exactly 5 cells along each moved axis.
    Walk5,
}

impl ScheduleKind {
    /// All schedules.
    pub const ALL: [ScheduleKind; 4] = [
        ScheduleKind::Incremental,
        ScheduleKind::Random,
        ScheduleKind::Walk1,
        ScheduleKind::Walk5,
    ];

    /// Name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            ScheduleKind::Incremental => "incremental",
            ScheduleKind::Random => "random",
            ScheduleKind::Walk1 => "walk1",
            ScheduleKind::Walk5 => "walk5",
        }
    }
}

impl fmt::Display for ScheduleKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ScheduleKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        ScheduleKind::ALL
            .into_iter()
            .find(|k| k.name() == s.to_ascii_lowercase())
            .ok_or_else(|| {
                format!("unknown schedule `{s}`: expected incremental, random, walk1 or walk5")
            })
    }
}

/// A schedule in progress over a set of grid cells. Serialisable, so a resumed run continues
/// the same sequence.
///
/// Random walks treat cells outside M as walls: only neighbours inside M are candidates. A
/// cell with no neighbour in M (a step-5 walk on a 4×4 set, or an island left by branching)
/// jumps to a uniformly random cell of M instead.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Schedule {
    kind: ScheduleKind,
    cells: Vec<(usize, usize)>,
    pos: Option<usize>,
    rng: ChaCha8Rng,
}

impl Schedule {
    /// A schedule of `kind` over `cells` (the grid cells of M, in grid order).
    ///
    /// # Panics
    /// When `cells` is empty.
    pub fn new(kind: ScheduleKind, cells: Vec<(usize, usize)>, seed: u64) -> Self {
        assert!(
            !cells.is_empty(),
            "a schedule needs at least one morphology"
        );
        Schedule {
            kind,
            cells,
            pos: None,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// The schedule's kind.
    pub fn kind(&self) -> ScheduleKind {
        self.kind
    }

    /// The cells it schedules over.
    pub fn cells(&self) -> &[(usize, usize)] {
        &self.cells
    }

    /// Index (into `cells`) of the morphology for the next generation.
    pub fn next_index(&mut self) -> usize {
        let n = self.cells.len();
        let next = match (self.kind, self.pos) {
            (ScheduleKind::Incremental, None) => 0,
            (ScheduleKind::Incremental, Some(p)) => (p + 1) % n,
            (ScheduleKind::Random, _) | (_, None) => self.rng.gen_range(0..n),
            (ScheduleKind::Walk1, Some(p)) => self.walk(p, 1),
            (ScheduleKind::Walk5, Some(p)) => self.walk(p, 5),
        };
        self.pos = Some(next);
        next
    }

    fn walk(&mut self, p: usize, step: isize) -> usize {
        let (i, j) = self.cells[p];
        let mut options = [0usize; 8];
        let mut count = 0;
        for di in -1..=1isize {
            for dj in -1..=1isize {
                if (di, dj) == (0, 0) {
                    continue;
                }
                let ni = i as isize + di * step;
                let nj = j as isize + dj * step;
                if ni < 0 || nj < 0 {
                    continue;
                }
                let target = (ni as usize, nj as usize);
                if let Some(k) = self.cells.iter().position(|&c| c == target) {
                    options[count] = k;
                    count += 1;
                }
            }
        }
        if count == 0 {
            self.rng.gen_range(0..self.cells.len())
        } else {
            options[self.rng.gen_range(0..count)]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(k: usize) -> Vec<(usize, usize)> {
        (0..k).flat_map(|i| (0..k).map(move |j| (i, j))).collect()
    }

    #[test]
    fn incremental_cycles_in_grid_order() {
        let mut s = Schedule::new(ScheduleKind::Incremental, square(2), 0);
        let seq: Vec<usize> = (0..6).map(|_| s.next_index()).collect();
        assert_eq!(seq, [0, 1, 2, 3, 0, 1]);
        let mut one = Schedule::new(ScheduleKind::Incremental, square(1), 0);
        assert_eq!((one.next_index(), one.next_index()), (0, 0));
    }

    #[test]
    fn random_covers_the_set_uniformly() {
        let mut s = Schedule::new(ScheduleKind::Random, square(4), 3);
        let mut counts = [0usize; 16];
        for _ in 0..16_000 {
            counts[s.next_index()] += 1;
        }
        assert!(
            counts.iter().all(|&c| (800..1200).contains(&c)),
            "{counts:?}"
        );
    }

    #[test]
    fn walk1_moves_to_a_neighbour_every_generation() {
        let cells = square(8);
        let mut s = Schedule::new(ScheduleKind::Walk1, cells.clone(), 11);
        let mut prev = cells[s.next_index()];
        let mut visited = std::collections::HashSet::new();
        for _ in 0..5000 {
            let cur = cells[s.next_index()];
            let di = cur.0.abs_diff(prev.0);
            let dj = cur.1.abs_diff(prev.1);
            assert!(
                di <= 1 && dj <= 1 && (di, dj) != (0, 0),
                "{prev:?} -> {cur:?}"
            );
            visited.insert(cur);
            prev = cur;
        }
        assert_eq!(visited.len(), 64);
    }

    #[test]
    fn walk5_moves_exactly_five_cells_or_jumps_when_stuck() {
        let cells = square(8);
        let mut s = Schedule::new(ScheduleKind::Walk5, cells.clone(), 5);
        let mut prev = cells[s.next_index()];
        for _ in 0..2000 {
            let cur = cells[s.next_index()];
            for (a, b) in [(cur.0, prev.0), (cur.1, prev.1)] {
                assert!(
                    a.abs_diff(b) == 0 || a.abs_diff(b) == 5,
                    "{prev:?} -> {cur:?}"
                );
            }
            assert_ne!(cur, prev);
            prev = cur;
        }
        // On a 4×4 set no cell has a neighbour 5 away: every move is a uniform jump.
        let mut stuck = Schedule::new(ScheduleKind::Walk5, square(4), 5);
        let seen: std::collections::HashSet<usize> =
            (0..2000).map(|_| stuck.next_index()).collect();
        assert_eq!(seen.len(), 16);
    }

    #[test]
    fn walks_stay_inside_a_set_with_holes() {
        // An L-shaped set, as left behind by branching.
        let cells = vec![(0, 0), (0, 1), (0, 2), (1, 0), (2, 0)];
        let mut s = Schedule::new(ScheduleKind::Walk1, cells.clone(), 1);
        for _ in 0..1000 {
            assert!(s.next_index() < cells.len());
        }
    }

    #[test]
    fn a_deserialised_schedule_continues_the_same_sequence() {
        let mut a = Schedule::new(ScheduleKind::Walk1, square(5), 9);
        for _ in 0..17 {
            a.next_index();
        }
        let mut b: Schedule = serde_json::from_str(&serde_json::to_string(&a).unwrap()).unwrap();
        let sa: Vec<usize> = (0..50).map(|_| a.next_index()).collect();
        let sb: Vec<usize> = (0..50).map(|_| b.next_index()).collect();
        assert_eq!(sa, sb);
    }
}
