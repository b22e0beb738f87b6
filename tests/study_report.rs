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

/// `generalist report ROOT --out OUT`.
fn report(root: &Path, out: &Path) {
    generalist(&[
        "report",
        root.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap();
}

/// `evolve_and_score` for each of `seeds`, into `dir/run-SEED`.
fn evolve_group(dir: &Path, flags: &[&str], seeds: &[&str]) {
    for seed in seeds {
        evolve_and_score(&dir.join(format!("run-{seed}")), flags, seed);
    }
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
                    "--patience",
                    "100",
                ],
                seed,
            );
        }
    }
    let out = tmp.path().join("report");
    report(&root, &out);

    let md = fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "from 15 finished run(s) in 7 configuration group(s)",
        "Score: `nearest`",
        "Handled well: reward ≥ 800 on the global set of 324 morphologies",
        "### Set-size series: inc-1-g60, inc-4-g60 (generalist, incremental schedule, threshold stop)",
        "| 1 | inc-1-g60 | 3 |",
        "| 4 | inc-4-g60 | 3 |",
        "### Baseline vs proposed at equal evaluations: inc-4-e144 vs base-4-e144",
        "`run.max_evaluations` = 144 = λ·|M|·B with λ = 18, |M| = 4, B = 2 baseline generations",
        "| baseline | base-4-e144 | 2 | 144 | 144.0 [144, 144] |",
        "### Training schedules at a fixed budget: inc-4-g12-nostop, walk1-4-g12-nostop",
        "|M| = 4: every run ran all 12 generations",
        "Ranking by median global fitness (best first):",
        "a baseline without an evaluation budget (run.max_evaluations)",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle:?}:\n{md}");
    }
    assert!(
        !md.contains("equal evaluations 2") && !md.contains("base-4-g3 vs"),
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
    assert!(scores.starts_with("run,task,group,seed,set,i,j,pole_mass_kg,pole_half_length_m,"));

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

/// The rows of a CSV table (`runs.csv`), each by column name, as a researcher would read
/// them.
fn csv_rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    lines
        .map(|l| {
            head.iter()
                .cloned()
                .zip(l.split(',').map(str::to_string))
                .collect()
        })
        .collect()
}

#[test]
fn a_report_never_claims_equal_evaluations_or_a_fixed_budget_its_runs_contradict() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("runs");
    // The proposed method capped at 5 generations (5 · (18 + 4) = 110 episodes) against a
    // baseline that spends the whole 576-episode budget: one budget, unequal evaluations.
    // (The patience only for the generalist: the baseline never branches and refuses it.)
    for (algo, gens, patience) in [
        ("generalist", "5", &["--patience", "100"][..]),
        ("baseline", "100", &[][..]),
    ] {
        let mut flags = vec![
            "--set-size",
            "4",
            "--algo",
            algo,
            "--max-evaluations",
            "576",
            "--no-threshold-stop",
            "--generations",
            gens,
        ];
        flags.extend_from_slice(patience);
        evolve_group(&root.join(format!("pair/{algo}")), &flags, &["1", "2"]);
    }
    // Schedules with the threshold stop: the runs stop when they reach 800, long before 400
    // generations — not a fixed budget.
    for schedule in ["incremental", "random"] {
        evolve_group(
            &root.join(format!("schedules/{schedule}")),
            &[
                "--set-size",
                "4",
                "--schedule",
                schedule,
                "--generations",
                "400",
                "--patience",
                "30",
            ],
            &["1", "2"],
        );
    }
    let out = tmp.path().join("report");
    report(&root, &out);
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    let runs = csv_rows(&out.join("runs.csv"));
    let evals = |algo: &str| -> Vec<f64> {
        runs.iter()
            .filter(|r| r["algo"] == algo && r["max_evaluations"] == "576")
            .map(|r| r["evaluations"].parse().unwrap())
            .collect()
    };
    let (p, b) = (evals("generalist"), evals("baseline"));
    assert_eq!((p.len(), b.len()), (2, 2));
    assert!(
        p.iter().all(|&e| e < 576.0) && b.iter().all(|&e| e >= 576.0),
        "{p:?} {b:?}"
    );
    assert!(
        md.contains(
            "### Baseline vs proposed under one episode budget, not at equal evaluations: \
             inc-4-e576 vs base-4-e576"
        ),
        "{md}"
    );
    assert!(!md.contains("vs proposed at equal evaluations"), "{md}");
    assert!(
        md.contains(
            "**Not at equal evaluations**: 2 of 2 proposed runs ended before the budget (2 at \
             the generation cap `run.generations` = 5)"
        ),
        "{md}"
    );
    assert!(!md.contains("same budget"), "{md}");
    let gens: Vec<u64> = runs
        .iter()
        .filter(|r| r["max_evaluations"].is_empty())
        .map(|r| r["generations"].parse().unwrap())
        .collect();
    assert_eq!(gens.len(), 4);
    assert!(gens.iter().all(|&g| g < 400), "{gens:?}");
    assert!(
        md.contains("### Training schedules each to its own stop: inc-4-g400, random-4-g400"),
        "{md}"
    );
    assert!(md.contains("not a fixed budget: the runs ran"), "{md}");
    assert!(!md.contains("at a fixed budget"), "{md}");
    // The figure draws each run only as far as it went: no proposed point past its episodes.
    let fig = fs::read_to_string(out.join("cartpole-baseline.csv")).unwrap();
    let last_p = p.iter().copied().fold(0.0, f64::max);
    for l in fig.lines().filter(|l| l.starts_with("a,proposed,")) {
        let x: f64 = l.split(',').nth(4).unwrap().parse().unwrap();
        assert!(
            x <= last_p,
            "proposed drawn at {x} past its {last_p} episodes: {l}"
        );
    }
}

#[test]
fn the_issues_small_study_reports_only_what_its_runs_show() {
    // `study plan cartpole --runs 2 --generations 20 --sizes 1,16`: `--generations` reaches the
    // set-size runs only, so the comparisons keep their designs, and every "equal" / "fixed"
    // the report says holds in its own runs.csv.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("study");
    let d = dir.to_str().unwrap();
    generalist(&[
        "study",
        "plan",
        "cartpole",
        "--runs",
        "2",
        "--generations",
        "20",
        "--sizes",
        "1,16",
        "--out",
        d,
    ])
    .unwrap();
    let plan: runfmt::StudyPlan<experiment::ExperimentConfig> =
        runfmt::StudyPlan::read(&dir).unwrap();
    let budget = plan
        .groups
        .iter()
        .find(|g| g.comparison == "evaluations")
        .and_then(|g| g.max_evaluations)
        .unwrap();
    assert_eq!(budget, 20 * 18 * 64);
    for g in &plan.groups {
        match g.comparison.as_str() {
            "sizes" => assert_eq!(g.generations, 20, "{g:?}"),
            "evaluations" => assert!(g.generations * 18 >= budget as usize, "{g:?}"),
            _ => assert_eq!(g.generations, 640, "{g:?}"),
        }
    }
    generalist(&["study", "run", d, "--all", "-q"]).unwrap();
    generalist(&["report", d]).unwrap();
    let md = fs::read_to_string(dir.join("report/report.md")).unwrap();
    let runs = csv_rows(&dir.join("report/runs.csv"));
    let evals = |algo: &str| -> Vec<f64> {
        runs.iter()
            .filter(|r| r["algo"] == algo && r["max_evaluations"] == budget.to_string())
            .map(|r| r["evaluations"].parse().unwrap())
            .collect()
    };
    let (p, b) = (evals("generalist"), evals("baseline"));
    assert_eq!((p.len(), b.len()), (2, 2));
    // Equal only if every run spent the budget, within the generation that reached it
    // (λ + 2|M| = 146 episodes for the proposed method, λ·|M| = 1152 for the baseline).
    let spent = |v: &[f64], per_gen: f64| {
        v.iter()
            .all(|&e| e >= budget as f64 && e <= budget as f64 + per_gen)
    };
    let equal = spent(&p, 146.0) && spent(&b, 1152.0);
    assert_eq!(
        md.contains("### Baseline vs proposed at equal evaluations:"),
        equal,
        "{p:?} {b:?}\n{md}"
    );
    assert_eq!(
        md.contains("**Not at equal evaluations**"),
        !equal,
        "{p:?} {b:?}\n{md}"
    );
    assert!(!md.contains("same budget"), "{md}");
    let sched: Vec<u64> = runs
        .iter()
        .filter(|r| r["set_size"] == "64" && r["max_evaluations"].is_empty())
        .map(|r| r["generations"].parse().unwrap())
        .collect();
    assert_eq!(sched.len(), 8);
    let fixed = sched.iter().all(|&g| g == 640);
    assert_eq!(
        md.contains("### Training schedules at a fixed budget:"),
        fixed,
        "{md}"
    );
    assert_eq!(
        md.contains("### Training schedules each to its own stop:"),
        !fixed,
        "{md}"
    );
}
