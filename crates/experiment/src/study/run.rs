//! Running a study's runs idempotently: a finished run is skipped, an interrupted one
//! resumes, several run at once on one shared pool.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Duration;

use morph::SetKind;
use runfmt::{Manifest, PlannedBodies, PlannedRun, StudyPlan};

use crate::config::{ExperimentConfig, Overrides};
use crate::evolve::{self, Event, EvolveOptions, Outcome};
use crate::run_dir::{Holds, RunDir};
use crate::score::{self, EvalProgress};
use crate::Error;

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

impl Select {
    /// The runs `study run` is told to run: exactly one of `--index I`, `--shard I/N` or
    /// `--all`.
    ///
    /// # Errors
    /// [`Error::Config`] for none of them, or more than one.
    pub fn of_flags(index: Option<usize>, shard: Option<Select>, all: bool) -> Result<Self, Error> {
        match (index, shard, all) {
            (Some(i), None, false) => Ok(Select::Index(i)),
            (None, Some(shard), false) => Ok(shard),
            (None, None, true) => Ok(Select::All),
            _ => Err(Error::Config {
                origin: "study run".into(),
                message: "takes exactly one of --index I, --shard I/N or --all".into(),
            }),
        }
    }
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

impl Tally {
    /// How the study command ends: failed if any run failed (the others still ran), to be
    /// resumed if any was interrupted, else done.
    pub fn ending(&self) -> crate::Ending {
        if self.failed > 0 {
            crate::Ending::Failed
        } else if self.interrupted > 0 {
            crate::Ending::Resume
        } else {
            crate::Ending::Done
        }
    }
}

impl Tally {
    /// What `study run` says when runs of `results` failed (how many, the first one's error,
    /// how to retry); `None` when none did.
    pub fn failure(&self, results: &[(usize, RunResult)]) -> Option<String> {
        if self.failed == 0 {
            return None;
        }
        let (k, e) = results
            .iter()
            .find_map(|(k, r)| match r {
                RunResult::Failed(e) => Some((k, e.as_str())),
                _ => None,
            })
            .unwrap_or((&0, "?"));
        Some(format!(
            "{} runs failed (first: run {k}: {e}); run the same command again to retry them",
            self.failed
        ))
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
    /// [`StudyRunOptions::threads`] workers; `None`: [`runs_at_once`] of the workers.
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

impl std::fmt::Display for RunResult {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunResult::Skipped => f.write_str("Skipped (already evolved and scored)"),
            RunResult::Completed => f.write_str("Completed"),
            RunResult::Interrupted => {
                f.write_str("Interrupted (checkpointed: run the same command again to continue)")
            }
            RunResult::Busy => f.write_str("Busy (another process holds it; left alone)"),
            RunResult::Failed(e) => write!(f, "Failed: {e}"),
        }
    }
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
        /// Why its evolution stopped, for a run that is done (from its manifest).
        stop: Option<runfmt::RunStop>,
    },
}

impl StudyEvent<'_> {
    /// The line `study run` prints for the event, if any: a run starting (unless `quiet`) or
    /// ending (how, and why a finished run stopped).
    pub fn describe(&self, quiet: bool) -> Option<String> {
        match self {
            StudyEvent::RunStarted { index, dir, group } if !quiet => {
                Some(format!("[{index}] {group}: {}", dir.display()))
            }
            StudyEvent::RunEnded {
                index,
                result,
                stop,
            } => Some(match stop {
                Some(stop) if matches!(result, RunResult::Completed) => {
                    format!("[{index}] {result}: stopped: {}", stop.describe())
                }
                _ => format!("[{index}] {result}"),
            }),
            _ => None,
        }
    }
}

/// Make run `index` of `plan` (in study directory `dir`) evolved and scored on its named sets
/// and on its body sets (of `bodies`, the plan's), in the current rayon pool: skip what is
/// done, resume what was interrupted, start what is absent.
///
/// # Errors
/// Only errors about the plan itself; a run's own failure is [`RunResult::Failed`].
pub fn ensure_run(
    dir: &Path,
    planned: &PlannedRun<ExperimentConfig>,
    bodies: &[PlannedBodies],
    opts: &StudyRunOptions,
    observe: &(dyn Fn(StudyEvent<'_>) + Sync),
) -> RunResult {
    let run = dir.join(&planned.dir);
    let index = planned.index;
    let result = (|| -> Result<RunResult, Error> {
        // The run's directory is a real directory inside the study: a symbolic link at any
        // level below the study directory is refused, not written through.
        runfmt::atomic::real_dir(dir, Path::new(&planned.dir))?;
        // Opened once: the lock is held from this look at the run through its evolution and
        // its scoring (another process's hold is `Busy`).
        let mut rd = RunDir::open(&run)?;
        if matches!(
            rd.holds(),
            Holds::Unstarted | Holds::Interrupted | Holds::Finished
        ) {
            let m: Manifest<ExperimentConfig> = Manifest::read(&run)?;
            if m.config != planned.config {
                return Err(Error::run_dir(
                    &run,
                    "holds a run of another configuration than the plan's: nothing was changed",
                ));
            }
            // A planned body set whose scores are of other bodies (`evaluate --name NAME
            // --force` replaced it) is neither done nor replaced here: refused, saying how
            // to settle it ([`score::holds_planned_bodies`]).
            score::check_planned_bodies(
                &run,
                planned.config.task,
                &planned.evaluate_bodies,
                bodies,
            )?;
            if rd.holds() == Holds::Finished
                && score::is_evaluated(
                    &run,
                    &planned.config,
                    &planned.evaluate,
                    &planned.evaluate_bodies,
                )
            {
                return Ok(RunResult::Skipped);
            }
        }
        observe(StudyEvent::RunStarted {
            index,
            dir: &run,
            group: &planned.group,
        });
        let mut forward = |e: Event<'_>| observe(StudyEvent::Evolve { index, event: &e });
        if rd.holds() == Holds::Other {
            // Files without a manifest: nothing says what they are. Keep them aside and run
            // the planned run afresh, in a new directory of the slot's name.
            set_aside(&run)?;
            drop(rd);
            rd = RunDir::open(&run)?;
        }
        match rd.holds() {
            Holds::Finished => {}
            Holds::Interrupted if run.join(runfmt::paths::CHECKPOINT).is_file() => {
                let outcome =
                    evolve::resume_in(&mut rd, &Overrides::default(), &opts.evolve, &mut forward)?;
                if !matches!(outcome, Outcome::Done(_)) {
                    return Ok(RunResult::Interrupted);
                }
            }
            held => {
                if held == Holds::Interrupted {
                    // Not done and no checkpoint (a failed run whose checkpoint is gone):
                    // nothing to continue either.
                    rd.clear_run()?;
                }
                // Nothing, or a run that died before its first checkpoint: it begins (again).
                let outcome =
                    evolve::start_in(&mut rd, planned.config.clone(), &opts.evolve, &mut forward)?;
                if !matches!(outcome, Outcome::Done(_)) {
                    return Ok(RunResult::Interrupted);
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
            .filter(|&s| !score::is_evaluated(&run, &planned.config, &[s], &[]))
            .collect();
        let missing_bodies: Vec<(String, morph::BodySet)> = planned
            .evaluate_bodies
            .iter()
            .filter(|&b| !score::is_evaluated(&run, &planned.config, &[], std::slice::from_ref(b)))
            .map(|name| {
                let b = bodies.iter().find(|b| &b.name == name).ok_or_else(|| {
                    Error::run_dir(
                        dir,
                        format!("the plan holds no body set `{name}` to score run {index} on"),
                    )
                })?;
                Ok((name.clone(), b.set(planned.config.task)?))
            })
            .collect::<Result<_, Error>>()?;
        let score = || -> Result<bool, Error> {
            let observe = |p| observe(StudyEvent::Evaluate { index, progress: p });
            let scored = score::evaluate_in(
                &rd,
                &missing,
                None,
                opts.progress_every,
                interrupt,
                &observe,
            )?;
            if scored.len() < missing.len() {
                return Ok(false);
            }
            for (name, set) in &missing_bodies {
                let scored = score::evaluate_bodies_in(
                    &rd,
                    set,
                    name,
                    opts.progress_every,
                    interrupt,
                    &observe,
                )?;
                if scored.is_none() {
                    return Ok(false);
                }
            }
            Ok(true)
        };
        let finished = match &opts.evolve.pool {
            Some(pool) => pool.install(score)?,
            None => score()?,
        };
        if !finished {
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
    let stop = match result {
        RunResult::Completed | RunResult::Skipped => Manifest::<runfmt::ConfigDoc>::read(&run)
            .ok()
            .and_then(|m| m.summary)
            .and_then(|s| s.stop),
        _ => None,
    };
    observe(StudyEvent::RunEnded {
        index,
        result: &result,
        stop,
    });
    result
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

/// The most episode steps a run of `cfg` can take: its episode budget, or its generations of
/// λ population episodes and |M| scoring episodes, each at most the task's step limit.
pub fn step_bound(cfg: &ExperimentConfig) -> u64 {
    let lambda =
        cfg.run
            .popsize
            .unwrap_or_else(|| evo::xnes::default_popsize(cfg.mlp().n_params())) as u64;
    let per_generation = lambda + cfg.set_size as u64;
    let episodes = (cfg.run.generations as u64).saturating_mul(per_generation);
    let episodes = cfg
        .run
        .max_evaluations
        .map_or(episodes, |e| episodes.min(e));
    episodes.saturating_mul(cfg.n_step as u64)
}

/// `indices` with the runs that may take longest ([`step_bound`]) first, ties in plan order:
/// the runs left at the end of a study are its short ones, so its cores stay busy to the end.
fn longest_first(plan: &StudyPlan<ExperimentConfig>, mut indices: Vec<usize>) -> Vec<usize> {
    indices.sort_by_key(|&k| std::cmp::Reverse(step_bound(&plan.runs[k].config)));
    indices
}

/// Runs in flight per worker thread when a study runs several at once and nobody says how
/// many: with more runs than workers, one run's wait for its generation's last episode is
/// filled with the others' episodes. Measured on a Walker2d study of 8 runs on 2 cores, six
/// alternated pairs: 8 runs at once gave 3.7 % more env steps per second than 2 on average
/// (−6.7 % to +9.0 %; BENCHMARKS.md, "Studies: every core busy").
pub const RUNS_PER_WORKER: usize = 4;

/// The runs a study runs at once on `threads` workers by default ([`RUNS_PER_WORKER`] each).
pub fn runs_at_once(threads: usize) -> usize {
    threads.max(1).saturating_mul(RUNS_PER_WORKER)
}

/// Run the selected runs of the study in `dir`. A selection of several runs goes `parallel`
/// runs at a time, the longest first ([`step_bound`]), all handing their episodes to one shared pool of `threads` workers (so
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
                    pool.install(|| ensure_run(dir, &plan.runs[k], &plan.bodies, opts, observe)),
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
    let workers = opts
        .parallel
        .unwrap_or_else(|| runs_at_once(threads))
        .max(1)
        .min(indices.len());
    let indices = longest_first(&plan, indices);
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
                let r = ensure_run(dir, &plan.runs[k], &plan.bodies, &shared, observe);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_runs_that_may_take_longest_start_first_ties_in_plan_order() {
        let plan = crate::study::plan(&crate::study::PlanSpec {
            runs: Some(2),
            sizes: Some(vec![1, 16, 4]),
            only: Some(vec![crate::study::Comparison::Sizes]),
            overrides: crate::config::Overrides {
                task: Some(registry::CARTPOLE),
                ..Default::default()
            },
            ..Default::default()
        })
        .unwrap();
        let sizes = |v: Vec<usize>| -> Vec<usize> {
            v.iter().map(|&k| plan.runs[k].config.set_size).collect()
        };
        let order = longest_first(&plan, (0..plan.runs.len()).collect());
        assert_eq!(sizes(order.clone()), [16, 16, 4, 4, 1, 1]);
        assert_eq!(order, [2, 3, 4, 5, 0, 1]);
        let cfg = &plan.runs[2].config;
        let lambda = evo::xnes::default_popsize(cfg.mlp().n_params()) as u64;
        assert_eq!(
            step_bound(cfg),
            cfg.run.generations as u64 * (lambda + 16) * cfg.n_step as u64
        );
    }

    #[test]
    fn several_runs_a_worker_are_in_flight_unless_told_how_many() {
        use std::sync::atomic::AtomicUsize;
        use std::time::{Duration, Instant};
        assert_eq!(runs_at_once(1), RUNS_PER_WORKER);
        assert_eq!(runs_at_once(0), RUNS_PER_WORKER);
        for (parallel, expect) in [(None, RUNS_PER_WORKER), (Some(2), 2), (Some(1), 1)] {
            let tmp = tempfile::tempdir().unwrap();
            let spec = crate::study::PlanSpec {
                runs: Some(3),
                generations: Some(2),
                sizes: Some(vec![1, 4]),
                only: Some(vec![crate::study::Comparison::Sizes]),
                evaluate: Some(vec![]),
                overrides: crate::config::Overrides {
                    task: Some(registry::CARTPOLE),
                    ..Default::default()
                },
                first_seed: 1,
                ..Default::default()
            };
            assert_eq!(
                crate::study::write_plan(tmp.path(), &spec)
                    .unwrap()
                    .runs
                    .len(),
                6
            );
            let (started, live, most) = (
                AtomicUsize::new(0),
                AtomicUsize::new(0),
                AtomicUsize::new(0),
            );
            let observe = |e: StudyEvent<'_>| match e {
                StudyEvent::RunStarted { .. } => {
                    started.fetch_add(1, Ordering::SeqCst);
                    let now = live.fetch_add(1, Ordering::SeqCst) + 1;
                    most.fetch_max(now, Ordering::SeqCst);
                    // The first runs wait for each other (a second at most), so the count
                    // does not depend on how quickly a run of two generations ends.
                    let t = Instant::now();
                    while started.load(Ordering::SeqCst) < expect
                        && t.elapsed() < Duration::from_secs(1)
                    {
                        std::thread::sleep(Duration::from_millis(1));
                    }
                }
                StudyEvent::RunEnded { .. } => {
                    live.fetch_sub(1, Ordering::SeqCst);
                }
                _ => {}
            };
            let opts = StudyRunOptions {
                threads: Some(1),
                parallel,
                ..Default::default()
            };
            let results = run_study(tmp.path(), Select::All, &opts, &observe).unwrap();
            assert!(results
                .iter()
                .all(|(_, r)| matches!(r, RunResult::Completed)));
            assert_eq!(most.into_inner(), expect, "{parallel:?}");
        }
    }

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

    #[test]
    fn a_failure_outranks_an_interruption_in_how_a_study_command_ends() {
        use crate::Ending;
        let t = |rs: &[RunResult]| {
            let results: Vec<(usize, RunResult)> = rs.iter().cloned().enumerate().collect();
            Tally::of(&results).ending()
        };
        assert_eq!(t(&[RunResult::Skipped, RunResult::Completed]), Ending::Done);
        assert_eq!(t(&[RunResult::Busy]), Ending::Done);
        assert_eq!(
            t(&[RunResult::Completed, RunResult::Interrupted]),
            Ending::Resume
        );
        assert_eq!(
            t(&[RunResult::Interrupted, RunResult::Failed("x".into())]),
            Ending::Failed
        );
        assert_eq!(
            [Ending::Done, Ending::Resume, Ending::Failed].map(Ending::code),
            [0, crate::EXIT_RESUME, 1]
        );
    }
}
