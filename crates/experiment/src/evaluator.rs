//! Parallel episode evaluation: models compiled once per morphology, one simulator state per
//! worker and morphology, results independent of the thread count.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;

use morph::GridPoint;
use rayon::prelude::*;
use registry::Task;
use tasks::{Episode, LaneJob, LaneJobs, Lockstep, Mlp, TaskEnv, TaskModel, TaskOptions};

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
/// set), in the current rayon pool: each worker steps up to the task's
/// [`lockstep_width`](TaskModel::lockstep_width) episodes in lockstep and takes the next job
/// as one ends, so every worker stays busy until the jobs run out. As an [`evo::Evaluate`] it
/// reports each episode's [`Episode::score`]: an unstable episode scores −∞.
pub struct ParallelEvaluator {
    models: Vec<TaskModel>,
    cells: Vec<(usize, usize)>,
    mlp: Mlp,
    reset: ResetPolicy,
    seed: u64,
    max_steps: usize,
    width: usize,
    id: u64,
    unstable: AtomicU64,
    failures: AtomicU64,
    first_failure: Mutex<Option<String>>,
    steps: AtomicU64,
    episodes: AtomicU64,
    /// The counts of the jobs run ahead (`evo::Evaluate::evaluate_ahead`), not yet settled:
    /// unstable episodes, steps, episodes.
    ahead: [AtomicU64; 3],
}

/// Source of evaluator ids, so that cached environments are never mixed up between
/// evaluators.
static NEXT_ID: AtomicU64 = AtomicU64::new(0);

/// How many environments a worker thread keeps for reuse.
const ENVS_PER_WORKER: usize = 64;

/// A cached environment: (evaluator id, morphology, environment, last use).
type Slot = (u64, usize, TaskEnv, u64);

thread_local! {
    /// Environments per worker thread and morphology, reused across episodes: every episode
    /// resets it, so reuse cannot change a result.
    static ENVS: RefCell<(Vec<Slot>, u64)> = const { RefCell::new((Vec::new(), 0)) };
    /// The worker's lockstep buffers, kept between generations.
    static LOCKSTEP: RefCell<Option<Lockstep<TaskEnv>>> = const { RefCell::new(None) };
}

/// What one episode job came to: its episode, why it could not run, or nothing (the jobs were
/// given up on an interrupt before it started).
type Outcome = Option<Result<Episode, Error>>;

/// A worker's feed of jobs: the next job index is shared by every worker of the call.
struct Feed<'a> {
    eval: &'a ParallelEvaluator,
    jobs: &'a [(&'a [f64], usize)],
    next: &'a AtomicUsize,
    interrupt: Option<&'a Interrupt>,
    /// Jobs from this index on are run ahead: counted apart.
    ahead_from: usize,
    results: Vec<(usize, Result<Episode, Error>)>,
}

impl<'a> LaneJobs<'a, TaskEnv> for Feed<'a> {
    fn next(&mut self) -> Option<LaneJob<'a, TaskEnv>> {
        loop {
            if self.interrupt.is_some_and(Interrupt::is_raised) {
                return None;
            }
            let id = self.next.fetch_add(1, Ordering::Relaxed);
            let &(params, cell) = self.jobs.get(id)?;
            match self.eval.take_env(cell) {
                Ok(env) => {
                    return Some(LaneJob {
                        id,
                        env,
                        params,
                        reset: self
                            .eval
                            .reset
                            .reset_for(self.eval.seed, self.eval.cells[cell]),
                    })
                }
                Err(e) => self.results.push((id, Err(e))),
            }
        }
    }

    fn done(&mut self, id: usize, env: TaskEnv, result: Result<Episode, tasks::Error>) {
        self.eval.put_env(self.jobs[id].1, env);
        if let Ok(ep) = &result {
            let e = self.eval;
            let [unstable, steps, episodes] = if id >= self.ahead_from {
                [&e.ahead[0], &e.ahead[1], &e.ahead[2]]
            } else {
                [&e.unstable, &e.steps, &e.episodes]
            };
            unstable.fetch_add(u64::from(ep.unstable), Ordering::Relaxed);
            steps.fetch_add(ep.steps as u64, Ordering::Relaxed);
            episodes.fetch_add(1, Ordering::Relaxed);
        }
        self.results.push((id, result.map_err(Error::from)));
    }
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
        let width = models.first().map_or(1, TaskModel::lockstep_width);
        ParallelEvaluator {
            models,
            cells,
            mlp,
            reset,
            seed,
            max_steps,
            width,
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            unstable: AtomicU64::new(0),
            failures: AtomicU64::new(0),
            first_failure: Mutex::new(None),
            steps: AtomicU64::new(0),
            episodes: AtomicU64::new(0),
            ahead: Default::default(),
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

    /// This thread's environment of morphology `cell`, taken out of its cache (made when it
    /// has none free).
    fn take_env(&self, cell: usize) -> Result<TaskEnv, Error> {
        let key = self.id;
        let cached = ENVS.with(|slots| {
            let mut slots = slots.borrow_mut();
            let pos = slots.0.iter().rposition(|s| s.0 == key && s.1 == cell)?;
            Some(slots.0.swap_remove(pos).2)
        });
        match cached {
            Some(env) => Ok(env),
            None => Ok(self.models[cell].make_env()?),
        }
    }

    /// Give `env` (of morphology `cell`) back to this thread's cache. A worker keeps at most
    /// `ENVS_PER_WORKER`, the least recently used go first (a MuJoCo state is ~0.4 MB; making
    /// one costs far less than an episode). Several evaluators share a worker when runs share
    /// a pool.
    fn put_env(&self, cell: usize, env: TaskEnv) {
        ENVS.with(|slots| {
            let mut slots = slots.borrow_mut();
            let (envs, clock) = &mut *slots;
            *clock += 1;
            if envs.len() >= ENVS_PER_WORKER {
                if let Some(oldest) = (0..envs.len()).min_by_key(|&k| envs[k].3) {
                    envs.swap_remove(oldest);
                }
            }
            envs.push((self.id, cell, env, *clock));
        });
    }

    /// Run `jobs` (parameters, morphology) on every worker of the current pool, each stepping
    /// its episodes in lockstep; outcomes in job order. Each outcome is the job's alone: the
    /// same whatever the thread count, the width, or which jobs shared a batch.
    fn run(&self, jobs: &[(&[f64], usize)], interrupt: Option<&Interrupt>) -> Vec<Outcome> {
        self.run_ahead(jobs, interrupt, jobs.len())
    }

    /// [`run`](Self::run), the jobs from `ahead_from` on counted apart (in `ahead`).
    fn run_ahead(
        &self,
        jobs: &[(&[f64], usize)],
        interrupt: Option<&Interrupt>,
        ahead_from: usize,
    ) -> Vec<Outcome> {
        let n = jobs.len();
        let threads = rayon::current_num_threads().max(1);
        // No wider than an even share, so that every worker gets jobs.
        let width = self.width.min(n.div_ceil(threads)).max(1);
        let workers = n.div_ceil(width).min(threads);
        let next = AtomicUsize::new(0);
        let done: Mutex<Vec<(usize, Result<Episode, Error>)>> = Mutex::new(Vec::with_capacity(n));
        let work = || {
            let mut feed = Feed {
                eval: self,
                jobs,
                next: &next,
                interrupt,
                ahead_from,
                results: Vec::new(),
            };
            let mut lockstep = LOCKSTEP
                .with(|l| l.borrow_mut().take())
                .filter(|l| l.fits(&self.mlp, width, self.max_steps))
                .unwrap_or_else(|| Lockstep::new(self.mlp, width, self.max_steps));
            lockstep.run(&mut feed);
            LOCKSTEP.with(|l| *l.borrow_mut() = Some(lockstep));
            if let Ok(mut all) = done.lock() {
                all.append(&mut feed.results);
            }
        };
        if workers <= 1 {
            work();
        } else {
            rayon::scope(|s| {
                for _ in 0..workers {
                    s.spawn(|_| work());
                }
            });
        }
        let mut out: Vec<Outcome> = (0..n).map(|_| None).collect();
        for (id, r) in done.into_inner().unwrap_or_else(|e| e.into_inner()) {
            out[id] = Some(r);
        }
        out
    }

    /// Run one episode of `params` on morphology `cell` (an index into the cells) in this
    /// thread's environment.
    ///
    /// # Errors
    /// When the parameters do not fit the network or the environment cannot be made.
    pub fn episode(&self, params: &[f64], cell: usize) -> Result<Episode, Error> {
        let mut out = self.episodes(&[(params, cell)])?;
        out.pop().ok_or_else(|| Error::Config {
            origin: "the evaluator".into(),
            message: "ran no episode".into(),
        })
    }

    /// Run many episodes in parallel; results in job order.
    ///
    /// # Errors
    /// The first episode that could not run.
    pub fn episodes(&self, jobs: &[(&[f64], usize)]) -> Result<Vec<Episode>, Error> {
        self.run(jobs, None)
            .into_iter()
            .map(|o| o.unwrap_or_else(unreachable_outcome))
            .collect()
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
        self.run(jobs, Some(interrupt))
            .into_iter()
            .map(|o| o.transpose())
            .collect::<Result<Option<Vec<Episode>>, Error>>()
    }
}

/// Without an interrupt every job runs: an outcome left empty is a bug, reported as one.
fn unreachable_outcome() -> Result<Episode, Error> {
    Err(Error::Config {
        origin: "the evaluator".into(),
        message: "left a job without an outcome (a bug: please report it)".into(),
    })
}

impl evo::Evaluate for ParallelEvaluator {
    fn evaluate(&self, jobs: &[evo::Job<'_>]) -> Vec<f64> {
        self.evaluate_ahead(jobs, 0)
    }

    fn evaluate_ahead(&self, jobs: &[evo::Job<'_>], ahead: usize) -> Vec<f64> {
        let pairs: Vec<(&[f64], usize)> = jobs.iter().map(|j| (j.params, j.cell)).collect();
        self.run_ahead(&pairs, None, jobs.len().saturating_sub(ahead))
            .into_iter()
            .map(|o| match o.unwrap_or_else(unreachable_outcome) {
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

    fn settle_ahead(&self, used: bool) {
        for (ahead, total) in self
            .ahead
            .iter()
            .zip([&self.unstable, &self.steps, &self.episodes])
        {
            let n = ahead.swap(0, Ordering::Relaxed);
            if used {
                total.fetch_add(n, Ordering::Relaxed);
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use evo::{Evaluate, Job};

    fn cartpole() -> ParallelEvaluator {
        let task = registry::CARTPOLE;
        let cells = [GridPoint {
            i: 0,
            j: 0,
            morph: morph::Morphology::new(0.1, 0.5),
        }];
        let models = compile_models(task, &cells, &TaskOptions::default()).unwrap();
        let mlp = Mlp::new(task.info().network, tasks::NetworkVariant::Reference);
        ParallelEvaluator::new(models, vec![(0, 0)], mlp, ResetPolicy::Reference, 1, 1001)
    }

    #[test]
    fn jobs_run_ahead_are_counted_only_once_used() {
        let eval = cartpole();
        let mlp = Mlp::new([4, 20, 1], tasks::NetworkVariant::Reference);
        let params: Vec<Vec<f64>> = (0..3).map(|k| mlp.random_params(k, 0.5)).collect();
        let jobs: Vec<Job<'_>> = params.iter().map(|p| Job { params: p, cell: 0 }).collect();
        let steps: Vec<u64> = eval
            .episodes(&[(&params[0], 0), (&params[1], 0), (&params[2], 0)])
            .unwrap()
            .iter()
            .map(|e| e.steps as u64)
            .collect();
        let base = eval.env_steps();
        assert_eq!(base, steps.iter().sum::<u64>());
        for used in [false, true] {
            let before = (eval.env_steps(), eval.episodes_done());
            eval.evaluate_ahead(&jobs, 2);
            assert_eq!(eval.env_steps(), before.0 + steps[0], "the early jobs wait");
            eval.settle_ahead(used);
            let ahead = if used { steps[1] + steps[2] } else { 0 };
            assert_eq!(
                eval.env_steps(),
                before.0 + steps[0] + ahead,
                "used: {used}"
            );
            assert_eq!(eval.episodes_done(), before.1 + 1 + 2 * u64::from(used));
        }
    }
}
