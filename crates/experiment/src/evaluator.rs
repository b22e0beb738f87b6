//! Parallel episode evaluation: models compiled once per morphology, one simulator state per
//! worker and morphology, results independent of the thread count.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use morph::GridPoint;
use rayon::prelude::*;
use registry::Task;
use tasks::{run_episode, Episode, Mlp, Scratch, TaskEnv, TaskModel, TaskOptions};

use crate::config::ResetPolicy;
use crate::{Error, Interrupt};

/// Compile `task` for every cell of `cells`, in parallel (in the current rayon pool).
///
/// # Errors
/// The first morphology that cannot be built, with its cell.
pub fn compile_models(
    task: Task,
    cells: &[GridPoint],
    opts: &TaskOptions,
) -> Result<Vec<TaskModel>, Error> {
    cells
        .par_iter()
        .map(|p| {
            TaskModel::build(task, p.morph, opts).map_err(|e| Error::Config {
                origin: format!("the {task} body {} at cell ({}, {})", p.morph, p.i, p.j),
                message: format!("cannot be built: {e}"),
            })
        })
        .collect()
}

/// Runs episodes of one network on a fixed list of compiled morphologies (the cells of a
/// set), in the current rayon pool. As an [`evo::Evaluate`] it reports each episode's
/// [`Episode::score`]: an unstable episode scores −∞.
pub struct ParallelEvaluator {
    models: Vec<TaskModel>,
    cells: Vec<(usize, usize)>,
    mlp: Mlp,
    reset: ResetPolicy,
    seed: u64,
    max_steps: usize,
    id: u64,
    unstable: AtomicU64,
    failures: AtomicU64,
    first_failure: Mutex<Option<String>>,
    steps: AtomicU64,
    episodes: AtomicU64,
}

/// Source of evaluator ids, so that cached environments are never mixed up between
/// evaluators.
static NEXT_ID: AtomicU64 = AtomicU64::new(0);

/// How many environments a worker thread keeps for reuse.
const ENVS_PER_WORKER: usize = 64;

/// A cached environment: (evaluator id, morphology, environment, episode buffers, last use).
type Slot = (u64, usize, TaskEnv, Scratch, u64);

thread_local! {
    /// Environments per worker thread and morphology, reused across episodes: every episode
    /// resets it, so reuse cannot change a result.
    static ENVS: RefCell<(Vec<Slot>, u64)> = const { RefCell::new((Vec::new(), 0)) };
}

impl ParallelEvaluator {
    /// An evaluator over `models` (compiled for the grid cells `cells`), for a run seeded with
    /// `seed` (which seeds the per-cell starts of [`ResetPolicy::Seeded`]).
    pub fn new(
        models: Vec<TaskModel>,
        cells: Vec<(usize, usize)>,
        mlp: Mlp,
        reset: ResetPolicy,
        seed: u64,
        max_steps: usize,
    ) -> Self {
        ParallelEvaluator {
            models,
            cells,
            mlp,
            reset,
            seed,
            max_steps,
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            unstable: AtomicU64::new(0),
            failures: AtomicU64::new(0),
            first_failure: Mutex::new(None),
            steps: AtomicU64::new(0),
            episodes: AtomicU64::new(0),
        }
    }

    /// An evaluator of `config`'s network on the bodies of `points` (compiled here, in the
    /// current rayon pool), with `config`'s episode starts and length.
    ///
    /// # Errors
    /// The first body that cannot be built.
    pub fn for_points(
        config: &crate::ExperimentConfig,
        points: &[GridPoint],
    ) -> Result<Self, Error> {
        let models = compile_models(config.task, points, &config.options)?;
        Ok(Self::new(
            models,
            points.iter().map(|p| (p.i, p.j)).collect(),
            config.mlp(),
            config.reset,
            config.run.seed,
            config.max_steps(),
        ))
    }

    /// Episodes cut short by an unstable simulation so far.
    pub fn unstable_episodes(&self) -> u64 {
        self.unstable.load(Ordering::Relaxed)
    }

    /// Environment steps run so far.
    pub fn env_steps(&self) -> u64 {
        self.steps.load(Ordering::Relaxed)
    }

    /// Episodes finished so far (for progress displays).
    pub fn episodes_done(&self) -> u64 {
        self.episodes.load(Ordering::Relaxed)
    }

    /// Episodes that could not run at all (scored −∞ in evolution; a run that has any fails),
    /// and the first one's error.
    pub fn failed_episodes(&self) -> (u64, Option<String>) {
        let first = self.first_failure.lock().map(|g| g.clone()).unwrap_or(None);
        (self.failures.load(Ordering::Relaxed), first)
    }

    /// Run one episode of `params` on morphology `cell` (an index into the cells) in this
    /// thread's environment.
    ///
    /// # Errors
    /// When the parameters do not fit the network or the environment cannot be made.
    pub fn episode(&self, params: &[f64], cell: usize) -> Result<Episode, Error> {
        let key = self.id;
        let reset = self.reset.reset_for(self.seed, self.cells[cell]);
        let ep = ENVS.with(|slots| -> Result<Episode, Error> {
            let mut slots = slots.borrow_mut();
            let (envs, clock) = &mut *slots;
            *clock += 1;
            let pos = match envs.iter().position(|s| s.0 == key && s.1 == cell) {
                Some(p) => p,
                None => {
                    // A worker keeps at most `ENVS_PER_WORKER`, the least recently used go
                    // first (a MuJoCo state is ~0.4 MB; making one costs far less than an
                    // episode). Several evaluators share a worker when runs share a pool.
                    if envs.len() >= ENVS_PER_WORKER {
                        if let Some(oldest) = (0..envs.len()).min_by_key(|&k| envs[k].4) {
                            envs.swap_remove(oldest);
                        }
                    }
                    let env = self.models[cell].make_env()?;
                    envs.push((key, cell, env, Scratch::new(&self.mlp), 0));
                    envs.len() - 1
                }
            };
            let (_, _, env, scratch, used) = &mut envs[pos];
            *used = *clock;
            Ok(run_episode(
                env,
                &self.mlp,
                params,
                reset,
                self.max_steps,
                scratch,
                None,
            )?)
        })?;
        if ep.unstable {
            self.unstable.fetch_add(1, Ordering::Relaxed);
        }
        self.steps.fetch_add(ep.steps as u64, Ordering::Relaxed);
        self.episodes.fetch_add(1, Ordering::Relaxed);
        Ok(ep)
    }

    /// Run many episodes in parallel; results in job order.
    ///
    /// # Errors
    /// The first episode that could not run.
    pub fn episodes(&self, jobs: &[(&[f64], usize)]) -> Result<Vec<Episode>, Error> {
        jobs.par_iter().map(|&(p, m)| self.episode(p, m)).collect()
    }

    /// [`episodes`](Self::episodes), given up (`None`) when `interrupt` is raised: the
    /// episodes under way finish, no new one starts.
    ///
    /// # Errors
    /// As [`episodes`](Self::episodes).
    pub fn episodes_unless(
        &self,
        jobs: &[(&[f64], usize)],
        interrupt: &Interrupt,
    ) -> Result<Option<Vec<Episode>>, Error> {
        let all: Option<Vec<Episode>> = jobs
            .par_iter()
            .map(|&(p, m)| {
                if interrupt.is_raised() {
                    Ok(None)
                } else {
                    self.episode(p, m).map(Some)
                }
            })
            .collect::<Result<_, Error>>()?;
        Ok(all)
    }
}

impl evo::Evaluate for ParallelEvaluator {
    fn evaluate(&self, jobs: &[evo::Job<'_>]) -> Vec<f64> {
        jobs.par_iter()
            .map(|j| match self.episode(j.params, j.cell) {
                Ok(ep) => ep.score(),
                Err(e) => {
                    if self.failures.fetch_add(1, Ordering::Relaxed) == 0 {
                        if let Ok(mut first) = self.first_failure.lock() {
                            *first = Some(e.to_string());
                        }
                    }
                    f64::NEG_INFINITY
                }
            })
            .collect()
    }
}

/// Worker threads allowed per core: `--threads` beyond this many times the cores is refused
/// before any thread starts.
pub const MAX_THREADS_PER_CORE: usize = 4;

fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The most worker threads `--threads` accepts on this machine.
pub fn max_threads() -> usize {
    MAX_THREADS_PER_CORE * cores()
}

/// A rayon pool of `threads` workers (all cores when `None`).
///
/// # Errors
/// `threads` is 0 or above [`max_threads`], or the threads cannot be started.
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, Error> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        let most = max_threads();
        if t == 0 || t > most {
            return Err(Error::Config {
                origin: "--threads".into(),
                message: format!(
                    "is {t}: give 1 to {most} ({MAX_THREADS_PER_CORE} per core of the {} this \
                     machine has; more threads only wait for each other)",
                    cores()
                ),
            });
        }
        b = b.num_threads(t);
    }
    b.build().map_err(|e| {
        Error::io(
            "cannot start worker threads",
            std::io::Error::other(e.to_string()),
        )
    })
}
