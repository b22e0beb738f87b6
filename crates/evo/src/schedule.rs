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

/// The neighbours of a body set that is not the paper's grid, over its rows (a body-set run's
/// cells are `(k, 0)`, `k` the body's row).
///
/// - A **lattice** (`--lattice`) walks as the grid does, on its own indices: a walk of step `s`
///   moves as [`WalkNeighbourhood`] says, generalised to N axes (compass: `s` lattice steps
///   along each moved axis, any non-empty set of axes moved; up-to: up to `s` steps along every
///   axis), and the incremental schedule's [`IncrementalOrder`] names which end of the axis
///   order varies fastest. A lattice equal to the paper's k×k learning grid walks as
///   `--set-size k²` does, draw for draw.
/// - **Any other set** (a file, a sample, a program's list) walks on a graph: each body joined
///   to its `k` nearest, both ways. A walk of step `s` moves to a body exactly `s` hops away
///   (compass) or 1 to `s` hops away (up-to).
#[derive(Clone, Debug, PartialEq)]
pub struct BodyGraph {
    kind: GraphKind,
}

#[derive(Clone, Debug, PartialEq)]
enum GraphKind {
    Lattice {
        /// coords[k]: body k's index along each axis, in the space's order.
        coords: Vec<Vec<usize>>,
        /// The axes in the order the bodies are listed in: the first outermost, the last
        /// fastest.
        listing: Vec<usize>,
    },
    Hops {
        /// within[k]: the bodies 1 to [`MAX_HOPS`] hops from body k, by row, with their hops
        /// (rows as `u32`: the balls are most of a large body set's memory).
        within: Vec<Vec<(u32, u8)>>,
    },
}

/// The longest walk step (the paper's walks: 1 and 5).
const MAX_HOPS: u8 = 5;

impl BodyGraph {
    /// The graph of `adjacency` (body k's neighbours; made symmetric here).
    ///
    /// # Panics
    /// When a neighbour index is out of range, or there are more than `u32::MAX` bodies (a
    /// body set holds at most 10⁶).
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
        // Hop distances by breadth-first search from every body, each search touching only
        // the bodies it reaches (so the whole is linear in n for a graph of bounded degree).
        let mut within = Vec::with_capacity(n);
        let mut hops = vec![u8::MAX; n];
        let mut reached: Vec<usize> = Vec::new();
        for k in 0..n {
            reached.clear();
            hops[k] = 0;
            reached.push(k);
            let mut head = 0;
            while head < reached.len() {
                let v = reached[head];
                head += 1;
                if hops[v] == MAX_HOPS {
                    continue;
                }
                for &w in &sym[v] {
                    if hops[w] == u8::MAX {
                        hops[w] = hops[v] + 1;
                        reached.push(w);
                    }
                }
            }
            let mut ball: Vec<(u32, u8)> = reached[1..]
                .iter()
                .map(|&j| (u32::try_from(j).expect("at most u32::MAX bodies"), hops[j]))
                .collect();
            ball.sort_unstable();
            within.push(ball);
            for &j in &reached {
                hops[j] = u8::MAX;
            }
        }
        BodyGraph {
            kind: GraphKind::Hops { within },
        }
    }

    /// The lattice whose body k sits at `coords[k]` (an index along each axis, in the space's
    /// order), its bodies listed with the axes varying in `listing` (the first outermost, the
    /// last fastest).
    ///
    /// # Panics
    /// When a body's coordinates or `listing` do not have one entry per axis.
    pub fn lattice(coords: Vec<Vec<usize>>, listing: Vec<usize>) -> Self {
        let d = listing.len();
        let mut sorted = listing.clone();
        sorted.sort_unstable();
        assert!(
            sorted.iter().copied().eq(0..d),
            "the listing {listing:?} is not an order of {d} axes"
        );
        assert!(
            coords.iter().all(|c| c.len() == d),
            "a body's coordinates are not {d} indices"
        );
        BodyGraph {
            kind: GraphKind::Lattice { coords, listing },
        }
    }

    /// Whether it is a lattice (its walks and incremental orders are the grid's).
    pub fn is_lattice(&self) -> bool {
        matches!(self.kind, GraphKind::Lattice { .. })
    }

    /// The bodies exactly `step` hops from body `k` (a graph's; a lattice's: its bodies a
    /// compass move of `step` away, in the grid's order of moves).
    pub fn ring(&self, k: usize, step: usize) -> Vec<usize> {
        let all = Members::new((0..self.len()).collect(), self.len());
        let mut out = Vec::new();
        self.candidates(k, step, WalkNeighbourhood::Compass, &all, |_, b| {
            out.push(b);
        });
        out
    }

    /// Bodies in the graph.
    pub fn len(&self) -> usize {
        match &self.kind {
            GraphKind::Lattice { coords, .. } => coords.len(),
            GraphKind::Hops { within } => within.len(),
        }
    }

    /// Whether it has no body.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Call `found(position, body)` for every body of `members` a walk of `step` may move to
    /// from body `from`, in the order the walk draws from: a lattice's in the grid's order of
    /// moves (the first axis outermost, the lower index first), a graph's by row.
    fn candidates(
        &self,
        from: usize,
        step: usize,
        neighbourhood: WalkNeighbourhood,
        members: &Members,
        mut found: impl FnMut(usize, usize),
    ) {
        match &self.kind {
            GraphKind::Lattice { coords, .. } => {
                let Some(at) = coords.get(from) else { return };
                let fits = |c: &[usize]| {
                    let mut moved = false;
                    for (&a, &b) in at.iter().zip(c) {
                        let d = a.abs_diff(b);
                        let ok = match neighbourhood {
                            WalkNeighbourhood::Compass => d == 0 || d == step,
                            WalkNeighbourhood::UpTo => d <= step,
                        };
                        if !ok {
                            return false;
                        }
                        moved |= d != 0;
                    }
                    moved
                };
                let mut hits: Vec<(&[usize], usize, usize)> = members
                    .rows
                    .iter()
                    .enumerate()
                    .filter_map(|(q, &b)| {
                        let c = coords.get(b)?;
                        fits(c).then_some((c.as_slice(), q, b))
                    })
                    .collect();
                hits.sort_unstable_by(|x, y| x.0.cmp(y.0));
                for (_, q, b) in hits {
                    found(q, b);
                }
            }
            GraphKind::Hops { within } => {
                let Some(near) = within.get(from) else { return };
                let reach = |h: u8| match neighbourhood {
                    WalkNeighbourhood::Compass => usize::from(h) == step,
                    WalkNeighbourhood::UpTo => usize::from(h) <= step,
                };
                for &(b, h) in near {
                    let b = b as usize;
                    if reach(h) {
                        if let Some(q) = members.position(b) {
                            found(q, b);
                        }
                    }
                }
            }
        }
    }

    /// The incremental schedule's visiting order of `members` (rows, by position): a
    /// lattice's listing for [`IncrementalOrder::Param2Fastest`] (the last axis of its order
    /// fastest, as the grid's parameter 2) and the listing's axes reversed for
    /// [`IncrementalOrder::Param1Fastest`] (its first axis fastest); a graph's, the rows' order.
    fn incremental(&self, members: &[usize], order: IncrementalOrder) -> Vec<usize> {
        let mut idx: Vec<usize> = (0..members.len()).collect();
        if let (GraphKind::Lattice { coords, listing }, IncrementalOrder::Param1Fastest) =
            (&self.kind, order)
        {
            let key = |q: usize| -> Vec<usize> {
                coords
                    .get(members[q])
                    .map(|c| listing.iter().rev().map(|&a| c[a]).collect())
                    .unwrap_or_default()
            };
            idx.sort_by_key(|&q| key(q));
        } else if let GraphKind::Lattice { coords, listing } = &self.kind {
            let key = |q: usize| -> Vec<usize> {
                coords
                    .get(members[q])
                    .map(|c| listing.iter().map(|&a| c[a]).collect())
                    .unwrap_or_default()
            };
            idx.sort_by_key(|&q| key(q));
        }
        idx
    }
}

/// The members of M on a body graph: their rows, by position, and each body's position among
/// them (built once per schedule, so a walk's step looks a neighbour up in O(1) instead of
/// searching M: linear, not quadratic, in the body count over a run).
#[derive(Clone, Debug, Default)]
struct Members {
    /// rows[q]: the body (row) of member q.
    rows: Vec<usize>,
    /// at[b]: the first position of body b among `rows`, [`Members::OUTSIDE`] for a body
    /// outside M.
    at: Vec<u32>,
}

impl Members {
    /// `at` of a body outside M.
    const OUTSIDE: u32 = u32::MAX;

    /// The members `rows` of a graph of `n` bodies (a row at or beyond `n` has no position:
    /// the graph names no such body).
    ///
    /// # Panics
    /// With `u32::MAX` members or more (a body set holds at most 10⁶).
    fn new(rows: Vec<usize>, n: usize) -> Self {
        let mut at = vec![Self::OUTSIDE; n];
        for (q, &b) in rows.iter().enumerate() {
            if let Some(slot) = at.get_mut(b) {
                if *slot == Self::OUTSIDE {
                    *slot = u32::try_from(q).expect("fewer than u32::MAX members of M");
                }
            }
        }
        Members { rows, at }
    }

    /// Body `b`'s first position among the members, if it is one.
    fn position(&self, b: usize) -> Option<usize> {
        match self.at.get(b) {
            Some(&q) if q != Self::OUTSIDE => Some(q as usize),
            _ => None,
        }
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
    /// The cells' rows on `graph` and their index (built with the graph, never saved).
    #[serde(skip)]
    members: Members,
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
            members: Members::default(),
        }
    }

    /// Walk on `graph` instead of the grid: the cells are `(k, 0)`, `k` a row of the body set.
    #[must_use]
    pub fn with_graph(mut self, graph: Option<std::sync::Arc<BodyGraph>>) -> Self {
        self.set_graph(graph);
        self
    }

    pub(crate) fn set_graph(&mut self, graph: Option<std::sync::Arc<BodyGraph>>) {
        self.members = match &graph {
            Some(g) => Members::new(self.cells.iter().map(|c| c.0).collect(), g.len()),
            None => Members::default(),
        };
        self.graph = graph;
    }

    /// Visit M in `order` when incremental (default [`IncrementalOrder::Param2Fastest`], the order
    /// `cells` were given in).
    #[must_use]
    /// On a body graph (give it first, [`with_graph`](Self::with_graph)) the order is the
    /// graph's: a lattice's listing, or its axes reversed ([`BodyGraph`]).
    pub fn with_order(mut self, order: IncrementalOrder) -> Self {
        if let Some(graph) = &self.graph {
            self.order = graph.incremental(&self.members.rows, order);
            return self;
        }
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

    /// Whether it has drawn a body yet.
    pub(crate) fn started(&self) -> bool {
        self.pos.is_some()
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

    /// A walk on the body graph: uniformly to one of the bodies of M its neighbourhood
    /// allows (in the order [`BodyGraph`] lists them, so a lattice draws as the grid does), else
    /// (none in M) to a uniformly random body of M.
    fn graph_walk(&mut self, graph: &BodyGraph, p: usize, step: usize) -> usize {
        let mut hits = Vec::new();
        let from = self.cells[p].0;
        graph.candidates(from, step, self.neighbourhood, &self.members, |q, _| {
            hits.push(q);
        });
        if hits.is_empty() {
            return self.rng.gen_range(0..self.cells.len());
        }
        hits[self.rng.gen_range(0..hits.len())]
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

    /// [`graph_walks_draw_the_pinned_sequences`]' draws, recorded before the walks looked
    /// members up by an index (the index must not change a draw).
    const PINNED: [[usize; 24]; 4] = [
        [
            9, 1, 3, 23, 21, 19, 2, 19, 2, 0, 26, 11, 12, 9, 10, 9, 10, 8, 6, 15, 16, 5, 16, 18,
        ],
        [
            9, 1, 3, 23, 21, 19, 2, 19, 2, 0, 26, 11, 12, 9, 10, 9, 10, 8, 6, 15, 16, 5, 16, 18,
        ],
        [
            9, 2, 10, 5, 23, 26, 3, 9, 26, 10, 1, 23, 3, 4, 0, 16, 9, 10, 6, 5, 11, 3, 13, 17,
        ],
        [
            9, 2, 11, 15, 5, 23, 5, 10, 26, 3, 9, 26, 10, 1, 4, 5, 0, 10, 16, 8, 11, 26, 6, 12,
        ],
    ];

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

    /// The k×k lattice as a body graph: body `i·k + j` at (i, j), the first axis outermost.
    fn lattice(k: usize) -> std::sync::Arc<BodyGraph> {
        let coords = square(k).into_iter().map(|(i, j)| vec![i, j]).collect();
        std::sync::Arc::new(BodyGraph::lattice(coords, vec![0, 1]))
    }

    #[test]
    fn a_lattice_equal_to_the_grid_schedules_draw_for_draw_as_the_grid() {
        for k in 1..=8 {
            let cells = square(k);
            let rows: Vec<(usize, usize)> = (0..k * k).map(|b| (b, 0)).collect();
            for kind in [
                ScheduleKind::Incremental,
                ScheduleKind::Random,
                ScheduleKind::Walk1,
                ScheduleKind::Walk5,
            ] {
                for n in [WalkNeighbourhood::Compass, WalkNeighbourhood::UpTo] {
                    for o in [
                        IncrementalOrder::Param2Fastest,
                        IncrementalOrder::Param1Fastest,
                    ] {
                        let mut grid = Schedule::new(kind, cells.clone(), 7)
                            .with_order(o)
                            .with_neighbourhood(n);
                        let mut lat = Schedule::new(kind, rows.clone(), 7)
                            .with_graph(Some(lattice(k)))
                            .with_order(o)
                            .with_neighbourhood(n);
                        let a: Vec<usize> = (0..400).map(|_| grid.next_index()).collect();
                        let b: Vec<usize> = (0..400).map(|_| lat.next_index()).collect();
                        assert_eq!(a, b, "k = {k}, {kind:?}, {n:?}, {o:?}");
                    }
                }
            }
        }
        // Also on a part of the lattice (a cluster after branching): an L of cells.
        let part = [0usize, 1, 2, 8, 16, 24, 25, 40, 45];
        let cells: Vec<(usize, usize)> = part.iter().map(|&b| (b / 8, b % 8)).collect();
        let rows: Vec<(usize, usize)> = part.iter().map(|&b| (b, 0)).collect();
        for kind in [ScheduleKind::Walk1, ScheduleKind::Walk5] {
            for n in [WalkNeighbourhood::Compass, WalkNeighbourhood::UpTo] {
                let mut grid = Schedule::new(kind, cells.clone(), 3).with_neighbourhood(n);
                let mut lat = Schedule::new(kind, rows.clone(), 3)
                    .with_graph(Some(lattice(8)))
                    .with_neighbourhood(n);
                let a: Vec<usize> = (0..400).map(|_| grid.next_index()).collect();
                let b: Vec<usize> = (0..400).map(|_| lat.next_index()).collect();
                assert_eq!(a, b, "{kind:?}, {n:?}");
            }
        }
    }

    #[test]
    fn a_lattice_of_three_axes_walks_and_is_visited_along_its_axes() {
        // 6 × 2 × 7, listed with axis 2 outermost, then 0, then 1 fastest.
        let listing = vec![2, 0, 1];
        let mut coords = Vec::new();
        for c in 0..7 {
            for a in 0..6 {
                for b in 0..2 {
                    coords.push(vec![a, b, c]);
                }
            }
        }
        let n = coords.len();
        let g = std::sync::Arc::new(BodyGraph::lattice(coords.clone(), listing));
        let rows: Vec<(usize, usize)> = (0..n).map(|b| (b, 0)).collect();
        for (kind, step) in [(ScheduleKind::Walk1, 1), (ScheduleKind::Walk5, 5)] {
            for nb in [WalkNeighbourhood::Compass, WalkNeighbourhood::UpTo] {
                let mut s = Schedule::new(kind, rows.clone(), 1)
                    .with_graph(Some(g.clone()))
                    .with_neighbourhood(nb);
                let mut at = s.next_index();
                let mut longest = 0;
                for _ in 0..2000 {
                    let next = s.next_index();
                    let d: Vec<usize> = (0..3)
                        .map(|x| coords[at][x].abs_diff(coords[next][x]))
                        .collect();
                    let ok = match nb {
                        WalkNeighbourhood::Compass => d.iter().all(|&x| x == 0 || x == step),
                        WalkNeighbourhood::UpTo => d.iter().all(|&x| x <= step),
                    };
                    // A compass move needs room for `step` along a moved axis; a body with
                    // none jumps (axis 1 has 2 values: it never moves 5).
                    let counts = [6, 2, 7];
                    let room =
                        (0..3).any(|x| coords[at][x] + step < counts[x] || coords[at][x] >= step);
                    let jumped = nb == WalkNeighbourhood::Compass && !room;
                    assert!(
                        ok || jumped,
                        "{kind:?} {nb:?}: {:?} -> {:?}",
                        coords[at],
                        coords[next]
                    );
                    assert!(d.iter().any(|&x| x > 0) || jumped);
                    longest = longest.max(*d.iter().max().unwrap());
                    at = next;
                }
                assert_eq!(longest, step, "{kind:?} {nb:?}");
            }
        }
        // Incremental: the listing (axis 1 fastest, then 0, then 2), or its axes reversed
        // (axis 2 fastest, then 0, then 1).
        let visit = |o| {
            let mut s = Schedule::new(ScheduleKind::Incremental, rows.clone(), 0)
                .with_graph(Some(g.clone()))
                .with_order(o);
            (0..n)
                .map(|_| coords[s.next_index()].clone())
                .collect::<Vec<_>>()
        };
        let listed = visit(IncrementalOrder::Param2Fastest);
        assert_eq!(listed, coords);
        let reversed = visit(IncrementalOrder::Param1Fastest);
        assert_eq!(
            &reversed[..3],
            [vec![0, 0, 0], vec![0, 0, 1], vec![0, 0, 2]]
        );
        assert_eq!(reversed[7], vec![1, 0, 0]);
        assert_eq!(reversed[7 * 6], vec![0, 1, 0]);
    }

    #[test]
    fn on_a_graph_compass_walks_move_exactly_their_hops_and_up_to_walks_at_most() {
        // A path 0 - 1 - ... - 11.
        let adjacency: Vec<Vec<usize>> = (0..12).map(|k| vec![(k + 1).min(11)]).collect();
        let g = std::sync::Arc::new(BodyGraph::new(&adjacency));
        let cells: Vec<(usize, usize)> = (0..12).map(|k| (k, 0)).collect();
        let mut s = Schedule::new(ScheduleKind::Walk5, cells.clone(), 8)
            .with_graph(Some(g))
            .with_neighbourhood(WalkNeighbourhood::UpTo);
        let mut at = s.next_index();
        let mut hops = std::collections::BTreeSet::new();
        for _ in 0..2000 {
            let next = s.next_index();
            let d = cells[at].0.abs_diff(cells[next].0);
            assert!((1..=5).contains(&d), "{at} -> {next}");
            hops.insert(d);
            at = next;
        }
        assert_eq!(hops.into_iter().collect::<Vec<_>>(), [1, 2, 3, 4, 5]);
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

    /// A graph with cycles and a subset M, for pinned draw sequences: body k joined to
    /// k + 1, k + 3 and (k · 7) mod n.
    fn tangled(n: usize) -> std::sync::Arc<BodyGraph> {
        let adjacency: Vec<Vec<usize>> = (0..n)
            .map(|k| vec![(k + 1) % n, (k + 3) % n, (k * 7) % n])
            .collect();
        std::sync::Arc::new(BodyGraph::new(&adjacency))
    }

    #[test]
    fn graph_walks_draw_the_pinned_sequences() {
        let g = tangled(40);
        let m: Vec<(usize, usize)> = (0..40).filter(|k| k % 3 != 1).map(|k| (k, 0)).collect();
        let mut seen = Vec::new();
        for kind in [ScheduleKind::Walk1, ScheduleKind::Walk5] {
            for hood in [WalkNeighbourhood::Compass, WalkNeighbourhood::UpTo] {
                let mut s = Schedule::new(kind, m.clone(), 11)
                    .with_graph(Some(g.clone()))
                    .with_neighbourhood(hood);
                seen.push((0..24).map(|_| s.next_index()).collect::<Vec<_>>());
            }
        }
        assert_eq!(seen, PINNED);
    }

    #[test]
    fn a_graph_walk_draw_costs_its_neighbourhood_not_the_size_of_m() {
        // A path of 300,000 bodies, all in M: a step looked each neighbour up among M's
        // 300,000 members (O(ball · |M|) per generation); with the index, O(ball).
        let n = 300_000;
        let adjacency: Vec<Vec<usize>> = (0..n)
            .map(|k| if k + 1 < n { vec![k + 1] } else { vec![] })
            .collect();
        let g = std::sync::Arc::new(BodyGraph::new(&adjacency));
        let cells: Vec<(usize, usize)> = (0..n).map(|k| (k, 0)).collect();
        let mut s = Schedule::new(ScheduleKind::Walk5, cells, 3).with_graph(Some(g));
        let start = std::time::Instant::now();
        let mut at = s.next_index();
        for _ in 0..10_000 {
            let next = s.next_index();
            assert!(
                at.abs_diff(next) == 5 || at < 5 || at + 5 >= n,
                "{at} -> {next}"
            );
            at = next;
        }
        let took = start.elapsed();
        // BENCHMARKS.md "Body sets at scale" quotes this line.
        eprintln!("10,000 walk5 draws over a 300,000-body path: {took:?}");
        assert!(took.as_millis() < 500, "10,000 draws took {took:?}");
    }
}
