//! End-to-end on every task of the registry: short runs give identical results with one and two
//! threads, evaluate, and roll out.
use std::fs;
use std::path::Path;

use morph::Morphology;
use registry::Task;

mod common;

use common::{generalist, generations_without_wall as without_wall};

/// Two generations on a 2×2 learning set with 150-step episodes, threads 1 and 2.
fn same_with_one_and_two_threads(task: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("short.json");
    fs::write(&cfg, r#"{"n_step": 150}"#).unwrap();
    let mut dirs = Vec::new();
    for threads in ["1", "2"] {
        let run = tmp.path().join(format!("t{threads}"));
        generalist(&[
            "evolve",
            "--task",
            task,
            "--config",
            cfg.to_str().unwrap(),
            "--set-size",
            "4",
            "--generations",
            "2",
            "--threshold",
            "1e9",
            "--seed",
            "4",
            "--threads",
            threads,
            "--out",
            run.to_str().unwrap(),
            "-q",
        ])
        .unwrap();
        dirs.push(run);
    }
    let rows = without_wall(&dirs[0]);
    assert_eq!(rows, without_wall(&dirs[1]), "{task}");
    assert_eq!(rows.lines().count(), 3, "{task}");
    let ctrl = |d: &Path| fs::read(d.join("controllers/cluster-0.json")).unwrap();
    assert_eq!(ctrl(&dirs[0]), ctrl(&dirs[1]), "{task}");
    let manifest = common::manifest(&dirs[0]);
    assert_eq!(manifest.config.n_step, 150);
    assert_ne!(manifest.versions.mujoco, "unknown");

    generalist(&[
        "evaluate",
        dirs[0].to_str().unwrap(),
        "--set",
        "default",
        "-q",
    ])
    .unwrap();
    let scores = fs::read_to_string(dirs[0].join("eval/default-scores.csv")).unwrap();
    let row = scores.lines().nth(1).unwrap();
    let reward: f64 = row.split(',').nth(6).unwrap().parse().unwrap();
    assert!(reward.is_finite(), "{task}: {row}");

    let trace = tmp.path().join("trace.csv");
    let controller = dirs[0].join("controllers/cluster-0.json");
    // An off-default body of the task's global grid, from the registry.
    let t: Task = task.parse().unwrap();
    let cell = morph::GridSpec::new(t, registry::GridPreset::Reference)
        .point(2, 3)
        .morph;
    let morph = format!("{},{}", cell[0], cell[1]);
    generalist(&[
        "rollout",
        "--task",
        task,
        "--morph",
        &morph,
        "--controller",
        controller.to_str().unwrap(),
        "--max-steps",
        "50",
        "--trace",
        trace.to_str().unwrap(),
    ])
    .unwrap();
    let text = fs::read_to_string(&trace).unwrap();
    let [ni, _, no] = t.info().network;
    let header = text.lines().next().unwrap();
    let [p1, p2] = t.info().default_body();
    let pose = tasks::TaskModel::build(t, Morphology::new(p1, p2), &Default::default())
        .unwrap()
        .make_env()
        .unwrap();
    let pose = tasks::Env::pose_columns(&pose).len();
    assert_eq!(
        header.split(',').count(),
        3 + ni + no + pose,
        "{task}: {header}"
    );
    assert!(text.lines().count() > 1);
}

#[test]
fn every_task_is_thread_count_independent() {
    // One after another (a new task is covered without a line of its own).
    for task in Task::all() {
        same_with_one_and_two_threads(task.name());
    }
}

#[test]
fn model_prints_the_generated_mjcf() {
    use experiment::rollout::describe;
    let xml = describe(registry::ANT, Morphology::new(0.5, 0.9)).unwrap();
    assert!(xml.contains("<mujoco"));
    assert!(xml.contains("0.5 0.5 0"), "upper leg extent missing");
    assert!(xml.contains("0.9 0.9 0"), "lower leg extent missing");
    let w = describe(registry::WALKER2D, Morphology::new(0.3, 0.4)).unwrap();
    assert!(w.contains("walker") || w.contains("torso"));
    let h = describe(registry::HOPPER, Morphology::new(0.6, 0.7)).unwrap();
    assert!(
        h.contains("fromto=\"0 0 0 0 0 -0.6\" name=\"thigh_geom\""),
        "{h}"
    );
    let err = describe(registry::CARTPOLE, Morphology::new(0.1, 0.5)).unwrap_err();
    assert!(format!("{err}").contains("has no model text"), "{err}");
    assert!(describe(registry::ANT, Morphology::new(-0.5, 0.9)).is_err());
    assert!(generalist(&["model", "--task", "ant", "--morph", "0.5,0.9"]).is_ok());
}

/// The generalist reward of the first and the last generation of a set-size-1 run (`extra`:
/// more evolve flags).
fn learning_curve(task: &str, generations: &str, n_step: usize, extra: &[&str]) -> (f64, f64) {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("cfg.json");
    fs::write(&cfg, format!(r#"{{"n_step": {n_step}}}"#)).unwrap();
    let run = tmp.path().join("run");
    generalist(
        &[
            "evolve",
            "--task",
            task,
            "--set-size",
            "1",
            "--generations",
            generations,
            "--seed",
            "1",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            run.to_str().unwrap(),
            "-q",
        ]
        .into_iter()
        .chain(extra.iter().copied())
        .collect::<Vec<_>>(),
    )
    .unwrap();
    let task = runfmt::Manifest::<runfmt::ConfigDoc>::read(&run)
        .unwrap()
        .task;
    let rows = runfmt::read_generations(&run, task).unwrap();
    (
        rows[0].generalist_mean,
        rows[rows.len() - 1].generalist_mean,
    )
}

#[test]
fn walker2d_learns_to_walk_forward_in_a_short_run() {
    // Seed 1 measured: −9.8 → 233.6 over 40 generations of 301-step episodes.
    let (first, last) = learning_curve("walker2d", "40", 300, &[]);
    assert!(last > first + 100.0, "{first} → {last}");
}

#[test]
fn biped_improves_in_a_short_run() {
    // Seed 1 measured (pybox2d Box2D 2.3): −3.8 → 5.1 over 40 generations of 301-step
    // episodes (Debian 2.4.1: 1.5 → 11.4).
    let (first, last) = learning_curve("biped", "40", 300, &[]);
    assert!(last > first + 5.0, "{first} → {last}");
}

/// Ant learns slowly (σ₀ = 0.01): 200 generations of full episodes take ~10 min on 2 cores,
/// so this runs only in the slow lane, `cargo xtask test --slow` (or by hand:
/// `cargo test --release --test simulated_tasks -- --ignored`).
#[test]
#[ignore = "slow (~10 min on 2 cores): cargo xtask test --slow runs it"]
fn ant_learns_over_two_hundred_generations() {
    // Its whole budget: with the default patience (⌈6 % of 200⌉ = 12) the one-body cluster
    // stagnates at generation 17 (reward 2.19) and the run ends there, as it should; this test
    // is about learning, so the patience is the budget.
    let (first, last) = learning_curve("ant", "200", 1000, &["--patience", "200"]);
    assert!(last > first + 300.0, "{first} → {last}");
}
