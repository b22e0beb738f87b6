//! A researcher's own program: evolve a generalist CartPole controller on a learning set of
//! bodies chosen by hand (not one of the paper's k×k squares), then score the ensemble on
//! another hand-picked set — with the library alone, no run directory.
//!
//!     cargo run --release -p experiment --example own_learning_set
use evo::{Evolution, RunConfig};
use experiment::{ExperimentConfig, ParallelEvaluator};
use morph::{GridPoint, GridSpec};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = ExperimentConfig::for_task(registry::CARTPOLE);
    let grid: GridSpec = config.grid_spec();
    // Learning set: the diagonal of the 18×18 grid's first 6 cells (light to heavy poles,
    // short to long).
    let learning: Vec<GridPoint> = (0..6).map(|k| grid.point(k, k)).collect();
    // Test set: the anti-diagonal of the same 6×6 block, bodies never trained on.
    let test: Vec<GridPoint> = (0..6).map(|k| grid.point(k, 5 - k)).collect();

    let pool = experiment::pool(None)?;
    pool.install(|| -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        let eval = ParallelEvaluator::for_points(&config, &learning)?;
        let cells: Vec<(usize, usize)> = learning.iter().map(|p| (p.i, p.j)).collect();
        let run = RunConfig {
            generations: 300,
            seed: 7,
            ..config.run.clone()
        };
        let mut evolution = Evolution::new(run, config.mlp().n_params(), cells)?;
        while evolution.step(&eval)?.is_some() {}
        println!(
            "evolved {} cluster(s) in {} generations ({} episodes)",
            evolution.clusters().len(),
            evolution.generation(),
            evolution.evaluations()
        );

        let scorer = ParallelEvaluator::for_points(&config, &test)?;
        for c in evolution.clusters() {
            let jobs: Vec<(&[f64], usize)> =
                (0..test.len()).map(|m| (c.params.as_slice(), m)).collect();
            let episodes = scorer.episodes(&jobs)?;
            print!("cluster {} on the unseen bodies:", c.cluster);
            for (p, ep) in test.iter().zip(&episodes) {
                print!(" {}→{}", p.morph, ep.score());
            }
            println!();
        }
        Ok(())
    })
    .map_err(|e| e as Box<dyn std::error::Error>)?;
    Ok(())
}
