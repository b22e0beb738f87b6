//! End-to-end on the simulated tasks: short runs of Biped (Box2D), Ant and Walker2d (MuJoCo)
//! give identical results with one and two threads, evaluate, and roll out.
use std::fs;
use std::path::Path;

use morph::{Morphology, Task};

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
    let manifest: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dirs[0].join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["config"]["n_step"], 150);
    assert_ne!(manifest["versions"]["mujoco"], "unknown");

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
    let morph = match task {
        "biped" => "10,40",
        "ant" => "0.5,0.9",
        _ => "0.3,0.4",
    };
    generalist(&[
        "rollout",
        "--task",
        task,
        "--morph",
        morph,
        "--controller",
        controller.to_str().unwrap(),
        "--max-steps",
        "50",
        "--trace",
        trace.to_str().unwrap(),
    ])
    .unwrap();
    let text = fs::read_to_string(&trace).unwrap();
    let [ni, _, no] = task.parse::<Task>().unwrap().network();
    let header = text.lines().next().unwrap();
    assert_eq!(header.split(',').count(), 3 + ni + no, "{task}: {header}");
    assert!(text.lines().count() > 1);
}

#[test]
fn biped_is_thread_count_independent() {
    same_with_one_and_two_threads("biped");
}

#[test]
fn ant_is_thread_count_independent() {
    same_with_one_and_two_threads("ant");
}

#[test]
fn walker2d_is_thread_count_independent() {
    same_with_one_and_two_threads("walker2d");
}

#[test]
fn model_prints_the_generated_mjcf() {
    let xml = generalist_cli::model_xml(Task::Ant, Morphology::new(0.5, 0.9)).unwrap();
    assert!(xml.contains("<mujoco"));
    assert!(xml.contains("0.5 0.5 0"), "upper leg extent missing");
    assert!(xml.contains("0.9 0.9 0"), "lower leg extent missing");
    let w = generalist_cli::model_xml(Task::Walker2d, Morphology::new(0.3, 0.4)).unwrap();
    assert!(w.contains("walker") || w.contains("torso"));
    let err = generalist_cli::model_xml(Task::CartPole, Morphology::new(0.1, 0.5)).unwrap_err();
    assert!(format!("{err}").contains("not a MuJoCo task"));
    assert!(generalist_cli::model_xml(Task::Ant, Morphology::new(-0.5, 0.9)).is_err());
}
