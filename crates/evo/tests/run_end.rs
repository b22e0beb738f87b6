//! `Evolution::end`: why a finished run ended and the budget it left, for each way a run ends.
use evo::{Budget, Evaluate, Evolution, Job, Patience, RunConfig, StopReason};

/// Morphology m wants the controller at (3m, …, 3m): reward −‖x − c_m‖².
struct Targets(Vec<f64>);

impl Evaluate for Targets {
    fn evaluate(&self, jobs: &[Job<'_>]) -> Vec<f64> {
        jobs.iter()
            .map(|j| {
                let c = self.0[j.cell];
                -j.params.iter().map(|x| (x - c) * (x - c)).sum::<f64>()
            })
            .collect()
    }
}

/// Every episode scores 1: nothing improves after the first generation.
struct Flat;

impl Evaluate for Flat {
    fn evaluate(&self, jobs: &[Job<'_>]) -> Vec<f64> {
        vec![1.0; jobs.len()]
    }
}

const CELLS: [(usize, usize); 4] = [(0, 0), (0, 1), (1, 0), (1, 1)];

fn run(cfg: RunConfig, eval: &impl Evaluate) -> Evolution {
    let mut run = Evolution::new(cfg, 4, CELLS.to_vec()).unwrap();
    assert_eq!(run.end(), None, "a run that has not started has not ended");
    while run.step(eval).unwrap().is_some() {
        if !run.is_done() {
            assert_eq!(run.end(), None);
        }
    }
    run
}

fn base(generations: usize) -> RunConfig {
    RunConfig {
        generations,
        threshold: f64::INFINITY,
        stdev_init: 0.5,
        seed: 3,
        ..RunConfig::default()
    }
}

#[test]
fn patience_that_runs_out_with_no_outliers_names_the_cluster_and_the_unused_budget() {
    // ⌈0.06 · 100⌉ = 6 generations without improvement after generation 1: ends at 7.
    let r = run(base(100), &Flat);
    let end = r.end().unwrap();
    assert_eq!(end.stop, StopReason::NoOutliers);
    assert_eq!((end.cluster, end.patience, end.budget), (0, 6, None));
    assert_eq!(end.generations_left, 93);
    assert_eq!(end.episodes_left, None);
}

#[test]
fn a_spent_generation_budget_leaves_nothing_and_says_which_budget() {
    let cfg = RunConfig {
        patience: Patience::Fixed(10),
        ..base(60)
    };
    let r = run(cfg, &Targets(vec![0.0, 3.0, 6.0, 9.0]));
    let end = r.end().unwrap();
    assert_eq!(end.stop, StopReason::Budget);
    assert_eq!(end.budget, Some(Budget::Generations));
    assert_eq!(end.generations_left, 0);
    assert_eq!(end.cluster, r.clusters().len() - 1);
    assert_eq!(end.patience, 10);
}

#[test]
fn a_spent_episode_budget_is_told_apart_from_the_generation_budget() {
    let cfg = RunConfig {
        max_evaluations: Some(200),
        ..base(1000)
    };
    let r = run(cfg, &Targets(vec![0.0, 0.0, 0.0, 0.0]));
    let end = r.end().unwrap();
    assert_eq!(end.stop, StopReason::Budget);
    assert_eq!(end.budget, Some(Budget::Episodes));
    assert_eq!(end.episodes_left, Some(0));
    assert_eq!(end.generations_left, 1000 - r.generation());
    assert!(end.generations_left > 900);
}

#[test]
fn a_later_cluster_reports_the_patience_of_its_own_start() {
    // Nothing ever improves, and the fourth morphology always scores far below the rest: the
    // first cluster stagnates, branches it off, stagnates again and ends; the fourth's own
    // cluster starts later, with ⌈0.06 × the generations left then⌉, and ends the run.
    let r = run(base(1000), &FlatButLast);
    let clusters = r.clusters();
    assert_eq!(clusters.len(), 2, "{clusters:?}");
    assert_eq!(clusters[1].cells, [3]);
    let end = r.end().unwrap();
    let started = clusters[0].generations;
    assert!(started > 60, "the first cluster ended at {started}");
    assert_eq!(end.stop, StopReason::NoOutliers);
    assert_eq!(end.cluster, 1);
    assert_eq!(
        end.patience,
        (0.06 * (1000 - started) as f64).ceil() as usize
    );
    assert_ne!(
        end.patience, 60,
        "the first cluster's patience, not the last one's"
    );
    assert_eq!(end.generations_left, 1000 - r.generation());
}

/// Every episode scores 1, but on the fourth morphology −100.
struct FlatButLast;

impl Evaluate for FlatButLast {
    fn evaluate(&self, jobs: &[Job<'_>]) -> Vec<f64> {
        jobs.iter()
            .map(|j| if j.cell == 3 { -100.0 } else { 1.0 })
            .collect()
    }
}

#[test]
fn patience_is_at_least_one_generation() {
    assert_eq!(Patience::RemainingBudget(0.06).generations(5000), 300);
    assert_eq!(Patience::RemainingBudget(0.06).generations(1), 1);
    assert_eq!(Patience::RemainingBudget(0.06).generations(0), 1);
    assert_eq!(Patience::Fixed(0).generations(10), 1);
    assert_eq!(Patience::Fixed(7).generations(10), 7);
}
