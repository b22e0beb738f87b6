//! Checkpoint cost per task: the state of a run after one generation (the size of a task's
//! checkpoint does not grow with the run: it is μ, A and a few counters), encoded and written
//! durably (temporary file, fsync, rename, directory fsync).
//!
//!     cargo bench -p experiment --bench checkpoint
//!
//! Prints each task's checkpoint size; criterion times `encode/TASK` and `write/TASK`.
use criterion::{criterion_group, criterion_main, Criterion};
use evo::{Evaluate, Evolution, EvolutionState, Job};
use experiment::ExperimentConfig;
use runfmt::Checkpoint;

/// No simulation: the state's size and cost do not depend on the rewards.
struct Zero;

impl Evaluate for Zero {
    fn evaluate(&self, jobs: &[Job<'_>]) -> Vec<f64> {
        jobs.iter().map(|j| j.params[0]).collect()
    }
}

fn checkpoint(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    for task in registry::Task::all() {
        let mut cfg = ExperimentConfig::for_task(task);
        cfg.set_size = 16;
        let cells = cfg.grid_spec().learning(16).unwrap();
        let cells: Vec<(usize, usize)> = cells.iter().map(|p| (p.i, p.j)).collect();
        let mut evo = Evolution::new(cfg.run.clone(), cfg.mlp().n_params(), cells).unwrap();
        evo.step(&Zero).unwrap();
        let cp = Checkpoint::<EvolutionState> {
            wall_ms: 1.0,
            unstable_episodes: 0,
            env_steps: 0,
            generations_logged: 1,
            state: evo.state().clone(),
        };
        let hash = runfmt::config_hash(&cfg).unwrap();
        let bytes = cp.encode(&hash).unwrap();
        println!(
            "checkpoint/{task}: {} parameters, {} bytes",
            cfg.mlp().n_params(),
            bytes.len()
        );
        c.bench_function(&format!("checkpoint_encode/{task}"), |b| {
            b.iter(|| cp.encode(&hash).unwrap())
        });
        let run = dir.path().join(task.name());
        std::fs::create_dir_all(&run).unwrap();
        c.bench_function(&format!("checkpoint_write/{task}"), |b| {
            b.iter(|| cp.write(&run, &hash).unwrap())
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = checkpoint
}
criterion_main!(benches);
