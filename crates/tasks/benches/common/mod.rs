//! What every step bench measures the same way: episodes stepped in lockstep
//! (`step/<task>/lockstep`, per env step, through `tasks::Lockstep` at the task's width) and
//! the network's forward pass one state at a time against a batch (`forward/<task>/one`,
//! `forward/<task>/batch`, and `forward/<task>/batch-sign` for a task that reads only the
//! actions' signs and so skips the output tanh, per state).
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion};
use tasks::mlp::Batch;
use tasks::{Episode, LaneJob, LaneJobs, Lockstep, Mlp, Reset, TaskEnv, TaskModel};

/// Episodes of `params` from gym's start, handed out until `target` env steps have ended;
/// environments reused.
struct Endless<'a> {
    model: &'a TaskModel,
    params: &'a [f64],
    envs: Vec<TaskEnv>,
    started: usize,
    steps: u64,
    target: u64,
}

impl<'a> LaneJobs<'a, TaskEnv> for Endless<'a> {
    fn next(&mut self) -> Option<LaneJob<'a, TaskEnv>> {
        if self.steps >= self.target {
            return None;
        }
        let env = match self.envs.pop() {
            Some(env) => env,
            None => self.model.make_env().expect("env"),
        };
        let id = self.started;
        self.started += 1;
        Some(LaneJob {
            id,
            env,
            params: self.params,
            reset: Reset::Reference,
        })
    }
    fn done(&mut self, _: usize, env: TaskEnv, result: Result<Episode, tasks::Error>) {
        self.envs.push(env);
        self.steps += result.expect("episode").steps as u64;
    }
}

/// `step/<task>/lockstep`: the time of one env step (network included) when the task's
/// episodes run through [`Lockstep`] at its width, every lane the controller `params` of the
/// `env` and `raw` benches from gym's start, so that all three step the same trajectory.
pub fn lockstep(
    g: &mut BenchmarkGroup<'_, WallTime>,
    model: &TaskModel,
    mlp: Mlp,
    params: &[f64],
    max_steps: usize,
) {
    let width = model.lockstep_width();
    let mut lockstep: Lockstep<TaskEnv> = Lockstep::new(mlp, width, max_steps);
    let mut envs = Vec::new();
    g.bench_function("lockstep", |b| {
        b.iter_custom(|iters| {
            let mut feed = Endless {
                model,
                params,
                envs: std::mem::take(&mut envs),
                started: 0,
                steps: 0,
                target: iters,
            };
            let t = Instant::now();
            lockstep.run(&mut feed);
            let spent = t.elapsed();
            envs = feed.envs;
            // The batch finishes its live episodes after the target: scale to `iters` steps.
            spent.mul_f64(iters as f64 / feed.steps.max(1) as f64)
        })
    });
}

/// `forward/<task>/one` and `forward/<task>/batch`: one forward pass of `mlp` per state, one
/// state at a time and as a batch of `width` lanes.
pub fn forward(c: &mut Criterion, task: &str, mlp: Mlp, width: usize) {
    let [ni, nh, no] = mlp.layout;
    let params: Vec<Vec<f64>> = (0..width)
        .map(|k| mlp.random_params(k as u64 + 1, 0.5))
        .collect();
    let obs: Vec<Vec<f64>> = (0..width)
        .map(|k| {
            (0..ni)
                .map(|i| ((k * ni + i) as f64 * 0.37).sin())
                .collect()
        })
        .collect();
    let mut g = c.benchmark_group(format!("forward/{task}"));
    let (mut hidden, mut out) = (vec![0.0; nh], vec![0.0; no]);
    g.bench_function("one", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % width;
            mlp.forward(&params[k], &obs[k], &mut hidden, &mut out);
            black_box(out[0])
        })
    });
    let mut batch = Batch::new(mlp, width);
    for (k, p) in params.iter().enumerate() {
        let lane = batch.push(p).expect("fits");
        batch.set_obs(lane, &obs[k]);
    }
    for (function, sign) in [("batch", false), ("batch-sign", true)] {
        g.bench_function(function, |b| {
            b.iter_custom(|iters| {
                let rounds = iters.div_ceil(width as u64);
                let t = Instant::now();
                for _ in 0..rounds {
                    batch.forward();
                    for lane in 0..width {
                        if sign {
                            batch.action_sign(lane, &mut out);
                        } else {
                            batch.action(lane, &mut out);
                        }
                        black_box(out[0]);
                    }
                }
                let spent: Duration = t.elapsed();
                spent.mul_f64(iters as f64 / (rounds * width as u64) as f64)
            })
        });
    }
    g.finish();
}
