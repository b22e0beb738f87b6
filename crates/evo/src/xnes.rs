//! Exponential natural evolution strategies (xNES) with a full covariance matrix, as EvoTorch's
//! `XNES` runs it with default arguments. Fitness is **maximised** (higher is better).
//!
//! # Quick start
//!
//! ```
//! use evo::xnes::{Termination, XnesOptions};
//!
//! // Maximise −‖x − 1‖² in 5 dimensions, starting from the origin.
//! let mut opt = XnesOptions::new(5, 0.5)
//!     .center_init(vec![0.0; 5])
//!     .seed(1)
//!     .build()?;
//! let sphere = |x: &[f64]| -x.iter().map(|v| (v - 1.0).powi(2)).sum::<f64>();
//! let end = opt.run(sphere, 2_000, Some(-1e-10));
//! assert!(matches!(end, Termination::TargetReached { .. }));
//! assert!(opt.center().iter().all(|c| (c - 1.0).abs() < 1e-3));
//! # Ok::<(), evo::xnes::XnesError>(())
//! ```
//!
//! Driving the loop yourself (e.g. to evaluate in parallel) is `ask` → evaluate → `tell`:
//!
//! ```
//! # use evo::xnes::XnesOptions;
//! # let mut opt = XnesOptions::new(3, 0.1).seed(7).build()?;
//! let mut fitness = vec![0.0; opt.popsize()];
//! for _ in 0..10 {
//!     let pop = opt.ask();
//!     for (f, x) in fitness.iter_mut().zip(pop.iter()) {
//!         *f = -x.iter().map(|v| v * v).sum::<f64>();
//!     }
//!     opt.tell(&fitness)?;
//! }
//! assert_eq!(opt.generation(), 10);
//! # Ok::<(), evo::xnes::XnesError>(())
//! ```
//!
//! # The algorithm
//!
//! The search distribution is `N(μ, A Aᵀ)` with a full d×d matrix `A`. Each generation draws
//! `z_k ~ N(0, I)` and proposes `x_k = μ + A z_k` for `k = 1..λ`. After evaluation, candidates
//! are ranked (best first) and get NES utilities `u` ([`nes_rank_utilities`]), and
//!
//! ```text
//! G_δ = Σ u_k z_k,            G_M = Σ u_k (z_k z_kᵀ − I)
//! μ  ← μ + η_μ · A · G_δ
//! A  ← A · expm(½ η_A G_M)
//! ```
//!
//! which is EvoTorch's `ExpGaussian` update (xNES with η_σ = η_B folded into `A`).
//!
//! **Cost.** `G_M` has rank ≤ λ, so the exponentials are applied exactly through the λ×λ core
//! `X = ½η_A·diag(u)·ZZᵀ` (see [`crate::expm`]): `A·expm(½η_A G_M) = A + (AZᵀ)·φ(X)·½η_A
//! diag(u)·Z`, and `AZᵀ` is already known from sampling. A generation costs two
//! (d×d)·(d×λ)-sized products, O(λd²) (sampling `A z` and the update of `A`), plus O(λ³) for
//! φ; no d×d matrix function is formed and no d×d temporary is ever allocated.
//!
//! # Differences from EvoTorch, on purpose
//!
//! - **Ties.** Ranking uses a *stable* sort, so equal fitnesses keep population order (the
//!   earlier candidate ranks higher). EvoTorch uses `torch.argsort`, which is not stable;
//!   with many ties (CartPole) the two can assign utilities differently.
//! - **Invalid fitness.** NaN counts as −∞, the worst possible value: it ranks last (after
//!   any real −∞, ties kept in population order), appears as −∞ in [`GenerationStats`], and never
//!   becomes the best-so-far. Only ranks reach `μ` and `A`, so bad values cannot poison them.
//! - **z is kept, not recovered.** EvoTorch recomputes `z = A⁻¹(x − μ)`; here the sampled `z`
//!   is stored, which is the same thing without the rounding error, so `A⁻¹` is never needed
//!   and not tracked; [`Xnes::a_inv`] computes it on demand.
//! - **Precision.** Everything is `f64` (EvoTorch runs the reference in float32).
//! - **Step order.** EvoTorch's first `step()` only samples and evaluates, and each later step
//!   first updates and then samples. `ask`/`tell` is the same sequence; after `T` tells,
//!   [`Xnes::generation`] is `T` and `T` updates have been applied (EvoTorch's `iter = T` has
//!   applied `T − 1`, its `T`-th population being evaluated but not yet used).

use crate::expm::PhiWork;
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::cmp::Ordering;

/// Why options were rejected, or why `tell` or a checkpoint was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum XnesError {
    /// `dim` was 0.
    #[error("xNES needs at least one dimension (got dim = 0); pass the number of parameters to XnesOptions::new")]
    Dimension,
    /// `stdev_init` was not a finite positive number.
    #[error("stdev_init must be finite and > 0 (got {0}); A starts as stdev_init·I, typical values are 0.01 to 1")]
    StdevInit(f64),
    /// `popsize` was below 2.
    #[error(
        "popsize must be at least 2 (got {0}); leave it unset for the default 4 + floor(3 ln d)"
    )]
    PopulationSize(usize),
    /// `center_learning_rate` was negative or not finite.
    #[error("center_learning_rate must be finite and >= 0 (got {0}); EvoTorch's default is 1.0")]
    CenterLearningRate(f64),
    /// `stdev_learning_rate` was negative or not finite.
    #[error("stdev_learning_rate must be finite and >= 0 (got {0}); leave it unset for the default 0.6(3 + ln d)/(d sqrt d)")]
    StdevLearningRate(f64),
    /// `initial_bounds` were not finite or had `lo > hi`.
    #[error("initial_bounds must be finite with lo <= hi (got ({lo}, {hi})); EvoTorch's default is (-1e-5, 1e-5)")]
    InitialBounds {
        /// Lower bound given.
        lo: f64,
        /// Upper bound given.
        hi: f64,
    },
    /// `center_init` had the wrong length.
    #[error(
        "center_init has {got} values but dim is {expected}; give exactly one value per parameter"
    )]
    CenterInitLength {
        /// The dimension.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// `center_init` contained a NaN or infinite value.
    #[error("center_init[{index}] = {value} is not finite; give finite starting values")]
    CenterInitNotFinite {
        /// Position of the bad value.
        index: usize,
        /// The bad value.
        value: f64,
    },
    /// `tell` got a fitness slice whose length is not the population size.
    #[error("tell() got {got} fitness values but the population has {expected} candidates; pass one value per candidate, in ask() order")]
    FitnessLength {
        /// The population size.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// `tell` was called with no population pending.
    #[error("tell() was called without a pending population; call ask() first and evaluate what it returns")]
    NotAsked,
    /// A deserialised checkpoint is internally inconsistent.
    #[error("inconsistent xNES checkpoint: {0}; it was not written by this version or was edited")]
    InvalidState(String),
}

/// EvoTorch's default population size, `4 + ⌊3 ln d⌋` (18, 20, 23, 23 at d = 121, 246, 584,
/// 728). `d = 0` is treated as 1.
pub fn default_popsize(dim: usize) -> usize {
    let d = dim.max(1) as f64;
    4 + (3.0 * d.ln()).floor() as usize
}

/// EvoTorch's default learning rate for `A`, `η_A = 0.6 (3 + ln d) / (d √d)` (0.0035143,
/// 0.0013226, 0.00039835, 0.00029295 at d = 121, 246, 584, 728). `d = 0` is treated as 1.
pub fn default_stdev_learning_rate(dim: usize) -> f64 {
    let d = dim.max(1) as f64;
    0.6 * (3.0 + d.ln()) / (d * d.sqrt())
}

/// NES utilities by rank: entry `i` (0-based, 0 = best) is `w_{i+1}/Σw − 1/λ` with
/// `w_j = max(0, ln(λ/2 + 1) − ln j)`. They sum to zero (up to rounding) and only the best
/// ⌊λ/2⌋ or so are positive.
pub fn nes_rank_utilities(popsize: usize) -> Vec<f64> {
    let lam = popsize as f64;
    let top = (lam / 2.0 + 1.0).ln();
    let w: Vec<f64> = (1..=popsize)
        .map(|j| (top - (j as f64).ln()).max(0.0))
        .collect();
    let sum: f64 = w.iter().sum();
    w.iter().map(|wj| wj / sum - 1.0 / lam).collect()
}

/// NaN becomes −∞ so that it ranks last; every other value is kept.
fn fitness_key(f: f64) -> f64 {
    if f.is_nan() {
        f64::NEG_INFINITY
    } else {
        f
    }
}

/// Descending order on keys that are never NaN.
fn descending(a: f64, b: f64) -> Ordering {
    b.partial_cmp(&a).unwrap_or(Ordering::Equal)
}

/// Fills `order` with the indices of `keys` sorted best (largest) first, stably.
fn rank_order(keys: &[f64], order: &mut Vec<usize>) {
    order.clear();
    order.extend(0..keys.len());
    order.sort_by(|&i, &j| descending(keys[i], keys[j]));
}

/// The NES utility of each candidate, in population order, for the given fitnesses
/// (maximisation). Ranks come from a stable sort (ties: earlier candidate ranks higher), NaN
/// counts as −∞, and the result is re-centred to mean zero as EvoTorch does.
pub fn nes_utilities(fitness: &[f64]) -> Vec<f64> {
    let keys: Vec<f64> = fitness.iter().map(|&f| fitness_key(f)).collect();
    let mut order = Vec::new();
    rank_order(&keys, &mut order);
    let by_rank = nes_rank_utilities(fitness.len());
    let mut u = vec![0.0; fitness.len()];
    for (rank, &k) in order.iter().enumerate() {
        u[k] = by_rank[rank];
    }
    centre(&mut u);
    u
}

fn centre(u: &mut [f64]) {
    if u.is_empty() {
        return;
    }
    let mean = u.iter().sum::<f64>() / u.len() as f64;
    u.iter_mut().for_each(|v| *v -= mean);
}

/// Settings for [`Xnes`]. Create with [`XnesOptions::new`], adjust with the builder methods of
/// the same names as the fields, and finish with [`XnesOptions::build`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct XnesOptions {
    /// Number of parameters d. Required, at least 1.
    pub dim: usize,
    /// Initial standard deviation: `A₀ = stdev_init · I`. Required, finite and > 0.
    pub stdev_init: f64,
    /// Population size λ. Default `4 + ⌊3 ln d⌋` ([`default_popsize`]). At least 2.
    pub popsize: usize,
    /// Learning rate η_μ of the center. Default `1.0`.
    pub center_learning_rate: f64,
    /// Learning rate η_A of `A`. Default `0.6 (3 + ln d)/(d √d)`
    /// ([`default_stdev_learning_rate`]). This is the absolute rate; EvoTorch, given an explicit
    /// rate with `scale_learning_rate=True`, would multiply it by this default.
    pub stdev_learning_rate: f64,
    /// Bounds `(lo, hi)` of the uniform initial center, used when `center_init` is `None`.
    /// Default `(-1e-5, 1e-5)`, EvoTorch's `initial_bounds` in the reference.
    pub initial_bounds: (f64, f64),
    /// An explicit initial center (length d). Default `None`: draw it uniformly in
    /// `initial_bounds` from the optimiser's RNG, before the first population.
    pub center_init: Option<Vec<f64>>,
    /// Seed of the `ChaCha8Rng` that draws the initial center and every `z`. Default `0`.
    pub seed: u64,
}

impl XnesOptions {
    /// Options with every default for `dim` parameters and initial standard deviation
    /// `stdev_init`. Nothing is checked until [`build`](Self::build).
    pub fn new(dim: usize, stdev_init: f64) -> Self {
        Self {
            dim,
            stdev_init,
            popsize: default_popsize(dim),
            center_learning_rate: 1.0,
            stdev_learning_rate: default_stdev_learning_rate(dim),
            initial_bounds: (-1e-5, 1e-5),
            center_init: None,
            seed: 0,
        }
    }

    /// Sets the population size λ (default `4 + ⌊3 ln d⌋`).
    #[must_use]
    pub fn popsize(mut self, popsize: usize) -> Self {
        self.popsize = popsize;
        self
    }

    /// Sets η_μ (default 1.0).
    #[must_use]
    pub fn center_learning_rate(mut self, rate: f64) -> Self {
        self.center_learning_rate = rate;
        self
    }

    /// Sets η_A (default `0.6 (3 + ln d)/(d √d)`), as an absolute value.
    #[must_use]
    pub fn stdev_learning_rate(mut self, rate: f64) -> Self {
        self.stdev_learning_rate = rate;
        self
    }

    /// Sets the bounds of the uniform initial center (default `(-1e-5, 1e-5)`).
    #[must_use]
    pub fn initial_bounds(mut self, lo: f64, hi: f64) -> Self {
        self.initial_bounds = (lo, hi);
        self
    }

    /// Starts from this center instead of a uniform draw (default: draw).
    #[must_use]
    pub fn center_init(mut self, center: Vec<f64>) -> Self {
        self.center_init = Some(center);
        self
    }

    /// Sets the RNG seed (default 0).
    #[must_use]
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Checks every option.
    ///
    /// # Errors
    /// The first problem found, as an [`XnesError`] whose message says how to fix it.
    pub fn validate(&self) -> Result<(), XnesError> {
        if self.dim == 0 {
            return Err(XnesError::Dimension);
        }
        if !(self.stdev_init.is_finite() && self.stdev_init > 0.0) {
            return Err(XnesError::StdevInit(self.stdev_init));
        }
        if self.popsize < 2 {
            return Err(XnesError::PopulationSize(self.popsize));
        }
        if !(self.center_learning_rate.is_finite() && self.center_learning_rate >= 0.0) {
            return Err(XnesError::CenterLearningRate(self.center_learning_rate));
        }
        if !(self.stdev_learning_rate.is_finite() && self.stdev_learning_rate >= 0.0) {
            return Err(XnesError::StdevLearningRate(self.stdev_learning_rate));
        }
        let (lo, hi) = self.initial_bounds;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(XnesError::InitialBounds { lo, hi });
        }
        if let Some(c) = &self.center_init {
            if c.len() != self.dim {
                return Err(XnesError::CenterInitLength {
                    expected: self.dim,
                    got: c.len(),
                });
            }
            if let Some((index, &value)) = c.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(XnesError::CenterInitNotFinite { index, value });
            }
        }
        Ok(())
    }

    /// Validates the options and creates the optimiser (same as [`Xnes::new`]).
    ///
    /// # Errors
    /// See [`validate`](Self::validate).
    pub fn build(self) -> Result<Xnes, XnesError> {
        Xnes::new(self)
    }
}

/// Summary of the fitnesses last passed to [`Xnes::tell`] (NaN counted as −∞).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerationStats {
    /// The population's best fitness (EvoTorch's `pop_best_eval`).
    pub pop_best: f64,
    /// Index of that candidate in the population; the first one among ties.
    pub pop_best_index: usize,
    /// Mean fitness (`mean_eval`).
    pub mean: f64,
    /// Median fitness; for even λ the mean of the two middle values. (PyTorch's
    /// `torch.median` returns the lower of the two instead.)
    pub median: f64,
    /// Worst fitness (`worst_eval`).
    pub worst: f64,
}

/// The best candidate seen so far (EvoTorch's `best` / `best_eval`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Best {
    /// Its fitness (never NaN).
    pub fitness: f64,
    /// The candidate itself (length d).
    pub x: Vec<f64>,
    /// The 0-based index of the generation whose population contained it, i.e. the value of
    /// [`Xnes::generation`] when that population was asked.
    pub generation: u64,
}

/// Why [`Xnes::run`] stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Termination {
    /// The best-so-far fitness reached the target.
    TargetReached {
        /// Generations completed (tells) when it was reached.
        generation: u64,
    },
    /// `max_generations` generations ran without reaching the target.
    MaxGenerations,
}

/// A population returned by [`Xnes::ask`]: λ candidates of length d, each contiguous.
///
/// The storage is a column-major d×λ matrix, i.e. a row-major λ×d buffer, so
/// [`as_slice`](Self::as_slice)`.chunks_exact(dim)` (or `par_chunks` with rayon) visits the
/// candidates in order.
#[derive(Clone, Copy, Debug)]
pub struct Population<'a> {
    x: &'a DMatrix<f64>,
}

impl<'a> Population<'a> {
    /// Number of candidates λ.
    pub fn len(&self) -> usize {
        self.x.ncols()
    }

    /// Always false (λ ≥ 2).
    pub fn is_empty(&self) -> bool {
        self.x.ncols() == 0
    }

    /// Length d of each candidate.
    pub fn dim(&self) -> usize {
        self.x.nrows()
    }

    /// Candidate `k`.
    ///
    /// # Panics
    /// If `k >= len()`.
    pub fn candidate(&self, k: usize) -> &'a [f64] {
        let d = self.dim();
        &self.x.as_slice()[k * d..(k + 1) * d]
    }

    /// The candidates in order.
    pub fn iter(&self) -> std::slice::ChunksExact<'a, f64> {
        self.x.as_slice().chunks_exact(self.dim())
    }

    /// All candidates back to back (λ·d values).
    pub fn as_slice(&self) -> &'a [f64] {
        self.x.as_slice()
    }

    /// The d×λ matrix whose column `k` is candidate `k`.
    pub fn as_matrix(&self) -> &'a DMatrix<f64> {
        self.x
    }
}

/// The optimiser's state. Only the part that cannot be derived is serialised ([`Saved`]).
#[derive(Clone, Debug)]
struct State {
    options: XnesOptions,
    center: DVector<f64>,
    a: DMatrix<f64>,
    rng: ChaCha8Rng,
    generation: u64,
    pending: bool,
    /// d×λ: the sampled z (column k = z_k).
    z: DMatrix<f64>,
    /// d×λ: A z, exactly as used to form x.
    y: DMatrix<f64>,
    /// d×λ: the candidates μ + A z.
    x: DMatrix<f64>,
    /// Fitnesses last told, as given (length λ; zeros before the first tell).
    fitness: Vec<f64>,
    /// Utilities last used, in population order.
    utilities: DVector<f64>,
    stats: Option<GenerationStats>,
    best: Option<Best>,
}

/// What a checkpoint holds: the options, μ, A, the RNG, the generation counter, the pending
/// population's z (only while one is pending), the last fitnesses and the best-so-far. `A z`,
/// the candidates, the utilities and the statistics are recomputed on load, bit for bit.
#[derive(Serialize, Deserialize)]
struct Saved<Mat, Vector, Fit, B> {
    options: XnesOptions,
    center: Vector,
    a: Mat,
    rng: ChaCha8Rng,
    generation: u64,
    z: Option<Mat>,
    fitness: Fit,
    best: B,
}

impl State {
    fn check(&self) -> Result<(), XnesError> {
        self.options
            .validate()
            .map_err(|e| XnesError::InvalidState(format!("options: {e}")))?;
        let d = self.options.dim;
        let lam = self.options.popsize;
        let bad = |what: &str| Err(XnesError::InvalidState(what.to_string()));
        if self.center.len() != d {
            return bad("center length differs from dim");
        }
        if self.a.shape() != (d, d) {
            return bad("A is not dim×dim");
        }
        if self.z.shape() != (d, lam) {
            return bad("the pending population is not dim×popsize");
        }
        if self.fitness.len() != lam {
            return bad("fitness length differs from popsize");
        }
        if let Some(b) = &self.best {
            if b.x.len() != d {
                return bad("best candidate length differs from dim");
            }
        }
        Ok(())
    }
}

/// Per-generation scratch space: never serialised, sized on first use, and always fully
/// overwritten before being read, so its contents never influence results.
#[derive(Clone, Debug, Default)]
struct Workspace {
    keys: Vec<f64>,
    order: Vec<usize>,
    rank_u: Vec<f64>,
    sorted: Vec<f64>,
    /// λ×λ Gram matrix Zᵀ Z (in row-vector terms, z_i · z_j).
    gram: DMatrix<f64>,
    /// λ×λ core X = ±½η_A diag(u) Gram.
    core: DMatrix<f64>,
    /// λ×λ φ(X)·(±½η_A) diag(u).
    mid: DMatrix<f64>,
    phi: PhiWork,
    /// d×λ left factor of the rank-λ update.
    left: DMatrix<f64>,
    /// λ×d copy of the z's as rows (a plain transpose, so that every product is a
    /// contiguous gemm).
    zt: DMatrix<f64>,
}

impl Workspace {
    fn ensure(&mut self, d: usize, lam: usize) {
        if self.rank_u.len() != lam {
            self.rank_u = nes_rank_utilities(lam);
        }
        for (m, shape) in [
            (&mut self.gram, (lam, lam)),
            (&mut self.core, (lam, lam)),
            (&mut self.mid, (lam, lam)),
            (&mut self.left, (d, lam)),
            (&mut self.zt, (lam, d)),
        ] {
            if m.shape() != shape {
                *m = DMatrix::zeros(shape.0, shape.1);
            }
        }
    }
}

/// The xNES optimiser (see the [module docs](self)).
///
/// Serialise it (serde) to checkpoint: the options, μ, A, the RNG state, the generation
/// counter, the pending population's noise, the last fitnesses and the best-so-far are saved
/// (nothing derivable), and a deserialised optimiser continues bit-identically.
/// Deserialisation checks that the shapes agree. Between generations the last told
/// population itself is not saved: after loading, [`Xnes::population`] is all zeros until the
/// next [`ask`](Self::ask).
#[derive(Clone, Debug)]
pub struct Xnes {
    s: State,
    work: Workspace,
}

impl Serialize for Xnes {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let s = &self.s;
        Saved {
            options: s.options.clone(),
            center: &s.center,
            a: &s.a,
            rng: s.rng.clone(),
            generation: s.generation,
            z: s.pending.then_some(&s.z),
            fitness: &s.fitness,
            best: &s.best,
        }
        .serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for Xnes {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        type Owned = Saved<DMatrix<f64>, DVector<f64>, Vec<f64>, Option<Best>>;
        let saved = Owned::deserialize(deserializer)?;
        saved
            .options
            .validate()
            .map_err(|e| serde::de::Error::custom(XnesError::InvalidState(e.to_string())))?;
        let d = saved.options.dim;
        let lam = saved.options.popsize;
        let pending = saved.z.is_some();
        let s = State {
            center: saved.center,
            a: saved.a,
            rng: saved.rng,
            generation: saved.generation,
            pending,
            z: saved.z.unwrap_or_else(|| DMatrix::zeros(d, lam)),
            y: DMatrix::zeros(d, lam),
            x: DMatrix::zeros(d, lam),
            fitness: saved.fitness,
            utilities: DVector::zeros(lam),
            stats: None,
            best: saved.best,
            options: saved.options,
        };
        s.check().map_err(serde::de::Error::custom)?;
        let mut opt = Self {
            s,
            work: Workspace::default(),
        };
        opt.work.ensure(d, lam);
        if pending {
            opt.sample_from_z();
        }
        if opt.s.generation > 0 {
            let fitness = opt.s.fitness.clone();
            opt.rank(&fitness);
        }
        Ok(opt)
    }
}

impl Xnes {
    /// Validates `options` and sets up `μ₀` (drawn uniformly in `initial_bounds` from the
    /// seeded RNG unless `center_init` is given) and `A₀ = stdev_init·I`.
    ///
    /// # Errors
    /// See [`XnesOptions::validate`].
    pub fn new(options: XnesOptions) -> Result<Self, XnesError> {
        options.validate()?;
        let d = options.dim;
        let lam = options.popsize;
        let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
        let center = match &options.center_init {
            Some(c) => DVector::from_column_slice(c),
            None => {
                let (lo, hi) = options.initial_bounds;
                DVector::from_fn(d, |_, _| lo + (hi - lo) * rng.gen::<f64>())
            }
        };
        let sd = options.stdev_init;
        let mut work = Workspace::default();
        work.ensure(d, lam);
        Ok(Self {
            s: State {
                center,
                a: DMatrix::from_diagonal_element(d, d, sd),
                rng,
                generation: 0,
                pending: false,
                z: DMatrix::zeros(d, lam),
                y: DMatrix::zeros(d, lam),
                x: DMatrix::zeros(d, lam),
                fitness: vec![0.0; lam],
                utilities: DVector::zeros(lam),
                stats: None,
                best: None,
                options,
            },
            work,
        })
    }

    /// The options in force (with defaults resolved).
    pub fn options(&self) -> &XnesOptions {
        &self.s.options
    }

    /// Number of parameters d.
    pub fn dim(&self) -> usize {
        self.s.options.dim
    }

    /// Population size λ.
    pub fn popsize(&self) -> usize {
        self.s.options.popsize
    }

    /// Completed generations: the number of successful [`tell`](Self::tell)s, i.e. updates.
    pub fn generation(&self) -> u64 {
        self.s.generation
    }

    /// Fitness evaluations consumed so far: `generation() · popsize()`.
    pub fn evaluations(&self) -> u64 {
        self.s.generation * self.s.options.popsize as u64
    }

    /// The current center μ (length d).
    pub fn center(&self) -> &[f64] {
        self.s.center.as_slice()
    }

    /// The current d×d transform `A` (the covariance is `A Aᵀ`).
    pub fn a(&self) -> &DMatrix<f64> {
        &self.s.a
    }

    /// `A⁻¹`, computed on demand by LU decomposition (the algorithm itself never needs it);
    /// `None` if `A` is numerically singular.
    pub fn a_inv(&self) -> Option<DMatrix<f64>> {
        self.s.a.clone().try_inverse()
    }

    /// Whether a population has been asked and not yet told.
    pub fn is_pending(&self) -> bool {
        self.s.pending
    }

    /// Samples a new population — `z_k ~ N(0, I)` drawn candidate by candidate from the seeded
    /// RNG, `x_k = μ + A z_k` — and returns it for evaluation. If a population is already
    /// pending (asked, not told), returns that same population again without drawing.
    pub fn ask(&mut self) -> Population<'_> {
        if !self.s.pending {
            let s = &mut self.s;
            for v in s.z.as_mut_slice() {
                *v = s.rng.sample(StandardNormal);
            }
            self.sample_from_z();
            self.s.pending = true;
        }
        self.population()
    }

    /// `y = A z` and `x = μ + y` from the stored z.
    fn sample_from_z(&mut self) {
        let s = &mut self.s;
        s.y.gemm(1.0, &s.a, &s.z, 0.0);
        let center = s.center.as_slice();
        for (xc, yc) in
            s.x.as_mut_slice()
                .chunks_exact_mut(center.len())
                .zip(s.y.as_slice().chunks_exact(center.len()))
        {
            for ((x, y), m) in xc.iter_mut().zip(yc).zip(center) {
                *x = m + y;
            }
        }
    }

    /// The pending population, or the last told one if none is pending (all zeros before the
    /// first [`ask`](Self::ask)).
    pub fn population(&self) -> Population<'_> {
        Population { x: &self.s.x }
    }

    /// Candidate `k` of [`population`](Self::population).
    ///
    /// # Panics
    /// If `k >= popsize()`.
    pub fn candidate(&self, k: usize) -> &[f64] {
        self.population().candidate(k)
    }

    /// The standard-normal sample `z_k` behind candidate `k` (`x_k = μ + A z_k`).
    ///
    /// # Panics
    /// If `k >= popsize()`.
    pub fn noise(&self, k: usize) -> &[f64] {
        let d = self.dim();
        &self.s.z.as_slice()[k * d..(k + 1) * d]
    }

    /// Fitnesses of the last told population, as given (before NaN handling).
    pub fn last_fitness(&self) -> &[f64] {
        &self.s.fitness
    }

    /// Utilities used in the last update, in population order.
    pub fn last_utilities(&self) -> &[f64] {
        self.s.utilities.as_slice()
    }

    /// Statistics of the last told population; `None` before the first tell.
    pub fn stats(&self) -> Option<&GenerationStats> {
        self.s.stats.as_ref()
    }

    /// The all-time best candidate (EvoTorch's `best_eval`); `None` until a non-NaN fitness
    /// has been told.
    pub fn best(&self) -> Option<&Best> {
        self.s.best.as_ref()
    }

    /// Reports the fitnesses of the pending population (one per candidate, in
    /// [`ask`](Self::ask) order, higher is better) and updates μ and A.
    ///
    /// NaN and −∞ are accepted and treated as the worst possible fitness (see the module
    /// docs); they never reach the distribution parameters.
    ///
    /// # Errors
    /// [`XnesError::NotAsked`] if nothing is pending, [`XnesError::FitnessLength`] if
    /// `fitness.len() != popsize()`. The state is unchanged on error.
    pub fn tell(&mut self, fitness: &[f64]) -> Result<(), XnesError> {
        if !self.s.pending {
            return Err(XnesError::NotAsked);
        }
        if fitness.len() != self.popsize() {
            return Err(XnesError::FitnessLength {
                expected: self.popsize(),
                got: fitness.len(),
            });
        }
        self.tell_checked(fitness);
        Ok(())
    }

    /// `tell` once the population is known to be pending and `fitness` to have length λ.
    fn tell_checked(&mut self, fitness: &[f64]) {
        self.work.ensure(self.dim(), self.popsize());
        self.record(fitness);
        self.update();
        self.s.generation += 1;
        self.s.pending = false;
    }

    /// Ranks, sets utilities, statistics and the best-so-far.
    fn record(&mut self, fitness: &[f64]) {
        self.s.fitness.copy_from_slice(fitness);
        let best_k = self.rank(fitness);
        let s = &mut self.s;
        let f = fitness[best_k];
        let improves = match &s.best {
            None => !f.is_nan(),
            Some(b) => f > b.fitness,
        };
        if improves {
            let d = s.options.dim;
            let x = &s.x.as_slice()[best_k * d..(best_k + 1) * d];
            match &mut s.best {
                Some(b) => {
                    b.fitness = f;
                    b.x.copy_from_slice(x);
                    b.generation = s.generation;
                }
                None => {
                    s.best = Some(Best {
                        fitness: f,
                        x: x.to_vec(),
                        generation: s.generation,
                    })
                }
            }
        }
    }

    /// Ranks `fitness`, sets the utilities and the statistics; returns the best index.
    fn rank(&mut self, fitness: &[f64]) -> usize {
        let (s, w) = (&mut self.s, &mut self.work);
        let lam = fitness.len();
        w.keys.clear();
        w.keys.extend(fitness.iter().map(|&f| fitness_key(f)));
        rank_order(&w.keys, &mut w.order);
        for (rank, &k) in w.order.iter().enumerate() {
            s.utilities[k] = w.rank_u[rank];
        }
        centre(s.utilities.as_mut_slice());

        w.sorted.clear();
        w.sorted.extend(w.order.iter().map(|&k| w.keys[k]));
        let best_k = w.order[0];
        let median = if lam % 2 == 1 {
            w.sorted[lam / 2]
        } else {
            let (hi, lo) = (w.sorted[lam / 2 - 1], w.sorted[lam / 2]);
            if hi == lo {
                hi
            } else {
                0.5 * (hi + lo)
            }
        };
        s.stats = Some(GenerationStats {
            pop_best: w.sorted[0],
            pop_best_index: best_k,
            mean: w.keys.iter().sum::<f64>() / lam as f64,
            median,
            worst: w.sorted[lam - 1],
        });
        best_k
    }

    /// The xNES update from the stored z, y = A z and utilities.
    fn update(&mut self) {
        let (s, w) = (&mut self.s, &mut self.work);
        let lam = s.options.popsize;
        let half_eta = 0.5 * s.options.stdev_learning_rate;
        let u = s.utilities.as_slice();
        // Here Z is the stored d×λ matrix whose columns are the z_k, and Y = A Z.
        // G_M = Z diag(u) Zᵀ − (Σu) I; Σu is zero up to rounding,
        // and its identity part commutes, contributing the exact scalar factor exp(∓½η_A Σu).
        let u_sum: f64 = u.iter().sum();

        // μ ← μ + η_μ A G_δ = μ + η_μ Σ u_k (A z_k), with the old A.
        s.center
            .gemv(s.options.center_learning_rate, &s.y, &s.utilities, 1.0);

        // Gram matrix of the z's, and the core X = ½η_A diag(u) ZᵀZ.
        s.z.transpose_to(&mut w.zt);
        w.gram.gemm(1.0, &w.zt, &s.z, 0.0);
        for (core_col, gram_col) in w.core.column_iter_mut().zip(w.gram.column_iter()) {
            for ((c, g), ui) in core_col.into_iter().zip(gram_col.iter()).zip(u) {
                *c = half_eta * ui * g;
            }
        }

        // A ← A expm(½η_A G_M) = e^{-½η_A Σu} (A + (A Z) φ(X) ½η_A diag(u) Zᵀ).
        let phi = w.phi.compute(&w.core);
        for j in 0..lam {
            let scale = half_eta * u[j];
            for i in 0..lam {
                w.mid[(i, j)] = phi[(i, j)] * scale;
            }
        }
        w.left.gemm(1.0, &s.y, &w.mid, 0.0);
        let grow = (-half_eta * u_sum).exp();
        s.a.gemm(grow, &w.left, &w.zt, grow);
    }

    /// Runs ask → evaluate (sequentially, with `f`) → tell for up to `max_generations`
    /// generations, stopping early once the best-so-far fitness is `>= target`.
    pub fn run<F: FnMut(&[f64]) -> f64>(
        &mut self,
        mut f: F,
        max_generations: u64,
        target: Option<f64>,
    ) -> Termination {
        let mut fitness = vec![0.0; self.popsize()];
        for _ in 0..max_generations {
            let pop = self.ask();
            for (fk, x) in fitness.iter_mut().zip(pop.iter()) {
                *fk = f(x);
            }
            self.tell_checked(&fitness);
            if let (Some(t), Some(b)) = (target, &self.s.best) {
                if b.fitness >= t {
                    return Termination::TargetReached {
                        generation: self.s.generation,
                    };
                }
            }
        }
        Termination::MaxGenerations
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expm::expm;

    #[test]
    fn rank_utilities_formula_lambda_18() {
        let u = nes_rank_utilities(18);
        let top = 10f64.ln();
        let w: Vec<f64> = (1..=18).map(|j| (top - (j as f64).ln()).max(0.0)).collect();
        let sw: f64 = w.iter().sum();
        for (i, ui) in u.iter().enumerate() {
            assert!((ui - (w[i] / sw - 1.0 / 18.0)).abs() < 1e-15);
        }
        // Ranks 10..18 have w = 0.
        assert!(u[9..].iter().all(|v| (*v + 1.0 / 18.0).abs() < 1e-15));
        assert!(u.iter().sum::<f64>().abs() < 1e-15);
    }

    /// The fast rank-λ update equals the dense `A·expm(½η_A G_M)`.
    fn check_against_dense(d: usize, lam: usize, eta: f64, warmup: usize) {
        let mut opt = XnesOptions::new(d, 0.3)
            .popsize(lam)
            .stdev_learning_rate(eta)
            .seed(d as u64)
            .build()
            .expect("valid options");
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        let mut fit = vec![0.0; lam];
        for g in 0..=warmup {
            opt.ask();
            for f in fit.iter_mut() {
                *f = rng.gen::<f64>();
            }
            let a0 = opt.a().clone();
            let z = opt.s.z.clone();
            opt.tell(&fit).expect("tell");
            if g < warmup {
                continue;
            }
            let u = DVector::from_column_slice(opt.last_utilities());
            let mut gm = &z * DMatrix::from_diagonal(&u) * z.transpose();
            for i in 0..d {
                gm[(i, i)] -= u.sum();
            }
            let a_dense = &a0 * expm(&(&gm * (0.5 * eta)));
            let ea = (opt.a() - &a_dense).amax() / a_dense.amax();
            assert!(ea < 1e-10, "d={d} λ={lam}: {ea:e}");
        }
    }

    #[test]
    fn fast_update_matches_dense_expm_d30() {
        check_against_dense(30, 10, 0.05, 3);
        // A much larger rate exercises scaling and squaring inside φ.
        check_against_dense(30, 10, 2.0, 3);
    }

    #[test]
    fn fast_update_matches_dense_expm_d121() {
        check_against_dense(121, 18, default_stdev_learning_rate(121), 2);
        check_against_dense(121, 18, 0.5, 1);
    }

    #[test]
    fn fast_update_matches_dense_expm_d300() {
        check_against_dense(300, 21, 0.01, 1);
    }

    #[test]
    fn fast_update_small_lambda_greater_than_d() {
        check_against_dense(3, 12, 0.8, 4);
    }
}
