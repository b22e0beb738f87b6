//! Layer 1 (runs): the numbers one run contributes for the chosen score ([`RunMetrics`]).
//!
//! The numbers one run contributes, for the chosen score and level, and each run's value of a
//! measure on the paper's grid sets.

use config::ExperimentConfig;

use crate::options::ReportOptions;
use crate::run::Run;
use crate::runs::bodies;
use crate::stats;

/// The numbers one run contributes, for the chosen score and threshold.
#[derive(Clone, Debug)]
pub(crate) struct RunMetrics {
    /// The run directory relative to the report's input (its id in the tables).
    pub id: String,
    pub run: Run,
    /// Mean fitness (−reward) on default, local, global, over the morphologies whose score
    /// is finite.
    pub fitness: [Option<f64>; 3],
    /// Morphologies per set whose score was not finite (an unstable episode scores −∞):
    /// left out of `fitness`, counted here and reported apart.
    pub left_out: [usize; 3],
    /// Global morphologies with reward ≥ threshold.
    pub handled: Option<usize>,
    /// Global-set (i, j, fitness).
    pub global_cells: Vec<(usize, usize, f64)>,
    /// The level a morphology counts as handled well at.
    pub threshold: f64,
    /// The run's configuration in its normal form without `run.seed`
    /// ([`config::ExperimentConfig::seedless`]): what runs are pooled by.
    pub seedless: serde_json::Value,
    /// The body sets it was scored on, by name.
    pub body_sets: Vec<bodies::BodySetMetrics>,
    /// Its learning bodies, for a run learned on a body set.
    pub learning: Option<config::bodies::LearningBodies>,
}

impl RunMetrics {
    pub(crate) fn new(
        id: String,
        run: Run,
        config: &ExperimentConfig,
        seedless: serde_json::Value,
        opts: &ReportOptions,
    ) -> Self {
        let threshold = opts
            .handled
            .unwrap_or_else(|| run.manifest.task.info().threshold);
        let mut fitness = [None; 3];
        let mut left_out = [0; 3];
        for k in 0..3 {
            if let Some(rows) = &run.scores[k] {
                let v: Vec<f64> = rows.iter().map(|r| -opts.score.of(r)).collect();
                let finite: Vec<f64> = v.iter().copied().filter(|f| f.is_finite()).collect();
                left_out[k] = v.len() - finite.len();
                fitness[k] = stats::mean(&finite);
            }
        }
        let global = run.scores[2].as_deref().unwrap_or(&[]);
        let handled = run.scores[2].as_ref().map(|rows| {
            rows.iter()
                .filter(|r| opts.score.of(r) >= threshold)
                .count()
        });
        let global_cells = global
            .iter()
            .map(|r| (r.i, r.j, -opts.score.of(r)))
            .filter(|c| c.2.is_finite())
            .collect();
        let body_sets = run
            .body_sets
            .iter()
            .map(|s| bodies::BodySetMetrics::new(run.manifest.task, s, opts.score, threshold))
            .collect();
        RunMetrics {
            id,
            run,
            fitness,
            left_out,
            handled,
            global_cells,
            threshold,
            seedless,
            body_sets,
            learning: config.bodies.clone(),
        }
    }
}

/// A run's fitness on set `k` (0 default, 1 local, 2 global), over the runs that have it.
pub(crate) fn set_values(runs: &[RunMetrics], k: usize) -> Vec<f64> {
    runs.iter().filter_map(|r| r.fitness[k]).collect()
}

/// Global morphologies handled well, per run.
pub(crate) fn handled_values(runs: &[RunMetrics]) -> Vec<f64> {
    runs.iter()
        .filter_map(|r| r.handled.map(|h| h as f64))
        .collect()
}
