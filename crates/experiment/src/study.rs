//! Studies: the plan of every run of a task's study (`study.json`), running any of its runs
//! idempotently (a finished run is skipped, an interrupted one resumes), several at once to
//! keep every core busy, and the study's status read from the run directories alone.
//!
//! The paper's study of a task (§4–5), as planned here:
//! - **sizes**: the generalist with the incremental schedule at each learning-set size (1, 16,
//!   25, 49, 64), stopping at the threshold, R runs each (Table 1, panels (a)–(f));
//! - for CartPole and Biped, at set size 64 (see [`plan`] for their designs):
//!   - **equal evaluations**: the proposed method and the baseline given the same episode
//!     budget, `B·λ·64` (B baseline generations; registry `compare_small`/`compare_paper`),
//!     both without the threshold stop;
//!   - **schedules**: the four schedules for G generations with the threshold stop.
//!
//! `study.json` records each group's budget ([`PlannedGroup`]).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Duration;

use evo::{Algo, Patience, ScheduleKind};
use morph::SetKind;
use registry::Task;
use runfmt::{Manifest, PlannedGroup, PlannedRun, Status, StudyPlan};

use crate::config::{ExperimentConfig, Overrides};
use crate::evolve::{self, Event, EvolveOptions, Outcome};
use crate::lock::RunLock;
use crate::score::{self, EvalProgress};
use crate::Error;

/// The paper's learning-set sizes.
pub const PAPER_SIZES: [usize; 5] = [1, 16, 25, 49, 64];

/// How big a study is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Budget {
    /// The registry's small budget: minutes for CartPole, a smoke test for the others.
    #[default]
    Small,
    /// The registry's reduced budget: at most an hour on 2 cores, enough runs for a median
    /// (≥ 5 per size), the comparisons scaled from the paper's by the same factor.
    Reduced,
    /// The paper's: 30 runs of 5000 generations.
    Paper,
}

impl Budget {
    /// Name in `study.json`.
    pub fn name(self) -> &'static str {
        match self {
            Budget::Small => "small",
            Budget::Reduced => "reduced",
            Budget::Paper => "paper",
        }
    }
}

/// The most runs per configuration a plan accepts (the paper's 30 × 11 groups is 330 runs).
pub const MAX_RUNS: usize = 10_000;

/// The paper's generation budget (§4.2).
pub const PAPER_GENERATIONS: usize = 5000;

/// The three experiments of a study.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Comparison {
    /// The set-size series (Table 1, panels (a)–(f)).
    Sizes,
    /// The baseline against the proposed method at equal evaluations (Fig. 5).
    Evaluations,
    /// The four training schedules (Fig. 6).
    Schedules,
}

impl Comparison {
    /// All three, in the paper's order.
    pub const ALL: [Comparison; 3] = [
        Comparison::Sizes,
        Comparison::Evaluations,
        Comparison::Schedules,
    ];

    /// Name on the command line and in `study.json`.
    pub fn name(self) -> &'static str {
        match self {
            Comparison::Sizes => "sizes",
            Comparison::Evaluations => "evaluations",
            Comparison::Schedules => "schedules",
        }
    }
}

/// A named study variant: fixed [`Overrides`] laid over every run of the plan, so that a
/// configuration the docs quote is one command (`generalist study plan TASK --variant NAME`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Variant {
    /// The configuration that reproduces the paper's CartPole numbers (`docs/fidelity.md`):
    /// the authors' config threshold, 1000, and the paper's network (tanh on every neuron).
    /// Defined for CartPole only, where it was measured.
    PaperNumbers,
}

impl Variant {
    /// Name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Variant::PaperNumbers => "paper-numbers",
        }
    }

    /// The overrides the variant fixes for `task`.
    ///
    /// # Errors
    /// [`Error::Config`] when the variant is not defined for `task`.
    pub fn overrides(self, task: Task) -> Result<Overrides, Error> {
        match self {
            Variant::PaperNumbers if task == registry::CARTPOLE => Ok(Overrides {
                threshold: Some(1000.0),
                network: Some(tasks::NetworkVariant::Paper),
                ..Overrides::default()
            }),
            Variant::PaperNumbers => Err(Error::Config {
                origin: "--variant paper-numbers".into(),
                message: format!(
                    "is defined for cartpole only (its numbers were measured there), not {task}"
                ),
            }),
        }
    }

    /// `flags` with the variant's overrides laid over them; a flag that sets one of the
    /// variant's fields to another value is an error (the variant would not be what it says).
    ///
    /// # Errors
    /// [`Error::Config`] naming the contradicting flag, or as [`Variant::overrides`].
    pub fn lay_over(self, task: Task, flags: &Overrides) -> Result<Overrides, Error> {
        let fixed = self.overrides(task)?;
        let mut out = flags.clone();
        let clash = |flag: &str| Error::Config {
            origin: format!("--variant {}", self.name()),
            message: format!("fixes {flag}; drop the {flag} flag or the variant"),
        };
        if let Some(t) = fixed.threshold {
            if flags.threshold.is_some_and(|f| f != t) {
                return Err(clash("--threshold"));
            }
            out.threshold = Some(t);
        }
        if let Some(n) = fixed.network {
            if flags.network.is_some_and(|f| f != n) {
                return Err(clash("--network"));
            }
            out.network = Some(n);
        }
        Ok(out)
    }
}

impl std::fmt::Display for Variant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What to plan.
#[derive(Clone, Debug, Default)]
pub struct PlanSpec {
    /// The budget (runs, generations, comparison budgets).
    pub budget: Budget,
    /// Runs per configuration instead of the budget's.
    pub runs: Option<usize>,
    /// Generation budget of the set-size runs instead of the budget's (the comparisons keep
    /// theirs).
    pub generations: Option<usize>,
    /// Learning-set sizes instead of the paper's.
    pub sizes: Option<Vec<usize>>,
    /// The episode budget of the baseline-vs-proposed comparison instead of the budget's.
    pub compare_evaluations: Option<u64>,
    /// The generation budget of the schedule comparison instead of the budget's.
    pub schedule_generations: Option<usize>,
    /// Run the schedule comparison without the threshold stop, so that every schedule runs
    /// its whole generation budget (a fixed-budget design; the paper's runs stop at the
    /// threshold).
    pub schedule_fixed_budget: bool,
    /// Which experiments to plan (`None`: every one the task has).
    pub only: Option<Vec<Comparison>>,
    /// Extra evolve flags laid over every run (a study variant), the task among them.
    pub overrides: Overrides,
    /// A named variant laid over the flags.
    pub variant: Option<Variant>,
    /// A configuration file every run starts from.
    pub config_file: Option<PathBuf>,
    /// Seed of run 0 of each configuration (run r has `first_seed + r`).
    pub first_seed: u64,
    /// The sets every run is scored on once evolved (`None`: [`STUDY_SETS`]).
    pub evaluate: Option<Vec<SetKind>>,
}

/// The sets every run is scored on.
pub const STUDY_SETS: [SetKind; 3] = SetKind::TEST_SETS;

/// Plan the study of `spec`.
///
/// The comparisons keep their own designs whatever the set-size flags say:
/// - **evaluations** (Fig. 5): the baseline and the proposed method at set size 64, both
///   without the threshold stop and capped at the same episode budget E (paper: 200 baseline
///   generations, λ · 64 · 200), so both spend E (the proposed method's last generation may
///   pass it by less than one generation);
/// - **schedules** (Fig. 6): the four schedules at set size 64 for G generations, with the
///   threshold stop as every run of the paper unless `schedule_fixed_budget`;
/// - both with the patience of the set-size runs, `⌈0.06 × their generation budget⌉` (300 at
///   the paper's 5000), not one derived from their own budgets.
///
/// # Errors
/// No task, an invalid configuration, zero runs, a comparison the task does not have.
pub fn plan(spec: &PlanSpec) -> Result<StudyPlan<ExperimentConfig>, Error> {
    let overrides = match (spec.variant, spec.overrides.task) {
        (Some(v), Some(task)) => v.lay_over(task, &spec.overrides)?,
        (Some(v), None) => {
            let task = spec.overrides.resolve(spec.config_file.as_deref())?.task;
            v.lay_over(task, &spec.overrides)?
        }
        (None, _) => spec.overrides.clone(),
    };
    let base = overrides.resolve(spec.config_file.as_deref())?;
    let task = base.task;
    let info = task.info();
    let (runs, generations, (cmp_base_gens, cmp_sched_gens), factor) = match spec.budget {
        Budget::Small => (
            info.study.small_runs,
            info.study.small_generations,
            info.study.compare_small,
            None,
        ),
        Budget::Reduced => {
            let (runs, gens) = info.study.reduced;
            let f = gens as f64 / PAPER_GENERATIONS as f64;
            let (b, g) = info.study.compare_paper;
            let scale = |x: usize| ((x as f64 * f).round() as usize).max(1);
            (runs, gens, (scale(b), scale(g)), Some(f))
        }
        Budget::Paper => (30, PAPER_GENERATIONS, info.study.compare_paper, None),
    };
    let runs = spec.runs.unwrap_or(runs);
    let generations = spec.generations.unwrap_or(generations);
    if runs == 0 || runs > MAX_RUNS {
        return Err(Error::Config {
            origin: "--runs".into(),
            message: format!(
                "is {runs}: give 1 to {MAX_RUNS} runs per configuration (the paper runs 30)"
            ),
        });
    }
    let compares = info.study.compares_schedules && cmp_base_gens > 0;
    let only = spec.only.clone().unwrap_or_else(|| {
        if compares {
            Comparison::ALL.to_vec()
        } else {
            vec![Comparison::Sizes]
        }
    });
    if !compares {
        if let Some(c) = only.iter().find(|c| **c != Comparison::Sizes) {
            return Err(Error::Config {
                origin: "--only".into(),
                message: format!(
                    "{task} has no {} comparison in the paper (only CartPole and Biped do)",
                    c.name()
                ),
            });
        }
    }
    if only.is_empty() {
        return Err(Error::Config {
            origin: "--only".into(),
            message: "names no experiment: give sizes, evaluations and/or schedules".into(),
        });
    }
    let sizes = spec.sizes.clone().unwrap_or_else(|| PAPER_SIZES.to_vec());
    let evaluate = spec.evaluate.clone().unwrap_or_else(|| STUDY_SETS.to_vec());
    // The patience every run of the study uses: the set-size runs' ⌈6 % of their budget⌉,
    // or the fixed `--patience` when one is given.
    let patience = match base.run.patience {
        Patience::Fixed(h) => h,
        Patience::RemainingBudget(f) => ((f * generations as f64).ceil() as usize).max(1),
    };
    let mut planned = Vec::new();
    let mut groups = Vec::new();
    // `runs` runs of one group: `base` with set size `size`, algorithm `algo`, schedule
    // `schedule`, as `shape` adjusts it, seeds first_seed, first_seed + 1, ...
    let mut group = |comparison: Comparison,
                     dir: &str,
                     label: &str,
                     size: usize,
                     algo: Algo,
                     schedule: ScheduleKind,
                     shape: &dyn Fn(&mut evo::RunConfig)|
     -> Result<(), Error> {
        let mut first = None;
        let mut same_as = None;
        for r in 0..runs {
            let mut cfg = base.clone();
            cfg.set_size = size;
            cfg.run.algo = algo;
            cfg.run.schedule = schedule;
            cfg.run.seed = spec.first_seed + r as u64;
            shape(&mut cfg.run);
            cfg.validate()?;
            first.get_or_insert_with(|| cfg.run.clone());
            // A group of another experiment with the same configuration (the schedule
            // comparison's incremental group is the size-64 group when their designs
            // coincide): its runs are those runs, not a second copy of them.
            if let Some(twin) = planned
                .iter()
                .find(|p: &&PlannedRun<ExperimentConfig>| p.config == cfg)
            {
                same_as.get_or_insert_with(|| twin.group.clone());
                continue;
            }
            planned.push(PlannedRun {
                index: planned.len(),
                dir: format!("{dir}/run-{r}"),
                group: label.to_string(),
                evaluate: evaluate.clone(),
                config: cfg,
            });
        }
        if let Some(r) = first {
            groups.push(PlannedGroup {
                group: label.to_string(),
                comparison: comparison.name().to_string(),
                runs,
                set_size: size,
                algo: algo.name().to_string(),
                schedule: schedule.name().to_string(),
                generations: r.generations,
                max_evaluations: r.max_evaluations,
                stop_at_threshold: r.stop_at_threshold,
                patience: match r.patience {
                    Patience::Fixed(h) => h,
                    Patience::RemainingBudget(f) => {
                        ((f * r.generations as f64).ceil() as usize).max(1)
                    }
                },
                same_runs_as: same_as,
            });
        }
        Ok(())
    };
    if only.contains(&Comparison::Sizes) {
        for &size in &sizes {
            group(
                Comparison::Sizes,
                &format!("size-{size}/generalist-incremental"),
                &format!("size {size} · generalist · incremental"),
                size,
                Algo::Generalist,
                ScheduleKind::Incremental,
                &|r| r.generations = generations,
            )?;
        }
    }
    let size = sizes.iter().copied().max().unwrap_or(64).max(64);
    let lambda = base
        .run
        .popsize
        .unwrap_or_else(|| evo::xnes::default_popsize(base.mlp().n_params()));
    if only.contains(&Comparison::Evaluations) {
        let budget = spec
            .compare_evaluations
            .unwrap_or((cmp_base_gens * lambda * size) as u64);
        if budget == 0 {
            return Err(Error::Config {
                origin: "--compare-evaluations".into(),
                message: "must be a positive number of episodes".into(),
            });
        }
        // Generations never bind: every generation spends at least λ episodes.
        let gens = (budget as usize).div_ceil(lambda).max(generations);
        for (algo, name) in [
            (Algo::Generalist, "generalist-incremental"),
            (Algo::Baseline, "baseline"),
        ] {
            group(
                Comparison::Evaluations,
                &format!("compare-evaluations/{name}"),
                &format!("equal evaluations ({budget}) · {name}"),
                size,
                algo,
                ScheduleKind::Incremental,
                &|r| {
                    r.generations = gens;
                    r.max_evaluations = Some(budget);
                    r.stop_at_threshold = false;
                    r.patience = Patience::Fixed(patience);
                },
            )?;
        }
    }
    if only.contains(&Comparison::Schedules) {
        let gens = spec.schedule_generations.unwrap_or(cmp_sched_gens);
        if gens == 0 {
            return Err(Error::Config {
                origin: "--schedule-generations".into(),
                message: "must be at least 1".into(),
            });
        }
        let stop = !spec.schedule_fixed_budget;
        // The paper's schedule runs are its §4.2 runs with the schedule changed: when the
        // budget is the set-size runs' and they stop at the threshold, they keep the set-size
        // runs' patience rule as it is (and the incremental group is the size-64 group);
        // otherwise the set-size runs' h, fixed.
        let same_design = gens == generations && stop;
        for schedule in ScheduleKind::ALL {
            group(
                Comparison::Schedules,
                &format!("compare-schedules/generalist-{schedule}"),
                &format!("schedules ({gens} generations) · {schedule}"),
                size,
                Algo::Generalist,
                schedule,
                &|r| {
                    r.generations = gens;
                    r.stop_at_threshold = stop;
                    if !same_design {
                        r.patience = Patience::Fixed(patience);
                    }
                },
            )?;
        }
    }
    let custom = spec.runs.is_some()
        || spec.generations.is_some()
        || spec.sizes.is_some()
        || spec.compare_evaluations.is_some()
        || spec.schedule_generations.is_some()
        || spec.schedule_fixed_budget
        || spec.only.is_some();
    let budget_name = if custom { "custom" } else { spec.budget.name() };
    let mut plan = StudyPlan::new(task, budget_name, planned);
    plan.groups = groups;
    plan.budget_fraction =
        factor.or_else(|| (spec.budget == Budget::Paper && !custom).then_some(1.0));
    Ok(plan)
}

/// One line per group of `plan`: its runs, label and budget (`runs × group: budget`); plans
/// written before groups were recorded list their runs' groups only.
pub fn describe_groups<C>(plan: &StudyPlan<C>) -> String
where
    C: serde::Serialize + serde::de::DeserializeOwned,
{
    let mut out = String::new();
    if plan.groups.is_empty() {
        for (g, n) in plan.group_sizes() {
            out.push_str(&format!("  {n:>3} × {g}\n"));
        }
    } else {
        for g in &plan.groups {
            let same = g
                .same_runs_as
                .as_ref()
                .map_or_else(String::new, |o| format!(" (the runs of `{o}`)"));
            out.push_str(&format!(
                "  {:>3} × {} [{}]: {}{same}\n",
                g.runs,
                g.group,
                g.comparison,
                g.budget_line()
            ));
        }
    }
    if let Some(f) = plan.budget_fraction {
        let pct = 100.0 * f;
        let pct = if pct >= 1.0 {
            format!("{pct:.1}")
        } else {
            format!("{pct:.2}")
        };
        out.push_str(&format!(
            "  budget: {pct} % of the paper's ({} generations of {PAPER_GENERATIONS})\n",
            (f * PAPER_GENERATIONS as f64).round()
        ));
    }
    out
}

/// Write the plan of `spec` into `dir/study.json`. An existing plan is kept when it is the
/// same plan (so re-planning is idempotent) and refused when it differs.
///
/// # Errors
/// As [`plan`], or a different plan already in `dir`.
pub fn write_plan(dir: &Path, spec: &PlanSpec) -> Result<StudyPlan<ExperimentConfig>, Error> {
    let new = plan(spec)?;
    if dir.join(runfmt::paths::STUDY).is_file() {
        let old: StudyPlan<ExperimentConfig> = StudyPlan::read(dir)?;
        if old.runs != new.runs || old.task != new.task {
            return Err(Error::run_dir(
                dir,
                "already holds another study plan: choose another --out (nothing was changed)",
            ));
        }
        return Ok(old);
    }
    new.write(dir)?;
    Ok(new)
}

/// Which runs of a plan to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Select {
    /// One run.
    Index(usize),
    /// Shard `i` of `n`, counted from 1 (as cargo-nextest's `--partition count:1/2` and
    /// Jest's `--shard=1/2`): the runs `k` with `k % n == i - 1`.
    Shard(usize, usize),
    /// Every run.
    All,
}

impl Select {
    fn indices(self, n: usize) -> Result<Vec<usize>, Error> {
        let bad = |m: String| Error::Config {
            origin: "the run selection".into(),
            message: m,
        };
        match self {
            Select::Index(k) if k < n => Ok(vec![k]),
            Select::Index(k) => Err(bad(format!("--index {k}: the plan has runs 0..{n}"))),
            Select::Shard(i, s) => {
                shard_ok(i, s).map_err(bad)?;
                Ok((0..n).filter(|k| k % s == i - 1).collect())
            }
            Select::All => Ok((0..n).collect()),
        }
    }
}

/// Whether shard `i` of `n` exists: shards count from 1, `1/n` to `n/n`.
fn shard_ok(i: usize, n: usize) -> Result<(), String> {
    if n == 0 {
        return Err(format!("--shard {i}/0: N must be at least 1"));
    }
    if i == 0 {
        return Err(format!(
            "--shard 0/{n}: shards count from 1, as in cargo-nextest and Jest: give 1/{n} to \
             {n}/{n}"
        ));
    }
    if i > n {
        return Err(format!(
            "--shard {i}/{n}: there are {n} shards, 1/{n} to {n}/{n}"
        ));
    }
    Ok(())
}

/// A shard `I/N` as typed on the command line (`--shard 1/4`), counted from 1.
impl std::str::FromStr for Select {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let (i, n) = s
            .split_once('/')
            .and_then(|(i, n)| Some((i.parse().ok()?, n.parse().ok()?)))
            .ok_or_else(|| format!("`{s}`: expected I/N counted from 1, e.g. 1/4"))?;
        shard_ok(i, n)?;
        Ok(Select::Shard(i, n))
    }
}

/// How many runs of a [`run_study`] call ended each way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// Runs looked at.
    pub runs: usize,
    /// Already done.
    pub skipped: usize,
    /// Done now.
    pub completed: usize,
    /// Checkpointed on a signal.
    pub interrupted: usize,
    /// Held by another process.
    pub busy: usize,
    /// Failed.
    pub failed: usize,
}

impl Tally {
    /// Count `results`.
    pub fn of(results: &[(usize, RunResult)]) -> Self {
        let mut t = Tally {
            runs: results.len(),
            ..Tally::default()
        };
        for (_, r) in results {
            *match r {
                RunResult::Skipped => &mut t.skipped,
                RunResult::Completed => &mut t.completed,
                RunResult::Interrupted => &mut t.interrupted,
                RunResult::Busy => &mut t.busy,
                RunResult::Failed(_) => &mut t.failed,
            } += 1;
        }
        t
    }
}

impl std::fmt::Display for Tally {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} runs: {} skipped, {} completed, {} interrupted, {} busy, {} failed",
            self.runs, self.skipped, self.completed, self.interrupted, self.busy, self.failed
        )
    }
}

/// How a study's runs are run.
#[derive(Clone, Debug)]
pub struct StudyRunOptions {
    /// Runs at once for a selection of several runs, all sharing one pool of
    /// [`StudyRunOptions::threads`] workers; `None`: as many as there are workers.
    pub parallel: Option<usize>,
    /// Worker threads (of the shared pool, or of a run that runs alone); `None`: all cores.
    pub threads: Option<usize>,
    /// Driving options of every run (checkpoint interval, interrupt).
    pub evolve: EvolveOptions,
    /// How often evaluation progress is reported.
    pub progress_every: Duration,
}

impl Default for StudyRunOptions {
    fn default() -> Self {
        StudyRunOptions {
            parallel: None,
            threads: None,
            evolve: EvolveOptions::default(),
            progress_every: Duration::from_secs(30),
        }
    }
}

/// What happened to one run.
#[derive(Clone, Debug, PartialEq)]
pub enum RunResult {
    /// It was already evolved and scored: nothing done.
    Skipped,
    /// Evolved (started or resumed) and/or scored now.
    Completed,
    /// Interrupted by the stop flag (checkpointed; run the study again to continue).
    Interrupted,
    /// Another process holds it.
    Busy,
    /// It failed with this error.
    Failed(String),
}

/// What a study run reports while it works.
#[derive(Clone, Debug)]
pub enum StudyEvent<'a> {
    /// Run `index` starts work.
    RunStarted {
        /// Plan index.
        index: usize,
        /// Its directory.
        dir: &'a Path,
        /// Its group.
        group: &'a str,
    },
    /// A run's evolution progressed (the per-generation event of [`evolve`]).
    Evolve {
        /// Plan index.
        index: usize,
        /// The event.
        event: &'a Event<'a>,
    },
    /// A run is being scored.
    Evaluate {
        /// Plan index.
        index: usize,
        /// Progress.
        progress: EvalProgress,
    },
    /// Run `index` ended.
    RunEnded {
        /// Plan index.
        index: usize,
        /// How.
        result: &'a RunResult,
    },
}

/// Make run `index` of `plan` (in study directory `dir`) evolved and scored, in the current
/// rayon pool: skip what is done, resume what was interrupted, start what is absent.
///
/// # Errors
/// Only errors about the plan itself; a run's own failure is [`RunResult::Failed`].
pub fn ensure_run(
    dir: &Path,
    planned: &PlannedRun<ExperimentConfig>,
    opts: &StudyRunOptions,
    observe: &(dyn Fn(StudyEvent<'_>) + Sync),
) -> RunResult {
    let run = dir.join(&planned.dir);
    let index = planned.index;
    let result = (|| -> Result<RunResult, Error> {
        // The run's directory is a real directory inside the study: a symbolic link at any
        // level below the study directory is refused, not written through.
        runfmt::atomic::real_dir(dir, Path::new(&planned.dir))?;
        let manifest = run.join(runfmt::paths::MANIFEST);
        if manifest.is_file() {
            if RunLock::is_held(&run) {
                return Ok(RunResult::Busy);
            }
            let m: Manifest<ExperimentConfig> = Manifest::read(&run)?;
            if m.config != planned.config {
                return Err(Error::run_dir(
                    &run,
                    "holds a run of another configuration than the plan's: nothing was changed",
                ));
            }
            if m.status == Status::Done && score::is_evaluated(&run, &planned.evaluate) {
                return Ok(RunResult::Skipped);
            }
        }
        observe(StudyEvent::RunStarted {
            index,
            dir: &run,
            group: &planned.group,
        });
        let mut forward = |e: Event<'_>| observe(StudyEvent::Evolve { index, event: &e });
        if run.exists() && !run.join(runfmt::paths::MANIFEST).is_file() && holds_files(&run)? {
            // Files without a manifest: nothing says what they are. Keep them aside and run
            // the planned run afresh.
            set_aside(&run)?;
        }
        let done = run.join(runfmt::paths::MANIFEST).is_file()
            && Manifest::<ExperimentConfig>::read(&run)?.status == Status::Done;
        if !done {
            let outcome = if run.join(runfmt::paths::CHECKPOINT).is_file() {
                evolve::resume(&run, &Overrides::default(), &opts.evolve, &mut forward)?
            } else {
                if run.exists() {
                    // Died before its first checkpoint: there is nothing to keep.
                    evolve::clear_unstarted(&run)?;
                }
                evolve::start(planned.config.clone(), &run, &opts.evolve, &mut forward)?
            };
            match outcome {
                Outcome::Done(_) => {}
                Outcome::Interrupted { .. } | Outcome::Paused { .. } => {
                    return Ok(RunResult::Interrupted)
                }
            }
        }
        if opts.evolve.interrupt.is_raised() {
            return Ok(RunResult::Interrupted);
        }
        let interrupt = &opts.evolve.interrupt;
        // The sets an interrupted call left unscored (all of them for a run just evolved).
        let missing: Vec<SetKind> = planned
            .evaluate
            .iter()
            .copied()
            .filter(|&s| !score::is_evaluated(&run, &[s]))
            .collect();
        let score = || {
            score::evaluate(&run, &missing, opts.progress_every, interrupt, &|p| {
                observe(StudyEvent::Evaluate { index, progress: p })
            })
        };
        let scored = match &opts.evolve.pool {
            Some(pool) => pool.install(score)?,
            None => score()?,
        };
        if scored.len() < missing.len() {
            // Stopped by the interrupt: the sets not written are scored on the next call.
            return Ok(RunResult::Interrupted);
        }
        Ok(RunResult::Completed)
    })();
    let result = match result {
        Ok(r) => r,
        Err(Error::Locked { .. }) => RunResult::Busy,
        Err(e) => RunResult::Failed(e.to_string()),
    };
    observe(StudyEvent::RunEnded {
        index,
        result: &result,
    });
    result
}

/// Whether `run` holds anything but a lock file.
fn holds_files(run: &Path) -> Result<bool, Error> {
    let entries = std::fs::read_dir(run)
        .map_err(|e| Error::io(format!("cannot list {}", run.display()), e))?;
    Ok(entries
        .flatten()
        .any(|e| e.file_name() != runfmt::paths::LOCK))
}

/// Rename `run` to `run.orphaned` (or `.orphaned-2`, …): a planned run directory whose
/// manifest is gone is kept, not deleted, and its slot begins again.
fn set_aside(run: &Path) -> Result<PathBuf, Error> {
    let name = run
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut k = 1;
    loop {
        let suffix = if k == 1 {
            ".orphaned".to_string()
        } else {
            format!(".orphaned-{k}")
        };
        let aside = run.with_file_name(format!("{name}{suffix}"));
        if !aside.exists() {
            std::fs::rename(run, &aside).map_err(|e| {
                Error::io(
                    format!("cannot move {} aside to {}", run.display(), aside.display()),
                    e,
                )
            })?;
            return Ok(aside);
        }
        k += 1;
    }
}

/// Run the selected runs of the study in `dir`. A selection of several runs goes `parallel`
/// runs at a time, all handing their episodes to one shared pool of `threads` workers (so
/// every core stays busy through the short, uneven episodes that leave a single run's pool
/// idle at its synchronisation points, and the last run left gets every core); results do
/// not depend on it.
///
/// # Errors
/// A missing or malformed plan, a bad selection, a thread pool that cannot start.
pub fn run_study(
    dir: &Path,
    select: Select,
    opts: &StudyRunOptions,
    observe: &(dyn Fn(StudyEvent<'_>) + Sync),
) -> Result<Vec<(usize, RunResult)>, Error> {
    let plan: StudyPlan<ExperimentConfig> = StudyPlan::read(dir)?;
    let indices = select.indices(plan.runs.len())?;
    if indices.len() == 1 || matches!(select, Select::Index(_)) {
        let pool = crate::evaluator::pool(opts.threads)?;
        return Ok(indices
            .into_iter()
            .map(|k| {
                (
                    k,
                    pool.install(|| ensure_run(dir, &plan.runs[k], opts, observe)),
                )
            })
            .collect());
    }
    // Several runs at once, all on one pool: each run's generation hands its episodes to the
    // pool, so the cores stay busy through one run's synchronisation points with the other
    // runs' episodes, and the last run left gets every core.
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let workers = opts.parallel.unwrap_or(threads).max(1).min(indices.len());
    let next = AtomicUsize::new(0);
    let results = Mutex::new(Vec::new());
    let shared = StudyRunOptions {
        evolve: EvolveOptions {
            pool: Some(std::sync::Arc::new(crate::evaluator::pool(Some(threads))?)),
            ..opts.evolve.clone()
        },
        ..opts.clone()
    };
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                if shared.evolve.interrupt.is_raised() {
                    break;
                }
                let at = next.fetch_add(1, Ordering::Relaxed);
                let Some(&k) = indices.get(at) else { break };
                let r = ensure_run(dir, &plan.runs[k], &shared, observe);
                if let Ok(mut v) = results.lock() {
                    v.push((k, r));
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|r| r.0);
    Ok(results)
}

/// Where one run of a study stands, read from its directory alone.
#[derive(Clone, Debug, PartialEq)]
pub enum RunState {
    /// Not started.
    Pending,
    /// A process holds it; generations logged so far.
    Running {
        /// Generations done.
        generation: usize,
    },
    /// Stopped with a checkpoint, nobody holds it: the next `study run` resumes it.
    Interrupted {
        /// Generations done.
        generation: usize,
    },
    /// Evolved but not yet scored on every set.
    Evolved,
    /// Evolved and scored.
    Done {
        /// Its evolution's wall time.
        wall_s: f64,
    },
    /// Failed; its last error.
    Failed {
        /// The error.
        message: String,
    },
}

/// Read the state of `run`, the directory of a planned run of configuration `planned`: a
/// run of another configuration in the slot (a directory copied in from elsewhere) is
/// [`RunState::Failed`], never done.
pub fn run_state(run: &Path, sets: &[SetKind], planned: &ExperimentConfig) -> RunState {
    if !run.join(runfmt::paths::MANIFEST).is_file() {
        return RunState::Pending;
    }
    let m: Manifest<runfmt::ConfigDoc> = match Manifest::read(run) {
        Ok(m) => m,
        Err(e) => {
            return RunState::Failed {
                message: e.to_string(),
            }
        }
    };
    if runfmt::config_hash(planned).ok().as_deref() != Some(m.config_hash.as_str()) {
        return RunState::Failed {
            message: format!(
                "{} holds a run of another configuration than the plan's (set size {}, seed \
                 {}): move it away and run the study again",
                run.display(),
                m.set_size,
                m.seed
            ),
        };
    }
    let logged = || {
        std::fs::read(run.join(runfmt::paths::GENERATIONS))
            .map(|b| b.iter().filter(|&&c| c == b'\n').count().saturating_sub(1))
            .unwrap_or(0)
    };
    match m.status {
        Status::Done if score::is_evaluated(run, sets) => RunState::Done {
            wall_s: m.summary.map_or(0.0, |s| s.wall_s),
        },
        Status::Done => RunState::Evolved,
        _ if RunLock::is_held(run) => RunState::Running {
            generation: logged(),
        },
        Status::Failed => RunState::Failed {
            message: m.failure.map_or_else(String::new, |f| f.message),
        },
        Status::Running if run.join(runfmt::paths::CHECKPOINT).is_file() => RunState::Interrupted {
            generation: logged(),
        },
        Status::Running => RunState::Pending,
    }
}

/// A study's status.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyStatus {
    /// The task.
    pub task: Task,
    /// Every run's state, in plan order, with its group.
    pub runs: Vec<(String, RunState)>,
    /// Estimated wall time left with `parallel` runs at a time ([`status`]); `None` before
    /// any run finished.
    pub eta: Option<Duration>,
    /// The groups and their budgets as planned (empty for plans that did not record them).
    pub groups: Vec<PlannedGroup>,
}

impl StudyStatus {
    /// How many runs are in each state: (done, running, pending incl. interrupted and
    /// evolved, failed).
    pub fn counts(&self) -> (usize, usize, usize, usize) {
        let mut c = (0, 0, 0, 0);
        for (_, s) in &self.runs {
            match s {
                RunState::Done { .. } => c.0 += 1,
                RunState::Running { .. } => c.1 += 1,
                RunState::Failed { .. } => c.3 += 1,
                _ => c.2 += 1,
            }
        }
        c
    }
}

/// What a finished run cost, measured from its files: evolution wall time, env steps of its
/// evolution and of its scoring episodes.
#[derive(Clone, Copy, Debug, Default)]
struct RunCost {
    wall_s: f64,
    evolve_steps: u64,
    evolve_episodes: u64,
    score_steps: u64,
}

fn run_cost(run: &Path, task: Task, sets: &[SetKind]) -> Option<RunCost> {
    let m: Manifest<runfmt::ConfigDoc> = Manifest::read(run).ok()?;
    let s = m.summary?;
    let mut score_steps = 0u64;
    for &set in sets {
        let rows: Vec<runfmt::EvalRow> =
            runfmt::read_set_csv(&run.join(runfmt::paths::eval(set, false)), task).ok()?;
        score_steps += rows.iter().map(|r| r.steps as u64).sum::<u64>();
    }
    Some(RunCost {
        wall_s: s.wall_s,
        evolve_steps: s.env_steps,
        evolve_episodes: s.evaluations,
        score_steps,
    })
}

/// Episodes a run of `config` spends per generation (generalist: λ + |M|; baseline λ·|M|).
fn episodes_per_generation(config: &ExperimentConfig) -> f64 {
    let lambda = config
        .run
        .popsize
        .unwrap_or_else(|| evo::xnes::default_popsize(config.mlp().n_params()))
        as f64;
    let m = config.set_size as f64;
    match config.run.algo {
        Algo::Generalist if config.set_size > 1 => lambda + m,
        Algo::Generalist => lambda,
        Algo::Baseline => lambda * m,
    }
}

/// The status of the study in `dir`, assuming `parallel` runs at a time for the ETA.
///
/// The ETA prices every run not yet done in env steps and converts them with the seconds
/// per env step measured on the study's finished runs (their evolution wall time over their
/// evolution steps). A run's steps: the mean of its group's finished runs (evolution and
/// scoring), or, for a group with none finished, its episode budget (`max_evaluations`)
/// or else the finished runs' mean generations × its own episodes per generation, times the
/// study's mean steps per episode, plus the study's mean scoring steps. A run under way
/// counts what its logged generations leave. The total is divided by `parallel` and is never
/// below the longest single run left.
///
/// # Errors
/// A missing or malformed plan.
pub fn status(dir: &Path, parallel: usize) -> Result<StudyStatus, Error> {
    let plan: StudyPlan<ExperimentConfig> = StudyPlan::read(dir)?;
    let runs: Vec<(String, RunState)> = plan
        .runs
        .iter()
        .map(|r| {
            (
                r.group.clone(),
                run_state(&dir.join(&r.dir), &r.evaluate, &r.config),
            )
        })
        .collect();
    let costs: Vec<Option<RunCost>> = plan
        .runs
        .iter()
        .zip(&runs)
        .map(|(r, (_, s))| match s {
            RunState::Done { .. } => run_cost(&dir.join(&r.dir), plan.task, &r.evaluate),
            _ => None,
        })
        .collect();
    let done: Vec<(usize, RunCost)> = costs
        .iter()
        .enumerate()
        .filter_map(|(k, c)| c.map(|c| (k, c)))
        .collect();
    let eta = (!done.is_empty()).then(|| {
        let sum = |f: &dyn Fn(&RunCost) -> f64| done.iter().map(|(_, c)| f(c)).sum::<f64>();
        let n = done.len() as f64;
        let s_per_step = sum(&|c| c.wall_s) / sum(&|c| c.evolve_steps as f64).max(1.0);
        let steps_per_episode =
            sum(&|c| c.evolve_steps as f64) / sum(&|c| c.evolve_episodes as f64).max(1.0);
        let score_steps = sum(&|c| c.score_steps as f64) / n;
        let gens_per_run = done
            .iter()
            .map(|(k, c)| c.evolve_episodes as f64 / episodes_per_generation(&plan.runs[*k].config))
            .sum::<f64>()
            / n;
        let mut left = Vec::new();
        for (k, planned) in plan.runs.iter().enumerate() {
            let state = &runs[k].1;
            if matches!(state, RunState::Done { .. } | RunState::Failed { .. }) {
                continue;
            }
            let same: Vec<&RunCost> = done
                .iter()
                .filter(|(d, _)| plan.runs[*d].group == planned.group)
                .map(|(_, c)| c)
                .collect();
            let cfg = &planned.config;
            let per_gen = episodes_per_generation(cfg);
            let (evolve, scoring) = if same.is_empty() {
                let episodes = cfg.run.max_evaluations.map_or_else(
                    || gens_per_run.min(cfg.run.generations as f64) * per_gen,
                    |e| e as f64,
                );
                (episodes * steps_per_episode, score_steps)
            } else {
                let m = same.len() as f64;
                (
                    same.iter().map(|c| c.evolve_steps as f64).sum::<f64>() / m,
                    same.iter().map(|c| c.score_steps as f64).sum::<f64>() / m,
                )
            };
            let progressed = match state {
                RunState::Running { generation } | RunState::Interrupted { generation } => {
                    let expected = (evolve / steps_per_episode.max(1.0) / per_gen).max(1.0);
                    (*generation as f64 / expected).min(1.0)
                }
                RunState::Evolved => 1.0,
                _ => 0.0,
            };
            left.push((evolve * (1.0 - progressed) + scoring) * s_per_step);
        }
        let total: f64 = left.iter().sum();
        let longest = left.iter().copied().fold(0.0, f64::max);
        Duration::from_secs_f64((total / parallel.max(1) as f64).max(longest))
    });
    Ok(StudyStatus {
        task: plan.task,
        runs,
        eta,
        groups: plan.groups.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shard_parses_and_a_tally_counts_every_outcome() {
        assert_eq!("1/4".parse::<Select>(), Ok(Select::Shard(1, 4)));
        assert_eq!("4/4".parse::<Select>(), Ok(Select::Shard(4, 4)));
        for bad in ["1", "a/4", "1/", "1/2/3", "", "5/4", "1/0"] {
            assert!(bad.parse::<Select>().is_err(), "{bad}");
        }
        let zero = "0/4".parse::<Select>().unwrap_err();
        assert!(
            zero.contains("count from 1") && zero.contains("1/4 to 4/4"),
            "{zero}"
        );
        assert!(Select::Shard(0, 4).indices(8).is_err());
        assert!(Select::Shard(5, 4).indices(8).is_err());
        // Shards count from 1: 1/2 and 2/2 are the two halves, 2/3 the runs 1, 4.
        assert_eq!(Select::Shard(1, 2).indices(5).unwrap(), vec![0, 2, 4]);
        assert_eq!(Select::Shard(2, 2).indices(5).unwrap(), vec![1, 3]);
        assert_eq!(Select::Shard(2, 3).indices(6).unwrap(), vec![1, 4]);
        let results = [
            (0, RunResult::Skipped),
            (1, RunResult::Completed),
            (2, RunResult::Completed),
            (3, RunResult::Interrupted),
            (4, RunResult::Busy),
            (5, RunResult::Failed("x".into())),
        ];
        assert_eq!(
            Tally::of(&results).to_string(),
            "6 runs: 1 skipped, 2 completed, 1 interrupted, 1 busy, 1 failed"
        );
    }

    fn spec(task: Task, variant: Option<Variant>, flags: Overrides) -> PlanSpec {
        PlanSpec {
            runs: Some(1),
            overrides: Overrides {
                task: Some(task),
                ..flags
            },
            variant,
            ..PlanSpec::default()
        }
    }

    #[test]
    fn the_paper_numbers_variant_fixes_threshold_and_network_of_every_run() {
        let p = plan(&spec(
            registry::CARTPOLE,
            Some(Variant::PaperNumbers),
            Overrides::default(),
        ))
        .unwrap();
        assert_eq!(p.runs.len(), 5 + 2 + 4);
        let groups = p.group_sizes();
        assert_eq!(groups.len(), 5 + 2 + 4, "{groups:?}");
        assert_eq!(p.groups.len(), 5 + 2 + 4);
        assert!(groups.iter().all(|&(_, n)| n == 1), "{groups:?}");
        for r in &p.runs {
            assert_eq!(r.config.run.threshold, 1000.0, "{}", r.dir);
            assert_eq!(r.config.network, tasks::NetworkVariant::Paper, "{}", r.dir);
        }
        // The same as the flags it stands for.
        let flags = Overrides {
            threshold: Some(1000.0),
            network: Some(tasks::NetworkVariant::Paper),
            ..Overrides::default()
        };
        assert_eq!(
            plan(&spec(registry::CARTPOLE, None, flags)).unwrap().runs,
            p.runs
        );
    }

    #[test]
    fn every_comparison_keeps_its_own_design_whatever_the_size_flags_say() {
        let budget = |p: &StudyPlan<ExperimentConfig>, label: &str| {
            p.groups
                .iter()
                .find(|g| g.group.starts_with(label))
                .cloned()
                .unwrap_or_else(|| panic!("no group {label}: {:?}", p.groups))
        };
        let paper = plan(&PlanSpec {
            budget: Budget::Paper,
            ..spec(registry::BIPED, None, Overrides::default())
        })
        .unwrap();
        // Fig. 5: 200 baseline generations of λ = 23 at |M| = 64.
        let ev = budget(&paper, "equal evaluations");
        assert_eq!(ev.max_evaluations, Some(200 * 23 * 64));
        assert!(!ev.stop_at_threshold);
        assert_eq!(ev.patience, 300);
        let sc = budget(&paper, "schedules");
        assert_eq!(
            (sc.generations, sc.stop_at_threshold, sc.patience),
            (5000, true, 300)
        );
        // At the paper's design the incremental schedule group is the size-64 group: planned
        // once, run once.
        let inc = budget(&paper, "schedules (5000 generations) · incremental");
        assert_eq!(
            inc.same_runs_as.as_deref(),
            Some("size 64 · generalist · incremental")
        );
        assert_eq!(paper.runs.len(), 5 + 2 + 3);
        // `--generations` reaches the set-size runs only.
        let short = plan(&PlanSpec {
            budget: Budget::Paper,
            generations: Some(20),
            ..spec(registry::BIPED, None, Overrides::default())
        })
        .unwrap();
        assert_eq!(budget(&short, "size 1 ").generations, 20);
        assert_eq!(
            budget(&short, "equal evaluations").max_evaluations,
            ev.max_evaluations
        );
        assert_eq!(budget(&short, "schedules").generations, 5000);
        // Every group takes the set-size runs' patience: ⌈0.06 · 20⌉ = 2.
        assert!(
            short.groups.iter().all(|g| g.patience == 2),
            "{:?}",
            short.groups
        );
        for r in &short.runs {
            if r.group.starts_with("schedules") || r.group.starts_with("equal") {
                assert_eq!(r.config.run.patience, Patience::Fixed(2), "{}", r.dir);
            }
        }
        // Their own flags, and --only.
        let own = plan(&PlanSpec {
            compare_evaluations: Some(5000),
            schedule_generations: Some(77),
            schedule_fixed_budget: true,
            only: Some(vec![Comparison::Evaluations, Comparison::Schedules]),
            ..spec(registry::CARTPOLE, None, Overrides::default())
        })
        .unwrap();
        assert!(own.groups.iter().all(|g| g.comparison != "sizes"));
        assert_eq!(own.groups.len(), 2 + 4);
        assert_eq!(budget(&own, "equal").max_evaluations, Some(5000));
        let sc = budget(&own, "schedules");
        assert_eq!((sc.generations, sc.stop_at_threshold), (77, false));
        assert_eq!(own.budget, "custom");
        let e = plan(&PlanSpec {
            only: Some(vec![Comparison::Schedules]),
            ..spec(registry::ANT, None, Overrides::default())
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("no schedules comparison"), "{e}");
    }

    #[test]
    fn the_reduced_budget_scales_the_comparisons_by_the_size_runs_factor() {
        let p = plan(&PlanSpec {
            budget: Budget::Reduced,
            runs: None,
            ..spec(registry::BIPED, None, Overrides::default())
        })
        .unwrap();
        let (runs, gens) = registry::BIPED.info().study.reduced;
        let f = gens as f64 / PAPER_GENERATIONS as f64;
        assert_eq!(p.budget, "reduced");
        assert_eq!(p.budget_fraction, Some(f));
        assert!(runs >= 5);
        for g in &p.groups {
            assert_eq!(g.runs, runs, "{}", g.group);
            match g.comparison.as_str() {
                "sizes" | "schedules" => assert_eq!(g.generations, gens, "{}", g.group),
                _ => {
                    let b = ((200.0 * f).round() as u64).max(1);
                    assert_eq!(g.max_evaluations, Some(b * 23 * 64), "{}", g.group);
                }
            }
        }
        let text = describe_groups(&p);
        assert!(text.contains("% of the paper's"), "{text}");
        assert!(text.contains("≤ 1472 episodes") || f > 0.0075, "{text}");
    }

    #[test]
    fn a_variant_refuses_contradicting_flags_and_other_tasks() {
        let clash = Overrides {
            threshold: Some(900.0),
            ..Overrides::default()
        };
        let e = plan(&spec(
            registry::CARTPOLE,
            Some(Variant::PaperNumbers),
            clash,
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("--threshold"), "{e}");
        let e = plan(&spec(
            registry::BIPED,
            Some(Variant::PaperNumbers),
            Overrides::default(),
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("cartpole only"), "{e}");
    }
}
