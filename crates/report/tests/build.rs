//! `build` on synthetic run directories written per `docs/run-format.md`.

use std::fs;
use std::path::{Path, PathBuf};

use morph::{GridSpec, SetKind};
use registry::GridPreset;
use report::{build, ReportOptions};
use runfmt::ConfigDoc;

/// One synthetic run.
struct Spec<'a> {
    algo: &'a str,
    schedule: &'a str,
    size: usize,
    seed: u64,
    clusters: usize,
    generations: u64,
    evaluations: u64,
    /// Reward lost per grid step away from the learning set.
    slope: f64,
    status: &'a str,
}

impl Default for Spec<'_> {
    fn default() -> Self {
        Spec {
            algo: "generalist",
            schedule: "incremental",
            size: 1,
            seed: 1,
            clusters: 1,
            generations: 50,
            evaluations: 1000,
            slope: 40.0,
            status: "done",
        }
    }
}

fn write_run(root: &Path, s: &Spec) -> PathBuf {
    let dir = root.join(format!("{}-{}-{}-s{}", s.algo, s.schedule, s.size, s.seed));
    fs::create_dir_all(dir.join("eval")).unwrap();
    let grid = GridSpec::new(registry::CARTPOLE, GridPreset::Reference);
    let algo: evo::Algo = s.algo.parse().unwrap();
    let schedule: evo::ScheduleKind = s.schedule.parse().unwrap_or_default();
    let config = ConfigDoc(serde_json::json!({ "task": "cartpole", "set_size": s.size }));
    let mut manifest = runfmt::Manifest {
        format: runfmt::FORMAT,
        status: if s.status == "done" {
            runfmt::Status::Done
        } else {
            runfmt::Status::Running
        },
        task: registry::CARTPOLE,
        algo,
        schedule,
        set_size: s.size,
        seed: s.seed,
        generations: 5000,
        threshold: 800.0,
        grid,
        config,
        config_hash: String::new(),
        versions: runfmt::Versions {
            generalist: "0.1.0".into(),
            git: "test".into(),
            rustc: "test".into(),
            profile: "test".into(),
            mujoco: "2.2.2".into(),
            box2d: "2.4.1".into(),
        },
        summary: (s.status == "done").then_some(runfmt::Summary {
            clusters: s.clusters,
            generations: s.generations as usize,
            evaluations: s.evaluations,
            wall_s: 1.5,
            generalist_mean: 900.0,
            unstable_episodes: 0,
            env_steps: 0,
        }),
        failure: None,
    };
    manifest.rehash().unwrap();
    manifest.write(&dir).unwrap();
    // generations.csv: clusters split the generations evenly; fitness improves over time.
    let per = s.generations.div_ceil(s.clusters as u64);
    let rows: Vec<runfmt::GenerationRow> = (1..=s.generations)
        .map(|gen| {
            let t = ((gen - 1) % per) as f64 / per as f64;
            let best = 200.0 + 800.0 * t + s.seed as f64;
            let mean = best * 0.6;
            let gm = best * 0.9;
            let cell = (s.algo != "baseline").then_some(0);
            runfmt::GenerationRow {
                generation: gen as usize,
                cluster: ((gen - 1) / per) as usize,
                i: cell,
                j: cell,
                pop_best: best,
                pop_mean: mean,
                pop_median: mean,
                pop_worst: mean * 0.5,
                generalist_mean: gm,
                generalist_std: 10.0,
                generalist_best: best,
                generalist_worst: gm * 0.5,
                evaluations: s.evaluations * gen / s.generations,
                wall_ms: gen * 10,
            }
        })
        .collect();
    runfmt::write_csv(&dir.join("generations.csv"), &rows).unwrap();
    let k = GridSpec::side(s.size).unwrap();
    let learning = grid.learning(s.size).unwrap();
    let chunk = learning.len().div_ceil(s.clusters);
    let clusters = runfmt::ClustersFile {
        format: runfmt::FORMAT,
        provisional: false,
        clusters: learning
            .chunks(chunk)
            .enumerate()
            .map(|(c, cells)| runfmt::ClusterEntry {
                cluster: c,
                controller: format!("controllers/cluster-{c}.json"),
                cells: cells.iter().map(|p| (p.i, p.j)).collect(),
                generations: 10,
                evaluations: 100,
                generalist_mean: 900.0,
                stop: Some(evo::StopReason::Threshold),
            })
            .collect(),
        unassigned: Vec::new(),
    };
    clusters.write(&dir).unwrap();
    for set in SetKind::TEST_SETS {
        let rows: Vec<runfmt::ScoreRow> = grid
            .set(set, s.size)
            .unwrap()
            .into_iter()
            .map(|p| {
                let dist = (p.i.saturating_sub(k - 1)).max(p.j.saturating_sub(k - 1)) as f64;
                let nearest = 1001.0 - s.slope * dist - 3.0 * s.seed as f64;
                runfmt::ScoreRow {
                    set,
                    i: p.i,
                    j: p.j,
                    p1: p.morph.p1,
                    p2: p.morph.p2,
                    first: nearest - 20.0,
                    nearest,
                    best: nearest + 5.0,
                    nearest_cluster: 0,
                    unstable: 0,
                }
            })
            .collect();
        runfmt::write_csv(
            &dir.join("eval").join(format!("{}-scores.csv", set.name())),
            &rows,
        )
        .unwrap();
    }
    dir
}

fn study(root: &Path) {
    for seed in 1..=3u64 {
        write_run(
            root,
            &Spec {
                seed,
                generations: 30 + 10 * seed,   // 40, 50, 60 → mean 50
                evaluations: 800 + 200 * seed, // 1000, 1200, 1400 → mean 1200
                ..Spec::default()
            },
        );
        write_run(
            &root.join("size16"),
            &Spec {
                size: 16,
                seed,
                clusters: seed as usize,        // 1, 2, 3 → 2.00 ± 1.00
                generations: 60 + 10 * seed,    // 70, 80, 90 → mean 80: +60.00%
                evaluations: 2400 + 600 * seed, // 3000, 3600, 4200 → mean 3600: +200.00%
                slope: 20.0,
                ..Spec::default()
            },
        );
        write_run(
            &root.join("schedules"),
            &Spec {
                schedule: "walk1",
                size: 16,
                seed,
                slope: 30.0,
                generations: 80,
                evaluations: 3000,
                ..Spec::default()
            },
        );
        write_run(
            &root.join("baseline"),
            &Spec {
                algo: "baseline",
                schedule: "none",
                size: 16,
                seed,
                generations: 10,
                evaluations: 16 * 10 * 10,
                slope: 50.0,
                ..Spec::default()
            },
        );
    }
    write_run(
        &root.join("unfinished"),
        &Spec {
            size: 16,
            seed: 99,
            status: "running",
            ..Spec::default()
        },
    );
}

/// The trimmed contents of every `<text>` element of an SVG.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim().to_string())
        })
        .collect()
}

/// With `REPORT_KEEP=DIR`, copy the report there to look at it.
fn keep(out: &Path) {
    if let Some(dest) = std::env::var_os("REPORT_KEEP") {
        let dest = PathBuf::from(dest);
        fs::create_dir_all(&dest).unwrap();
        for e in fs::read_dir(out).unwrap() {
            let e = e.unwrap();
            fs::copy(e.path(), dest.join(e.file_name())).unwrap();
        }
    }
}

const FIGURES: [&str; 5] = ["sets", "heatmaps", "trends", "baseline", "schedules"];

#[test]
fn builds_every_figure_and_table() {
    let tmp = tempfile::tempdir().unwrap();
    let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
    study(&input);
    let summary = build(&input, &out, &ReportOptions::default()).unwrap();
    keep(&out);
    assert_eq!(summary.runs, 12);
    assert_eq!(summary.groups, 4);
    assert!(
        summary
            .skipped
            .iter()
            .any(|s| s.what.contains("unfinished") && s.reason.contains("running")),
        "{:?}",
        summary.skipped
    );
    for f in FIGURES {
        for ext in ["png", "svg"] {
            let p = out.join(format!("cartpole-{f}.{ext}"));
            let len = fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
            assert!(len > 1000, "{} missing or empty", p.display());
            assert!(
                summary.written.contains(&p),
                "{} not in summary",
                p.display()
            );
        }
    }
    let png = fs::read(out.join("cartpole-sets.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");

    let svg = |f: &str| fs::read_to_string(out.join(format!("cartpole-{f}.svg"))).unwrap();
    let sets = svg("sets");
    for needle in [
        "(a) default",
        "(b) local",
        "(c) global",
        "(d) handled well",
        "learning set size",
        "fitness (−reward, lower is better)",
    ] {
        assert!(sets.contains(needle), "sets figure lacks {needle:?}");
    }
    let labels = svg_texts(&sets);
    assert!(
        labels.iter().any(|t| t == "1") && labels.iter().any(|t| t == "16"),
        "{labels:?}"
    );
    let heat = svg("heatmaps");
    for needle in [
        "(e) |M| = 1",
        "(f) |M| = 16",
        "pole mass",
        "pole half-length",
        "median",
    ] {
        assert!(heat.contains(needle), "heatmap figure lacks {needle:?}");
    }
    let trends = svg("trends");
    assert!(trends.contains("generation") && trends.contains("generalist mean on M"));
    assert!(
        trends.contains("3 clusters"),
        "the seed-3 run has 3 clusters"
    );
    assert!(trends.contains("stroke-dasharray") || trends.matches("<polyline").count() > 6);
    let base = svg("baseline");
    assert!(base.contains("evaluations") && base.contains("baseline") && base.contains("MWU p"));
    let sch = svg("schedules");
    assert!(sch.contains("incremental") && sch.contains("walk1") && sch.contains("(b) global"));

    let md = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("Score: `nearest`"));
    // Table 1: 1, 1, 1 and 1, 2, 3 clusters.
    assert!(
        md.contains("| cartpole | 1.00 ± 0.00 | 2.00 ± 1.00 |"),
        "{md}"
    );
    assert!(md.contains("| cartpole | 1 | 3 | 50.00 | 1200.00 |"));
    assert!(md.contains("| cartpole | 16 | 3 | 80.00 | 3600.00 |"));
    assert!(
        md.contains("generations +60.00%, evaluations +200.00%"),
        "{md}"
    );
    // Fitness medians: default set = −(1001 − 3·seed) → seeds 1..3 → median −995.
    assert!(md.contains("| 1 | 3 | -995.00 [3.00] |"), "{md}");
    // Global handled well at |M| = 1, slope 40: 1001 − 40·d − 3·seed ≥ 800 ⇔ d ≤ 4 → 5² = 25
    // cells; at |M| = 16, slope 20: d ≤ 9 → 13² = 169 cells (any seed).
    assert!(md.contains("-535.37 [3.00] | 25.00 [0.00] |"), "{md}");
    assert!(md.contains("| 169.00 [0.00] |"), "{md}");
    assert!(md.contains("### Pairwise tests between set sizes"));
    assert!(md.contains("| 1 | 16 | 3 | 3 |"));
    assert!(md.contains("### Baseline vs proposed"));
    assert!(md.contains("At |M| = 16"));
    assert!(md.contains("### Training schedules"));
    assert!(
        md.contains("using |M| = 16"),
        "no 64: falls back with a note"
    );
    assert!(md.contains("| incremental | walk1 | 3 | 3 |"));
    assert!(md.contains("[PNG](cartpole-sets.png) [SVG](cartpole-sets.svg)"));
    assert!(md.contains("status is \"running\""));
}

#[test]
fn missing_inputs_give_notes_not_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
    let dir = write_run(&input, &Spec::default());
    fs::remove_file(dir.join("eval/local-scores.csv")).unwrap();
    fs::remove_file(dir.join("eval/global-scores.csv")).unwrap();
    let summary = build(&input, &out, &ReportOptions::default()).unwrap();
    assert_eq!(summary.runs, 1);
    let reasons: Vec<&str> = summary.skipped.iter().map(|s| s.reason.as_str()).collect();
    assert!(
        reasons.contains(&"eval/local-scores.csv missing"),
        "{reasons:?}"
    );
    assert!(reasons.contains(&"no global-set scores"), "{reasons:?}");
    assert!(reasons.contains(&"no baseline runs"), "{reasons:?}");
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("skipped — no global-set scores."));
    assert!(md.contains("skipped — no baseline runs."));
    assert!(md.contains("eval/local-scores.csv missing"));
    assert!(out.join("cartpole-sets.svg").is_file());
    assert!(!out.join("cartpole-heatmaps.svg").exists());
}

#[test]
fn malformed_csv_names_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
    let dir = write_run(&input, &Spec::default());
    let p = dir.join("eval/global-scores.csv");
    let mut text = fs::read_to_string(&p).unwrap();
    text = text.replacen("global,0,2,", "global,0,two,", 1);
    fs::write(&p, text).unwrap();
    let err = report::read_run(&dir).unwrap_err().to_string();
    assert!(
        err.contains("global-scores.csv") && err.contains("line 4"),
        "{err}"
    );
    assert!(err.contains("column `j`"), "{err}");

    let summary = build(&input, &out, &ReportOptions::default()).unwrap();
    assert_eq!(summary.runs, 0);
    assert!(summary
        .skipped
        .iter()
        .any(|s| s.reason.contains("global-scores.csv") && s.reason.contains("line 4")));
    let strict = ReportOptions {
        strict: true,
        ..ReportOptions::default()
    };
    assert!(build(&input, &out, &strict).is_err());
    assert!(build(&tmp.path().join("nope"), &out, &strict).is_err());
}

#[test]
fn score_and_threshold_options_change_the_numbers() {
    let tmp = tempfile::tempdir().unwrap();
    let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
    write_run(&input, &Spec::default());
    let opts = ReportOptions {
        score: report::Score::Best,
        handled: Some(1000.0),
        ..ReportOptions::default()
    };
    build(&input, &out, &opts).unwrap();
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("Score: `best`"));
    // best = nearest + 5 = 1003 on the default cell (seed 1).
    assert!(md.contains("| 1 | 1 | -1003.00 [0.00] |"), "{md}");
    // reward ≥ 1000 only where distance 0 (1003) → 1 cell.
    assert!(md.contains("| 1.00 [0.00] |"), "{md}");
}
