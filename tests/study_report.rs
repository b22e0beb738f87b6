//! End-to-end: real CartPole runs → `generalist evaluate` → `generalist report`, and the report
//! carries every figure with its panels and labels.
use std::fs;
use std::path::Path;

mod common;

use common::generalist;

fn evolve_and_score(dir: &Path, size: &str, algo: &str, seed: &str) {
    let d = dir.to_str().unwrap();
    generalist(&[
        "evolve",
        "--task",
        "cartpole",
        "--set-size",
        size,
        "--algo",
        algo,
        "--seed",
        seed,
        "--generations",
        "60",
        "--out",
        d,
        "-q",
    ])
    .unwrap();
    generalist(&["evaluate", d, "--set", "default,local,global", "-q"]).unwrap();
}

#[test]
fn a_small_study_gives_the_papers_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("study");
    for size in ["1", "4"] {
        for seed in ["1", "2", "3"] {
            evolve_and_score(
                &root.join(format!("size-{size}/generalist-incremental/run-{seed}")),
                size,
                "generalist",
                seed,
            );
        }
    }
    for seed in ["1", "2"] {
        evolve_and_score(
            &root.join(format!("size-4/baseline-incremental/run-{seed}")),
            "4",
            "baseline",
            seed,
        );
    }
    let out = tmp.path().join("report");
    generalist(&[
        "report",
        root.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap();

    let md = fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "cartpole",
        "Score: `nearest`",
        "Pairwise tests between set sizes",
        "Baseline vs proposed",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle:?}");
    }
    for fig in ["sets", "heatmaps", "trends", "baseline"] {
        for ext in ["png", "svg"] {
            let p = out.join(format!("cartpole-{fig}.{ext}"));
            let len = fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
            assert!(len > 1000, "{} missing or empty", p.display());
        }
    }
    let sets = fs::read_to_string(out.join("cartpole-sets.svg")).unwrap();
    for label in [
        "(a) default",
        "(b) local",
        "(c) global",
        "(d) handled well",
        "learning set size",
        "fitness",
    ] {
        assert!(sets.contains(label), "sets figure lacks {label:?}");
    }
    let heat = fs::read_to_string(out.join("cartpole-heatmaps.svg")).unwrap();
    for label in ["(e)", "(f)", "pole mass", "pole half-length"] {
        assert!(heat.contains(label), "heatmaps lack {label:?}");
    }
    let png = fs::read(out.join("cartpole-sets.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}
