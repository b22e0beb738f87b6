//! The generalist algorithm (paper Algorithm 1, with the reference code's details as switches)
//! and the averaging baseline, as one resumable state machine: [`Run::step`] runs a generation.
//!
//! Everything is in reward terms (higher is better); the paper's fitness is −reward.

use serde::{Deserialize, Serialize};

use crate::schedule::{Schedule, ScheduleKind};
use crate::xnes::{Xnes, XnesOptions};
use crate::{split_seed, Error, Evaluate, Job};

/// Which algorithm a run uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Algo {
    /// One morphology per generation by the schedule, the population best scored on all of M,
    /// evolutionary branching on outliers with restarts.
    #[default]
    Generalist,
    /// Plain xNES whose fitness is the mean reward over all of M (λ·|M| episodes a generation).
    Baseline,
}

impl Algo {
    /// Name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Algo::Generalist => "generalist",
            Algo::Baseline => "baseline",
        }
    }
}

impl std::str::FromStr for Algo {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "generalist" | "proposed" => Ok(Algo::Generalist),
            "baseline" => Ok(Algo::Baseline),
            _ => Err(format!(
                "unknown algorithm `{s}`: expected generalist or baseline"
            )),
        }
    }
}

/// How many generations without improvement of the best training reward trigger branching.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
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

/// Which morphologies stay in M when a cluster branches. Let `f̂`, `σ` be the mean and population
/// standard deviation of the generalist's rewards on M.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SplitRule {
    /// The reference code: keep `m` if `reward(m) > f̂ − σ` (fitness `< f̂ + σ`).
    #[default]
    Strict,
    /// The paper's pseudocode: keep `m` if `reward(m) ≥ f̂ − σ` (fitness `≤ f̂ + σ`).
    NonStrict,
}

/// Everything that configures a run. Defaults are the reference code's choices.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunConfig {
    /// Generalist or baseline.
    pub algo: Algo,
    /// Training schedule (generalist only).
    pub schedule: ScheduleKind,
    /// Generation budget shared by all clusters (paper: 5000).
    pub generations: usize,
    /// Mean reward on M at which a cluster stops.
    pub threshold: f64,
    /// Branching patience.
    pub patience: Patience,
    /// Outlier rule.
    pub split: SplitRule,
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
            generations: 5000,
            threshold: f64::INFINITY,
            patience: Patience::default(),
            split: SplitRule::Strict,
            refresh_after_split: false,
            reevaluate_after_split: true,
            stdev_init: 0.1,
            popsize: None,
            seed: 0,
        }
    }
}

/// Why a cluster ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The generalist's mean reward on M reached the threshold.
    Threshold,
    /// Patience ran out and no morphology was an outlier.
    NoOutliers,
    /// The shared generation budget ran out.
    Budget,
}

/// A finished cluster: one controller of the ensemble and the morphologies it owns.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClusterResult {
    /// 0-based cluster index.
    pub cluster: usize,
    /// The controller's parameters.
    pub params: Vec<f64>,
    /// Indices (into the learning set) of the morphologies it owns.
    pub morphologies: Vec<usize>,
    /// Generations this cluster ran.
    pub generations: usize,
    /// Episodes this cluster ran.
    pub evaluations: u64,
    /// Mean reward of the controller on the morphologies it owns.
    pub generalist_mean: f64,
    /// Why it ended.
    pub stop: StopReason,
}

/// Summary statistics of a set of rewards.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stats {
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

impl Stats {
    /// Statistics of `xs` (NaN when empty).
    pub fn of(xs: &[f64]) -> Stats {
        if xs.is_empty() {
            return Stats {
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
        Stats {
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
    /// Learning-set index of the morphology trained on (`None` for the baseline).
    pub morph: Option<usize>,
    /// Rewards of the population.
    pub pop: Stats,
    /// The stored generalist's rewards on the cluster's current M.
    pub generalist: Stats,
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
        let s = Stats::of(&scores);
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
}

/// A run of the generalist algorithm or the baseline, advanced a generation at a time.
///
/// The whole state serialises, so a checkpoint taken between generations resumes to exactly
/// the result of an uninterrupted run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Run {
    config: RunConfig,
    dim: usize,
    cells: Vec<(usize, usize)>,
    generation: usize,
    evaluations: u64,
    current: Option<Cluster>,
    finished: Vec<ClusterResult>,
    unassigned: Vec<usize>,
}

impl Run {
    /// A run over the learning set whose grid cells are `cells` (in grid order), optimising
    /// `dim` controller parameters.
    ///
    /// # Errors
    /// When the learning set is empty or the optimiser settings are invalid.
    pub fn new(config: RunConfig, dim: usize, cells: Vec<(usize, usize)>) -> Result<Run, Error> {
        if cells.is_empty() {
            return Err(Error::EmptySet);
        }
        if config.generations == 0 {
            return Err(Error::NoBudget);
        }
        let members = (0..cells.len()).collect();
        let mut run = Run {
            config,
            dim,
            cells,
            generation: 0,
            evaluations: 0,
            current: None,
            finished: Vec::new(),
            unassigned: Vec::new(),
        };
        run.current = Some(run.start_cluster(0, members)?);
        Ok(run)
    }

    /// The configuration.
    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    /// Generations run so far.
    pub fn generation(&self) -> usize {
        self.generation
    }

    /// Episodes run so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// The run has finished: every morphology is owned, or the budget is spent.
    pub fn is_done(&self) -> bool {
        self.current.is_none()
    }

    /// The finished clusters — the ensemble so far.
    pub fn clusters(&self) -> &[ClusterResult] {
        &self.finished
    }

    /// Learning-set indices no controller owns (the budget ran out before their cluster).
    pub fn unassigned(&self) -> &[usize] {
        &self.unassigned
    }

    /// The xNES population size.
    pub fn popsize(&self) -> usize {
        self.current.as_ref().map_or(0, |c| c.xnes.popsize())
    }

    fn start_cluster(&self, index: usize, members: Vec<usize>) -> Result<Cluster, Error> {
        let mut opts = XnesOptions::new(self.dim, self.config.stdev_init)
            .seed(split_seed(self.config.seed, 2 * index as u64));
        if let Some(p) = self.config.popsize {
            opts = opts.popsize(p);
        }
        let xnes = Xnes::new(opts)?;
        let remaining = self.config.generations - self.generation;
        let patience = match self.config.patience {
            Patience::RemainingBudget(f) => ((f * remaining as f64).ceil() as usize).max(1),
            Patience::Fixed(h) => h.max(1),
        };
        let schedule = (self.config.algo == Algo::Generalist).then(|| {
            Schedule::new(
                self.config.schedule,
                members.iter().map(|&m| self.cells[m]).collect(),
                split_seed(self.config.seed, 2 * index as u64 + 1),
            )
        });
        Ok(Cluster {
            index,
            xnes,
            members,
            outliers: Vec::new(),
            schedule,
            kept: None,
            best_train: f64::NEG_INFINITY,
            improved_at: self.generation,
            patience,
            no_outliers: false,
            start_generation: self.generation,
            start_evaluations: self.evaluations,
        })
    }

    /// Run one generation. Returns `None` when the run was already done.
    ///
    /// # Errors
    /// When the evaluator returns the wrong number of rewards.
    pub fn step<E: Evaluate + ?Sized>(
        &mut self,
        eval: &E,
    ) -> Result<Option<GenerationRecord>, Error> {
        let Some(mut c) = self.current.take() else {
            return Ok(None);
        };
        let record = match self.config.algo {
            Algo::Generalist => self.generalist_generation(&mut c, eval)?,
            Algo::Baseline => self.baseline_generation(&mut c, eval)?,
        };
        match self.stop_reason(&c) {
            None => self.current = Some(c),
            Some(reason) => self.finish_cluster(c, reason)?,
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
        self.evaluations += jobs.len() as u64;
        Ok(rewards)
    }

    fn generalist_generation<E: Evaluate + ?Sized>(
        &mut self,
        c: &mut Cluster,
        eval: &E,
    ) -> Result<GenerationRecord, Error> {
        let schedule = c
            .schedule
            .as_mut()
            .ok_or(Error::Corrupt("schedule missing"))?;
        let morph = c.members[schedule.next_index()];
        c.xnes.ask();
        let lambda = c.xnes.popsize();
        let jobs: Vec<Job<'_>> = (0..lambda)
            .map(|k| Job {
                params: c.xnes.candidate(k),
                morph,
            })
            .collect();
        let rewards = self.run_jobs(eval, &jobs)?;
        let best = argmax(&rewards);
        let best_params = c.xnes.candidate(best).to_vec();
        c.xnes.tell(&rewards)?;
        self.generation += 1;
        if rewards[best] > c.best_train {
            c.best_train = rewards[best];
            c.improved_at = self.generation;
        }
        // Score the population best on all of M (with one morphology that is its training
        // reward, which the reference reuses instead of running the episode again).
        let scores = if c.members.len() == 1 {
            vec![rewards[best]]
        } else {
            let jobs: Vec<Job<'_>> = c
                .members
                .iter()
                .map(|&m| Job {
                    params: &best_params,
                    morph: m,
                })
                .collect();
            self.run_jobs(eval, &jobs)?
        };
        let candidate = Kept::new(best_params, scores);
        if c.kept.as_ref().is_none_or(|k| candidate.mean > k.mean) {
            c.kept = Some(candidate);
        }
        // Branching: after `patience` generations without a better training reward.
        if c.members.len() > 1
            && self.generation - c.improved_at >= c.patience
            && c.kept
                .as_ref()
                .is_some_and(|k| k.mean < self.config.threshold)
        {
            self.split(c, eval)?;
        }
        Ok(GenerationRecord {
            generation: self.generation,
            cluster: c.index,
            morph: Some(morph),
            pop: Stats::of(&rewards),
            generalist: c
                .kept
                .as_ref()
                .map_or_else(Stats::default, |k| Stats::of(&k.scores)),
            evaluations: self.evaluations,
        })
    }

    /// Move the generalist's outliers from M to O. Leaves `c.members` unchanged and marks the
    /// cluster finished when nothing moves.
    fn split<E: Evaluate + ?Sized>(&mut self, c: &mut Cluster, eval: &E) -> Result<(), Error> {
        let kept = c
            .kept
            .as_ref()
            .ok_or(Error::Corrupt("no generalist at a split"))?;
        let keep = split_mask(&kept.scores, kept.mean, kept.std, self.config.split);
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
                    morph: m,
                })
                .collect();
            scores = self.run_jobs(eval, &jobs)?;
        }
        let kept = c
            .kept
            .as_mut()
            .ok_or(Error::Corrupt("no generalist at a split"))?;
        kept.scores = scores;
        if self.config.refresh_after_split {
            let s = Stats::of(&kept.scores);
            kept.mean = s.mean;
            kept.std = s.std;
        }
        c.members = members;
        c.improved_at = self.generation;
        let seed = split_seed(
            self.config.seed,
            1_000_003 * (c.index as u64 + 1) + self.generation as u64,
        );
        c.schedule = Some(Schedule::new(
            self.config.schedule,
            c.members.iter().map(|&m| self.cells[m]).collect(),
            seed,
        ));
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
                    morph: m,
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
        self.generation += 1;
        if c.kept.as_ref().is_none_or(|k| candidate.mean > k.mean) {
            c.kept = Some(candidate);
        }
        Ok(GenerationRecord {
            generation: self.generation,
            cluster: 0,
            morph: None,
            pop: Stats::of(&means),
            generalist: c
                .kept
                .as_ref()
                .map_or_else(Stats::default, |k| Stats::of(&k.scores)),
            evaluations: self.evaluations,
        })
    }

    fn stop_reason(&self, c: &Cluster) -> Option<StopReason> {
        let mean = c.kept.as_ref().map_or(f64::NEG_INFINITY, |k| k.mean);
        if mean >= self.config.threshold {
            Some(StopReason::Threshold)
        } else if c.no_outliers {
            Some(StopReason::NoOutliers)
        } else if self.generation >= self.config.generations {
            Some(StopReason::Budget)
        } else {
            None
        }
    }

    fn finish_cluster(&mut self, c: Cluster, stop: StopReason) -> Result<(), Error> {
        let kept = c
            .kept
            .ok_or(Error::Corrupt("a cluster ended without a generalist"))?;
        let owned_mean = Stats::of(&kept.scores).mean;
        self.finished.push(ClusterResult {
            cluster: c.index,
            params: kept.params,
            morphologies: c.members,
            generations: self.generation - c.start_generation,
            evaluations: self.evaluations - c.start_evaluations,
            generalist_mean: owned_mean,
            stop,
        });
        if c.outliers.is_empty() {
            return Ok(());
        }
        let mut outliers = c.outliers;
        outliers.sort_unstable();
        if self.generation >= self.config.generations {
            self.unassigned = outliers;
            return Ok(());
        }
        self.current = Some(self.start_cluster(c.index + 1, outliers)?);
        Ok(())
    }
}

/// Which rewards stay in M under `rule`, given the generalist's mean and std.
pub fn split_mask(scores: &[f64], mean: f64, std: f64, rule: SplitRule) -> Vec<bool> {
    let limit = mean - std;
    scores
        .iter()
        .map(|&s| match rule {
            SplitRule::Strict => s > limit,
            SplitRule::NonStrict => s >= limit,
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
