//! Training schedules: which morphology of the current learning set M the population is
//! evaluated on in each generation (paper §4.3).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

pub use registry::ScheduleKind;

/// The order in which the incremental schedule visits M.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum IncrementalOrder {
    /// Parameter 2 varies fastest: the reference code's grid order, and the paper's "along the
    /// x axis first, then the y axis" read with Fig. 1's axes (x is the Biped's leg length,
    /// its parameter 2). Written `param2_fastest`; `reference` is read as it.
    #[default]
    #[serde(rename = "param2_fastest", alias = "reference")]
    #[cfg_attr(feature = "clap", value(name = "param2-fastest", alias = "reference"))]
    Param2Fastest,
    /// Parameter 1 varies fastest: the paper's sentence read with parameter 1 on x (the other
    /// reading). Written `param1_fastest`; `paper` is read as it.
    #[serde(rename = "param1_fastest", alias = "paper")]
    #[cfg_attr(feature = "clap", value(name = "param1-fastest", alias = "paper"))]
    Param1Fastest,
}

impl std::str::FromStr for IncrementalOrder {
    type Err = registry::UnknownName;
    /// `param2-fastest` (also `param2_fastest`, `reference`) or `param1-fastest` (also
    /// `param1_fastest`, `paper`).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        registry::parse_name(
            "incremental order",
            s,
            &[
                ("param2-fastest", IncrementalOrder::Param2Fastest),
                ("param2_fastest", IncrementalOrder::Param2Fastest),
                ("reference", IncrementalOrder::Param2Fastest),
                ("param1-fastest", IncrementalOrder::Param1Fastest),
                ("param1_fastest", IncrementalOrder::Param1Fastest),
                ("paper", IncrementalOrder::Param1Fastest),
            ],
        )
    }
}

/// Which cells a random walk of step `s` may move to from cell (i, j).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum WalkNeighbourhood {
    /// The 8 compass moves of exactly `s` cells along each moved axis: (i ± s, j), (i, j ± s),
    /// (i ± s, j ± s).
    #[default]
    Compass,
    /// Any move of up to `s` cells in each coordinate: (i + di, j + dj) with |di|, |dj| ≤ s,
    /// not both 0 (the 8-neighbourhood for `s` = 1, where both rules agree).
    UpTo,
}

impl std::str::FromStr for WalkNeighbourhood {
    type Err = registry::UnknownName;
    /// `compass` or `up-to` (also `up_to`).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        registry::parse_name(
            "walk neighbourhood",
            s,
            &[
                ("compass", WalkNeighbourhood::Compass),
                ("up-to", WalkNeighbourhood::UpTo),
                ("up_to", WalkNeighbourhood::UpTo),
            ],
        )
    }
}

/// The neighbours of a body set that is not a grid (a file of bodies, a sample, an N-D
/// lattice): who is next to whom, and the bodies exactly 1 and 5 hops away, which the walks of
/// step 1 and 5 move to. A body-set run's cells are `(k, 0)`, `k` the body's row; the graph is
/// over the rows.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyGraph {
    /// rings[0][k]: the bodies 1 hop from body k; rings[1][k]: exactly 5 hops.
    rings: [Vec<Vec<usize>>; 2],
}

impl BodyGraph {
    /// The graph of `adjacency` (body k's neighbours; made symmetric here).
    ///
    /// # Panics
    /// When a neighbour index is out of range.
    pub fn new(adjacency: &[Vec<usize>]) -> Self {
        let n = adjacency.len();
        let mut sym: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (k, near) in adjacency.iter().enumerate() {
            for &j in near {
                assert!(j < n, "neighbour {j} of body {k} beyond the {n} bodies");
                if j != k {
                    sym[k].push(j);
                    sym[j].push(k);
                }
            }
        }
        for near in &mut sym {
            near.sort_unstable();
            near.dedup();
        }
        // Hop distances by breadth-first search from every body.
        let mut ring1 = Vec::with_capacity(n);
        let mut ring5 = Vec::with_capacity(n);
        let mut hops = vec![usize::MAX; n];
        let mut queue = std::collections::VecDeque::new();
        for k in 0..n {
            hops.fill(usize::MAX);
            hops[k] = 0;
            queue.clear();
            queue.push_back(k);
            while let Some(v) = queue.pop_front() {
                if hops[v] == 5 {
                    continue;
                }
                for &w in &sym[v] {
                    if hops[w] == usize::MAX {
                        hops[w] = hops[v] + 1;
                        queue.push_back(w);
                    }
                }
            }
            ring1.push((0..n).filter(|&j| hops[j] == 1).collect());
            ring5.push((0..n).filter(|&j| hops[j] == 5).collect());
        }
        BodyGraph {
            rings: [ring1, ring5],
        }
    }

    /// The bodies exactly `step` (1 or 5) hops from body `k`.
    pub fn ring(&self, k: usize, step: usize) -> &[usize] {
        let r = if step == 1 {
            &self.rings[0]
        } else {
            &self.rings[1]
        };
        r.get(k).map_or(&[], Vec::as_slice)
    }

    /// Bodies in the graph.
    pub fn len(&self) -> usize {
        self.rings[0].len()
    }

    /// Whether it has no body.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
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
    /// The incremental schedule's visiting order (indices into `cells`).
    order: Vec<usize>,
    neighbourhood: WalkNeighbourhood,
    pos: Option<usize>,
    rng: ChaCha8Rng,
    /// A body-set run's neighbours (derived from its bodies, so supplied again on resume,
    /// never saved).
    #[serde(skip)]
    graph: Option<std::sync::Arc<BodyGraph>>,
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
        let order = (0..cells.len()).collect();
        Schedule {
            kind,
            cells,
            order,
            neighbourhood: WalkNeighbourhood::default(),
            pos: None,
            rng: ChaCha8Rng::seed_from_u64(seed),
            graph: None,
        }
    }

    /// Walk on `graph` instead of the grid: the cells are `(k, 0)`, `k` a row of the body set.
    #[must_use]
    pub fn with_graph(mut self, graph: Option<std::sync::Arc<BodyGraph>>) -> Self {
        self.graph = graph;
        self
    }

    pub(crate) fn set_graph(&mut self, graph: Option<std::sync::Arc<BodyGraph>>) {
        self.graph = graph;
    }

    /// Visit M in `order` when incremental (default [`IncrementalOrder::Param2Fastest`], the order
    /// `cells` were given in).
    #[must_use]
    pub fn with_order(mut self, order: IncrementalOrder) -> Self {
        let mut idx: Vec<usize> = (0..self.cells.len()).collect();
        if order == IncrementalOrder::Param1Fastest {
            idx.sort_by_key(|&k| (self.cells[k].1, self.cells[k].0));
        }
        self.order = idx;
        self
    }

    /// The random walks' neighbourhood (default [`WalkNeighbourhood::Compass`]).
    #[must_use]
    pub fn with_neighbourhood(mut self, neighbourhood: WalkNeighbourhood) -> Self {
        self.neighbourhood = neighbourhood;
        self
    }

    /// Check a deserialised schedule (a damaged checkpoint must not panic later).
    pub(crate) fn is_consistent(&self) -> bool {
        let n = self.cells.len();
        let mut sorted = self.order.clone();
        sorted.sort_unstable();
        n > 0 && sorted.iter().copied().eq(0..n) && self.pos.is_none_or(|p| p < n)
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
            (ScheduleKind::Incremental, None) => self.order[0],
            (ScheduleKind::Incremental, Some(p)) => {
                let at = self.order.iter().position(|&k| k == p).unwrap_or(n - 1);
                self.order[(at + 1) % n]
            }
            (ScheduleKind::Random, _) | (_, None) => self.rng.gen_range(0..n),
            (ScheduleKind::Walk1, Some(p)) => self.walk(p, 1),
            (ScheduleKind::Walk5, Some(p)) => self.walk(p, 5),
        };
        self.pos = Some(next);
        next
    }

    /// A walk on the body graph: uniformly to one of the bodies of M exactly `step` hops away,
    /// else (none in M) to a uniformly random body of M. No allocation per generation.
    fn graph_walk(&mut self, graph: &BodyGraph, p: usize, step: usize) -> usize {
        let ring = graph.ring(self.cells[p].0, step);
        let in_m = |k: &usize| self.cells.iter().position(|c| c.0 == *k);
        let count = ring.iter().filter_map(in_m).count();
        if count == 0 {
            return self.rng.gen_range(0..self.cells.len());
        }
        let pick = self.rng.gen_range(0..count);
        ring.iter().filter_map(in_m).nth(pick).unwrap_or(p)
    }

    fn walk(&mut self, p: usize, step: isize) -> usize {
        if let Some(graph) = self.graph.clone() {
            return self.graph_walk(&graph, p, step.unsigned_abs());
        }
        let (i, j) = self.cells[p];
        // Up to (2·5 + 1)² − 1 = 120 candidates; no allocation per generation.
        let mut options = [0usize; 120];
        let mut count = 0;
        let (reach, stride) = match self.neighbourhood {
            WalkNeighbourhood::Compass => (1, step),
            WalkNeighbourhood::UpTo => (step, 1),
        };
        for di in -reach..=reach {
            for dj in -reach..=reach {
                if (di, dj) == (0, 0) {
                    continue;
                }
                let ni = i as isize + di * stride;
                let nj = j as isize + dj * stride;
                if ni < 0 || nj < 0 {
                    continue;
                }
                let target = (ni as usize, nj as usize);
                if let Some(k) = self.cells.iter().position(|&c| c == target) {
                    if count < options.len() {
                        options[count] = k;
                        count += 1;
                    }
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
    fn walks_on_a_body_graph_move_exactly_their_hops_inside_m() {
        // A path 0 - 1 - 2 - ... - 9, given one way only.
        let adjacency: Vec<Vec<usize>> = (0..10)
            .map(|k| if k < 9 { vec![k + 1] } else { vec![] })
            .collect();
        let g = std::sync::Arc::new(BodyGraph::new(&adjacency));
        assert_eq!(g.ring(4, 1), [3, 5]);
        assert_eq!(g.ring(0, 5), [5]);
        assert_eq!(g.ring(7, 5), [2]);
        let cells: Vec<(usize, usize)> = (0..10).map(|k| (k, 0)).collect();
        let mut s =
            Schedule::new(ScheduleKind::Walk1, cells.clone(), 4).with_graph(Some(g.clone()));
        let mut at = s.next_index();
        for _ in 0..200 {
            let next = s.next_index();
            assert_eq!(cells[at].0.abs_diff(cells[next].0), 1, "{at} -> {next}");
            at = next;
        }
        let mut s5 =
            Schedule::new(ScheduleKind::Walk5, cells.clone(), 4).with_graph(Some(g.clone()));
        let mut at = s5.next_index();
        for _ in 0..200 {
            let next = s5.next_index();
            assert_eq!(cells[at].0.abs_diff(cells[next].0), 5, "{at} -> {next}");
            at = next;
        }
        // M without body 5's neighbours: 5 jumps anywhere in M; the others keep to the graph.
        let m: Vec<(usize, usize)> = [0, 1, 2, 5, 8, 9].iter().map(|&k| (k, 0)).collect();
        let mut s = Schedule::new(ScheduleKind::Walk1, m.clone(), 2).with_graph(Some(g));
        let mut at = s.next_index();
        for _ in 0..300 {
            let next = s.next_index();
            if m[at].0 != 5 {
                assert_eq!(
                    m[at].0.abs_diff(m[next].0),
                    1,
                    "{:?} -> {:?}",
                    m[at],
                    m[next]
                );
            }
            at = next;
        }
        // Without the graph the same cells walk as a 10 x 1 grid strip: the same moves here,
        // but a grid walk of step 5 from (0, 0) could reach (5, 0) only.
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
    fn paper_incremental_order_varies_parameter_1_fastest() {
        let mut s = Schedule::new(ScheduleKind::Incremental, square(2), 0)
            .with_order(IncrementalOrder::Param1Fastest);
        let cells = square(2);
        let seq: Vec<(usize, usize)> = (0..5).map(|_| cells[s.next_index()]).collect();
        assert_eq!(seq, [(0, 0), (1, 0), (0, 1), (1, 1), (0, 0)]);
        // Files written before the readings were named still read back.
        let old: IncrementalOrder = serde_json::from_str("\"paper\"").unwrap();
        assert_eq!(old, IncrementalOrder::Param1Fastest);
        let old: IncrementalOrder = serde_json::from_str("\"reference\"").unwrap();
        assert_eq!(old, IncrementalOrder::Param2Fastest);
        assert_eq!(
            serde_json::to_string(&IncrementalOrder::default()).unwrap(),
            "\"param2_fastest\""
        );
    }

    #[test]
    fn up_to_walk5_moves_at_most_five_in_each_coordinate_and_reaches_near_cells() {
        let cells = square(8);
        let mut s = Schedule::new(ScheduleKind::Walk5, cells.clone(), 5)
            .with_neighbourhood(WalkNeighbourhood::UpTo);
        let mut prev = cells[s.next_index()];
        let mut small_moves = 0;
        for _ in 0..3000 {
            let cur = cells[s.next_index()];
            let (di, dj) = (cur.0.abs_diff(prev.0), cur.1.abs_diff(prev.1));
            assert!(
                di <= 5 && dj <= 5 && (di, dj) != (0, 0),
                "{prev:?} -> {cur:?}"
            );
            if di.max(dj) < 5 {
                small_moves += 1;
            }
            prev = cur;
        }
        assert!(small_moves > 1000, "{small_moves}");
        // On a 4×4 set it never has to jump.
        let mut four = Schedule::new(ScheduleKind::Walk5, square(4), 2)
            .with_neighbourhood(WalkNeighbourhood::UpTo);
        let c4 = square(4);
        let mut prev = c4[four.next_index()];
        for _ in 0..500 {
            let cur = c4[four.next_index()];
            assert_ne!(cur, prev);
            prev = cur;
        }
    }

    #[test]
    fn walks_on_a_set_with_holes_move_along_its_cells_only() {
        // An L-shaped set, as left behind by branching: (1, 1), (1, 2), (2, 1), … are holes.
        //   (0,0) (0,1) (0,2)
        //   (1,0)
        //   (2,0)
        // Every cell has a neighbour in the set, so a step-1 walk never jumps: it takes exactly
        // these moves (both ways), and over 1000 generations takes each of them.
        let cells = vec![(0, 0), (0, 1), (0, 2), (1, 0), (2, 0)];
        let edges = [
            ((0, 0), (0, 1)),
            ((0, 1), (0, 2)),
            ((0, 0), (1, 0)),
            ((1, 0), (2, 0)),
            ((0, 1), (1, 0)),
        ];
        let want: std::collections::BTreeSet<_> =
            edges.iter().flat_map(|&(a, b)| [(a, b), (b, a)]).collect();
        let mut s = Schedule::new(ScheduleKind::Walk1, cells.clone(), 1);
        let mut prev = cells[s.next_index()];
        let mut seen = std::collections::BTreeSet::new();
        for _ in 0..1000 {
            let cur = cells[s.next_index()];
            assert!(want.contains(&(prev, cur)), "{prev:?} -> {cur:?}");
            seen.insert((prev, cur));
            prev = cur;
        }
        assert_eq!(seen, want);
        // A step-5 walk on the same set has no neighbour anywhere: each generation is a
        // uniform jump, so it reaches every cell about equally often, may stay on a cell, and
        // (unlike a walk) moves between cells that are not neighbours.
        let mut jump = Schedule::new(ScheduleKind::Walk5, cells.clone(), 1);
        let seq: Vec<usize> = (0..500).map(|_| jump.next_index()).collect();
        let mut counts = [0usize; 5];
        for &k in &seq {
            counts[k] += 1;
        }
        assert!(counts.iter().all(|&c| (60..140).contains(&c)), "{counts:?}");
        assert!(seq.windows(2).any(|w| w[0] == w[1]));
        assert!(seq
            .windows(2)
            .any(|w| (cells[w[0]], cells[w[1]]) == ((0, 2), (2, 0))));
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
