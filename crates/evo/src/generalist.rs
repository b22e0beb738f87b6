//! The generalist algorithm (paper Algorithm 1, with the reference code's details as switches)
//! and the averaging baseline, as one resumable state machine: [`Evolution::step`] runs a
//! generation.
//!
//! Everything is in reward terms (higher is better); the paper's fitness is −reward. An
//! episode the evaluator could not score (an unstable simulation) arrives as −∞: it ranks below
//! every real reward, a generalist scored −∞ on any morphology never replaces one scored
//! everywhere, and such morphologies are always outliers when a cluster branches.

use serde::{Deserialize, Serialize};

pub use registry::{Algo, StopReason};

use crate::schedule::{IncrementalOrder, Schedule, ScheduleKind, WalkNeighbourhood};
use crate::xnes::{Xnes, XnesOptions};
use crate::{split_seed, Error, Evaluate, Job};

/// How many generations without improvement of the best training reward trigger branching.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Patience {
    /// The reference code: `h = ⌈fraction × remaining generation budget⌉`, fixed when a cluster
    /// starts (300 for the first cluster of a 5000-generation run with 0.06).
    RemainingBudget(f64),
    /// A fixed number of generations.
    Fixed(usize),
}

impl Default for Patience {
    fn default() -> Self {
        Patience::RemainingBudget(0.06)
    }
}

impl Patience {
    /// The patience `h` in generations of a cluster that starts with `remaining` generations
    /// of the budget left (at least 1).
    pub fn generations(self, remaining: usize) -> usize {
        match self {
            Patience::RemainingBudget(f) => ((f * remaining as f64).ceil() as usize).max(1),
            Patience::Fixed(h) => h.max(1),
        }
    }
}

/// Which morphologies stay in M when a cluster branches. Let `f̂`, `σ` be the mean and population
/// standard deviation of the generalist's rewards on M.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum SplitRule {
    /// The reference code: keep `m` if `reward(m) > f̂ − σ` (fitness `< f̂ + σ`).
    #[default]
    Strict,
    /// The paper's pseudocode: keep `m` if `reward(m) ≥ f̂ − σ` (fitness `≤ f̂ + σ`).
    #[cfg_attr(feature = "clap", value(alias = "nonstrict"))]
    NonStrict,
}

impl std::str::FromStr for SplitRule {
    type Err = registry::UnknownName;
    /// `strict`, or `nonstrict` (also `non-strict`).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        registry::parse_name(
            "split rule",
            s,
            &[
                ("strict", SplitRule::Strict),
                ("nonstrict", SplitRule::NonStrict),
                ("non-strict", SplitRule::NonStrict),
            ],
        )
    }
}

/// When a generation's candidate replaces the kept generalist (or, for the baseline, the kept
/// best controller): compared by mean reward on M.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum ReplaceRule {
    /// Only when its mean is strictly greater (the reference code's HEAD with its signs put
    /// right): once the kept controller scores the maximum on every body of M (CartPole's
    /// 1001), nothing can replace it.
    #[default]
    Better,
    /// Also on an equal mean (the authors' older minimisation code, `if new <= old`): the
    /// newest of equally good controllers is kept.
    #[cfg_attr(feature = "clap", value(name = "better-or-equal"))]
    BetterOrEqual,
}

impl ReplaceRule {
    /// Whether a candidate of mean `new` replaces a kept one of mean `kept`.
    pub fn replaces(self, new: f64, kept: f64) -> bool {
        match self {
            ReplaceRule::Better => new > kept,
            ReplaceRule::BetterOrEqual => new >= kept,
        }
    }
}

impl std::str::FromStr for ReplaceRule {
    type Err = registry::UnknownName;
    /// `better` or `better-or-equal` (also `better_or_equal`).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        registry::parse_name(
            "replace rule",
            s,
            &[
                ("better", ReplaceRule::Better),
                ("better-or-equal", ReplaceRule::BetterOrEqual),
                ("better_or_equal", ReplaceRule::BetterOrEqual),
            ],
        )
    }
}

/// When a stagnating cluster may branch.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum BranchGate {
    /// Only while the kept generalist's mean on M is below the threshold: a cluster that has
    /// reached it is done, and with the threshold stop off it runs on unsplit.
    #[default]
    BelowThreshold,
    /// Whatever the kept generalist's mean (the reference code's stagnation test, which
    /// knows no threshold; the paper's Algorithm 1 tests stagnation inside a loop that has
    /// already ended at the threshold).
    Always,
}

impl std::str::FromStr for BranchGate {
    type Err = registry::UnknownName;
    /// `below-threshold` (also `below_threshold`) or `always`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        registry::parse_name(
            "branch gate",
            s,
            &[
                ("below-threshold", BranchGate::BelowThreshold),
                ("below_threshold", BranchGate::BelowThreshold),
                ("always", BranchGate::Always),
            ],
        )
    }
}

/// What a cluster of one morphology does when its training reward stagnates for `h`
/// generations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum SingleStagnation {
    /// The paper's Algorithm 1: the outlier test runs as for any cluster; with one morphology
    /// σ = 0, nothing is an outlier, and the cluster ends (`no_outliers`).
    #[default]
    Stop,
    /// The reference code: a set of one skips the stagnation test and runs on to the
    /// threshold or the budget.
    Continue,
}

impl std::str::FromStr for SingleStagnation {
    type Err = registry::UnknownName;
    /// `stop` or `continue`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        registry::parse_name(
            "single-stagnation rule",
            s,
            &[
                ("stop", SingleStagnation::Stop),
                ("continue", SingleStagnation::Continue),
            ],
        )
    }
}

/// The largest xNES population a run accepts: each generation holds λ parameter vectors and
/// their noise (λ · d · 16 bytes: 116 MB for the Ant at the bound), checked before anything
/// is allocated.
pub const MAX_POPSIZE: usize = 10_000;

/// The largest generation budget a run accepts (the paper's is 5000).
pub const MAX_GENERATIONS: usize = 10_000_000;

/// Everything that configures a run. Defaults are the reference code's choices.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// Generalist or baseline.
    pub algo: Algo,
    /// Training schedule (generalist only).
    pub schedule: ScheduleKind,
    /// Order of the incremental schedule (default: the reference code's, parameter 2 fastest).
    pub incremental_order: IncrementalOrder,
    /// Neighbourhood of the random walks (default: exactly `s` cells along each moved axis).
    pub walk_neighbourhood: WalkNeighbourhood,
    /// Generation budget shared by all clusters (paper: 5000).
    pub generations: usize,
    /// An evaluation (episode) budget shared by all clusters; the run stops after the
    /// generation that reaches it. `None`: no such budget.
    pub max_evaluations: Option<u64>,
    /// Mean reward on M at which a cluster stops.
    pub threshold: f64,
    /// Stop a cluster when its generalist reaches the threshold (the paper). `false` runs to
    /// the budget, for comparisons at a fixed budget.
    pub stop_at_threshold: bool,
    /// Branching patience.
    pub patience: Patience,
    /// What a cluster of one morphology does when it stagnates (default: the paper's stop).
    pub single_stagnation: SingleStagnation,
    /// Outlier rule.
    pub split: SplitRule,
    /// When a candidate replaces the kept generalist (both methods).
    pub replace: ReplaceRule,
    /// When a stagnating cluster may branch.
    pub branch_gate: BranchGate,
    /// Recompute `f̂` and `σ` over the reduced M after a split (the reference keeps the stale
    /// values of the larger set; `false`).
    pub refresh_after_split: bool,
    /// Re-evaluate the generalist on the reduced M after a split, as the reference does
    /// (|M′| extra episodes; only matters for counting and for stochastic resets).
    pub reevaluate_after_split: bool,
    /// xNES initial standard deviation (A₀ = stdev_init·I).
    pub stdev_init: f64,
    /// xNES population size; `None` for the default `4 + ⌊3 ln d⌋`.
    pub popsize: Option<usize>,
    /// Master seed of the run; every random stream derives from it.
    pub seed: u64,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            algo: Algo::Generalist,
            schedule: ScheduleKind::Incremental,
            incremental_order: IncrementalOrder::default(),
            walk_neighbourhood: WalkNeighbourhood::default(),
            generations: 5000,
            max_evaluations: None,
            threshold: f64::INFINITY,
            stop_at_threshold: true,
            patience: Patience::default(),
            single_stagnation: SingleStagnation::Stop,
            split: SplitRule::Strict,
            replace: ReplaceRule::Better,
            branch_gate: BranchGate::BelowThreshold,
            refresh_after_split: false,
            reevaluate_after_split: true,
            stdev_init: 0.1,
            popsize: None,
            seed: 0,
        }
    }
}

impl RunConfig {
    /// Check every value the optimiser and the branching rule depend on.
    ///
    /// # Errors
    /// [`Error::Config`] naming the field and what it accepts.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |field: &'static str, message: String| Err(Error::Config { field, message });
        if self.generations == 0 {
            return Err(Error::NoBudget);
        }
        if self.max_evaluations == Some(0) {
            return bad(
                "max_evaluations",
                "is 0: give a positive episode budget, or leave it unset".into(),
            );
        }
        if !(self.stdev_init.is_finite() && self.stdev_init > 0.0 && self.stdev_init < 1e6) {
            return bad(
                "stdev_init",
                format!(
                    "must be a finite number in (0, 1e6), not {}; the paper uses 0.1 (Ant 0.01)",
                    self.stdev_init
                ),
            );
        }
        if self.threshold.is_nan() {
            return bad(
                "threshold",
                "is not a number: give a finite reward (to run the whole budget without \
                 stopping at it, use --no-threshold-stop)"
                    .into(),
            );
        }
        match self.patience {
            Patience::RemainingBudget(f) if !(f.is_finite() && f > 0.0 && f <= 1.0) => {
                return bad(
                    "patience",
                    format!("remaining_budget must be a fraction in (0, 1], not {f}"),
                )
            }
            Patience::Fixed(0) => {
                return bad("patience", "fixed must be at least 1 generation".into())
            }
            _ => {}
        }
        if let Some(p) = self.popsize {
            if !(2..=MAX_POPSIZE).contains(&p) {
                return bad(
                    "popsize",
                    format!(
                        "must be 2 to {MAX_POPSIZE}, not {p} (the default 4 + ⌊3 ln d⌋ is 18 \
                         to 23 for the paper's networks)"
                    ),
                );
            }
        }
        if self.generations > MAX_GENERATIONS {
            return bad(
                "generations",
                format!(
                    "must be at most {MAX_GENERATIONS}, not {} (the paper runs 5000)",
                    self.generations
                ),
            );
        }
        Ok(())
    }
}

/// Which budget a run spent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Budget {
    /// The generation budget (`generations`).
    Generations,
    /// The episode budget (`max_evaluations`).
    Episodes,
}

/// Why a finished run ended, and what it left unused: the reason of its last cluster (the
/// clusters run one after another, so the last one ends the run).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunEnd {
    /// The last cluster's reason.
    pub stop: StopReason,
    /// The budget it spent, when `stop` is [`StopReason::Budget`].
    pub budget: Option<Budget>,
    /// The last cluster (0-based).
    pub cluster: usize,
    /// That cluster's patience `h` in generations.
    pub patience: usize,
    /// Generations of the budget left unused.
    pub generations_left: usize,
    /// Episodes of the episode budget left unused (`None` without an episode budget).
    pub episodes_left: Option<u64>,
}

/// A finished cluster: one controller of the ensemble and the learning cells it owns.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClusterResult {
    /// 0-based cluster index.
    pub cluster: usize,
    /// The controller's parameters.
    pub params: Vec<f64>,
    /// Indices into the learning set of the cells it owns.
    pub cells: Vec<usize>,
    /// Generations this cluster ran.
    pub generations: usize,
    /// Episodes this cluster ran.
    pub evaluations: u64,
    /// Mean reward of the controller on the cells it owns.
    pub generalist_mean: f64,
    /// Why it ended.
    pub stop: StopReason,
}

/// The cluster in progress: its current generalist, which becomes a [`ClusterResult`] when
/// the cluster ends.
#[derive(Clone, Copy, Debug)]
pub struct CurrentCluster<'a> {
    /// 0-based cluster index.
    pub cluster: usize,
    /// The generalist kept so far (`None` before its first generation).
    pub params: Option<&'a [f64]>,
    /// Indices into the learning set of the cells of its current M.
    pub cells: &'a [usize],
    /// Cells already moved to the outliers (they go to later clusters).
    pub outliers: &'a [usize],
    /// Generations it has run.
    pub generations: usize,
    /// Episodes it has run.
    pub evaluations: u64,
    /// Mean reward of the kept generalist on M (−∞ before its first generation).
    pub generalist_mean: f64,
}

/// Summary statistics of a set of rewards.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RewardStats {
    /// Largest.
    pub best: f64,
    /// Mean.
    pub mean: f64,
    /// Median (mean of the two middle values for an even count).
    pub median: f64,
    /// Smallest.
    pub worst: f64,
    /// Population standard deviation (ddof 0).
    pub std: f64,
}

impl RewardStats {
    /// Statistics of `xs` (NaN when empty).
    pub fn of(xs: &[f64]) -> RewardStats {
        if xs.is_empty() {
            return RewardStats {
                best: f64::NAN,
                mean: f64::NAN,
                median: f64::NAN,
                worst: f64::NAN,
                std: f64::NAN,
            };
        }
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
        let mut sorted = xs.to_vec();
        sorted.sort_by(f64::total_cmp);
        let mid = sorted.len() / 2;
        let median = if sorted.len() % 2 == 1 {
            sorted[mid]
        } else {
            0.5 * (sorted[mid - 1] + sorted[mid])
        };
        RewardStats {
            best: sorted[sorted.len() - 1],
            mean,
            median,
            worst: sorted[0],
            std: var.sqrt(),
        }
    }
}

/// What one generation did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerationRecord {
    /// Generation number, from 1, across clusters.
    pub generation: usize,
    /// Cluster index.
    pub cluster: usize,
    /// Index into the learning set of the cell trained on (`None` for the baseline).
    pub cell: Option<usize>,
    /// Rewards of the population.
    pub pop: RewardStats,
    /// The stored generalist's rewards on the cluster's current M.
    pub generalist: RewardStats,
    /// Episodes run so far in the whole run.
    pub evaluations: u64,
}

/// The controller a cluster keeps, with its rewards on each morphology of M.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Kept {
    params: Vec<f64>,
    scores: Vec<f64>,
    mean: f64,
    std: f64,
}

impl Kept {
    fn new(params: Vec<f64>, scores: Vec<f64>) -> Self {
        let s = RewardStats::of(&scores);
        Kept {
            params,
            scores,
            mean: s.mean,
            std: s.std,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct Cluster {
    index: usize,
    xnes: Xnes,
    members: Vec<usize>,
    outliers: Vec<usize>,
    schedule: Option<Schedule>,
    kept: Option<Kept>,
    best_train: f64,
    improved_at: usize,
    patience: usize,
    no_outliers: bool,
    start_generation: usize,
    start_evaluations: u64,
    /// The next generation's population, already asked and evaluated together with this
    /// generation's scoring. Never saved: a resumed run evaluates the pending population
    /// again (xNES saves it), which gives the same rewards.
    #[serde(skip)]
    prefetched: Option<Prefetched>,
}

/// A population evaluated a generation early: the cell it ran on (the schedule's next, not yet
/// taken) and its rewards (not yet counted in the evaluations).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Prefetched {
    cell: usize,
    rewards: Vec<f64>,
}

/// The part of an [`Evolution`] that changes as it runs: what a checkpoint saves. The
/// configuration, the dimension and the learning cells are supplied again on
/// [`Evolution::from_state`], so nothing derivable is stored.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EvolutionState {
    generation: usize,
    evaluations: u64,
    current: Option<Cluster>,
    finished: Vec<ClusterResult>,
    unassigned: Vec<usize>,
}

/// A run of the generalist algorithm or the baseline, advanced a generation at a time.
///
/// Its [`state`](Self::state) serialises, so a checkpoint taken between generations resumes to
/// exactly the result of an uninterrupted run.
#[derive(Clone, Debug)]
pub struct Evolution {
    config: RunConfig,
    dim: usize,
    cells: Vec<(usize, usize)>,
    graph: Option<std::sync::Arc<crate::schedule::BodyGraph>>,
    s: EvolutionState,
}

impl Evolution {
    /// An evolution over the learning set whose grid cells are `cells` (in grid order),
    /// optimising `dim` controller parameters.
    ///
    /// # Errors
    /// When the learning set is empty or the settings are invalid.
    pub fn new(
        config: RunConfig,
        dim: usize,
        cells: Vec<(usize, usize)>,
    ) -> Result<Evolution, Error> {
        if cells.is_empty() {
            return Err(Error::EmptySet);
        }
        config.validate()?;
        let members = (0..cells.len()).collect();
        let mut run = Evolution {
            config,
            dim,
            cells,
            graph: None,
            s: EvolutionState {
                generation: 0,
                evaluations: 0,
                current: None,
                finished: Vec::new(),
                unassigned: Vec::new(),
            },
        };
        run.s.current = Some(run.start_cluster(0, members)?);
        Ok(run)
    }

    /// Continue from a saved [`state`](Self::state) with the configuration, dimension and
    /// cells it was made with. The state is checked thoroughly, so a damaged or edited
    /// checkpoint is an error, never a panic later.
    ///
    /// # Errors
    /// [`Error::Corrupt`] naming what does not fit.
    pub fn from_state(
        config: RunConfig,
        dim: usize,
        cells: Vec<(usize, usize)>,
        state: EvolutionState,
    ) -> Result<Evolution, Error> {
        if cells.is_empty() {
            return Err(Error::EmptySet);
        }
        config.validate()?;
        let run = Evolution {
            config,
            dim,
            cells,
            graph: None,
            s: state,
        };
        run.check()?;
        Ok(run)
    }

    fn check(&self) -> Result<(), Error> {
        let corrupt = |what: String| Err(Error::Corrupt(what));
        let s = &self.s;
        let n = self.cells.len();
        let mut seen = vec![0u32; n];
        let mut mark = |what: &str, idx: &[usize]| -> Result<(), Error> {
            for &m in idx {
                match seen.get_mut(m) {
                    Some(c) => *c += 1,
                    None => {
                        return Err(Error::Corrupt(format!(
                            "{what} names learning cell {m}, but the set has {n}"
                        )))
                    }
                }
            }
            Ok(())
        };
        for (k, c) in s.finished.iter().enumerate() {
            if c.cluster != k {
                return corrupt(format!("finished cluster {k} is numbered {}", c.cluster));
            }
            if c.params.len() != self.dim {
                return corrupt(format!(
                    "cluster {k} has {} parameters, the network {}",
                    c.params.len(),
                    self.dim
                ));
            }
            mark(&format!("cluster {k}"), &c.cells)?;
        }
        mark("the unassigned list", &s.unassigned)?;
        if let Some(c) = &s.current {
            if c.index != s.finished.len() {
                return corrupt(format!(
                    "the current cluster is numbered {} after {} finished ones",
                    c.index,
                    s.finished.len()
                ));
            }
            if c.members.is_empty() {
                return corrupt("the current cluster has no morphology".into());
            }
            mark("the current cluster", &c.members)?;
            mark("the current outliers", &c.outliers)?;
            if c.xnes.dim() != self.dim {
                return corrupt(format!(
                    "the optimiser has {} dimensions, the network {}",
                    c.xnes.dim(),
                    self.dim
                ));
            }
            // The configured population, or the default the configuration implies.
            let p = self
                .config
                .popsize
                .unwrap_or_else(|| crate::xnes::default_popsize(self.dim));
            if c.xnes.popsize() != p {
                return corrupt(format!(
                    "the optimiser's population is {}, the configuration's is {p}",
                    c.xnes.popsize()
                ));
            }
            if let Some(k) = &c.kept {
                if k.params.len() != self.dim || k.scores.len() != c.members.len() {
                    return corrupt("the kept generalist does not fit its cluster".into());
                }
            }
            match (&c.schedule, self.config.algo) {
                (Some(sch), Algo::Generalist) => {
                    let want: Vec<(usize, usize)> =
                        c.members.iter().map(|&m| self.cells[m]).collect();
                    if sch.cells() != want.as_slice()
                        || sch.kind() != self.config.schedule
                        || !sch.is_consistent()
                    {
                        return corrupt("the schedule does not match the cluster".into());
                    }
                }
                (None, Algo::Baseline) => {}
                _ => return corrupt("the schedule does not match the algorithm".into()),
            }
            if c.improved_at > s.generation
                || c.start_generation > s.generation
                || c.start_evaluations > s.evaluations
                || c.patience == 0
            {
                return corrupt("the current cluster's counters are inconsistent".into());
            }
        }
        if s.generation > self.config.generations {
            return corrupt(format!(
                "generation {} is beyond the budget of {}",
                s.generation, self.config.generations
            ));
        }
        if let Some(m) = seen.iter().position(|&c| c != 1) {
            return corrupt(format!(
                "learning cell {m} is owned {} times (each must be owned once)",
                seen[m]
            ));
        }
        Ok(())
    }

    /// The state to checkpoint.
    pub fn state(&self) -> &EvolutionState {
        &self.s
    }

    /// The configuration.
    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    /// Number of controller parameters.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The learning set's grid cells.
    pub fn cells(&self) -> &[(usize, usize)] {
        &self.cells
    }

    /// Generations run so far.
    pub fn generation(&self) -> usize {
        self.s.generation
    }

    /// Episodes run so far.
    pub fn evaluations(&self) -> u64 {
        self.s.evaluations
    }

    /// The run has finished: every morphology is owned, or the budget is spent.
    pub fn is_done(&self) -> bool {
        self.s.current.is_none()
    }

    /// The finished clusters — the ensemble so far.
    pub fn clusters(&self) -> &[ClusterResult] {
        &self.s.finished
    }

    /// Why the run ended and the budget it left, once it is done (`None` before).
    pub fn end(&self) -> Option<RunEnd> {
        if !self.is_done() {
            return None;
        }
        let last = self.s.finished.last()?;
        // The clusters ran one after another: the last one started where the others ended.
        let started: usize =
            self.s.finished.iter().map(|c| c.generations).sum::<usize>() - last.generations;
        let spent = if self.s.generation >= self.config.generations {
            Budget::Generations
        } else {
            Budget::Episodes
        };
        let budget = (last.stop == StopReason::Budget).then_some(spent);
        Some(RunEnd {
            stop: last.stop,
            budget,
            cluster: last.cluster,
            patience: self
                .config
                .patience
                .generations(self.config.generations.saturating_sub(started)),
            generations_left: self.config.generations.saturating_sub(self.s.generation),
            episodes_left: self
                .config
                .max_evaluations
                .map(|m| m.saturating_sub(self.s.evaluations)),
        })
    }

    /// The cluster in progress, if any.
    pub fn current(&self) -> Option<CurrentCluster<'_>> {
        self.s.current.as_ref().map(|c| CurrentCluster {
            cluster: c.index,
            params: c.kept.as_ref().map(|k| k.params.as_slice()),
            cells: &c.members,
            outliers: &c.outliers,
            generations: self.s.generation - c.start_generation,
            evaluations: self.s.evaluations - c.start_evaluations,
            generalist_mean: c.kept.as_ref().map_or(f64::NEG_INFINITY, |k| k.mean),
        })
    }

    /// Learning-set indices no controller owns (the budget ran out before their cluster).
    pub fn unassigned(&self) -> &[usize] {
        &self.s.unassigned
    }

    /// The xNES population size.
    pub fn popsize(&self) -> usize {
        self.s.current.as_ref().map_or(0, |c| c.xnes.popsize())
    }

    /// Whether the generation just run may branch ([`split`](Self::split)), whatever the
    /// scores: the patience has run out (the stored generalist's mean decides the rest).
    fn may_branch(&self, c: &Cluster) -> bool {
        (c.members.len() > 1 || self.config.single_stagnation == SingleStagnation::Stop)
            && self.s.generation - c.improved_at >= c.patience
    }

    /// Whether the budget is spent once `more` further episodes are counted.
    fn budget_spent_after(&self, more: usize) -> bool {
        self.s.generation >= self.config.generations
            || self
                .config
                .max_evaluations
                .is_some_and(|m| self.s.evaluations + more as u64 >= m)
    }

    /// Advance the cluster's schedule: the index into its members of the next cell.
    fn next_cell(&self, c: &mut Cluster) -> Result<usize, Error> {
        Ok(c.schedule
            .as_mut()
            .ok_or_else(|| Error::Corrupt("schedule missing".into()))?
            .next_index())
    }

    fn budget_spent(&self) -> bool {
        self.budget_spent_after(0)
    }

    fn start_cluster(&self, index: usize, members: Vec<usize>) -> Result<Cluster, Error> {
        let mut opts = XnesOptions::new(self.dim, self.config.stdev_init)
            .seed(split_seed(self.config.seed, 2 * index as u64));
        if let Some(p) = self.config.popsize {
            opts = opts.popsize(p);
        }
        let xnes = Xnes::new(opts)?;
        let patience = self
            .config
            .patience
            .generations(self.config.generations - self.s.generation);
        let schedule = (self.config.algo == Algo::Generalist)
            .then(|| self.schedule(&members, split_seed(self.config.seed, 2 * index as u64 + 1)));
        Ok(Cluster {
            index,
            xnes,
            members,
            outliers: Vec::new(),
            schedule,
            kept: None,
            best_train: f64::NEG_INFINITY,
            improved_at: self.s.generation,
            patience,
            no_outliers: false,
            start_generation: self.s.generation,
            start_evaluations: self.s.evaluations,
            prefetched: None,
        })
    }

    fn schedule(&self, members: &[usize], seed: u64) -> Schedule {
        Schedule::new(
            self.config.schedule,
            members.iter().map(|&m| self.cells[m]).collect(),
            seed,
        )
        .with_graph(self.graph.clone())
        .with_order(self.config.incremental_order)
        .with_neighbourhood(self.config.walk_neighbourhood)
    }

    /// Walk on `graph` (a body-set run: its cells are `(k, 0)`, `k` the body's row) instead of
    /// the grid. Call it right after [`new`](Self::new) or [`from_state`](Self::from_state):
    /// the neighbours are derived from the bodies, never saved in the state.
    ///
    /// # Errors
    /// [`Error::Corrupt`] when the graph has another number of bodies than the cells.
    pub fn with_graph(
        mut self,
        graph: Option<std::sync::Arc<crate::schedule::BodyGraph>>,
    ) -> Result<Self, Error> {
        if let Some(g) = &graph {
            if g.len() != self.cells.len() {
                return Err(Error::Corrupt(format!(
                    "a body graph of {} bodies for {} learning bodies",
                    g.len(),
                    self.cells.len()
                )));
            }
        }
        if let Some(sch) = self.s.current.as_mut().and_then(|c| c.schedule.as_mut()) {
            sch.set_graph(graph.clone());
            // A schedule that has not drawn yet (a new run's first) takes the graph's
            // incremental order; one in progress keeps the order it was saved with.
            if !sch.started() {
                *sch = sch.clone().with_order(self.config.incremental_order);
            }
        }
        self.graph = graph;
        Ok(self)
    }

    /// Run one generation. Returns `None` when the run was already done.
    ///
    /// # Errors
    /// When the evaluator returns the wrong number of rewards.
    pub fn step<E: Evaluate + ?Sized>(
        &mut self,
        eval: &E,
    ) -> Result<Option<GenerationRecord>, Error> {
        let Some(mut c) = self.s.current.take() else {
            return Ok(None);
        };
        let record = match self.config.algo {
            Algo::Generalist => self.generalist_generation(&mut c, eval),
            Algo::Baseline => self.baseline_generation(&mut c, eval),
        };
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                self.s.current = Some(c);
                return Err(e);
            }
        };
        match self.stop_reason(&c) {
            None => self.s.current = Some(c),
            Some(reason) => {
                // The scores ended the cluster (its threshold reached): the population run
                // early for a next generation is dropped.
                if c.prefetched.take().is_some() {
                    eval.settle_ahead(false);
                }
                self.finish_cluster(c, reason)?;
            }
        }
        Ok(Some(record))
    }

    fn run_jobs<E: Evaluate + ?Sized>(
        &mut self,
        eval: &E,
        jobs: &[Job<'_>],
    ) -> Result<Vec<f64>, Error> {
        let rewards = eval.evaluate(jobs);
        if rewards.len() != jobs.len() {
            return Err(Error::EvaluatorLength {
                expected: jobs.len(),
                got: rewards.len(),
            });
        }
        self.s.evaluations += jobs.len() as u64;
        Ok(rewards)
    }

    fn generalist_generation<E: Evaluate + ?Sized>(
        &mut self,
        c: &mut Cluster,
        eval: &E,
    ) -> Result<GenerationRecord, Error> {
        let lambda = c.xnes.popsize();
        let next = self.next_cell(c)?;
        let cell = c.members[next];
        let (cell, rewards) = match c.prefetched.take() {
            Some(p) if p.cell == cell && p.rewards.len() == lambda && c.xnes.is_pending() => {
                eval.settle_ahead(true);
                self.s.evaluations += lambda as u64;
                (cell, p.rewards)
            }
            early => {
                if early.is_some() {
                    eval.settle_ahead(false);
                }
                c.xnes.ask();
                let jobs: Vec<Job<'_>> = (0..lambda)
                    .map(|k| Job {
                        params: c.xnes.candidate(k),
                        cell,
                    })
                    .collect();
                (cell, self.run_jobs(eval, &jobs)?)
            }
        };
        let best = argmax(&rewards);
        let best_params = c.xnes.candidate(best).to_vec();
        c.xnes.tell(&rewards)?;
        self.s.generation += 1;
        if rewards[best] > c.best_train {
            c.best_train = rewards[best];
            c.improved_at = self.s.generation;
        }
        // Score the population best on all of M (with one morphology that is its training
        // reward, which the reference reuses instead of running the episode again).
        let scores = if c.members.len() == 1 {
            vec![rewards[best]]
        } else {
            let scoring: Vec<Job<'_>> = c
                .members
                .iter()
                .map(|&m| Job {
                    params: &best_params,
                    cell: m,
                })
                .collect();
            if self.may_branch(c) || self.budget_spent_after(scoring.len()) {
                self.run_jobs(eval, &scoring)?
            } else {
                // Pipelined: no branching can follow this scoring and the budget lasts, so
                // the next generation trains on the schedule's next cell with the population
                // xNES samples now (its rewards alone decide it: the scores never reach xNES).
                // Both run in one call, with no wait between them. Should the scores end the
                // cluster (its threshold reached), the population is dropped unused.
                let next = c
                    .schedule
                    .clone()
                    .ok_or_else(|| Error::Corrupt("schedule missing".into()))?
                    .next_index();
                let next_cell = c.members[next];
                c.xnes.ask();
                let mut jobs = scoring;
                jobs.extend((0..lambda).map(|k| Job {
                    params: c.xnes.candidate(k),
                    cell: next_cell,
                }));
                let mut all = eval.evaluate_ahead(&jobs, lambda);
                if all.len() != jobs.len() {
                    return Err(Error::EvaluatorLength {
                        expected: jobs.len(),
                        got: all.len(),
                    });
                }
                let rewards = all.split_off(c.members.len());
                self.s.evaluations += all.len() as u64;
                c.prefetched = Some(Prefetched {
                    cell: next_cell,
                    rewards,
                });
                all
            }
        };
        let candidate = Kept::new(best_params, scores);
        if c.kept
            .as_ref()
            .is_none_or(|k| self.config.replace.replaces(candidate.mean, k.mean))
        {
            c.kept = Some(candidate);
        }
        // Branching: after `patience` generations without a better training reward. A cluster
        // of one morphology takes the same test (and so ends: σ = 0 leaves no outlier) unless
        // the reference code's behaviour is asked for.
        if self.may_branch(c)
            && c.kept.as_ref().is_some_and(|k| {
                self.config.branch_gate == BranchGate::Always || k.mean < self.config.threshold
            })
        {
            self.split(c, eval)?;
        }
        Ok(GenerationRecord {
            generation: self.s.generation,
            cluster: c.index,
            cell: Some(cell),
            pop: RewardStats::of(&rewards),
            generalist: c
                .kept
                .as_ref()
                .map_or_else(RewardStats::default, |k| RewardStats::of(&k.scores)),
            evaluations: self.s.evaluations,
        })
    }

    /// Move the generalist's outliers from M to O. Leaves `c.members` unchanged and marks the
    /// cluster finished when nothing moves.
    fn split<E: Evaluate + ?Sized>(&mut self, c: &mut Cluster, eval: &E) -> Result<(), Error> {
        let kept = c
            .kept
            .as_ref()
            .ok_or_else(|| Error::Corrupt("no generalist at a split".into()))?;
        let mut keep = split_mask(&kept.scores, kept.mean, kept.std, self.config.split);
        if !keep.contains(&true) {
            // All stable scores equal under the strict rule: only the unstable ones (if any)
            // are outliers.
            keep = kept.scores.iter().map(|s| s.is_finite()).collect();
        }
        let n_keep = keep.iter().filter(|&&k| k).count();
        if n_keep == keep.len() || n_keep == 0 {
            // Nothing is an outlier (or everything would be: all scores equal under the strict
            // rule) — the cluster is finished.
            c.no_outliers = true;
            return Ok(());
        }
        let (mut members, mut scores) = (Vec::new(), Vec::new());
        for ((&m, &s), &k) in c.members.iter().zip(&kept.scores).zip(&keep) {
            if k {
                members.push(m);
                scores.push(s);
            } else {
                c.outliers.push(m);
            }
        }
        if self.config.reevaluate_after_split {
            let jobs: Vec<Job<'_>> = members
                .iter()
                .map(|&m| Job {
                    params: &kept.params,
                    cell: m,
                })
                .collect();
            scores = self.run_jobs(eval, &jobs)?;
        }
        let kept = c
            .kept
            .as_mut()
            .ok_or_else(|| Error::Corrupt("no generalist at a split".into()))?;
        kept.scores = scores;
        if self.config.refresh_after_split {
            let s = RewardStats::of(&kept.scores);
            kept.mean = s.mean;
            kept.std = s.std;
        }
        c.members = members;
        c.improved_at = self.s.generation;
        // Never the case (no population is evaluated early where a split may follow), and
        // would be wrong after one: the next generation trains on the new schedule's cell.
        if c.prefetched.take().is_some() {
            eval.settle_ahead(false);
        }
        let seed = split_seed(
            self.config.seed,
            1_000_003 * (c.index as u64 + 1) + self.s.generation as u64,
        );
        c.schedule = Some(self.schedule(&c.members, seed));
        Ok(())
    }

    fn baseline_generation<E: Evaluate + ?Sized>(
        &mut self,
        c: &mut Cluster,
        eval: &E,
    ) -> Result<GenerationRecord, Error> {
        c.xnes.ask();
        let lambda = c.xnes.popsize();
        let n = c.members.len();
        let mut jobs = Vec::with_capacity(lambda * n);
        for k in 0..lambda {
            for &m in &c.members {
                jobs.push(Job {
                    params: c.xnes.candidate(k),
                    cell: m,
                });
            }
        }
        let rewards = self.run_jobs(eval, &jobs)?;
        let means: Vec<f64> = rewards
            .chunks_exact(n)
            .map(|r| r.iter().sum::<f64>() / n as f64)
            .collect();
        let best = argmax(&means);
        let candidate = Kept::new(
            c.xnes.candidate(best).to_vec(),
            rewards[best * n..(best + 1) * n].to_vec(),
        );
        c.xnes.tell(&means)?;
        self.s.generation += 1;
        if c.kept
            .as_ref()
            .is_none_or(|k| self.config.replace.replaces(candidate.mean, k.mean))
        {
            c.kept = Some(candidate);
        }
        Ok(GenerationRecord {
            generation: self.s.generation,
            cluster: 0,
            cell: None,
            pop: RewardStats::of(&means),
            generalist: c
                .kept
                .as_ref()
                .map_or_else(RewardStats::default, |k| RewardStats::of(&k.scores)),
            evaluations: self.s.evaluations,
        })
    }

    fn stop_reason(&self, c: &Cluster) -> Option<StopReason> {
        let mean = c.kept.as_ref().map_or(f64::NEG_INFINITY, |k| k.mean);
        if self.config.stop_at_threshold && mean >= self.config.threshold {
            Some(StopReason::Threshold)
        } else if c.no_outliers {
            Some(StopReason::NoOutliers)
        } else if self.budget_spent() {
            Some(StopReason::Budget)
        } else {
            None
        }
    }

    fn finish_cluster(&mut self, c: Cluster, stop: StopReason) -> Result<(), Error> {
        let kept = c
            .kept
            .ok_or_else(|| Error::Corrupt("a cluster ended without a generalist".into()))?;
        let owned_mean = RewardStats::of(&kept.scores).mean;
        self.s.finished.push(ClusterResult {
            cluster: c.index,
            params: kept.params,
            cells: c.members,
            generations: self.s.generation - c.start_generation,
            evaluations: self.s.evaluations - c.start_evaluations,
            generalist_mean: owned_mean,
            stop,
        });
        if c.outliers.is_empty() {
            return Ok(());
        }
        let mut outliers = c.outliers;
        outliers.sort_unstable();
        if self.budget_spent() {
            self.s.unassigned = outliers;
            return Ok(());
        }
        self.s.current = Some(self.start_cluster(c.index + 1, outliers)?);
        Ok(())
    }
}

/// Which rewards stay in M under `rule`, given the generalist's mean and std.
///
/// A non-finite reward (an unstable episode scores −∞) is always an outlier; when `mean` or
/// `std` is not finite because of one, both are taken over the finite rewards instead.
pub fn split_mask(scores: &[f64], mean: f64, std: f64, rule: SplitRule) -> Vec<bool> {
    let (mean, std) = if mean.is_finite() && std.is_finite() {
        (mean, std)
    } else {
        let finite: Vec<f64> = scores.iter().copied().filter(|s| s.is_finite()).collect();
        let s = RewardStats::of(&finite);
        (s.mean, s.std)
    };
    let limit = mean - std;
    scores
        .iter()
        .map(|&s| {
            s.is_finite()
                && match rule {
                    SplitRule::Strict => s > limit,
                    SplitRule::NonStrict => s >= limit,
                }
        })
        .collect()
}

fn argmax(xs: &[f64]) -> usize {
    // First maximum; NaN never wins.
    let mut best = 0;
    for (k, &x) in xs.iter().enumerate() {
        if x > xs[best] || xs[best].is_nan() {
            best = k;
        }
    }
    best
}
