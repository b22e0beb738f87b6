//! End-to-end: real CartPole runs → `generalist evaluate` → `generalist report`: the report
//! finds the paper's comparisons from the runs' configurations (set sizes, baseline vs
//! proposed at equal evaluations, schedules at a fixed budget), never pools runs of different
//! configurations, and writes every figure with its data and the tidy tables;
//! `report --compare` sets two run sets side by side; `study plan --variant` fixes its flags.
use std::fs;
use std::path::Path;

mod common;

use common::generalist;

fn evolve_and_score(dir: &Path, flags: &[&str], seed: &str) {
    let d = dir.to_str().unwrap();
    let mut args = vec![
        "evolve", "--task", "cartpole", "--seed", seed, "--out", d, "-q",
    ];
    args.extend_from_slice(flags);
    generalist(&args).unwrap();
    generalist(&["evaluate", d, "--set", "default,local,global", "-q"]).unwrap();
}

#[test]
fn a_small_study_gives_the_papers_comparisons() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("study");
    for size in ["1", "4"] {
        for seed in ["1", "2", "3"] {
            evolve_and_score(
                &root.join(format!("size-{size}/generalist-incremental/run-{seed}")),
                &["--set-size", size, "--generations", "60"],
                seed,
            );
        }
    }
    // Equal evaluations: 2 baseline generations' worth (λ·|M|·2 = 18·4·2) for both.
    for algo in ["generalist", "baseline"] {
        for seed in ["1", "2"] {
            evolve_and_score(
                &root.join(format!("compare-evaluations/{algo}/run-{seed}")),
                &[
                    "--set-size",
                    "4",
                    "--algo",
                    algo,
                    "--max-evaluations",
                    "144",
                    "--no-threshold-stop",
                ],
                seed,
            );
        }
    }
    // A baseline that stops at the threshold: the old, unequal comparison. It must be left out.
    evolve_and_score(
        &root.join("baseline-threshold/run-1"),
        &[
            "--set-size",
            "4",
            "--algo",
            "baseline",
            "--generations",
            "3",
        ],
        "1",
    );
    for schedule in ["incremental", "walk1"] {
        for seed in ["1", "2"] {
            evolve_and_score(
                &root.join(format!("compare-schedules/{schedule}/run-{seed}")),
                &[
                    "--set-size",
                    "4",
                    "--schedule",
                    schedule,
                    "--generations",
                    "12",
                    "--no-threshold-stop",
                ],
                seed,
            );
        }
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
        "from 15 finished run(s) in 7 configuration group(s)",
        "Score: `nearest`",
        "Handled well: reward ≥ 800 on the global set of 324 morphologies",
        "### Set sizes 1: G1, G2 (generalist, incremental schedule, threshold stop)",
        "| 1 | G1 | 3 |",
        "| 4 | G2 | 3 |",
        "### Baseline vs proposed at equal evaluations 1:",
        "`run.max_evaluations` = 144 = λ·|M|·B with λ = 18, |M| = 4, B = 2 baseline generations",
        "| baseline | G7 | 2 | 144 | 144.0 [144, 144] |",
        "### Training schedules at a fixed budget 1:",
        "|M| = 4, 12 generations each",
        "Ranking by median global fitness (best first):",
        "a baseline that stops at the threshold",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle:?}:\n{md}");
    }
    assert!(
        !md.contains("equal evaluations 2"),
        "the threshold-stopped baseline was paired:\n{md}"
    );
    // The gallery: the largest learning set's controller on its own bodies and an unseen one.
    assert!(md.contains("## Gallery") && md.contains("unseen"), "{md}");
    let gif = fs::read(out.join("gallery/cartpole-cluster-0.gif")).unwrap();
    assert!(gif.starts_with(b"GIF89a"));
    for fig in ["sets", "heatmaps", "trends", "baseline", "schedules"] {
        for ext in ["png", "svg", "csv"] {
            let p = out.join(format!("cartpole-{fig}.{ext}"));
            let len = fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
            assert!(len > 100, "{} missing or empty", p.display());
        }
    }
    let sets = fs::read_to_string(out.join("cartpole-sets.svg")).unwrap();
    for label in [
        "(a) default",
        "(b) local",
        "(c) global",
        "(d) reward ≥ 800",
        "handled well, of 324",
        "learning set size",
        "fitness",
    ] {
        assert!(sets.contains(label), "sets figure lacks {label:?}");
    }
    let heat = fs::read_to_string(out.join("cartpole-heatmaps.svg")).unwrap();
    for label in ["(e)", "(f)", "pole mass (kg)", "pole half-length (m)"] {
        assert!(heat.contains(label), "heatmaps lack {label:?}");
    }
    let runs = fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 1 + 15);
    let scores = fs::read_to_string(out.join("scores.csv")).unwrap();
    assert!(scores.starts_with("run,task,group,set,i,j,pole_mass_kg,pole_half_length_m,"));

    // Two run sets side by side: the schedule groups against each other.
    let cmp = tmp.path().join("cmp");
    generalist(&[
        "report",
        "--compare",
        root.join("compare-schedules/incremental").to_str().unwrap(),
        root.join("compare-schedules/walk1").to_str().unwrap(),
        "--out",
        cmp.to_str().unwrap(),
    ])
    .unwrap();
    let c = fs::read_to_string(cmp.join("compare.md")).unwrap();
    assert!(
        c.contains("- `run.schedule`: A incremental, B walk1"),
        "{c}"
    );
    assert!(c.contains("| global fitness | 2 | 2 |"), "{c}");
}

#[test]
fn the_paper_numbers_variant_plans_threshold_1000_and_the_paper_network() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("plan");
    generalist(&[
        "study",
        "plan",
        "cartpole",
        "--runs",
        "1",
        "--variant",
        "paper-numbers",
        "--out",
        dir.to_str().unwrap(),
    ])
    .unwrap();
    let plan: runfmt::StudyPlan<experiment::ExperimentConfig> =
        runfmt::StudyPlan::read(&dir).unwrap();
    assert_eq!(plan.runs.len(), 5 + 2 + 4);
    for r in &plan.runs {
        assert_eq!(r.config.run.threshold, 1000.0);
        assert_eq!(r.config.network, tasks::NetworkVariant::Paper);
    }
    let e = generalist(&[
        "study",
        "plan",
        "biped",
        "--variant",
        "paper-numbers",
        "--out",
        tmp.path().join("b").to_str().unwrap(),
    ])
    .unwrap_err();
    assert!(e.contains("cartpole only"), "{e}");
}
