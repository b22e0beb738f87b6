//! The evolve driver: run the generalist algorithm (or the baseline) into a run directory,
//! checkpointing by wall-clock interval and on signals, resumable to exactly the result of an
//! uninterrupted run.
//!
//! The order of writes keeps the directory consistent whenever the process dies: the
//! manifest first (status `running`), `generations.csv` appended after each generation, and
//! at each checkpoint `generations.csv` synced, then `checkpoint.bin`, then the provisional
//! ensemble (`controllers/`, `clusters.json`). At the end the final ensemble, then the
//! manifest (`done`), then the checkpoint is removed.
//!
//! The directory is opened once ([`RunDir::open`]: locked, stale temporaries swept, what it
//! holds classified) and the work is done through that handle ([`start_in`], [`resume_in`]),
//! so the lock is never let go between the look at the directory and the work; [`start`] and
//! [`resume`] open it and do just that.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use evo::{Algo, Evolution, EvolutionState, GenerationRecord, StopReason};
use runfmt::{
    Checkpoint, ClusterEntry, ClustersFile, ControllerFile, GenerationRow, GenerationsLog,
    Manifest, Status, Summary,
};

use crate::config::{ExperimentConfig, Overrides};
use crate::evaluator::ParallelEvaluator;
use crate::run_dir::{Holds, RunDir};
use crate::signals::Interrupt;
use crate::{versions, Error};

/// How a run is driven.
#[derive(Clone, Debug)]
pub struct EvolveOptions {
    /// Write a checkpoint at least this often (default 30 s of wall time).
    pub checkpoint_every: Duration,
    /// Stop (resumably) after this many generations in this invocation.
    pub stop_after: Option<usize>,
    /// Stop (resumably) when raised, e.g. by a signal.
    pub interrupt: Interrupt,
    /// Run the generations' episodes in this pool instead of the current one (several runs
    /// sharing one pool keep every core busy at each other's synchronisation points).
    pub pool: Option<std::sync::Arc<rayon::ThreadPool>>,
}

impl Default for EvolveOptions {
    fn default() -> Self {
        EvolveOptions {
            checkpoint_every: Duration::from_secs(30),
            stop_after: None,
            interrupt: Interrupt::new(),
            pool: None,
        }
    }
}

/// What a progress display is told.
#[derive(Clone, Debug)]
pub enum Event<'a> {
    /// The run is about to evolve.
    Started {
        /// The configuration.
        config: &'a ExperimentConfig,
        /// Generations already done (a resumed run).
        generation: usize,
        /// Work already done (a resumed run) against the budget.
        work: Work,
        /// Wall time already spent (a resumed run).
        wall: Duration,
    },
    /// A generation finished.
    Generation {
        /// What it did.
        record: &'a GenerationRecord,
        /// How far the run has got against its budget.
        work: Work,
        /// Wall time since the run started (all invocations).
        wall: Duration,
        /// Wall time of this invocation.
        elapsed: Duration,
    },
    /// Something the user should know before trusting the run (see [`warnings`]).
    Warning {
        /// What, and what to do about it.
        message: String,
    },
    /// A checkpoint was written.
    Checkpoint {
        /// Its size.
        bytes: usize,
        /// How long writing it (with the provisional ensemble) took.
        took: Duration,
    },
}

/// Below this many generations a cluster's patience makes a run end early on stagnation:
/// [`warnings`] says so when a run starts.
pub const SHORT_PATIENCE: usize = 10;

/// What a run of `config` should warn about as it starts: a branching patience of fewer than
/// [`SHORT_PATIENCE`] generations (a short budget with the default ⌈6 % of the remaining
/// budget⌉ gives clusters little time before they stop on stagnation).
pub fn warnings(config: &ExperimentConfig) -> Vec<String> {
    let run = &config.run;
    let h = run.patience.generations(run.generations);
    if run.algo != Algo::Generalist || h >= SHORT_PATIENCE {
        return Vec::new();
    }
    let how = match run.patience {
        evo::Patience::RemainingBudget(f) => {
            format!("⌈{} % of the {} generations⌉", f * 100.0, run.generations)
        }
        evo::Patience::Fixed(_) => "--patience".to_string(),
    };
    let n = if h == 1 {
        "1 generation".to_string()
    } else {
        format!("{h} generations")
    };
    vec![format!(
        "the branching patience is {n} ({how}): a cluster whose best reward does not improve \
         for {n} branches or ends, so this run may stop long before its budget; give \
         --patience N (or more --generations) for a longer run"
    )]
}

/// How far a run has got, counted in the unit of its budget: episodes for a run with an
/// episode budget (`run.max_evaluations`, e.g. the baseline against the proposed method at
/// equal evaluations), else generations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Work {
    /// Done so far (all invocations).
    pub done: u64,
    /// Done when this invocation started (what an ETA must not count).
    pub first: u64,
    /// The budget. A run stops after the generation that reaches it, so `done` can pass an
    /// episode budget by less than one generation's episodes.
    pub total: u64,
    /// What the budget counts.
    pub unit: WorkUnit,
    /// The run may end before its budget: it stops when its generalists reach the threshold
    /// (`run.stop_at_threshold`), so `total` and any ETA from it are upper bounds.
    pub may_end_early: bool,
}

impl Work {
    /// The work of a run of `config` as an invocation starts, with `generations` generations
    /// and `evaluations` episodes done before it.
    pub fn start(config: &ExperimentConfig, generations: u64, evaluations: u64) -> Work {
        let run = &config.run;
        let (total, unit) = match run.max_evaluations {
            Some(n) => (n, WorkUnit::Episodes),
            None => (run.generations as u64, WorkUnit::Generations),
        };
        let work = Work {
            done: 0,
            first: 0,
            total,
            unit,
            may_end_early: run.stop_at_threshold,
        };
        let now = work.at(generations, evaluations);
        Work {
            first: now.done,
            ..now
        }
    }

    /// The same run's work once it has done `generations` generations and `evaluations`
    /// episodes in all.
    pub fn at(self, generations: u64, evaluations: u64) -> Work {
        Work {
            done: match self.unit {
                WorkUnit::Episodes => evaluations,
                WorkUnit::Generations => generations,
            },
            ..self
        }
    }

    /// The time left at the rate of this invocation so far (`elapsed`), if there is a rate.
    pub fn eta(&self, elapsed: Duration) -> Option<Duration> {
        let rate = self.done.saturating_sub(self.first) as f64 / elapsed.as_secs_f64();
        (rate > 0.0)
            .then(|| Duration::from_secs_f64(self.total.saturating_sub(self.done) as f64 / rate))
    }
}

/// What a run's budget counts: the unit of [`Work`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WorkUnit {
    /// An episode budget (`run.max_evaluations`).
    Episodes,
    /// A generation budget.
    Generations,
}

impl WorkUnit {
    /// The unit's name, plural, as a person reads it.
    pub fn name(self) -> &'static str {
        match self {
            WorkUnit::Episodes => "episodes",
            WorkUnit::Generations => "generations",
        }
    }
}

impl std::fmt::Display for WorkUnit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How an evolve call ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// The run finished; its manifest's summary.
    Done(Summary),
    /// Stopped by the interrupt flag after writing a checkpoint at `generation`: resume it.
    Interrupted {
        /// Generations done.
        generation: usize,
        /// What stopped it ([`crate::Interrupt::cause`]: a signal's name, or `request`).
        cause: &'static str,
    },
    /// Stopped after [`EvolveOptions::stop_after`] generations, checkpointed: resume it.
    Paused {
        /// Generations done.
        generation: usize,
    },
}

impl Outcome {
    /// How the command that ran it ends: an interrupted run is to be resumed.
    pub fn ending(&self) -> crate::Ending {
        match self {
            Outcome::Interrupted { .. } => crate::Ending::Resume,
            Outcome::Done(_) | Outcome::Paused { .. } => crate::Ending::Done,
        }
    }

    /// How `generalist evolve` reports it for the run in `out`: what the run did, or how to
    /// continue it.
    pub fn describe(&self, out: &Path) -> String {
        let out = out.display();
        match self {
            Outcome::Done(s) => {
                let unstable = if s.unstable_episodes > 0 {
                    format!(
                        ", {} unstable episodes (scored −∞, see docs/fidelity.md)",
                        s.unstable_episodes
                    )
                } else {
                    String::new()
                };
                let stopped = s.stop.as_ref().map_or_else(String::new, |stop| {
                    format!("; stopped: {}", stop.describe())
                });
                format!(
                    "{out}: {} cluster(s), {} generations, {} episodes, {} env steps, generalist \
                     mean reward {:.2}{unstable} ({:.1} s){stopped}",
                    s.clusters,
                    s.generations,
                    s.evaluations,
                    s.env_steps,
                    s.generalist_mean,
                    s.wall_s
                )
            }
            Outcome::Paused { generation } => {
                format!("{out}: stopped at generation {generation}; continue with --resume")
            }
            Outcome::Interrupted { generation, cause } => format!(
                "{out}: stopped by {cause} at generation {generation}, checkpoint written; \
                 continue with `generalist evolve --resume --out {out}`"
            ),
        }
    }
}

/// The counters a checkpoint carries besides the optimiser state.
#[derive(Clone, Copy, Debug, Default)]
struct Counters {
    wall_ms: f64,
    unstable: u64,
    steps: u64,
}

/// Start a new run of `config` in `out` (absent or empty): [`start_in`] the directory opened
/// once ([`RunDir::open`]), its lock held from the check to the end of the run.
///
/// # Errors
/// An invalid configuration, a directory that holds something, a locked directory, a body
/// that cannot be built, episodes that cannot run, a write that fails.
pub fn start(
    config: ExperimentConfig,
    out: &Path,
    opts: &EvolveOptions,
    observe: &mut dyn FnMut(Event<'_>),
) -> Result<Outcome, Error> {
    // The configuration is refused before the directory is looked at (or locked).
    crate::check_runnable(&config)?;
    let mut dir = RunDir::open(out)?;
    start_validated(&mut dir, config, opts, observe)
}

/// Start a new run of `config` in the opened directory `dir`, which must hold nothing or an
/// unstarted run (which begins again); `dir` then holds the run as it stopped.
///
/// # Errors
/// As [`start`].
pub fn start_in(
    dir: &mut RunDir,
    config: ExperimentConfig,
    opts: &EvolveOptions,
    observe: &mut dyn FnMut(Event<'_>),
) -> Result<Outcome, Error> {
    crate::check_runnable(&config)?;
    start_validated(dir, config, opts, observe)
}

/// [`start_in`] with `config` validated.
fn start_validated(
    dir: &mut RunDir,
    config: ExperimentConfig,
    opts: &EvolveOptions,
    observe: &mut dyn FnMut(Event<'_>),
) -> Result<Outcome, Error> {
    // A run that died before its first checkpoint (or whose first checkpoint a full disk
    // refused) left nothing to continue: it begins again.
    if dir.holds() == Holds::Unstarted {
        dir.clear_run()?;
    }
    // Refuse before anything is written.
    refuse_unless_empty(dir)?;
    // Every body is built before anything is written: an impossible body leaves no run.
    let learning = config.learning_points()?;
    let eval = in_pool(opts, || ParallelEvaluator::for_points(&config, &learning))?;
    // An absent directory is made and locked only now; had another process made it in
    // between, what it holds is refused as above.
    dir.create()?;
    refuse_unless_empty(dir)?;
    let out = dir.path().to_path_buf();
    let outcome = (|| {
        let evo = Evolution::new(
            config.run.clone(),
            config.mlp().n_params(),
            config.learning_cells()?,
        )?
        .with_graph(body_graph(&config)?)?;
        let manifest = new_manifest(&config)?;
        manifest.write(&out)?;
        let log = GenerationsLog::create(&out, config.task)?;
        let mut driver = Driver {
            out: out.clone(),
            config,
            manifest,
            evo,
            log,
            before: Counters::default(),
            eval: Some(eval),
        };
        driver.checkpoint(&Counters::default(), &mut |_| {})?;
        driver.run(opts, observe)
    })();
    worked(dir, &outcome);
    outcome
}

/// Record in `dir` what a run's work left there.
fn worked(dir: &mut RunDir, outcome: &Result<Outcome, Error>) {
    match outcome {
        Ok(Outcome::Done(_)) => dir.set_holds(Holds::Finished),
        Ok(Outcome::Interrupted { .. } | Outcome::Paused { .. }) => {
            dir.set_holds(Holds::Interrupted)
        }
        Err(_) => dir.reclassify(),
    }
}

/// Continue the interrupted run in `out`: [`resume_in`] the directory opened once
/// ([`RunDir::open`]), its lock held from the check to the end of the run.
///
/// # Errors
/// No run, a finished run, contradicting flags, a damaged checkpoint, a locked directory, and
/// whatever [`start`] can meet while running.
pub fn resume(
    out: &Path,
    overrides: &Overrides,
    opts: &EvolveOptions,
    observe: &mut dyn FnMut(Event<'_>),
) -> Result<Outcome, Error> {
    let mut dir = RunDir::open(out)?;
    resume_in(&mut dir, overrides, opts, observe)
}

/// Continue the interrupted run in the opened directory `dir` (an unstarted one begins
/// again). Flags in `overrides` must agree with the stored configuration (the budget
/// included: a run's budget is part of what it is); `dir` then holds the run as it stopped.
///
/// # Errors
/// As [`resume`].
pub fn resume_in(
    dir: &mut RunDir,
    overrides: &Overrides,
    opts: &EvolveOptions,
    observe: &mut dyn FnMut(Event<'_>),
) -> Result<Outcome, Error> {
    let out = dir.path().to_path_buf();
    match dir.holds() {
        Holds::Nothing | Holds::Other => {
            return Err(Error::run_dir(
                &out,
                "is not a run directory (no manifest.json): nothing to resume",
            ))
        }
        Holds::Unstarted => {
            // Nothing to continue: begin the stored run again.
            let stored: Manifest<ExperimentConfig> = Manifest::read(&out)?;
            let config = stored.config;
            refuse_contradictions(&out, overrides, &config)?;
            dir.clear_run()?;
            return start_in(dir, config, opts, observe);
        }
        Holds::Interrupted | Holds::Finished => {}
    }
    let outcome = resume_locked(&out, overrides, opts, observe);
    worked(dir, &outcome);
    outcome
}

/// Continue the run in `out`, whose lock the caller holds.
fn resume_locked(
    out: &Path,
    overrides: &Overrides,
    opts: &EvolveOptions,
    observe: &mut dyn FnMut(Event<'_>),
) -> Result<Outcome, Error> {
    // The manifest keeps its configuration as it was written (an older layout included) for
    // the run's whole life: the checkpoint is bound to that text's hash (its header holds the
    // manifest's `config_hash`), so an old run resumes, a checkpoint of another run is refused,
    // and the flags are compared with the typed configuration read from it (the normal form
    // every comparison uses), so a genuinely different configuration is refused.
    let mut manifest: Manifest<runfmt::ConfigDoc> = Manifest::read(out)?;
    if manifest.status == Status::Done {
        return Err(Error::run_dir(
            out,
            "is already finished: nothing to resume",
        ));
    }
    let shown = out.join(runfmt::paths::MANIFEST).display().to_string();
    let config =
        ExperimentConfig::from_value(manifest.config.0.clone(), Some(manifest.task), &shown)?;
    refuse_contradictions(out, overrides, &config)?;
    crate::check_runnable(&config)?;
    let cp: Checkpoint<EvolutionState> = Checkpoint::read(out, &manifest.config_hash)?;
    let cells = config.learning_cells()?;
    let graph = body_graph(&config)?;
    let evo = Evolution::from_state(config.run.clone(), config.mlp().n_params(), cells, cp.state)
        .and_then(|e| e.with_graph(graph))
        .map_err(|e| {
            Error::run_dir(
                out,
                format!("has a checkpoint that does not fit its manifest: {e}"),
            )
        })?;
    if cp.generations_logged != evo.generation() {
        return Err(Error::run_dir(
            out,
            "has a checkpoint whose generation count disagrees with its log",
        ));
    }
    let log = GenerationsLog::resume(out, cp.generations_logged, config.task)?;
    if manifest.status == Status::Failed || manifest.interrupted.is_some() {
        manifest.status = Status::Running;
        manifest.failure = None;
        manifest.interrupted = None;
        manifest.write(out)?;
    }
    let mut driver = Driver {
        out: out.to_path_buf(),
        config,
        manifest,
        evo,
        log,
        before: Counters {
            wall_ms: cp.wall_ms,
            unstable: cp.unstable_episodes,
            steps: cp.env_steps,
        },
        eval: None,
    };
    driver.run(opts, observe)
}

/// Flags of `--resume` that would change the stored configuration are an error.
fn refuse_contradictions(
    out: &Path,
    overrides: &Overrides,
    config: &ExperimentConfig,
) -> Result<(), Error> {
    let differ = overrides.contradictions(config)?;
    if differ.is_empty() {
        return Ok(());
    }
    let list: Vec<String> = differ
        .iter()
        .map(|(k, a, b)| format!("{k}: stored {a}, given {b}"))
        .collect();
    Err(Error::run_dir(
        out,
        format!(
            "holds a run of another configuration than the flags ask for ({}); --resume \
             continues the stored run as it is (a larger budget is a new run: start one with \
             its own --out)",
            list.join("; ")
        ),
    ))
}

/// A body-set run's walk graph (none for the grid's runs).
fn body_graph(config: &ExperimentConfig) -> Result<Option<std::sync::Arc<evo::BodyGraph>>, Error> {
    match (&config.bodies, config.learning_bodies()?) {
        (Some(learning), Some(set)) => Ok(Some(crate::bodies::graph(learning, &set)?)),
        _ => Ok(None),
    }
}

/// A new run's manifest.
pub(crate) fn new_manifest(
    config: &ExperimentConfig,
) -> Result<Manifest<runfmt::ConfigDoc>, Error> {
    let mut m = Manifest {
        format: runfmt::FORMAT,
        status: Status::Running,
        task: config.task,
        algo: config.run.algo,
        schedule: config.run.schedule,
        set_size: config.set_size,
        seed: config.run.seed,
        generations: config.run.generations,
        threshold: config.run.threshold,
        grid: config.grid_spec(),
        nearest: Some(config.nearest.name().to_string()),
        config: runfmt::ConfigDoc(config.identity()?),
        config_hash: String::new(),
        versions: versions(),
        summary: None,
        failure: None,
        interrupted: None,
    };
    m.rehash()?;
    Ok(m)
}

/// `dir` may take a new run: it holds nothing.
fn refuse_unless_empty(dir: &RunDir) -> Result<(), Error> {
    let out = dir.path();
    match dir.holds() {
        Holds::Nothing => Ok(()),
        Holds::Other if !out.is_dir() => Err(Error::run_dir(out, "exists and is not a directory")),
        _ if out.join(runfmt::paths::CHECKPOINT).exists() => Err(Error::run_dir(
            out,
            "holds an unfinished run: continue it with --resume, or choose another --out",
        )),
        _ => Err(Error::run_dir(
            out,
            "is not empty: choose a new --out directory (nothing was changed)",
        )),
    }
}

struct Driver {
    out: PathBuf,
    config: ExperimentConfig,
    /// The manifest, its configuration as written (see [`resume`]).
    manifest: Manifest<runfmt::ConfigDoc>,
    evo: Evolution,
    log: GenerationsLog,
    /// Counters of earlier invocations.
    before: Counters,
    /// The evaluator, when it was built before the run started (its bodies checked).
    eval: Option<ParallelEvaluator>,
}

impl Driver {
    fn run(
        &mut self,
        opts: &EvolveOptions,
        observe: &mut dyn FnMut(Event<'_>),
    ) -> Result<Outcome, Error> {
        let learning = self.config.learning_points()?;
        let eval = match self.eval.take() {
            Some(e) => e,
            None => in_pool(opts, || {
                ParallelEvaluator::for_points(&self.config, &learning)
            })?,
        };
        let start = Instant::now();
        let first_generation = self.evo.generation();
        let started = Work::start(
            &self.config,
            first_generation as u64,
            self.evo.evaluations(),
        );
        if first_generation == 0 {
            for message in warnings(&self.config) {
                observe(Event::Warning { message });
            }
        }
        observe(Event::Started {
            config: &self.config,
            generation: first_generation,
            work: started,
            wall: Duration::from_secs_f64(self.before.wall_ms / 1e3),
        });
        let counters = |eval: &ParallelEvaluator, before: Counters| Counters {
            wall_ms: before.wall_ms + start.elapsed().as_secs_f64() * 1e3,
            unstable: before.unstable + eval.unstable_episodes(),
            steps: before.steps + eval.env_steps(),
        };
        let mut last_checkpoint = Instant::now();
        let mut here = 0usize;
        // A second stop signal from here on says the last checkpoint stays valid.
        let _checkpointing = opts.interrupt.checkpointing();
        loop {
            if self.evo.is_done() {
                break;
            }
            if opts.interrupt.is_raised() {
                self.checkpoint(&counters(&eval, self.before), observe)?;
                let cause = opts.interrupt.cause().unwrap_or("request");
                let generation = self.evo.generation();
                self.manifest.interrupted = Some(runfmt::Interruption {
                    signal: cause.to_string(),
                    generation,
                });
                self.manifest.write(&self.out)?;
                return Ok(Outcome::Interrupted { generation, cause });
            }
            let evo = &mut self.evo;
            let Some(rec) = in_pool(opts, || evo.step(&eval))? else {
                break;
            };
            let (failed, first) = eval.failed_episodes();
            if failed > 0 {
                // The generation used −∞ for episodes that never ran: keep the last good
                // checkpoint and stop.
                let e = Error::Episodes {
                    failed,
                    first: first.unwrap_or_default(),
                };
                self.fail(&e);
                return Err(e);
            }
            let now = counters(&eval, self.before);
            self.log.append(&row(&rec, &learning, now.wall_ms))?;
            here += 1;
            observe(Event::Generation {
                record: &rec,
                work: started.at(rec.generation as u64, rec.evaluations),
                wall: Duration::from_secs_f64(now.wall_ms / 1e3),
                elapsed: start.elapsed(),
            });
            if self.evo.is_done() {
                break;
            }
            let pause = opts.stop_after.is_some_and(|n| here >= n);
            if pause || last_checkpoint.elapsed() >= opts.checkpoint_every {
                self.checkpoint(&now, observe)?;
                last_checkpoint = Instant::now();
            }
            if pause {
                return Ok(Outcome::Paused {
                    generation: self.evo.generation(),
                });
            }
        }
        let end = counters(&eval, self.before);
        self.finish(&end).map(Outcome::Done)
    }

    /// Record a failure in the manifest (best effort: the disk may be the problem).
    fn fail(&mut self, e: &Error) {
        self.manifest.status = Status::Failed;
        self.manifest.failure = Some(runfmt::Failure {
            message: e.to_string(),
            generation: self.evo.generation(),
        });
        let _ = self.manifest.write(&self.out);
    }

    fn checkpoint(
        &mut self,
        c: &Counters,
        observe: &mut dyn FnMut(Event<'_>),
    ) -> Result<(), Error> {
        let t0 = Instant::now();
        self.log.sync()?;
        let cp = Checkpoint {
            wall_ms: c.wall_ms,
            unstable_episodes: c.unstable,
            env_steps: c.steps,
            generations_logged: self.evo.generation(),
            state: self.evo.state().clone(),
        };
        let bytes = cp.write(&self.out, &self.manifest.config_hash)?;
        self.write_ensemble(true)?;
        observe(Event::Checkpoint {
            bytes,
            took: t0.elapsed(),
        });
        Ok(())
    }

    /// Write `controllers/` and `clusters.json`: the finished clusters and, while
    /// `provisional`, the current cluster's generalist.
    fn write_ensemble(&self, provisional: bool) -> Result<(), Error> {
        runfmt::atomic::real_dir(&self.out, Path::new(runfmt::paths::CONTROLLERS))?;
        let mlp = self.config.mlp();
        let cells = self.evo.cells();
        let controller = |cluster: usize, params: &[f64], provisional: bool| {
            let rel = runfmt::paths::controller(cluster);
            ControllerFile {
                format: runfmt::FORMAT,
                task: self.config.task,
                layout: mlp.layout,
                variant: mlp.variant.name().to_string(),
                cluster,
                provisional,
                params: params.to_vec(),
            }
            .write(&self.out.join(&rel))
            .map(|()| rel)
        };
        let mut entries = Vec::new();
        for c in self.evo.clusters() {
            let rel = controller(c.cluster, &c.params, false)?;
            entries.push(ClusterEntry {
                cluster: c.cluster,
                controller: rel,
                cells: c.cells.iter().map(|&m| cells[m]).collect(),
                generations: c.generations,
                evaluations: c.evaluations,
                generalist_mean: c.generalist_mean,
                stop: Some(c.stop),
            });
        }
        let mut unassigned: Vec<(usize, usize)> =
            self.evo.unassigned().iter().map(|&m| cells[m]).collect();
        if provisional {
            if let Some(cur) = self.evo.current() {
                match cur.params {
                    Some(params) => {
                        let rel = controller(cur.cluster, params, true)?;
                        entries.push(ClusterEntry {
                            cluster: cur.cluster,
                            controller: rel,
                            cells: cur.cells.iter().map(|&m| cells[m]).collect(),
                            generations: cur.generations,
                            evaluations: cur.evaluations,
                            generalist_mean: cur.generalist_mean,
                            stop: None,
                        });
                    }
                    None => unassigned.extend(cur.cells.iter().map(|&m| cells[m])),
                }
                unassigned.extend(cur.outliers.iter().map(|&m| cells[m]));
            }
        }
        unassigned.sort_unstable();
        if entries.is_empty() {
            // Nothing to show yet (before the first generation).
            return Ok(());
        }
        ClustersFile {
            format: runfmt::FORMAT,
            provisional,
            clusters: entries,
            unassigned,
        }
        .write(&self.out)?;
        Ok(())
    }

    fn finish(&mut self, c: &Counters) -> Result<Summary, Error> {
        self.log.sync()?;
        self.write_ensemble(false)?;
        let evo = &self.evo;
        let summary = Summary {
            clusters: evo.clusters().len(),
            generations: evo.generation(),
            evaluations: evo.evaluations(),
            wall_s: c.wall_ms / 1e3,
            generalist_mean: evo
                .clusters()
                .first()
                .map_or(f64::NAN, |c| c.generalist_mean),
            unstable_episodes: c.unstable,
            env_steps: c.steps,
            stop: evo.end().map(|e| run_stop(e, &self.config.run)),
        };
        self.manifest.status = Status::Done;
        self.manifest.summary = Some(summary.clone());
        self.manifest.write(&self.out)?;
        runfmt::checkpoint::remove(&self.out)?;
        Ok(summary)
    }
}

/// `f` in the options' pool, or in the current one.
fn in_pool<R: Send>(opts: &EvolveOptions, f: impl FnOnce() -> R + Send) -> R {
    match &opts.pool {
        Some(p) => p.install(f),
        None => f(),
    }
}

/// A generation's row of `generations.csv`.
fn row(r: &GenerationRecord, learning: &[morph::GridPoint], wall_ms: f64) -> GenerationRow {
    let cell = r.cell.map(|m| &learning[m]);
    GenerationRow {
        generation: r.generation,
        cluster: r.cluster,
        i: cell.map(|p| p.i),
        j: cell.map(|p| p.j),
        // The paper's two parameters; a body of another space has more (its row is `i`, its
        // values in the configuration's `bodies`).
        p1: cell.filter(|p| p.morph.is_paper()).map(|p| p.morph[0]),
        p2: cell.filter(|p| p.morph.is_paper()).map(|p| p.morph[1]),
        pop_best: r.pop.best,
        pop_mean: r.pop.mean,
        pop_median: r.pop.median,
        pop_worst: r.pop.worst,
        generalist_mean: r.generalist.mean,
        generalist_std: r.generalist.std,
        generalist_best: r.generalist.best,
        generalist_worst: r.generalist.worst,
        evaluations: r.evaluations,
        wall_ms: wall_ms.round() as u64,
    }
}

/// The manifest's record of why a run ended.
fn run_stop(end: evo::RunEnd, run: &evo::RunConfig) -> runfmt::RunStop {
    use runfmt::EndReason;
    runfmt::RunStop {
        reason: match (end.stop, end.budget) {
            (StopReason::Threshold, _) => EndReason::Threshold,
            (StopReason::NoOutliers, _) => EndReason::NoOutliers,
            (StopReason::Budget, Some(evo::Budget::Episodes)) => EndReason::EpisodeBudget,
            (StopReason::Budget, _) => EndReason::GenerationBudget,
        },
        cluster: end.cluster,
        patience: end.patience,
        generation_budget: run.generations,
        generations_left: end.generations_left,
        episode_budget: run.max_evaluations,
        episodes_left: end.episodes_left,
    }
}
