//! Runs of fixed seeds write the same controllers, ensembles, per-generation logs and
//! evaluation scores as they did before the library restructuring (issue 8): the fixtures in
//! `tests/fixtures/golden/` were recorded with that build (`extract.py` says how), and every
//! number must match bit for bit. The branching fixtures were recorded before a cluster of
//! one morphology stopped on stagnation, so they run with `--single-stagnation continue` (the
//! reference code's behaviour, which they pin).
use std::path::Path;

use serde_json::Value;

mod common;

use common::generalist;

fn fixture(name: &str) -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/golden")
        .join(format!("{name}.json"));
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Run the fixture's command (plus `extra` flags) and compare everything it recorded.
fn check(name: &str, extra: &[&str], eval_sets: &[&str]) {
    let fx = fixture(name);
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let mut args: Vec<String> = fx["args"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_str().unwrap().to_string())
        .collect();
    args.extend(extra.iter().map(|s| s.to_string()));
    args.extend(["--out".into(), run.display().to_string(), "-q".into()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    generalist(&args).unwrap();

    let ensemble = runfmt::ClustersFile::read_ensemble(&run).unwrap();
    let want = fx["clusters"].as_array().unwrap();
    assert_eq!(
        ensemble.clusters.clusters.len(),
        want.len(),
        "{name}: clusters"
    );
    for ((c, ctrl), w) in ensemble
        .clusters
        .clusters
        .iter()
        .zip(&ensemble.controllers)
        .zip(want)
    {
        let cells: Vec<(usize, usize)> = serde_json::from_value(w["morphologies"].clone()).unwrap();
        assert_eq!(c.cells, cells, "{name}: cells of cluster {}", c.cluster);
        assert_eq!(c.generations as u64, w["generations"].as_u64().unwrap());
        assert_eq!(c.evaluations, w["evaluations"].as_u64().unwrap());
        assert_eq!(
            c.generalist_mean.to_bits(),
            f(&w["generalist_mean"]).to_bits(),
            "{name}: generalist mean of cluster {}",
            c.cluster
        );
        assert_eq!(c.stop.map(|s| s.name()), w["stop"].as_str());
        let params: Vec<f64> = serde_json::from_value(w["params"].clone()).unwrap();
        assert_eq!(ctrl.params.len(), params.len());
        for (k, (a, b)) in ctrl.params.iter().zip(&params).enumerate() {
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "{name}: cluster {} weight {k}",
                c.cluster
            );
        }
        assert!(!ctrl.provisional);
    }
    let unassigned: Vec<(usize, usize)> = serde_json::from_value(fx["unassigned"].clone()).unwrap();
    assert_eq!(ensemble.clusters.unassigned, unassigned);

    let task = runfmt::Manifest::<runfmt::ConfigDoc>::read(&run)
        .unwrap()
        .task;
    let rows = runfmt::read_generations(&run, task).unwrap();
    let want = fx["generations"].as_array().unwrap();
    assert_eq!(rows.len(), want.len(), "{name}: generations");
    for (r, w) in rows.iter().zip(want) {
        let w = w.as_array().unwrap();
        let idx = |v: &Value| v.as_str().unwrap().parse::<usize>().ok();
        assert_eq!(r.generation.to_string(), w[0].as_str().unwrap());
        assert_eq!(r.cluster.to_string(), w[1].as_str().unwrap());
        assert_eq!(
            (r.i, r.j),
            (idx(&w[2]), idx(&w[3])),
            "{name}: cell of {}",
            r.generation
        );
        let got = [
            r.pop_best,
            r.pop_mean,
            r.pop_median,
            r.pop_worst,
            r.generalist_mean,
            r.generalist_std,
            r.generalist_best,
            r.generalist_worst,
        ];
        for (k, (a, b)) in got.iter().zip(&w[4..12]).enumerate() {
            assert_eq!(
                a.to_bits(),
                f(b).to_bits(),
                "{name}: generation {} column {k}",
                r.generation
            );
        }
        assert_eq!(r.evaluations, w[12].as_u64().unwrap());
    }

    if eval_sets.is_empty() {
        return;
    }
    let sets = eval_sets.join(",");
    // The fixtures were recorded when the ensemble's nearest body was found in grid indices.
    generalist(&[
        "evaluate",
        run.to_str().unwrap(),
        "--set",
        &sets,
        "--nearest",
        "grid",
        "-q",
    ])
    .unwrap();
    let task = runfmt::Manifest::<runfmt::ConfigDoc>::read(&run)
        .unwrap()
        .task;
    for set in eval_sets {
        let rows: Vec<runfmt::ScoreRow> =
            runfmt::read_set_csv(&run.join(format!("eval/{set}-scores.csv")), task).unwrap();
        let want = fx["eval"][*set].as_array().unwrap();
        assert_eq!(rows.len(), want.len(), "{name}: {set}");
        for (r, w) in rows.iter().zip(want) {
            let w = w.as_array().unwrap();
            assert_eq!(
                (r.i as u64, r.j as u64),
                (w[0].as_u64().unwrap(), w[1].as_u64().unwrap())
            );
            for (a, b) in [r.first, r.nearest, r.best].iter().zip(&w[2..5]) {
                assert_eq!(
                    a.to_bits(),
                    f(b).to_bits(),
                    "{name}: {set} ({}, {})",
                    r.i,
                    r.j
                );
            }
        }
    }
}

#[test]
fn cartpole_incremental_to_the_threshold() {
    check(
        "cartpole-16",
        &["--threads", "2"],
        &["default", "local", "global"],
    );
}

#[test]
fn cartpole_baseline() {
    check("cartpole-9-baseline", &["--threads", "1"], &[]);
}

#[test]
fn cartpole_walk1_branching() {
    check(
        "cartpole-16-walk1",
        &["--threads", "2", "--single-stagnation", "continue"],
        &[],
    );
}

#[test]
fn walker2d_branching() {
    check(
        "walker2d-4-branching",
        &["--threads", "2", "--single-stagnation", "continue"],
        &["default", "local"],
    );
}

#[test]
fn biped_branching_on_box2d_2_4_1() {
    check(
        "biped-4-branching-box2d241",
        &[
            "--threads",
            "2",
            "--box2d",
            "debian",
            "--single-stagnation",
            "continue",
        ],
        &[],
    );
}
