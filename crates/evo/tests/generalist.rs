//! The generalist algorithm and the baseline on synthetic morphologies: a morphology m is a
//! target point c_m and the reward of x on m is −‖x − c_m‖².
use evo::{
    split_mask, Algo, BranchGate, Evaluate, Evolution, Job, Patience, ReplaceRule, RunConfig,
    SingleStagnation, SplitRule, StopReason,
};

struct Targets(Vec<Vec<f64>>);

impl Evaluate for Targets {
    fn evaluate(&self, jobs: &[Job<'_>]) -> Vec<f64> {
        jobs.iter()
            .map(|j| {
                -j.params
                    .iter()
                    .zip(&self.0[j.cell])
                    .map(|(x, c)| (x - c) * (x - c))
                    .sum::<f64>()
            })
            .collect()
    }
}

/// A flat landscape: every episode scores 1, so nothing improves after generation 1.
struct Flat;

impl Evaluate for Flat {
    fn evaluate(&self, jobs: &[Job<'_>]) -> Vec<f64> {
        vec![1.0; jobs.len()]
    }
}

fn square(k: usize) -> Vec<(usize, usize)> {
    (0..k).flat_map(|i| (0..k).map(move |j| (i, j))).collect()
}

const DIM: usize = 5;

fn config(generations: usize, threshold: f64) -> RunConfig {
    RunConfig {
        patience: Patience::Fixed(1000),
        generations,
        threshold,
        stdev_init: 0.5,
        seed: 7,
        ..RunConfig::default()
    }
}

fn run_to_end(run: &mut Evolution, eval: &impl Evaluate) -> Vec<evo::GenerationRecord> {
    let mut out = Vec::new();
    while let Some(r) = run.step(eval).unwrap() {
        out.push(r);
    }
    out
}

#[test]
fn generalist_counts_lambda_plus_set_size_per_generation() {
    let eval = Targets(vec![vec![0.0; DIM]; 4]);
    let mut run = Evolution::new(config(6, f64::INFINITY), DIM, square(2)).unwrap();
    let lambda = run.popsize() as u64;
    let recs = run_to_end(&mut run, &eval);
    assert_eq!(recs.len(), 6);
    for (g, r) in recs.iter().enumerate() {
        assert_eq!(r.evaluations, (g as u64 + 1) * (lambda + 4));
    }
    // Set size 1: the population only.
    let eval1 = Targets(vec![vec![0.0; DIM]]);
    let mut run = Evolution::new(config(6, f64::INFINITY), DIM, square(1)).unwrap();
    let recs = run_to_end(&mut run, &eval1);
    assert_eq!(recs.last().unwrap().evaluations, 6 * lambda);
}

#[test]
fn incremental_schedule_cycles_through_the_set() {
    let eval = Targets(vec![vec![0.0; DIM]; 4]);
    let mut run = Evolution::new(config(9, f64::INFINITY), DIM, square(2)).unwrap();
    let recs = run_to_end(&mut run, &eval);
    let morphs: Vec<usize> = recs.iter().map(|r| r.cell.unwrap()).collect();
    assert_eq!(morphs, [0, 1, 2, 3, 0, 1, 2, 3, 0]);
}

#[test]
fn a_cluster_stops_at_the_threshold_and_owns_the_whole_set() {
    let eval = Targets(vec![vec![0.1; DIM]; 4]);
    let mut run = Evolution::new(config(400, -0.05), DIM, square(2)).unwrap();
    let recs = run_to_end(&mut run, &eval);
    assert!(run.is_done());
    assert!(
        recs.len() < 400,
        "threshold not reached in {} generations",
        recs.len()
    );
    let c = &run.clusters()[0];
    assert_eq!(run.clusters().len(), 1);
    assert_eq!(c.stop, StopReason::Threshold);
    assert_eq!(c.cells, [0, 1, 2, 3]);
    assert!(c.generalist_mean >= -0.05);
    // The generalist never gets worse.
    for w in recs.windows(2) {
        assert!(w[1].generalist.mean >= w[0].generalist.mean);
    }
}

#[test]
fn an_outlier_morphology_branches_into_its_own_cluster() {
    // Three morphologies agree, the fourth wants a far-away controller.
    let mut targets = vec![vec![0.0; DIM]; 4];
    targets[3] = vec![4.0; DIM];
    let eval = Targets(targets);
    let cfg = RunConfig {
        patience: Patience::Fixed(15),
        ..config(3000, -1e-3)
    };
    let mut run = Evolution::new(cfg, DIM, square(2)).unwrap();
    let recs = run_to_end(&mut run, &eval);
    let clusters = run.clusters();
    assert!(clusters.len() >= 2, "no branching: {clusters:?}");
    assert_eq!(clusters[0].cells, [0, 1, 2]);
    assert!(clusters.iter().skip(1).any(|c| c.cells.contains(&3)));
    // Ownership partitions the learning set.
    let mut owned: Vec<usize> = clusters.iter().flat_map(|c| c.cells.clone()).collect();
    owned.extend(run.unassigned());
    owned.sort_unstable();
    assert_eq!(owned, [0, 1, 2, 3]);
    // The budget is shared: the clusters' generations add up to the run's.
    assert_eq!(
        clusters.iter().map(|c| c.generations).sum::<usize>(),
        recs.len()
    );
    assert_eq!(
        clusters.iter().map(|c| c.evaluations).sum::<u64>(),
        run.evaluations()
    );
    // Records name the cluster they belong to, in order.
    assert!(recs.windows(2).all(|w| w[1].cluster >= w[0].cluster));
    assert_eq!(recs.last().unwrap().cluster, clusters.len() - 1);
}

#[test]
fn the_budget_is_shared_across_clusters_and_can_run_out() {
    let targets: Vec<Vec<f64>> = (0..4).map(|m| vec![3.0 * m as f64; DIM]).collect();
    let eval = Targets(targets);
    let cfg = RunConfig {
        patience: Patience::Fixed(10),
        ..config(60, f64::INFINITY)
    };
    let mut run = Evolution::new(cfg, DIM, square(2)).unwrap();
    let recs = run_to_end(&mut run, &eval);
    assert_eq!(recs.len(), 60);
    assert_eq!(run.generation(), 60);
    let last = run.clusters().last().unwrap();
    assert_eq!(last.stop, StopReason::Budget);
    assert_eq!(
        run.clusters().iter().map(|c| c.generations).sum::<usize>(),
        60
    );
}

#[test]
fn patience_defaults_to_six_percent_of_the_remaining_budget() {
    // With a flat landscape nothing improves after generation 1, so the first split check
    // comes after ⌈0.06 · 100⌉ = 6 generations; all rewards are equal, nothing is an outlier,
    // and the cluster ends right there.
    let cfg = RunConfig {
        patience: Patience::default(),
        ..config(100, f64::INFINITY)
    };
    let mut run = Evolution::new(cfg, DIM, square(2)).unwrap();
    let recs = run_to_end(&mut run, &Flat);
    assert_eq!(recs.len(), 7);
    assert_eq!(run.clusters()[0].stop, StopReason::NoOutliers);
    assert_eq!(run.clusters()[0].cells, [0, 1, 2, 3]);
}

#[test]
fn a_cluster_of_one_morphology_ends_on_stagnation_unless_asked_to_run_on() {
    // A flat landscape: the training reward never improves after generation 1. The paper's
    // rule (σ = 0, no outlier) ends the cluster after h = 6 stagnant generations; the reference
    // code's skips the test for a set of one and runs the whole budget.
    let cfg = RunConfig {
        patience: Patience::Fixed(6),
        ..config(100, f64::INFINITY)
    };
    let mut paper = Evolution::new(cfg.clone(), DIM, square(1)).unwrap();
    let lambda = paper.popsize() as u64;
    let recs = run_to_end(&mut paper, &Flat);
    assert_eq!(recs.len(), 7);
    assert_eq!(paper.clusters().len(), 1);
    assert_eq!(paper.clusters()[0].stop, StopReason::NoOutliers);
    assert_eq!(
        paper.evaluations(),
        7 * lambda,
        "no extra episode at the test"
    );
    let mut reference = Evolution::new(
        RunConfig {
            single_stagnation: SingleStagnation::Continue,
            ..cfg
        },
        DIM,
        square(1),
    )
    .unwrap();
    let recs = run_to_end(&mut reference, &Flat);
    assert_eq!(recs.len(), 100);
    assert_eq!(reference.clusters()[0].stop, StopReason::Budget);
}

#[test]
fn split_rules_differ_exactly_at_the_boundary() {
    // mean 2, std 1: the limit is 1.
    let scores = [1.0, 3.0];
    assert_eq!(
        split_mask(&scores, 2.0, 1.0, SplitRule::Strict),
        [false, true]
    );
    assert_eq!(
        split_mask(&scores, 2.0, 1.0, SplitRule::NonStrict),
        [true, true]
    );
    let scores = [0.0, 2.0, 2.5];
    assert_eq!(
        split_mask(&scores, 1.5, 1.0, SplitRule::Strict),
        [false, true, true]
    );
}

#[test]
fn baseline_scores_every_individual_on_every_morphology() {
    let eval = Targets(vec![vec![0.2; DIM]; 9]);
    let cfg = RunConfig {
        algo: Algo::Baseline,
        ..config(5, f64::INFINITY)
    };
    let mut run = Evolution::new(cfg, DIM, square(3)).unwrap();
    let lambda = run.popsize() as u64;
    let recs = run_to_end(&mut run, &eval);
    assert_eq!(recs.last().unwrap().evaluations, 5 * lambda * 9);
    assert!(recs.iter().all(|r| r.cell.is_none() && r.cluster == 0));
    assert_eq!(run.clusters().len(), 1);
    assert_eq!(run.clusters()[0].cells.len(), 9);
}

/// [`Targets`], counting the calls and their sizes.
struct Counted(Targets, std::cell::RefCell<Vec<usize>>);

impl Evaluate for Counted {
    fn evaluate(&self, jobs: &[Job<'_>]) -> Vec<f64> {
        self.1.borrow_mut().push(jobs.len());
        self.0.evaluate(jobs)
    }
}

#[test]
fn a_generations_scoring_and_the_next_population_run_in_one_call_unless_it_may_branch() {
    let eval = Counted(Targets(vec![vec![0.0; DIM]; 4]), Default::default());
    let mut run = Evolution::new(config(6, f64::INFINITY), DIM, square(2)).unwrap();
    let lambda = run.popsize();
    let recs = run_to_end(&mut run, &eval);
    // The first population alone, then each scoring with the next population, then the last
    // scoring alone (the budget ends there): one wait a generation instead of two.
    let mut want = vec![lambda];
    want.extend([4 + lambda; 5]);
    want.push(4);
    assert_eq!(*eval.1.borrow(), want);
    // Evaluations are counted as the generations use them.
    for (g, r) in recs.iter().enumerate() {
        assert_eq!(r.evaluations, (g as u64 + 1) * (lambda as u64 + 4));
    }
    // Where the patience has run out a split may follow the scoring: it runs alone. On a
    // flat landscape nothing improves after generation 1: with a patience of 2, generation 3
    // may branch (and ends the cluster: no outliers).
    struct CountedFlat(std::cell::RefCell<Vec<usize>>);
    impl Evaluate for CountedFlat {
        fn evaluate(&self, jobs: &[Job<'_>]) -> Vec<f64> {
            self.0.borrow_mut().push(jobs.len());
            Flat.evaluate(jobs)
        }
    }
    let eval = CountedFlat(Default::default());
    let cfg = RunConfig {
        patience: Patience::Fixed(2),
        ..config(6, f64::INFINITY)
    };
    let mut run = Evolution::new(cfg, DIM, square(2)).unwrap();
    let recs = run_to_end(&mut run, &eval);
    assert_eq!(recs.len(), 3);
    assert_eq!(*eval.0.borrow(), [lambda, 4 + lambda, 4 + lambda, 4]);
}

#[test]
fn a_resumed_run_continues_exactly() {
    let mut targets = vec![vec![0.0; DIM]; 4];
    targets[3] = vec![4.0; DIM];
    let eval = Targets(targets);
    let cfg = RunConfig {
        patience: Patience::Fixed(10),
        ..config(120, -1e-3)
    };
    let mut whole = Evolution::new(cfg.clone(), DIM, square(2)).unwrap();
    let all = run_to_end(&mut whole, &eval);

    // Stop after every generation count, including the ones where a cluster starts or splits.
    for stop in [1, 9, 10, 11, 12, 37, 60] {
        let mut first = Evolution::new(cfg.clone(), DIM, square(2)).unwrap();
        let mut part: Vec<_> = (0..stop)
            .map_while(|_| first.step(&eval).unwrap())
            .collect();
        let saved = serde_json::to_string(first.state()).unwrap();
        drop(first);
        let state = serde_json::from_str(&saved).unwrap();
        let mut resumed = Evolution::from_state(cfg.clone(), DIM, square(2), state).unwrap();
        part.extend(run_to_end(&mut resumed, &eval));
        assert_eq!(part, all, "stopped after {stop}");
        assert_eq!(resumed.clusters(), whole.clusters());
    }
}

#[test]
fn a_tampered_state_is_an_error_not_a_panic() {
    let eval = Targets(vec![vec![0.0; DIM]; 4]);
    let cfg = config(30, f64::INFINITY);
    let mut run = Evolution::new(cfg.clone(), DIM, square(2)).unwrap();
    for _ in 0..3 {
        run.step(&eval).unwrap();
    }
    let saved: serde_json::Value = serde_json::to_value(run.state()).unwrap();
    let load = |v: &serde_json::Value, cells: Vec<(usize, usize)>, dim: usize| {
        let state = serde_json::from_value(v.clone()).map_err(|e| e.to_string())?;
        Evolution::from_state(cfg.clone(), dim, cells, state).map_err(|e| e.to_string())
    };
    assert!(load(&saved, square(2), DIM).is_ok());
    let mut bad = saved.clone();
    bad["current"]["members"][0] = 99.into();
    let e = load(&bad, square(2), DIM).unwrap_err();
    assert!(e.contains("cell 99"), "{e}");
    let mut dup = saved.clone();
    dup["current"]["members"][1] = 0.into();
    assert!(load(&dup, square(2), DIM).is_err());
    // Another learning set or network than the one the state was made for.
    assert!(load(&saved, square(3), DIM).is_err());
    assert!(load(&saved, square(2), DIM + 1).is_err());
    // A state of a run with another population (here 30) under a configuration that leaves
    // the population at its default (issue 19, row 14).
    let big = RunConfig {
        popsize: Some(30),
        ..cfg.clone()
    };
    let mut other = Evolution::new(big, DIM, square(2)).unwrap();
    other.step(&eval).unwrap();
    let foreign = serde_json::to_value(other.state()).unwrap();
    let e = load(&foreign, square(2), DIM).unwrap_err();
    assert!(e.contains("population is 30"), "{e}");
}

#[test]
fn bad_configurations_are_errors() {
    assert!(Evolution::new(config(10, 0.0), DIM, Vec::new()).is_err());
    assert!(Evolution::new(config(0, 0.0), DIM, square(1)).is_err());
    let bad_sigma = RunConfig {
        stdev_init: -1.0,
        ..config(10, 0.0)
    };
    assert!(Evolution::new(bad_sigma, DIM, square(1)).is_err());
}

/// Morphology 3 "goes unstable" (scores −∞) for every controller; the others are the usual
/// targets.
struct Unstable(Targets);

impl Evaluate for Unstable {
    fn evaluate(&self, jobs: &[Job<'_>]) -> Vec<f64> {
        let mut r = self.0.evaluate(jobs);
        for (v, j) in r.iter_mut().zip(jobs) {
            if j.cell == 3 {
                *v = f64::NEG_INFINITY;
            }
        }
        r
    }
}

#[test]
fn unstable_morphologies_never_outrank_stable_ones_and_become_outliers() {
    let eval = Unstable(Targets(vec![vec![0.0; DIM]; 4]));
    let cfg = RunConfig {
        patience: Patience::Fixed(4),
        ..config(60, -1e-3)
    };
    let mut run = Evolution::new(cfg, DIM, square(2)).unwrap();
    let recs = run_to_end(&mut run, &eval);
    assert!(recs
        .iter()
        .all(|r| r.pop.best.is_finite() || r.cell == Some(3)));
    // The first cluster keeps the three stable cells; the unstable one is split off.
    let clusters = run.clusters();
    assert_eq!(clusters[0].cells, [0, 1, 2], "{clusters:?}");
    assert!(clusters[0].generalist_mean.is_finite());
    // The split-off cell is not dropped: it gets a cluster of its own while budget is left.
    // Nothing finite is ever scored there, so its generalist's mean stays −∞ (reported as is,
    // no finite stand-in), no generation counts as an improvement and the cluster ends on
    // stagnation after exactly h = 4 generations. Every cell is then owned: the run ends
    // well before its budget of 60.
    assert_eq!(clusters.len(), 2, "{clusters:?}");
    let lone = &clusters[1];
    assert_eq!(lone.cells, [3]);
    assert_eq!(lone.generalist_mean, f64::NEG_INFINITY);
    assert_eq!((lone.stop, lone.generations), (StopReason::NoOutliers, 4));
    assert!(run.unassigned().is_empty());
    assert!(run.is_done());
    assert_eq!(recs.len(), clusters[0].generations + 4);
    assert!(recs
        .iter()
        .filter(|r| r.cluster == 1)
        .all(|r| r.cell == Some(3) && r.pop.best == f64::NEG_INFINITY));
    // The split statistics ignore the −∞: a finite mask for the finite scores.
    let mask = split_mask(
        &[1.0, 2.0, f64::NEG_INFINITY, 3.0],
        f64::NEG_INFINITY,
        f64::NAN,
        SplitRule::Strict,
    );
    assert_eq!(mask, [false, true, false, true]);
}

/// A saturated landscape: every episode scores the maximum, 1001 (CartPole's full episode).
struct Saturated;

impl Evaluate for Saturated {
    fn evaluate(&self, jobs: &[Job<'_>]) -> Vec<f64> {
        vec![1001.0; jobs.len()]
    }
}

#[test]
fn at_the_maximum_only_the_non_strict_tie_rule_replaces_the_kept_controller() {
    for algo in [Algo::Generalist, Algo::Baseline] {
        let kept = |replace: ReplaceRule| {
            let cfg = RunConfig {
                algo,
                replace,
                stop_at_threshold: false,
                ..config(5, 800.0)
            };
            let mut run = Evolution::new(cfg, DIM, square(2)).unwrap();
            let mut first = None;
            while run.step(&Saturated).unwrap().is_some() {
                // The population best of generation 1 (the first candidate: ties go to it).
                first.get_or_insert_with(|| run.current().unwrap().params.unwrap().to_vec());
            }
            (first.unwrap(), run.clusters()[0].params.clone())
        };
        let (first, strict) = kept(ReplaceRule::Better);
        assert_eq!(
            strict, first,
            "{algo:?}: nothing beats 1001, generation 1's stays"
        );
        let (first, tie) = kept(ReplaceRule::BetterOrEqual);
        assert_ne!(tie, first, "{algo:?}: an equal mean replaces it");
    }
}

#[test]
fn a_saturated_cluster_branches_only_when_the_gate_is_open() {
    let end = |branch_gate: BranchGate| {
        let cfg = RunConfig {
            branch_gate,
            stop_at_threshold: false,
            patience: Patience::Fixed(3),
            ..config(40, 800.0)
        };
        let mut run = Evolution::new(cfg, DIM, square(2)).unwrap();
        let recs = run_to_end(&mut run, &Saturated);
        (recs.len(), run.clusters()[0].stop)
    };
    // Below the threshold only: at 1001 ≥ 800 the cluster never branches and runs to the end.
    assert_eq!(end(BranchGate::BelowThreshold), (40, StopReason::Budget));
    // Always: the stagnation test runs; every score equal, nothing is an outlier, it ends
    // three generations after generation 1's best.
    assert_eq!(end(BranchGate::Always), (4, StopReason::NoOutliers));
}
