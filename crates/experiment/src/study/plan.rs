//! The plan of a study: its budgets, comparisons and variants, every run it holds, and
//! `study.json`.

use std::path::{Path, PathBuf};

use evo::{Algo, Patience, ScheduleKind};
use morph::SetKind;
use registry::Task;
use runfmt::{PlannedGroup, PlannedRun, StudyPlan};

use crate::config::{ExperimentConfig, Overrides};
use crate::Error;

/// The paper's learning-set sizes.
pub const PAPER_SIZES: [usize; 5] = [1, 16, 25, 49, 64];

pub use config::study::Budget;

/// The most runs per configuration a plan accepts (the paper's 30 × 11 groups is 330 runs).
pub const MAX_RUNS: usize = 10_000;

/// The fewest baseline generations a scaled Fig. 5 budget gives (`--budget reduced`).
pub const MIN_BASELINE_GENERATIONS: usize = 20;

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

impl std::str::FromStr for Comparison {
    type Err = registry::UnknownName;
    /// `sizes`, `evaluations` or `schedules`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let names = Comparison::ALL.map(|c| (c.name(), c));
        registry::parse_name("comparison", s, &names)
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

impl std::str::FromStr for Variant {
    type Err = registry::UnknownName;
    /// `paper-numbers`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        registry::parse_name(
            "study variant",
            s,
            &[("paper-numbers", Variant::PaperNumbers)],
        )
    }
}

/// What to plan.
#[derive(Clone, Debug)]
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
    /// The algorithm of the set-size runs instead of the paper's generalist (the comparisons
    /// keep theirs).
    pub algo: Option<Algo>,
    /// The training schedule of the set-size runs instead of the paper's incremental one (the
    /// comparisons keep theirs).
    pub schedule: Option<ScheduleKind>,
    /// Put the runs in `run-R` directly in the study directory instead of `GROUP/run-R`: for a
    /// plan of one group (one configuration's R runs), an error for more.
    pub flat: bool,
    /// The episode budget of the baseline-vs-proposed comparison instead of the budget's.
    pub compare_evaluations: Option<u64>,
    /// The generation budget of the schedule comparison instead of the budget's.
    pub schedule_generations: Option<usize>,
    /// Run the schedule comparison without the threshold stop, so that every schedule runs
    /// its whole generation budget (a fixed-budget design; the paper's runs stop at the
    /// threshold).
    pub schedule_fixed_budget: bool,
    /// Run the baseline-vs-proposed comparison with the threshold stop (each method to its
    /// own stop within the episode budget: the paper's Algorithm 1 loop), instead of both
    /// spending the whole budget.
    pub compare_threshold_stop: bool,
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
    /// The sets every run is scored on once evolved (`None`: [`STUDY_SETS`], or for a plan
    /// learned on a body set its `learning` and `default` sets).
    pub evaluate: Option<Vec<SetKind>>,
    /// Body sets every run is scored on besides (`--eval-bodies NAME=…`): name, body space,
    /// where the bodies come from. Made once, at planning, and kept in `study.json`.
    pub eval_bodies: Vec<(String, String, morph::Selection)>,
    /// Learning sets to compare (`--learn NAME=BODIES`, repeatable): name, body space, where
    /// the bodies come from. Each is a group of the set-size series (the body-set analogue of
    /// the paper's set sizes), its runs scored on the same sets.
    pub learn: Vec<(String, String, morph::Selection)>,
}

impl Default for PlanSpec {
    fn default() -> Self {
        PlanSpec {
            budget: Budget::default(),
            runs: None,
            generations: None,
            sizes: None,
            algo: None,
            schedule: None,
            flat: false,
            compare_evaluations: None,
            schedule_generations: None,
            schedule_fixed_budget: false,
            compare_threshold_stop: false,
            only: None,
            overrides: Overrides::default(),
            variant: None,
            config_file: None,
            first_seed: FIRST_SEED,
            evaluate: None,
            eval_bodies: Vec::new(),
            learn: Vec::new(),
        }
    }
}

/// Seed of each group's first run unless `--seed` says otherwise (the others follow it).
pub const FIRST_SEED: u64 = 1;

/// The sets every run is scored on.
pub const STUDY_SETS: [SetKind; 3] = SetKind::TEST_SETS;

/// The sets a study scores its runs on, by name: `default`, `local`, `global`, or `none`
/// alone for no scoring.
///
/// # Errors
/// [`Error::Config`] for an unknown name, or `none` beside a set.
pub fn sets_to_score<S: AsRef<str>>(names: &[S]) -> Result<Vec<SetKind>, Error> {
    let bad = |message: String| Error::Config {
        origin: "--evaluate".into(),
        message,
    };
    if names.iter().any(|n| n.as_ref() == "none") {
        if names.len() > 1 {
            return Err(bad(
                "gives `none` beside sets: give `none` alone (no scoring), or the sets".into(),
            ));
        }
        return Ok(Vec::new());
    }
    names
        .iter()
        .map(|n| {
            n.as_ref()
                .parse::<SetKind>()
                .map_err(|e| bad(e.to_string()))
        })
        .collect()
}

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
            let task = spec
                .overrides
                .resolve_base(spec.config_file.as_deref())?
                .task;
            v.lay_over(task, &spec.overrides)?
        }
        (None, _) => spec.overrides.clone(),
    };
    // The groups set the algorithm and the schedule: a flag is checked against them once
    // they are planned (below), not against the base's.
    let mut base = overrides.resolve_base(spec.config_file.as_deref())?;
    let task = base.task;
    let info = task.info();
    let medium = match spec.budget {
        Budget::Medium => Some(info.study.medium.ok_or_else(|| Error::Config {
            origin: "--budget medium".into(),
            message: format!(
                "is not defined for {task}: its paper budget already runs in minutes \
                 (use --budget paper)"
            ),
        })?),
        _ => None,
    };
    if let Some(m) = medium {
        // The medium budget fixes the patience (a flag given for it wins, and is recorded).
        if overrides.patience.is_none() {
            base.run.patience = Patience::Fixed(m.patience);
        }
        if let Some(c) = spec
            .only
            .iter()
            .flatten()
            .find(|c| **c != Comparison::Sizes)
        {
            return Err(Error::Config {
                origin: "--only".into(),
                message: format!(
                    "names the {} comparison, which --budget medium does not plan (it sizes \
                     the set-size claims only): use --budget reduced or paper for it",
                    c.name()
                ),
            });
        }
    }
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
            // Fig. 5's baseline gets at least MIN_BASELINE_GENERATIONS generations however
            // small the factor: one generation of it (the Biped's 200 · 15 / 5000) compares
            // nothing.
            (
                runs,
                gens,
                (scale(b).max(MIN_BASELINE_GENERATIONS), scale(g)),
                Some(f),
            )
        }
        Budget::Medium => {
            let m = medium.ok_or_else(|| Error::Config {
                origin: "--budget medium".into(),
                message: format!("is not defined for {task}"),
            })?;
            (m.runs, m.generations, (0, 0), None)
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
        // A study of learning sets compares the sets (the set-size series) only.
        if compares && spec.learn.is_empty() {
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
    // A learning body set (`--bodies`, `--lattice`, `--sample`) is every group's learning set:
    // its size is its number of bodies, and its runs have no local or global grid set.
    let body_set = base
        .bodies
        .as_ref()
        .map(|b| (b.space.clone(), base.set_size));
    if body_set.is_some() && spec.sizes.is_some() {
        return Err(Error::Config {
            origin: "--sizes".into(),
            message: "and a learning body set (--bodies, --lattice, --sample) both say what the \
                      learning set is: give one"
                .into(),
        });
    }
    let learning = learning_sets(spec, &overrides, &base, body_set.is_some(), &only)?;
    let sizes = match &body_set {
        Some((_, n)) => vec![*n],
        None if !learning.is_empty() => Vec::new(),
        None => spec.sizes.clone().unwrap_or_else(|| match medium {
            Some(m) => m.sizes.to_vec(),
            None => PAPER_SIZES.to_vec(),
        }),
    };
    let on_bodies = body_set.is_some() || !learning.is_empty();
    let evaluate = spec.evaluate.clone().unwrap_or_else(|| {
        if on_bodies {
            vec![SetKind::Learning, SetKind::Default]
        } else {
            STUDY_SETS.to_vec()
        }
    });
    if on_bodies {
        if let Some(s) = evaluate
            .iter()
            .find(|s| matches!(s, SetKind::Local | SetKind::Global))
        {
            return Err(Error::Config {
                origin: "--evaluate".into(),
                message: format!(
                    "names the {s} set, which a run learned on a body set does not have (it has \
                     no grid): give learning and/or default, and other bodies with --eval-bodies"
                ),
            });
        }
    }
    let mut eval_bodies: Vec<runfmt::PlannedBodies> = Vec::new();
    for (name, space, selection) in &spec.eval_bodies {
        let bad = |message: String| Error::Config {
            origin: format!("--eval-bodies {name}"),
            message,
        };
        config::bodies::check_name(name)?;
        if matches!(name.as_str(), "learning" | "default") {
            return Err(bad(format!(
                "`{name}` names a body-set run's own {name} set: choose another name"
            )));
        }
        if eval_bodies.iter().any(|b| &b.name == name) {
            return Err(bad("is given twice: give each body set its own name".into()));
        }
        let set = morph::BodySet::select(task, space, selection).map_err(|e| bad(e.to_string()))?;
        eval_bodies.push(runfmt::PlannedBodies::of(name, &set));
    }
    let evaluate_bodies: Vec<String> = eval_bodies.iter().map(|b| b.name.clone()).collect();
    // The patience every run of the study uses: the set-size runs' ⌈6 % of their budget⌉,
    // or the fixed `--patience` when one is given.
    let patience = base.run.patience.generations(generations);
    let mut planned = Vec::new();
    let mut groups = Vec::new();
    // `runs` runs of one group: `base` with set size `size`, algorithm `algo`, schedule
    // `schedule`, as `shape` adjusts it, seeds first_seed, first_seed + 1, ...
    let mut group = |base: &ExperimentConfig,
                     comparison: Comparison,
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
            crate::check_runnable(&cfg)?;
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
                dir: if spec.flat {
                    format!("run-{r}")
                } else {
                    format!("{dir}/run-{r}")
                },
                group: label.to_string(),
                evaluate: evaluate.clone(),
                evaluate_bodies: evaluate_bodies.clone(),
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
                patience: r.patience.generations(r.generations),
                same_runs_as: same_as,
            });
        }
        Ok(())
    };
    if let (Some(Algo::Baseline), Some(s)) = (spec.algo, spec.schedule) {
        return Err(Error::Config {
            origin: "--schedule".into(),
            message: format!(
                "{s} chooses the generalist's training schedule; the baseline (--algo \
                 baseline) trains every candidate on the whole learning set and has none: drop \
                 it, or plan the generalist"
            ),
        });
    }
    if only.contains(&Comparison::Sizes) {
        let algo = spec.algo.unwrap_or(Algo::Generalist);
        let schedule = spec.schedule.unwrap_or(ScheduleKind::Incremental);
        for &size in &sizes {
            let (dir, label) = match &body_set {
                Some((space, n)) => (
                    format!("bodies-{n}/{algo}-{schedule}"),
                    format!("{n} bodies of {space} · {algo} · {schedule}"),
                ),
                None => (
                    format!("size-{size}/{algo}-{schedule}"),
                    format!("size {size} · {algo} · {schedule}"),
                ),
            };
            group(
                &base,
                Comparison::Sizes,
                &dir,
                &label,
                size,
                algo,
                schedule,
                &|r| r.generations = generations,
            )?;
        }
        for (name, cfg) in &learning {
            let n = cfg.set_size;
            group(
                cfg,
                Comparison::Sizes,
                &format!("learn-{name}/{algo}-{schedule}"),
                &format!(
                    "{name}: {n} {} of {} · {algo} · {schedule}",
                    if n == 1 { "body" } else { "bodies" },
                    space_of(cfg)
                ),
                n,
                algo,
                schedule,
                &|r| r.generations = generations,
            )?;
        }
    }
    // The comparisons at the paper's |M| = 64, or on the learning body set.
    let size = match &body_set {
        Some((_, n)) => *n,
        None => sizes.iter().copied().max().unwrap_or(64).max(64),
    };
    let lambda = base
        .run
        .popsize
        .unwrap_or_else(|| evo::xnes::default_popsize(base.mlp().n_params()));
    if spec.compare_threshold_stop && !only.contains(&Comparison::Evaluations) {
        return Err(Error::Config {
            origin: "--compare-threshold-stop".into(),
            message: "shapes the baseline-vs-proposed comparison, which this plan does not \
                      hold: add evaluations to --only, or drop the flag"
                .into(),
        });
    }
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
        let stop = spec.compare_threshold_stop;
        let design = if stop {
            format!("one budget ({budget}), threshold stop")
        } else {
            format!("equal evaluations ({budget})")
        };
        for (algo, name) in [
            (Algo::Generalist, "generalist-incremental"),
            (Algo::Baseline, "baseline"),
        ] {
            group(
                &base,
                Comparison::Evaluations,
                &format!("compare-evaluations/{name}"),
                &format!("{design} · {name}"),
                size,
                algo,
                ScheduleKind::Incremental,
                &|r| {
                    r.generations = gens;
                    r.max_evaluations = Some(budget);
                    r.stop_at_threshold = stop;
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
                &base,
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
        || spec.compare_threshold_stop
        || spec.only.is_some()
        || spec.algo.is_some()
        || spec.schedule.is_some()
        || on_bodies;
    if spec.flat && groups.len() > 1 {
        return Err(Error::Config {
            origin: "--flat".into(),
            message: format!(
                "puts every run in DIR/run-R, so the plan must have one group, not {}: give \
                 one set size and --only sizes",
                groups.len()
            ),
        });
    }
    // A flag after `--` that means nothing for every planned run's algorithm and schedule
    // (`-- --walk-neighbourhood up-to` in a plan with no walk5 run) is refused; one that some
    // group uses is laid over every run, recorded and unread in the others, as a
    // configuration file's value would be.
    overrides.check_used_by("the flags after `--`:", planned.iter().map(|p| &p.config))?;
    let budget_name = if custom { "custom" } else { spec.budget.name() };
    let mut plan = StudyPlan::new(task, budget_name, planned);
    plan.groups = groups;
    plan.bodies = eval_bodies;
    plan.budget_fraction =
        factor.or_else(|| (spec.budget == Budget::Paper && !custom).then_some(1.0));
    Ok(plan)
}

/// The body space a body-set configuration learns in.
fn space_of(cfg: &ExperimentConfig) -> &str {
    cfg.bodies
        .as_ref()
        .map_or(registry::space::PAPER, |b| &b.space)
}

/// The learning sets of a study that compares them (`--learn NAME=BODIES`): each set's name and
/// the configuration of its runs — `base` (the flags, the budget's patience) with the set as its
/// learning set, named. None without `--learn`.
///
/// # Errors
/// [`Error::Config`] when a learning body set (`--bodies`, …) or `--sizes` is also given, a
/// comparison other than the set-size series is asked for, a name is bad or repeated, two sets
/// hold the same bodies, or a set cannot be made.
fn learning_sets(
    spec: &PlanSpec,
    overrides: &Overrides,
    base: &ExperimentConfig,
    body_set: bool,
    only: &[Comparison],
) -> Result<Vec<(String, ExperimentConfig)>, Error> {
    if spec.learn.is_empty() {
        return Ok(Vec::new());
    }
    let bad = |origin: &str, message: String| Error::Config {
        origin: origin.into(),
        message,
    };
    if body_set {
        return Err(bad(
            "--learn",
            "and a learning body set (--bodies, --lattice, --sample) both say what the learning              set is: give every set to compare as --learn NAME=BODIES"
                .into(),
        ));
    }
    if spec.sizes.is_some() {
        return Err(bad(
            "--sizes",
            "and --learn both say what the learning sets are: give one (--sizes for the \
             paper's grid blocks, --learn for body sets)"
                .into(),
        ));
    }
    if let Some(c) = only.iter().find(|c| **c != Comparison::Sizes) {
        return Err(bad(
            "--only",
            format!(
                "names the {} comparison, which a study of learning sets (--learn) does not                  plan (it compares the sets, as the set-size series compares sizes): drop it",
                c.name()
            ),
        ));
    }
    let mut out: Vec<(String, ExperimentConfig)> = Vec::new();
    for (name, space, selection) in &spec.learn {
        let origin = format!("--learn {name}");
        config::bodies::check_name(name)?;
        if out.iter().any(|(n, _)| n == name) {
            return Err(bad(
                &origin,
                "is given twice: give each learning set its own name".into(),
            ));
        }
        let mut o = overrides.clone();
        o.bodies = Some(config::BodySource {
            space: space.clone(),
            selection: selection.clone(),
        });
        let mut cfg = o
            .resolve_base(spec.config_file.as_deref())
            .map_err(|e| bad(&origin, e.to_string()))?;
        cfg.run.patience = base.run.patience;
        let same = |c: &ExperimentConfig| match (&c.bodies, &cfg.bodies) {
            (Some(a), Some(b)) => a.space == b.space && a.bodies == b.bodies,
            _ => false,
        };
        if let Some((other, _)) = out.iter().find(|(_, c)| same(c)) {
            return Err(bad(
                &origin,
                format!("holds the same bodies as `{other}`: give each set other bodies"),
            ));
        }
        if let Some(b) = cfg.bodies.as_mut() {
            b.name = Some(name.clone());
        }
        out.push((name.clone(), cfg));
    }
    Ok(out)
}

/// What a plan should warn about: generalist groups whose branching patience is under
/// [`crate::evolve::SHORT_PATIENCE`] generations (their runs may stop long before their
/// budget on stagnation).
pub fn plan_warnings<C>(plan: &StudyPlan<C>) -> Vec<String>
where
    C: serde::Serialize + serde::de::DeserializeOwned,
{
    let short: Vec<&PlannedGroup> = plan
        .groups
        .iter()
        .filter(|g| g.algo == Algo::Generalist.name())
        .filter(|g| g.patience < crate::evolve::SHORT_PATIENCE)
        .collect();
    let Some(least) = short.iter().map(|g| g.patience).min() else {
        return Vec::new();
    };
    vec![format!(
        "{} of {} groups have a branching patience under {} generations (down to {least}): \
         their clusters branch or end after so few generations without improvement that runs \
         may stop long before their budget; give more --generations, or `-- --patience N`",
        short.len(),
        plan.groups.len(),
        crate::evolve::SHORT_PATIENCE
    )]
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
    write_planned(dir, plan(spec)?)
}

/// Write `new`, a plan made by [`plan`], into `dir/study.json`, as [`write_plan`] does (a
/// front end that reads the plan's body sets under a stop signal's watch plans first, then
/// writes).
///
/// # Errors
/// A different plan already in `dir`; a plan that cannot be written.
pub fn write_planned(
    dir: &Path,
    new: StudyPlan<ExperimentConfig>,
) -> Result<StudyPlan<ExperimentConfig>, Error> {
    if dir.join(runfmt::paths::STUDY).is_file() {
        let old: StudyPlan<ExperimentConfig> = StudyPlan::read(dir)?;
        if old.runs != new.runs || old.task != new.task || old.bodies != new.bodies {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_group_s_runs_are_seeded_from_the_first_seed_one_by_default() {
        let p = plan(&PlanSpec {
            runs: Some(3),
            sizes: Some(vec![1]),
            only: Some(vec![Comparison::Sizes]),
            overrides: Overrides {
                task: Some(registry::CARTPOLE),
                ..Overrides::default()
            },
            ..PlanSpec::default()
        })
        .unwrap();
        let seeds: Vec<u64> = p.runs.iter().map(|r| r.config.run.seed).collect();
        assert_eq!(seeds, [FIRST_SEED, FIRST_SEED + 1, FIRST_SEED + 2]);
        assert_eq!(FIRST_SEED, 1);
    }

    #[test]
    fn a_plan_with_a_short_patience_is_warned_about_and_the_paper_s_is_not() {
        let at = |generations: usize| {
            plan(&PlanSpec {
                generations: Some(generations),
                ..spec(registry::CARTPOLE, None, Overrides::default())
            })
            .unwrap()
        };
        let short = plan_warnings(&at(100));
        assert_eq!(short.len(), 1, "{short:?}");
        assert!(
            short[0].contains("under 10 generations (down to 6)"),
            "{short:?}"
        );
        // The baseline group (no branching) is not counted.
        let p = at(100);
        let generalist = p.groups.iter().filter(|g| g.algo == "generalist").count();
        assert!(generalist < p.groups.len());
        assert!(short[0].starts_with(&format!("{generalist} of {} groups", p.groups.len())));
        assert!(plan_warnings(&at(5000)).is_empty());
        assert!(plan_warnings(&at(167)).is_empty(), "⌈0.06 · 167⌉ = 11");
    }

    #[test]
    fn the_sets_to_score_are_named_or_none_alone() {
        assert_eq!(
            sets_to_score(&["default", "global"]).unwrap(),
            [SetKind::Default, SetKind::Global]
        );
        assert!(sets_to_score(&["none"]).unwrap().is_empty());
        let e = sets_to_score(&["none", "local"]).unwrap_err().to_string();
        assert!(e.contains("`none` alone"), "{e}");
        assert!(sets_to_score(&["everything"]).is_err());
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
                    // Scaled, but never below 20 baseline generations (the Biped's 0.6
                    // would give one).
                    let b = ((200.0 * f).round() as u64).max(MIN_BASELINE_GENERATIONS as u64);
                    assert_eq!(g.max_evaluations, Some(b * 23 * 64), "{}", g.group);
                }
            }
        }
        let text = describe_groups(&p);
        assert!(text.contains("% of the paper's"), "{text}");
        assert!(text.contains("≤ 29440 episodes") || f > 0.02, "{text}");
    }

    #[test]
    fn the_medium_budget_is_the_registrys_sizes_runs_generations_and_fixed_patience() {
        for task in [
            registry::WALKER2D,
            registry::HOPPER,
            registry::BIPED,
            registry::ANT,
        ] {
            let m = task.info().study.medium.unwrap();
            assert!(m.runs >= 10 && m.patience >= 30, "{task}");
            let p = plan(&PlanSpec {
                budget: Budget::Medium,
                runs: None,
                ..spec(task, None, Overrides::default())
            })
            .unwrap();
            assert_eq!(p.budget, "medium");
            let sizes: Vec<usize> = p.groups.iter().map(|g| g.set_size).collect();
            assert_eq!(sizes, m.sizes, "{task}");
            for g in &p.groups {
                assert_eq!(g.comparison, "sizes");
                assert_eq!((g.runs, g.generations), (m.runs, m.generations));
                assert_eq!(g.patience, m.patience, "{task}: a fixed patience");
                assert!(g.stop_at_threshold);
            }
            assert!(p
                .runs
                .iter()
                .all(|r| r.config.run.patience == Patience::Fixed(m.patience)));
        }
        // A --patience given wins.
        let p = plan(&PlanSpec {
            budget: Budget::Medium,
            ..spec(
                registry::HOPPER,
                None,
                Overrides {
                    patience: Some(40),
                    ..Overrides::default()
                },
            )
        })
        .unwrap();
        assert!(p.groups.iter().all(|g| g.patience == 40));
        // CartPole has none, and a comparison is refused with the reason.
        let e = plan(&PlanSpec {
            budget: Budget::Medium,
            ..spec(registry::CARTPOLE, None, Overrides::default())
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("not defined for cartpole"), "{e}");
        let e = plan(&PlanSpec {
            budget: Budget::Medium,
            only: Some(vec![Comparison::Evaluations]),
            ..spec(registry::BIPED, None, Overrides::default())
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("does not plan"), "{e}");
    }

    #[test]
    fn fig_5_with_the_threshold_stop_is_planned_only_with_the_comparison() {
        let p = plan(&PlanSpec {
            budget: Budget::Paper,
            runs: Some(2),
            only: Some(vec![Comparison::Evaluations]),
            compare_threshold_stop: true,
            ..spec(registry::CARTPOLE, None, Overrides::default())
        })
        .unwrap();
        assert_eq!(p.groups.len(), 2);
        for g in &p.groups {
            assert!(g.stop_at_threshold, "{}", g.group);
            assert_eq!(g.max_evaluations, Some(200 * 18 * 64));
        }
        let e = plan(&PlanSpec {
            budget: Budget::Paper,
            only: Some(vec![Comparison::Sizes]),
            compare_threshold_stop: true,
            ..spec(registry::CARTPOLE, None, Overrides::default())
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("--compare-threshold-stop"), "{e}");
    }

    #[test]
    fn a_flat_plan_of_one_configuration_puts_its_runs_in_the_study_directory() {
        let one = PlanSpec {
            runs: Some(3),
            sizes: Some(vec![64]),
            only: Some(vec![Comparison::Sizes]),
            algo: Some(Algo::Generalist),
            schedule: Some(ScheduleKind::Walk5),
            flat: true,
            first_seed: 4,
            ..spec(registry::CARTPOLE, None, Overrides::default())
        };
        let p = plan(&one).unwrap();
        let dirs: Vec<&str> = p.runs.iter().map(|r| r.dir.as_str()).collect();
        assert_eq!(dirs, ["run-0", "run-1", "run-2"]);
        assert_eq!(p.groups.len(), 1);
        assert_eq!(p.groups[0].group, "size 64 · generalist · walk5");
        // A schedule for the baseline's runs means nothing: refused, not planned.
        let e = plan(&PlanSpec {
            algo: Some(Algo::Baseline),
            ..one.clone()
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("--schedule walk5") && e.contains("has none"),
            "{e}"
        );
        for (k, r) in p.runs.iter().enumerate() {
            assert_eq!(r.config.run.algo, Algo::Generalist);
            assert_eq!(r.config.run.schedule, ScheduleKind::Walk5);
            assert_eq!((r.config.set_size, r.config.run.seed), (64, 4 + k as u64));
        }
        assert_eq!(p.budget, "custom");
        // Not flat: the group's directory names the algorithm and schedule.
        let nested = plan(&PlanSpec {
            flat: false,
            ..one.clone()
        })
        .unwrap();
        assert_eq!(nested.runs[0].dir, "size-64/generalist-walk5/run-0");
        // Flat needs one group.
        let e = plan(&PlanSpec {
            sizes: Some(vec![16, 64]),
            ..one
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("--flat") && e.contains("one group"), "{e}");
    }

    fn lattice(axes: &str) -> morph::Selection {
        morph::Selection::Lattice(axes.parse().unwrap(), None)
    }

    fn learn_spec(sets: &[(&str, &str)]) -> PlanSpec {
        PlanSpec {
            runs: Some(2),
            generations: Some(7),
            learn: sets
                .iter()
                .map(|(n, axes)| (n.to_string(), "paper".to_string(), lattice(axes)))
                .collect(),
            eval_bodies: vec![(
                "far".into(),
                "cart-mass".into(),
                "sample:5:2".parse().unwrap(),
            )],
            overrides: Overrides {
                task: Some(registry::CARTPOLE),
                ..Overrides::default()
            },
            ..PlanSpec::default()
        }
    }

    #[test]
    fn a_study_of_learning_sets_plans_one_named_group_per_set_scored_on_the_same_sets() {
        let p = plan(&learn_spec(&[
            ("one", "0.1:0:1,0.5:0:1"),
            ("nine", "0.1:0.2:3,0.5:0.3:3"),
        ]))
        .unwrap();
        // Only the set-size series, even for CartPole (whose default plan has all three).
        assert_eq!(p.groups.len(), 2);
        assert!(p.groups.iter().all(|g| g.comparison == "sizes"));
        assert_eq!(
            p.groups.iter().map(|g| g.set_size).collect::<Vec<_>>(),
            [1, 9]
        );
        assert_eq!(
            p.groups[0].group,
            "one: 1 body of paper · generalist · incremental"
        );
        let dirs: Vec<&str> = p.runs.iter().map(|r| r.dir.as_str()).collect();
        assert_eq!(
            dirs,
            [
                "learn-one/generalist-incremental/run-0",
                "learn-one/generalist-incremental/run-1",
                "learn-nine/generalist-incremental/run-0",
                "learn-nine/generalist-incremental/run-1",
            ]
        );
        for r in &p.runs {
            let b = r.config.bodies.as_ref().unwrap();
            assert_eq!(b.bodies.len(), r.config.set_size);
            assert_eq!(b.name.as_deref(), Some(&r.dir[6..r.dir.find('/').unwrap()]));
            assert_eq!(r.config.run.generations, 7);
            // Every run is scored on its own learning set, the default body and `far`.
            assert_eq!(r.evaluate, [SetKind::Learning, SetKind::Default]);
            assert_eq!(r.evaluate_bodies, ["far"]);
        }
        assert_eq!(p.runs[0].config.run.seed, p.runs[2].config.run.seed);
        assert_eq!(p.budget, "custom");
    }

    #[test]
    fn a_study_of_learning_sets_refuses_what_would_make_its_groups_ambiguous() {
        let two = [("one", "0.1:0:1,0.5:0:1"), ("nine", "0.1:0.2:3,0.5:0.3:3")];
        let err = |spec: PlanSpec| plan(&spec).unwrap_err().to_string();
        let e = err(learn_spec(&[two[0], ("one", "0.2:0:1,0.5:0:1")]));
        assert!(
            e.contains("--learn one") && e.contains("given twice"),
            "{e}"
        );
        let e = err(learn_spec(&[two[0], ("same", "0.1:0:1,0.5:0:1")]));
        assert!(e.contains("same bodies as `one`"), "{e}");
        let e = err(learn_spec(&[("bad name", "0.1:0:1,0.5:0:1")]));
        assert!(e.contains("bad name"), "{e}");
        let e = err(PlanSpec {
            sizes: Some(vec![1, 4]),
            ..learn_spec(&two)
        });
        assert!(e.contains("--sizes") && e.contains("--learn"), "{e}");
        let e = err(PlanSpec {
            only: Some(vec![Comparison::Sizes, Comparison::Schedules]),
            ..learn_spec(&two)
        });
        assert!(e.contains("schedules comparison"), "{e}");
        let mut with_body_set = learn_spec(&two);
        with_body_set.overrides.bodies = Some(config::BodySource {
            space: "paper".into(),
            selection: lattice("0.1:0.1:2,0.5:0.1:2"),
        });
        let e = err(with_body_set);
        assert!(e.contains("--learn") && e.contains("both say"), "{e}");
        let e = err(PlanSpec {
            evaluate: Some(vec![SetKind::Global]),
            ..learn_spec(&two)
        });
        assert!(e.contains("global set"), "{e}");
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
