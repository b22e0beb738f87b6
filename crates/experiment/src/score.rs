//! Scoring a run's saved ensemble on morphology sets (`eval/SET.csv`, `eval/SET-scores.csv`):
//! every controller on every morphology of the set, then the ensemble's three scores per
//! morphology.
//!
//! - **first**: the first cluster's controller alone;
//! - **nearest**: the controller owning the learning body nearest to the morphology — what
//!   the ensemble does when deployed. One rule, [`NearestMetric`] (ties to the earlier owned
//!   cell in grid order): physical units on the grid's sets unless `--nearest` chooses grid
//!   indices or span-normalised units; span-normalised units on body sets, the one reading
//!   defined for every body space ([`NearestMetric::for_scoring`]);
//! - **best**: the best controller of the ensemble (an upper bound).
//!
//! An episode's score is its reward, or −∞ when the simulation went unstable
//! ([`tasks::Episode::score`]). A run that has not finished is scored with its provisional
//! ensemble into `eval/provisional/`.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use morph::{GridPoint, SetKind};
use runfmt::{ClustersFile, EvalRow, Manifest, ScoreRow, Status};

use crate::config::ExperimentConfig;
use crate::evaluator::ParallelEvaluator;
use crate::run_dir::RunDir;
use crate::{Error, Interrupt};

/// A set scored: one of the paper's named sets, or a body set (`--bodies`, `--lattice`,
/// `--sample`) under its name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SetName {
    /// A named set of the run's grid.
    Named(SetKind),
    /// A body set, written as `eval/bodies-NAME*.csv`.
    Bodies(String),
}

impl std::fmt::Display for SetName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SetName::Named(k) => write!(f, "{k}"),
            SetName::Bodies(name) => write!(f, "bodies-{name}"),
        }
    }
}

/// What scoring one set measured.
#[derive(Clone, Debug, PartialEq)]
pub struct SetScore {
    /// The set.
    pub set: SetName,
    /// Morphologies in it.
    pub morphologies: usize,
    /// Mean of the `nearest` score over them (−∞ if one of its episodes was unstable).
    pub nearest_mean: f64,
    /// The rule that chose each body's nearest learning body.
    pub nearest: NearestMetric,
    /// Episodes that went unstable, per controller (cluster order).
    pub unstable: Vec<usize>,
    /// Scored with a provisional ensemble (the run is not finished).
    pub provisional: bool,
}

impl SetScore {
    /// How `generalist evaluate` reports the scoring of a named set of the run in `run`.
    pub fn describe(&self, run: &Path) -> String {
        format!(
            "{}: {} set{}, {} morphologies, mean nearest score {:.2} (nearest by {} units){}",
            run.display(),
            self.set,
            if self.provisional {
                " (provisional ensemble: the run is not finished; written to eval/provisional/)"
            } else {
                ""
            },
            self.morphologies,
            self.nearest_mean,
            self.nearest,
            self.unstable_note()
        )
    }

    fn unstable_note(&self) -> String {
        if self.unstable.iter().sum::<usize>() > 0 {
            format!(", unstable episodes per controller {:?}", self.unstable)
        } else {
            String::new()
        }
    }
}

/// What `generalist evaluate` says of the named sets `asked` of the run in `run` once
/// `scores` are in (the sets scored, in order): a line a set, then, when the interrupt stopped
/// the scoring first, the sets left; and whether every set was scored.
pub fn describe_sets(run: &Path, asked: &[SetKind], scores: &[SetScore]) -> (Vec<String>, bool) {
    let mut lines: Vec<String> = scores.iter().map(|s| s.describe(run)).collect();
    let done = scores.len();
    if done < asked.len() {
        let left: Vec<String> = asked[done..].iter().map(|s| s.to_string()).collect();
        lines.push(format!(
            "{}: interrupted before the {} set(s) were scored; the sets above are written, \
             score the rest with `--set` again",
            run.display(),
            left.join(", ")
        ));
    }
    (lines, done >= asked.len())
}

/// Progress of a scoring: episodes done and in all.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EvalProgress {
    /// The set being scored.
    pub set: SetName,
    /// Episodes done.
    pub done: u64,
    /// Episodes in all for this set.
    pub total: u64,
}

/// How the ensemble measures which learning body is nearest to an unseen one: the
/// configuration's one rule (`config::NearestMetric`, recorded as the run's `nearest`).
pub use config::NearestMetric;

/// The cluster that owns the learning body nearest to `point` under `metric` (ties go to
/// the earlier owned cell in grid order).
pub fn nearest_owner(
    clusters: &ClustersFile,
    grid: &morph::GridSpec,
    point: &GridPoint,
    metric: NearestMetric,
) -> Option<usize> {
    let mut owned: Vec<((usize, usize), usize)> = clusters
        .clusters
        .iter()
        .flat_map(|c| c.cells.iter().map(move |&m| (m, c.cluster)))
        .collect();
    owned.sort_unstable();
    let params = grid.task.info().params();
    let same_unit = params[0].unit == params[1].unit;
    let d2 = |m: (usize, usize)| -> f64 {
        match metric {
            NearestMetric::Grid => {
                let di = m.0 as f64 - point.i as f64;
                let dj = m.1 as f64 - point.j as f64;
                di * di + dj * dj
            }
            NearestMetric::Physical => {
                let cell = grid.point(m.0, m.1).morph;
                let (s1, s2) = if same_unit {
                    (1.0, 1.0)
                } else {
                    (grid.step[0].abs(), grid.step[1].abs())
                };
                let d1 = (cell[0] - point.morph[0]) / s1;
                let d2 = (cell[1] - point.morph[1]) / s2;
                d1 * d1 + d2 * d2
            }
            NearestMetric::Span => {
                let cell = grid.point(m.0, m.1).morph;
                morph::bodies::distance2(&grid.task.info().spaces[0], &cell, &point.morph)
            }
        }
    };
    owned
        .iter()
        .map(|&(m, c)| (d2(m), c))
        .fold(None, |best: Option<(f64, usize)>, (d, c)| match best {
            Some((bd, _)) if bd <= d => best,
            _ => Some((d, c)),
        })
        .map(|(_, c)| c)
}

/// [`evaluate_with`] on the opened run directory `dir`, under the lock its handle holds (a
/// study scores its runs so: no other process can resume or start one while it is scored).
///
/// # Errors
/// As [`evaluate`].
pub fn evaluate_in(
    dir: &RunDir,
    sets: &[SetKind],
    metric: Option<NearestMetric>,
    every: Duration,
    interrupt: &Interrupt,
    progress: &(dyn Fn(EvalProgress) + Sync),
) -> Result<Vec<SetScore>, Error> {
    evaluate_with(dir.path(), sets, metric, every, interrupt, progress)
}

/// A body set scored by [`evaluate_selection`]: the set as it was made, the name its files
/// carry, and its score (`None` when the interrupt stopped it: nothing written).
#[derive(Clone, Debug)]
pub struct ScoredBodies {
    /// The bodies, in the space they were read in.
    pub set: morph::BodySet,
    /// The name of its files (`eval/bodies-NAME*`).
    pub name: String,
    /// What scoring it measured.
    pub score: Option<SetScore>,
}

impl ScoredBodies {
    /// How `generalist evaluate --bodies/--lattice/--sample` reports it for the run in `run`:
    /// the set and its score, or that it was interrupted before it was scored.
    pub fn describe(&self, run: &Path) -> String {
        let Some(s) = &self.score else {
            return format!(
                "{}: interrupted before the body set {} was scored; nothing written, score it \
                 again",
                run.display(),
                self.name
            );
        };
        format!(
            "{}: {} ({} bodies of space `{}`, {}){}, mean nearest score {:.2}{}",
            run.display(),
            s.set,
            s.morphologies,
            self.set.space_info().name,
            self.set.source,
            if s.provisional {
                " (provisional ensemble: written to eval/provisional/)"
            } else {
                ""
            },
            s.nearest_mean,
            s.unstable_note()
        )
    }
}

/// Score the run in `run` on a body set as a front end names it (`generalist evaluate RUN
/// --bodies/--lattice/--sample [--space S] [--name N] [--force]`, Python's `evaluate_run(run,
/// bodies=..., space=..., name=..., force=...)`), under the run's lock ([`RunDir::open`]: a
/// second evaluation, an evolve or a resume of the run meanwhile is refused): read in the
/// space [`scoring_space`](config::bodies::scoring_space) says (`space`, else the file's
/// columns', else the run's learning space or the paper's), named `name` or after its source,
/// then scored as [`evaluate_bodies`] does. A name that holds another set (the run's own
/// `learning` or `default` set, a set scored before under it, a study's planned set) is
/// refused unless `force` ([`check_body_set_name`]).
///
/// # Errors
/// A locked run; a space the file's columns contradict; a set that cannot be made; a name
/// that holds another set; as [`evaluate_bodies`].
#[allow(clippy::too_many_arguments)]
pub fn evaluate_selection(
    run: &Path,
    selection: &morph::Selection,
    space: Option<&str>,
    name: Option<&str>,
    force: bool,
    every: Duration,
    interrupt: &Interrupt,
    progress: &(dyn Fn(EvalProgress) + Sync),
) -> Result<ScoredBodies, Error> {
    let dir = RunDir::open(run)?;
    let manifest: Manifest<ExperimentConfig> = config::run_files::read_manifest(dir.path())?;
    // The first stop signal while the bodies are read (a huge file, a pipe with no writer)
    // ends the command at once: nothing is written before they are scored.
    let set = interrupt.reading("the body set", || -> Result<_, Error> {
        let space = config::bodies::scoring_space(&manifest.config, space, selection)?;
        Ok(morph::BodySet::select(
            manifest.config.task,
            &space,
            selection,
        )?)
    })?;
    let name = name.map_or_else(|| selection.default_name(), str::to_string);
    let score = bodies_checked(dir.path(), &set, &name, force, every, interrupt, progress)?;
    Ok(ScoredBodies { set, name, score })
}

/// [`evaluate_with`] under the run's lock ([`RunDir::open`], then [`evaluate_in`]): what
/// `generalist evaluate RUN --set …` and Python's `evaluate_run(run, sets)` do, so that two
/// evaluations of one run (or an evaluation and an evolve) never interleave.
///
/// # Errors
/// [`Error::Locked`] when another process holds the run; as [`evaluate`].
pub fn evaluate_sets(
    run: &Path,
    sets: &[SetKind],
    metric: Option<NearestMetric>,
    every: Duration,
    interrupt: &Interrupt,
    progress: &(dyn Fn(EvalProgress) + Sync),
) -> Result<Vec<SetScore>, Error> {
    let dir = RunDir::open(run)?;
    evaluate_in(&dir, sets, metric, every, interrupt, progress)
}

/// [`evaluate_bodies`] on the opened run directory `dir`, under the lock its handle holds.
///
/// # Errors
/// As [`evaluate_bodies`].
pub fn evaluate_bodies_in(
    dir: &RunDir,
    set: &morph::BodySet,
    name: &str,
    every: Duration,
    interrupt: &Interrupt,
    progress: &(dyn Fn(EvalProgress) + Sync),
) -> Result<Option<SetScore>, Error> {
    evaluate_bodies(dir.path(), set, name, every, interrupt, progress)
}

/// Score every controller of the run in `run` on each of `sets` (in the current rayon pool);
/// writes `eval/SET.csv` and `eval/SET-scores.csv` (under `eval/provisional/` while the run
/// is unfinished). `progress` is called from a helper thread about every `every` while
/// episodes run.
///
/// When `interrupt` is raised the scoring stops after the episodes under way (one per worker)
/// and returns the sets finished before; the set it was in writes nothing, so calling it again
/// scores that set and the rest.
///
/// The run's lock is not taken: a run is scored while it evolves (its provisional ensemble,
/// written at each checkpoint). To score a run under its lock, open it ([`RunDir::open`]) and
/// use [`evaluate_in`].
///
/// # Errors
/// A run directory without an ensemble, malformed files, a controller for another task or
/// network, a body that cannot be built.
pub fn evaluate(
    run: &Path,
    sets: &[SetKind],
    every: Duration,
    interrupt: &Interrupt,
    progress: &(dyn Fn(EvalProgress) + Sync),
) -> Result<Vec<SetScore>, Error> {
    evaluate_with(run, sets, None, every, interrupt, progress)
}

/// [`evaluate`] with the ensemble's `nearest` score under `metric` (`None`: the run's default,
/// [`NearestMetric::for_scoring`]).
///
/// # Errors
/// As [`evaluate`]; a metric that does not apply to the run's sets.
pub fn evaluate_with(
    run: &Path,
    sets: &[SetKind],
    metric: Option<NearestMetric>,
    every: Duration,
    interrupt: &Interrupt,
    progress: &(dyn Fn(EvalProgress) + Sync),
) -> Result<Vec<SetScore>, Error> {
    let (manifest, ensemble) = load(run)?;
    let provisional = manifest.status != Status::Done;
    let config = &manifest.config;
    // The run's own rule, unless `--nearest` chooses another for this scoring.
    let metric = match metric {
        Some(m) => NearestMetric::for_scoring(Some(m), config.bodies.is_some())?,
        None => config.nearest,
    };
    let scoring = Scoring {
        run,
        config,
        metric,
        ensemble: &ensemble,
        provisional,
        every,
        interrupt,
        progress,
    };
    let mut out = Vec::new();
    let learning = config.learning_bodies()?;
    for &set in sets {
        let scored = match &learning {
            None => score_set(&scoring, set)?,
            Some(bodies) => score_body_run_set(&scoring, bodies, set)?,
        };
        match scored {
            Some(s) => out.push(s),
            None => break,
        }
    }
    Ok(out)
}

/// What scoring one set of a run needs.
struct Scoring<'a> {
    run: &'a Path,
    config: &'a ExperimentConfig,
    metric: NearestMetric,
    ensemble: &'a runfmt::Ensemble,
    provisional: bool,
    every: Duration,
    interrupt: &'a Interrupt,
    progress: &'a (dyn Fn(EvalProgress) + Sync),
}

/// Every controller of the ensemble on every body of `points`; `None` when the interrupt
/// stopped it.
fn run_points(
    s: &Scoring<'_>,
    set: &SetName,
    points: &[GridPoint],
) -> Result<Option<Vec<tasks::Episode>>, Error> {
    let Scoring {
        config,
        ensemble,
        every,
        interrupt,
        progress,
        ..
    } = *s;
    let ctrls = &ensemble.controllers;
    let eval = ParallelEvaluator::for_points(config, points)?;
    let jobs: Vec<(&[f64], usize)> = ctrls
        .iter()
        .flat_map(|c| (0..points.len()).map(move |m| (c.params.as_slice(), m)))
        .collect();
    let total = jobs.len() as u64;
    let finished = AtomicBool::new(false);
    let at = |done| EvalProgress {
        set: set.clone(),
        done,
        total,
    };
    let episodes = std::thread::scope(|s| {
        s.spawn(|| {
            let mut last = std::time::Instant::now();
            progress(at(0));
            while !finished.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(50).min(every));
                if last.elapsed() >= every && !finished.load(Ordering::Relaxed) {
                    last = std::time::Instant::now();
                    progress(at(eval.episodes_done()));
                }
            }
        });
        let r = eval.episodes_unless(&jobs, interrupt);
        finished.store(true, Ordering::Relaxed);
        r
    })?;
    if episodes.is_some() {
        progress(at(total));
    }
    Ok(episodes)
}

/// A named set of a body-set run: its learning bodies (as `bodies-learning`) or the default
/// body in their space (as `bodies-default`); it has no local or global grid set.
fn score_body_run_set(
    s: &Scoring<'_>,
    learning: &morph::BodySet,
    set: SetKind,
) -> Result<Option<SetScore>, Error> {
    match set {
        SetKind::Learning => score_bodies(s, learning, "learning"),
        SetKind::Default => score_bodies(s, &default_set(learning)?, "default"),
        SetKind::Local | SetKind::Global => Err(Error::run_dir(
            s.run,
            format!(
                "learned on a body set ({}): it has no {set} grid set; score it on the sets \
                 `learning` and `default`, or on bodies with --bodies, --lattice or --sample",
                learning.source
            ),
        )),
    }
}

/// The default body (gym's) in the space of the body set `learning`: a body-set run's
/// `default` set.
fn default_set(learning: &morph::BodySet) -> Result<morph::BodySet, Error> {
    let info = learning.task.info();
    let space = learning.space_info();
    let v = space.embed(&info.spaces[0], info.default_body());
    let body = morph::Morphology::in_space(learning.space, &v[..space.params.len()])?;
    Ok(morph::BodySet {
        bodies: vec![body],
        source: morph::bodies::Source::Default,
        ..learning.clone()
    })
}

/// Whether the bodies `values` of the space `space` (by position among the task's) are
/// those of `set`, in its order.
fn same_bodies<'a>(
    set: &morph::BodySet,
    space: usize,
    mut values: impl ExactSizeIterator<Item = &'a [f64]>,
) -> bool {
    space == set.space
        && values.len() == set.bodies.len()
        && set.bodies.iter().all(|b| values.next() == Some(b.values()))
}

/// Refuse to score `set` as the body set `name` of the run in `run` (of `config`) when the
/// name already holds another set, so that no result is replaced silently: for a run learned
/// on a body set, its own sets `learning` and `default`; the set scored before under the name
/// (`eval/bodies-NAME-scores.csv`, or under `eval/provisional/` while `provisional`); the body
/// set a study plans under the name for this run (`study.json` in a directory above it).
/// Scoring the same set again under its name is not refused (it writes the same files).
///
/// # Errors
/// [`Error::RunDir`] naming what the name holds and saying to give another name, or to
/// `--force` the replacement; a scores file or study plan that cannot be read.
pub fn check_body_set_name(
    run: &Path,
    config: &ExperimentConfig,
    set: &morph::BodySet,
    name: &str,
    provisional: bool,
) -> Result<(), Error> {
    let refuse = |holds: String| {
        Error::run_dir(
            run,
            format!(
                "already has the body set name `{name}` for {holds}, not the {} bodies given: \
                 give another --name, or --force to replace its results",
                set.bodies.len()
            ),
        )
    };
    let values = |s: &morph::BodySet| -> Vec<Vec<f64>> {
        s.bodies.iter().map(|b| b.values().to_vec()).collect()
    };
    if let Some(learning) = config.learning_bodies()? {
        let own = match name {
            "learning" => Some(learning),
            "default" => Some(default_set(&learning)?),
            _ => None,
        };
        if let Some(own) = own {
            if !same_bodies(set, own.space, values(&own).iter().map(Vec::as_slice)) {
                return Err(refuse(format!(
                    "its own {name} set ({} bodies: `generalist evaluate RUN --set {name}` \
                     scores it)",
                    own.bodies.len()
                )));
            }
        }
    }
    let scores = run.join(runfmt::paths::body_scores(name, provisional));
    if fs_exists(&scores) {
        let held = runfmt::read_body_scores_at(run, name, config.task, provisional)?;
        if !same_bodies(
            set,
            held.space,
            held.rows.iter().map(|r| r.values.as_slice()),
        ) {
            return Err(refuse(format!(
                "a set scored before ({} bodies of space `{}` in {})",
                held.rows.len(),
                config.task.info().spaces[held.space].name,
                scores.display()
            )));
        }
    }
    if let Some((study, planned)) = planned_bodies(run, name)? {
        let planned_set = planned.set(config.task)?;
        if !same_bodies(
            set,
            planned_set.space,
            values(&planned_set).iter().map(Vec::as_slice),
        ) {
            return Err(refuse(format!(
                "the body set the study in {} plans for it ({} bodies of space `{}`)",
                study.display(),
                planned_set.bodies.len(),
                planned.space
            )));
        }
    }
    Ok(())
}

/// Whether the run in `run`, of `task`, has final scores on the body set `planned` a study
/// plans for it: `Ok(true)` when `eval/bodies-NAME-scores.csv` holds the planned bodies (the
/// same space, the same values in the same order), `Ok(false)` when the run has no final
/// scores under the name (the set is still to be scored). The one check of `study run` and
/// `study status` ([`check_planned_bodies`]).
///
/// # Errors
/// [`Error::RunDir`] when the scores under the name are of other bodies (`evaluate --name
/// NAME --force` replaced the planned set), naming the run, the set and how to score the
/// planned set there again without losing the other one; a scores file that cannot be read;
/// a planned set that does not fit the task.
pub fn holds_planned_bodies(
    run: &Path,
    task: registry::Task,
    planned: &runfmt::PlannedBodies,
) -> Result<bool, Error> {
    let name = planned.name.as_str();
    let scores = run.join(runfmt::paths::body_scores(name, false));
    if !fs_exists(&scores) {
        return Ok(false);
    }
    let held = runfmt::read_body_scores(run, name, task)?;
    let set = planned.set(task)?;
    if same_bodies(
        &set,
        held.space,
        held.rows.iter().map(|r| r.values.as_slice()),
    ) {
        return Ok(true);
    }
    let spaces = &task.info().spaces;
    let held_from = held
        .source
        .as_ref()
        .map_or_else(String::new, |s| format!(" ({s})"));
    let [about, eval, scores] = [
        runfmt::paths::body_about(name, false),
        runfmt::paths::body_eval(name, false),
        runfmt::paths::body_scores(name, false),
    ];
    let other = |p: &str| p.replace(&format!("bodies-{name}"), "bodies-OTHER");
    let rescore = planned.source.flags().map_or_else(String::new, |flags| {
        format!(
            "run `generalist evaluate {} --space {} {flags} --name {name} --force` (this \
             replaces those scores), or ",
            run.display(),
            planned.space
        )
    });
    Err(Error::run_dir(
        run,
        format!(
            "holds in {scores} the scores of {} bodies of space `{}`{held_from}, not of the \
             body set `{name}` the study plans for it ({} bodies of space `{}`, {}; a forced \
             `generalist evaluate --name {name}` replaced it): the study does not count them \
             and `study run` leaves them as they are. To score the planned set there, \
             {rescore}move {about}, {eval} and {scores} to {}, {} and {} (they stay the run's \
             body set OTHER) and run `generalist study run` again",
            held.rows.len(),
            spaces[held.space].name,
            set.bodies.len(),
            planned.space,
            planned.source,
            other(&about),
            other(&eval),
            other(&scores),
        ),
    ))
}

/// Check every body set of `names` a study plans for the run in `run` (of `task`; the sets
/// themselves in `plan_bodies`, the plan's): each is either unscored or scored on the planned
/// bodies ([`holds_planned_bodies`]).
///
/// # Errors
/// As [`holds_planned_bodies`], for the first set that holds other bodies; a name the plan
/// holds no set of.
pub fn check_planned_bodies(
    run: &Path,
    task: registry::Task,
    names: &[String],
    plan_bodies: &[runfmt::PlannedBodies],
) -> Result<(), Error> {
    for name in names {
        let planned = plan_bodies
            .iter()
            .find(|b| &b.name == name)
            .ok_or_else(|| {
                Error::run_dir(
                    run,
                    format!(
                        "is to be scored on the body set `{name}`, which its study plan \
                         does not hold: plan the study again (`generalist study plan`)"
                    ),
                )
            })?;
        holds_planned_bodies(run, task, planned)?;
    }
    Ok(())
}

/// Whether `p` exists (a symbolic link included: reading it is what refuses it).
fn fs_exists(p: &Path) -> bool {
    std::fs::symlink_metadata(p).is_ok()
}

/// The study directory above the run in `run` (at most four levels up) whose plan lists the
/// run, and the body set it plans under `name` for it, if any.
fn planned_bodies(
    run: &Path,
    name: &str,
) -> Result<Option<(std::path::PathBuf, runfmt::PlannedBodies)>, Error> {
    let Ok(real) = run.canonicalize() else {
        return Ok(None);
    };
    for study in real.ancestors().skip(1).take(4) {
        if !study.join(runfmt::paths::STUDY).is_file() {
            continue;
        }
        let plan: runfmt::StudyPlan<runfmt::ConfigDoc> = runfmt::StudyPlan::read(study)?;
        let mine = plan
            .runs
            .iter()
            .find(|r| study.join(&r.dir).canonicalize().is_ok_and(|d| d == real));
        let Some(mine) = mine else { continue };
        if !mine.evaluate_bodies.iter().any(|b| b == name) {
            return Ok(None);
        }
        let planned = plan.bodies.iter().find(|b| b.name == name).cloned();
        return Ok(planned.map(|b| (study.to_path_buf(), b)));
    }
    Ok(None)
}

/// Score `set`; `None` when the interrupt stopped it (nothing written).
fn score_set(s: &Scoring<'_>, set: SetKind) -> Result<Option<SetScore>, Error> {
    let Scoring {
        run,
        config,
        metric,
        ensemble,
        provisional,
        ..
    } = *s;
    let ctrls = &ensemble.controllers;
    let grid = config.grid_spec();
    let points: Vec<GridPoint> = grid.set(set, config.set_size)?;
    let Some(episodes) = run_points(s, &SetName::Named(set), &points)? else {
        return Ok(None);
    };
    let n = points.len();
    let mut long = Vec::with_capacity(ctrls.len() * n);
    let mut unstable = vec![0usize; ctrls.len()];
    for (k, c) in ctrls.iter().enumerate() {
        for (m, p) in points.iter().enumerate() {
            let ep = &episodes[k * n + m];
            unstable[k] += usize::from(ep.unstable);
            long.push(EvalRow {
                set,
                cluster: c.cluster,
                i: p.i,
                j: p.j,
                p1: p.morph[0],
                p2: p.morph[1],
                reward: ep.reward,
                steps: ep.steps,
                unstable: ep.unstable,
            });
        }
    }
    let mut scores = Vec::with_capacity(n);
    let mut sum = 0.0;
    for (m, p) in points.iter().enumerate() {
        let score = |k: usize| episodes[k * n + m].score();
        let owner = nearest_owner(&ensemble.clusters, &grid, p, metric).unwrap_or(ctrls[0].cluster);
        let owner_k = ctrls.iter().position(|c| c.cluster == owner).unwrap_or(0);
        let row = ScoreRow {
            set,
            i: p.i,
            j: p.j,
            p1: p.morph[0],
            p2: p.morph[1],
            first: score(0),
            nearest: score(owner_k),
            best: (0..ctrls.len())
                .map(score)
                .fold(f64::NEG_INFINITY, f64::max),
            nearest_cluster: owner,
            unstable: (0..ctrls.len())
                .filter(|&k| episodes[k * n + m].unstable)
                .count(),
        };
        sum += row.nearest;
        scores.push(row);
    }
    runfmt::atomic::real_dir(
        run,
        Path::new(if provisional {
            runfmt::paths::PROVISIONAL_EVAL
        } else {
            runfmt::paths::EVAL
        }),
    )?;
    let task = config.task;
    runfmt::write_set_csv(
        &run.join(runfmt::paths::eval(set, provisional)),
        task,
        &long,
    )?;
    runfmt::write_set_csv(
        &run.join(runfmt::paths::scores(set, provisional)),
        task,
        &scores,
    )?;
    Ok(Some(SetScore {
        set: SetName::Named(set),
        morphologies: n,
        nearest_mean: sum / n as f64,
        nearest: metric,
        unstable,
        provisional,
    }))
}

/// Score every controller of the run in `run` on the bodies of `set` (any of the task's body
/// spaces), as the body set `name`: writes `eval/bodies-NAME.csv` (every controller on every
/// body), `eval/bodies-NAME-scores.csv` (the ensemble's three scores per body, the body's
/// parameters under the registry's column names) and `eval/bodies-NAME.json` (the task,
/// space and where the bodies came from); under `eval/provisional/` while the run is
/// unfinished. The ensemble's `nearest` controller owns the learning body nearest in
/// normalised physical units (each parameter divided by the width of its span), the learning
/// bodies placed in the set's space as its symmetric points. `None` when the interrupt
/// stopped it (nothing written).
///
/// # Errors
/// As [`evaluate`]; a set of another task; a name that is not a plain word; a name that
/// holds another set ([`check_body_set_name`]).
pub fn evaluate_bodies(
    run: &Path,
    set: &morph::BodySet,
    name: &str,
    every: Duration,
    interrupt: &Interrupt,
    progress: &(dyn Fn(EvalProgress) + Sync),
) -> Result<Option<SetScore>, Error> {
    bodies_checked(run, set, name, false, every, interrupt, progress)
}

/// [`evaluate_bodies`], the name's set checked unless `force` ([`check_body_set_name`]).
fn bodies_checked(
    run: &Path,
    set: &morph::BodySet,
    name: &str,
    force: bool,
    every: Duration,
    interrupt: &Interrupt,
    progress: &(dyn Fn(EvalProgress) + Sync),
) -> Result<Option<SetScore>, Error> {
    config::bodies::check_name(name)?;
    let (manifest, ensemble) = load(run)?;
    let provisional = manifest.status != Status::Done;
    let config = &manifest.config;
    if set.task != config.task {
        return Err(Error::run_dir(
            run,
            format!(
                "is a {} run; the body set is of {}: give bodies of {}",
                config.task, set.task, config.task
            ),
        ));
    }
    if !force {
        check_body_set_name(run, config, set, name, provisional)?;
    }
    let scoring = Scoring {
        run,
        config,
        metric: NearestMetric::Span,
        ensemble: &ensemble,
        provisional,
        every,
        interrupt,
        progress,
    };
    score_bodies(&scoring, set, name)
}

/// Score the ensemble on `set` as the body set `name` (see [`evaluate_bodies`]).
fn score_bodies(
    scoring: &Scoring<'_>,
    set: &morph::BodySet,
    name: &str,
) -> Result<Option<SetScore>, Error> {
    let Scoring {
        run,
        config,
        ensemble,
        provisional,
        metric,
        ..
    } = *scoring;
    let points: Vec<GridPoint> = set
        .bodies
        .iter()
        .enumerate()
        .map(|(k, &morph)| GridPoint { i: k, j: 0, morph })
        .collect();
    let label = SetName::Bodies(name.to_string());
    let Some(episodes) = run_points(scoring, &label, &points)? else {
        return Ok(None);
    };
    let ctrls = &ensemble.controllers;
    let space = set.space_info();
    let info = config.task.info();
    let grid = config.grid_spec();
    let learning_set = config.learning_bodies()?;
    // The learning bodies, in grid order, in the set's space: a paper body as its symmetric
    // point, a body-set run's bodies as they are.
    let mut owned: Vec<((usize, usize), usize)> = ensemble
        .clusters
        .clusters
        .iter()
        .flat_map(|c| c.cells.iter().map(move |&m| (m, c.cluster)))
        .collect();
    owned.sort_unstable();
    let in_space = |m: morph::Morphology, from: usize| -> Result<morph::Morphology, Error> {
        if from == set.space {
            Ok(m)
        } else if from == 0 {
            let v = space.embed(&info.spaces[0], [m[0], m[1]]);
            Ok(morph::Morphology::in_space(
                set.space,
                &v[..space.params.len()],
            )?)
        } else {
            Err(Error::run_dir(
                run,
                format!(
                    "learned on bodies of space `{}`; bodies of space `{}` cannot be compared \
                     with them (only the paper's bodies are placed in another space): give \
                     bodies of space `{}` (--space {})",
                    info.spaces[from].name,
                    space.name,
                    info.spaces[from].name,
                    info.spaces[from].name
                ),
            ))
        }
    };
    let learning: Vec<(morph::Morphology, usize)> = owned
        .iter()
        .map(|&((i, j), c)| {
            let (m, from) = match &learning_set {
                Some(ls) => (ls.bodies[i], ls.space),
                None => (grid.point(i, j).morph, 0),
            };
            in_space(m, from).map(|b| (b, c))
        })
        .collect::<Result<_, _>>()?;
    let n = points.len();
    let cols: Vec<String> = space.params.iter().map(|p| p.column_with_unit()).collect();
    let header = |head: &[&str], tail: &[&str]| -> Vec<String> {
        head.iter()
            .map(|s| s.to_string())
            .chain(cols.iter().cloned())
            .chain(tail.iter().map(|s| s.to_string()))
            .collect()
    };
    use runfmt::Field::{Flag, Int, Num};
    let body = |p: &GridPoint| p.morph.values().iter().map(|&v| Num(v)).collect::<Vec<_>>();
    let mut long = Vec::with_capacity(ctrls.len() * n);
    let mut unstable = vec![0usize; ctrls.len()];
    for (k, c) in ctrls.iter().enumerate() {
        for (m, p) in points.iter().enumerate() {
            let ep = &episodes[k * n + m];
            unstable[k] += usize::from(ep.unstable);
            let mut row = vec![Int(c.cluster as u64), Int(m as u64)];
            row.extend(body(p));
            row.extend([Num(ep.reward), Int(ep.steps as u64), Flag(ep.unstable)]);
            long.push(row);
        }
    }
    let mut scores = Vec::with_capacity(n);
    let mut sum = 0.0;
    for (m, p) in points.iter().enumerate() {
        let score = |k: usize| episodes[k * n + m].score();
        let owner = learning
            .iter()
            .map(|(b, c)| (morph::bodies::distance2(space, b, &p.morph), *c))
            .fold(None, |best: Option<(f64, usize)>, (d, c)| match best {
                Some((bd, _)) if bd <= d => best,
                _ => Some((d, c)),
            })
            .map_or(ctrls[0].cluster, |(_, c)| c);
        let owner_k = ctrls.iter().position(|c| c.cluster == owner).unwrap_or(0);
        let best = (0..ctrls.len())
            .map(score)
            .fold(f64::NEG_INFINITY, f64::max);
        let bad = (0..ctrls.len())
            .filter(|&k| episodes[k * n + m].unstable)
            .count();
        let mut row = vec![Int(m as u64)];
        row.extend(body(p));
        row.extend([
            Num(score(0)),
            Num(score(owner_k)),
            Num(best),
            Int(owner as u64),
            Int(bad as u64),
        ]);
        scores.push(row);
        sum += score(owner_k);
    }
    runfmt::atomic::real_dir(
        run,
        Path::new(if provisional {
            runfmt::paths::PROVISIONAL_EVAL
        } else {
            runfmt::paths::EVAL
        }),
    )?;
    let about = runfmt::BodySetAbout {
        task: config.task,
        space: space.name.to_string(),
        source: set.source.clone(),
        bodies: n,
        nearest: metric.name().into(),
    };
    let about =
        serde_json::to_vec_pretty(&about).map_err(|e| Error::run_dir(run, e.to_string()))?;
    runfmt::atomic::write_atomic(
        &run.join(runfmt::paths::body_about(name, provisional)),
        &about,
    )?;
    runfmt::write_table(
        &run.join(runfmt::paths::body_eval(name, provisional)),
        &header(&["cluster", "body"], &["reward", "steps", "unstable"]),
        &long,
    )?;
    runfmt::write_table(
        &run.join(runfmt::paths::body_scores(name, provisional)),
        &header(&["body"], &runfmt::SCORE_COLUMNS),
        &scores,
    )?;
    Ok(Some(SetScore {
        set: label,
        morphologies: n,
        nearest_mean: sum / n as f64,
        nearest: metric,
        unstable,
        provisional,
    }))
}

/// The run's manifest and ensemble, every controller checked against the run's task and
/// network.
fn load(run: &Path) -> Result<(Manifest<ExperimentConfig>, runfmt::Ensemble), Error> {
    // The one strict reader: the configuration within bounds, every cell of the ensemble
    // one of the learning set's.
    let manifest = config::run_files::read_manifest(run)?;
    let ensemble = config::run_files::read_ensemble(run, &manifest.config)?;
    let config = &manifest.config;
    let mlp = config.mlp();
    for c in &ensemble.controllers {
        if c.task != config.task || c.layout != mlp.layout || c.variant != mlp.variant.name() {
            return Err(Error::run_dir(
                run,
                format!(
                    "has a controller (cluster {}) for {} {} {:?}, but the run is {} {} {:?}",
                    c.cluster, c.task, c.variant, c.layout, config.task, mlp.variant, mlp.layout
                ),
            ));
        }
    }
    Ok((manifest, ensemble))
}

/// Whether `run`, a run of `config`, has final scores for every set of `sets` and every body
/// set named in `bodies`.
pub fn is_evaluated(
    run: &Path,
    config: &ExperimentConfig,
    sets: &[SetKind],
    bodies: &[String],
) -> bool {
    sets.iter()
        .all(|&s| run.join(config.scores_file(s)).is_file())
        && bodies
            .iter()
            .all(|b| run.join(runfmt::paths::body_scores(b, false)).is_file())
}

#[cfg(test)]
mod tests {
    use super::*;
    use registry::GridPreset;
    use runfmt::ClusterEntry;

    fn clusters(cells: &[&[(usize, usize)]]) -> ClustersFile {
        ClustersFile {
            format: runfmt::FORMAT,
            provisional: false,
            clusters: cells
                .iter()
                .enumerate()
                .map(|(k, c)| ClusterEntry {
                    cluster: k,
                    controller: format!("controllers/cluster-{k}.json"),
                    cells: c.to_vec(),
                    generations: 1,
                    evaluations: 1,
                    generalist_mean: 0.0,
                    stop: None,
                })
                .collect(),
            unassigned: Vec::new(),
        }
    }

    #[test]
    fn the_nearest_body_is_measured_in_physical_units_unless_grid_indices_are_asked_for() {
        // Owners (0, 2) and (2, 0), body (0, 0): two indices from each (a tie, which goes to
        // the earlier cell, (0, 2)); but the Biped's steps are 1 px in width and 2 px in
        // height, so (2, 0) is 2 px away and (0, 2) 4 px.
        let f = clusters(&[&[(0, 2)], &[(2, 0)]]);
        let grid = morph::GridSpec::new(registry::BIPED, GridPreset::Reference);
        let p = grid.point(0, 0);
        assert_eq!(nearest_owner(&f, &grid, &p, NearestMetric::Grid), Some(0));
        assert_eq!(
            nearest_owner(&f, &grid, &p, NearestMetric::Physical),
            Some(1)
        );
        // Walker2d's thigh steps 0.025 m, its leg 0.05 m: the same.
        let grid = morph::GridSpec::new(registry::WALKER2D, GridPreset::Reference);
        let p = grid.point(0, 0);
        assert_eq!(nearest_owner(&f, &grid, &p, NearestMetric::Grid), Some(0));
        assert_eq!(
            nearest_owner(&f, &grid, &p, NearestMetric::Physical),
            Some(1)
        );
        // CartPole's kg and m cannot be added: each axis counts in its own steps, so the two
        // metrics agree (the tie goes to the earlier cell).
        let grid = morph::GridSpec::new(registry::CARTPOLE, GridPreset::Reference);
        let p = grid.point(0, 0);
        assert_eq!(
            nearest_owner(&f, &grid, &p, NearestMetric::Physical),
            Some(0)
        );
        let f = clusters(&[&[(0, 3)], &[(2, 0)]]);
        assert_eq!(
            nearest_owner(&f, &grid, &p, NearestMetric::Physical),
            Some(1)
        );
        assert_eq!(nearest_owner(&f, &grid, &p, NearestMetric::Grid), Some(1));
        // An off-grid body (the default of the Biped's `paper` grid) is placed by its own
        // parameters: (8, 34) px against owners at (22, 5 + 2·15) and (22 + 5, 5).
        let grid = morph::GridSpec::new(registry::BIPED, GridPreset::Paper);
        let d = grid.default_point();
        let f = clusters(&[&[(0, 15)], &[(5, 0)]]);
        assert_eq!(
            nearest_owner(&f, &grid, &d, NearestMetric::Physical),
            Some(0)
        );
    }

    #[test]
    fn span_units_are_a_third_reading_on_the_grid_and_the_only_one_on_body_sets() {
        // Biped owners (0, 2) and (3, 0), body (0, 0): 4 px of height against 3 px of width
        // (physical: (3, 0)); but the height's span is 63 px and the width's 34 px, so in span
        // units 4/63 < 3/34 (span: (0, 2)).
        let f = clusters(&[&[(0, 2)], &[(3, 0)]]);
        let grid = morph::GridSpec::new(registry::BIPED, GridPreset::Reference);
        let p = grid.point(0, 0);
        assert_eq!(
            nearest_owner(&f, &grid, &p, NearestMetric::Physical),
            Some(1)
        );
        assert_eq!(nearest_owner(&f, &grid, &p, NearestMetric::Span), Some(0));
        // The rule that scores a run's sets: physical on the grid unless chosen, span on body
        // sets, where the grid's readings are refused.
        use NearestMetric::{Grid, Physical, Span};
        let rule =
            |given, bodies| NearestMetric::for_scoring(given, bodies).map_err(|e| e.to_string());
        assert_eq!(rule(None, false), Ok(Physical));
        assert_eq!(rule(Some(Grid), false), Ok(Grid));
        assert_eq!(rule(Some(Span), false), Ok(Span));
        assert_eq!(rule(None, true), Ok(Span));
        assert_eq!(rule(Some(Span), true), Ok(Span));
        for m in [Grid, Physical] {
            let e = rule(Some(m), true).unwrap_err();
            assert!(
                e.starts_with(&format!("--nearest {m}")) && e.contains("give span"),
                "{e}"
            );
        }
    }
}
