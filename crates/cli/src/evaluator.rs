//! Parallel episode evaluation: models compiled once per morphology, one simulator state per
//! worker and morphology, results independent of the thread count.
use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Context, Result};
use morph::{GridPoint, Task};
use rayon::prelude::*;
use tasks::{run_episode, Episode, Mlp, Reset, Scratch, TaskEnv, TaskModel, TaskOptions};

use crate::config::ResetMode;

/// Compile `task` for every cell of `cells`, in parallel.
///
/// # Errors
/// The first morphology that cannot be built.
pub fn compile_models(
    task: Task,
    cells: &[GridPoint],
    opts: &TaskOptions,
) -> Result<Vec<TaskModel>> {
    cells
        .par_iter()
        .map(|p| {
            TaskModel::build(task, p.morph, opts).with_context(|| {
                format!(
                    "cannot build {task} morphology {} at cell ({}, {})",
                    p.morph, p.i, p.j
                )
            })
        })
        .collect()
}

/// Runs episodes of one network on a fixed list of compiled morphologies.
pub struct ParallelEvaluator {
    models: Vec<TaskModel>,
    cells: Vec<(usize, usize)>,
    mlp: Mlp,
    reset: ResetMode,
    seed: u64,
    max_steps: usize,
    id: u64,
    unstable: AtomicU64,
    failures: AtomicU64,
    steps: AtomicU64,
}

/// Source of evaluator ids, so that cached environments are never mixed up between
/// evaluators.
static NEXT_ID: AtomicU64 = AtomicU64::new(0);

/// How many environments a worker thread keeps for reuse.
const ENVS_PER_WORKER: usize = 64;

/// A cached environment: (evaluator id, morphology, environment, episode buffers).
type Slot = (u64, usize, TaskEnv, Scratch);

thread_local! {
    /// Environments per worker thread and morphology, reused across episodes: every episode
    /// resets it, so reuse cannot change a result.
    static ENVS: RefCell<Vec<Slot>> = const { RefCell::new(Vec::new()) };
}

impl ParallelEvaluator {
    /// An evaluator over `models` (compiled for the grid cells `cells`).
    pub fn new(
        models: Vec<TaskModel>,
        cells: Vec<(usize, usize)>,
        mlp: Mlp,
        reset: ResetMode,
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
            steps: AtomicU64::new(0),
        }
    }

    /// Episodes cut short by an unstable simulation so far.
    pub fn unstable_episodes(&self) -> u64 {
        self.unstable.load(Ordering::Relaxed)
    }

    /// Environment steps run so far.
    pub fn env_steps(&self) -> u64 {
        self.steps.load(Ordering::Relaxed)
    }

    /// Episodes that could not run at all (scored −∞; a run that has any fails).
    pub fn failed_episodes(&self) -> u64 {
        self.failures.load(Ordering::Relaxed)
    }

    fn reset_for(&self, morph: usize) -> Reset {
        match self.reset {
            ResetMode::Reference => Reset::Reference,
            ResetMode::Seeded => {
                let (i, j) = self.cells[morph];
                Reset::Seeded(evo::split_seed(self.seed, ((i as u64) << 32) | j as u64))
            }
        }
    }

    /// Run one episode of `params` on morphology `morph` in this thread's environment.
    ///
    /// # Errors
    /// When the parameters do not fit the network or the environment cannot be made.
    pub fn episode(&self, params: &[f64], morph: usize) -> Result<Episode> {
        let key = self.id;
        ENVS.with(|cell| {
            let mut envs = cell.borrow_mut();
            let pos = match envs
                .iter()
                .position(|(k, m, _, _)| *k == key && *m == morph)
            {
                Some(p) => p,
                None => {
                    // Environments of earlier evaluators are never used again, and a worker
                    // keeps at most `ENVS_PER_WORKER` (a MuJoCo state is ~1.5 MB; making one
                    // costs far less than an episode).
                    envs.retain(|(k, _, _, _)| *k == key);
                    if envs.len() >= ENVS_PER_WORKER {
                        envs.remove(0);
                    }
                    let env = self.models[morph].make_env()?;
                    envs.push((key, morph, env, Scratch::new(&self.mlp)));
                    envs.len() - 1
                }
            };
            let (_, _, env, scratch) = &mut envs[pos];
            let ep = run_episode(
                env,
                &self.mlp,
                params,
                self.reset_for(morph),
                self.max_steps,
                scratch,
                None,
            )?;
            if ep.unstable {
                self.unstable.fetch_add(1, Ordering::Relaxed);
            }
            self.steps.fetch_add(ep.steps as u64, Ordering::Relaxed);
            Ok(ep)
        })
    }

    /// Run many episodes in parallel; results in job order.
    ///
    /// # Errors
    /// The first episode that could not run.
    pub fn episodes(&self, jobs: &[(&[f64], usize)]) -> Result<Vec<Episode>> {
        jobs.par_iter().map(|&(p, m)| self.episode(p, m)).collect()
    }
}

impl evo::Evaluate for ParallelEvaluator {
    fn evaluate(&self, jobs: &[evo::Job<'_>]) -> Vec<f64> {
        jobs.par_iter()
            .map(|j| match self.episode(j.params, j.morph) {
                Ok(ep) => ep.reward,
                Err(_) => {
                    self.failures.fetch_add(1, Ordering::Relaxed);
                    f64::NEG_INFINITY
                }
            })
            .collect()
    }
}
