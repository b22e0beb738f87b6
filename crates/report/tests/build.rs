//! `build` and `compare` on synthetic run directories written per `docs/run-format.md`, with
//! whole configurations, so that the grouping and the paper's comparisons are what is tested:
//! runs of different configurations must never be pooled, and each comparison must find its
//! groups from their configurations alone.

use std::fs;
use std::path::{Path, PathBuf};

use morph::{GridSpec, SetKind};
use registry::GridPreset;
use report::{build, ReportOptions};
use runfmt::ConfigDoc;

/// One synthetic run.
#[derive(Clone)]
struct Spec<'a> {
    tag: &'a str,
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
    threshold: f64,
    stop: bool,
    max_evaluations: Option<u64>,
    budget_generations: usize,
    /// Global-set morphologies (the first ones) whose episodes went unstable (scored −∞).
    unstable_global: usize,
    task: registry::Task,
    /// The reward on the learning set (the default body's), before the seed's small offset.
    base: f64,
}

impl Default for Spec<'_> {
    fn default() -> Self {
        Spec {
            tag: "sizes",
            algo: "generalist",
            schedule: "incremental",
            size: 1,
            seed: 1,
            clusters: 1,
            generations: 50,
            evaluations: 1000,
            slope: 40.0,
            status: "done",
            threshold: 800.0,
            stop: true,
            max_evaluations: None,
            budget_generations: 5000,
            unstable_global: 0,
            task: registry::CARTPOLE,
            base: 1001.0,
        }
    }
}

/// A configuration shaped like `experiment::ExperimentConfig`'s JSON.
fn config(s: &Spec) -> serde_json::Value {
    serde_json::json!({
        "task": s.task.name(),
        "set_size": s.size,
        "grid": "reference",
        "network": "reference",
        "reset": "reference",
        "n_step": 1000,
        "run": {
            "algo": s.algo,
            "schedule": s.schedule,
            "incremental_order": "param2_fastest",
            "walk_neighbourhood": "compass",
            "generations": s.budget_generations,
            "max_evaluations": s.max_evaluations,
            "threshold": s.threshold,
            "stop_at_threshold": s.stop,
            "patience": {"remaining_budget": 0.06},
            "split": "strict",
            "refresh_after_split": false,
            "reevaluate_after_split": true,
            "stdev_init": 0.1,
            "popsize": null,
            "seed": s.seed
        },
        "options": {"biped": {"hip_anchor": "reference"}}
    })
}

fn write_run(root: &Path, s: &Spec) -> PathBuf {
    let dir = root.join(format!(
        "{}/{}-{}-{}/run-{}",
        s.tag, s.algo, s.schedule, s.size, s.seed
    ));
    fs::create_dir_all(dir.join("eval")).unwrap();
    let grid = GridSpec::new(s.task, GridPreset::Reference);
    let algo: evo::Algo = s.algo.parse().unwrap();
    let schedule: evo::ScheduleKind = s.schedule.parse().unwrap_or_default();
    let mut manifest = runfmt::Manifest {
        format: runfmt::FORMAT,
        status: if s.status == "done" {
            runfmt::Status::Done
        } else {
            runfmt::Status::Running
        },
        task: s.task,
        algo,
        schedule,
        set_size: s.size,
        seed: s.seed,
        generations: s.budget_generations,
        threshold: s.threshold,
        grid,
        nearest: None,
        config: ConfigDoc(config(s)),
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
            stop: None,
        }),
        failure: None,
        interrupted: None,
    };
    manifest.rehash().unwrap();
    manifest.write(&dir).unwrap();
    // generations.csv: clusters split the generations evenly; fitness improves over time.
    let per = s.generations.div_ceil(s.clusters as u64);
    let rows: Vec<runfmt::GenerationRow> = (1..=s.generations)
        .map(|gen| {
            let t = ((gen - 1) % per) as f64 / per as f64;
            let best = 200.0 + 800.0 * t + s.seed as f64 - s.slope;
            let mean = best * 0.6;
            let gm = best * 0.9;
            let cell = (s.algo != "baseline").then_some(0);
            runfmt::GenerationRow {
                generation: gen as usize,
                cluster: ((gen - 1) / per) as usize,
                i: cell,
                j: cell,
                p1: None,
                p2: None,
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
            .enumerate()
            .map(|(n, p)| {
                let dist = (p.i.saturating_sub(k - 1)).max(p.j.saturating_sub(k - 1)) as f64;
                let unstable = set == SetKind::Global && n < s.unstable_global;
                let nearest = if unstable {
                    f64::NEG_INFINITY
                } else {
                    s.base - s.slope * dist - 3.0 * s.seed as f64
                };
                runfmt::ScoreRow {
                    set,
                    i: p.i,
                    j: p.j,
                    p1: p.morph[0],
                    p2: p.morph[1],
                    first: nearest - 20.0,
                    nearest,
                    best: nearest + 5.0,
                    nearest_cluster: 0,
                    unstable: usize::from(unstable),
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

/// Budget of the equal-evaluation pair: 10 baseline generations at |M| = 16, λ = 18.
const BUDGET: u64 = 18 * 16 * 10;

/// The specs of a small study with every comparison and two decoys.
fn specs() -> Vec<Spec<'static>> {
    let mut v = Vec::new();
    for seed in 1..=3u64 {
        v.push(Spec {
            seed,
            generations: 30 + 10 * seed,   // 40, 50, 60 → mean 50
            evaluations: 800 + 200 * seed, // 1000, 1200, 1400 → mean 1200
            ..Spec::default()
        });
        v.push(Spec {
            size: 16,
            seed,
            clusters: seed as usize,        // 1, 2, 3 → 2.00 ± 1.00
            generations: 60 + 10 * seed,    // 70, 80, 90 → mean 80: +60.00 %
            evaluations: 2400 + 600 * seed, // 3000, 3600, 4200 → mean 3600: +200.00 %
            slope: 20.0,
            ..Spec::default()
        });
        // Decoy: the same role at another training threshold; must never be pooled.
        v.push(Spec {
            tag: "threshold-1000",
            size: 16,
            seed,
            threshold: 1000.0,
            slope: 100.0,
            generations: 500,
            evaluations: 20_000,
            ..Spec::default()
        });
        // Equal evaluations: both to the same budget without the threshold stop.
        v.push(Spec {
            tag: "compare-evaluations",
            size: 16,
            seed,
            stop: false,
            max_evaluations: Some(BUDGET),
            generations: 85,
            evaluations: 85 * 34,
            slope: 25.0,
            ..Spec::default()
        });
        v.push(Spec {
            tag: "compare-evaluations",
            algo: "baseline",
            size: 16,
            seed,
            stop: false,
            max_evaluations: Some(BUDGET),
            generations: 10,
            evaluations: BUDGET,
            slope: 60.0,
            ..Spec::default()
        });
        // Decoy: a baseline that stopped at the threshold, as the old comparison had it.
        v.push(Spec {
            tag: "baseline-threshold",
            algo: "baseline",
            size: 16,
            seed,
            generations: 40,
            evaluations: 40 * 288,
            slope: 5.0,
            ..Spec::default()
        });
        for (schedule, slope) in [
            ("incremental", 22.0),
            ("random", 30.0),
            ("walk1", 27.0),
            ("walk5", 45.0),
        ] {
            v.push(Spec {
                tag: "compare-schedules",
                schedule,
                size: 16,
                seed,
                stop: false,
                budget_generations: 200,
                generations: 200,
                evaluations: 200 * 34,
                slope,
                ..Spec::default()
            });
        }
    }
    v
}

fn study(root: &Path) {
    for s in specs() {
        write_run(root, &s);
    }
    write_run(
        root,
        &Spec {
            tag: "unfinished",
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

/// The value of the first `name="…"` attribute after each occurrence of `name=`.
fn attrs(svg: &str, name: &str) -> Vec<f64> {
    let key = format!("{name}=\"");
    svg.split(&key)
        .skip(1)
        .filter_map(|t| t[..t.find('"')?].parse().ok())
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

/// The report section that starts with `heading`, up to the next heading of its level.
fn section<'a>(md: &'a str, heading: &str) -> &'a str {
    let start = md
        .find(heading)
        .unwrap_or_else(|| panic!("no section {heading:?} in\n{md}"));
    let rest = &md[start + heading.len()..];
    let end = rest.find("\n### ").map_or(rest.len(), |e| e + 1);
    &rest[..end]
}

#[test]
fn groups_by_configuration_and_finds_the_papers_comparisons() {
    let tmp = tempfile::tempdir().unwrap();
    let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
    study(&input);
    let summary = build(&input, &out, &ReportOptions::default()).unwrap();
    keep(&out);
    assert_eq!(summary.runs, 3 * 10);
    assert_eq!(summary.groups, 10, "runs of ten configurations");
    assert!(
        summary
            .skipped
            .iter()
            .any(|s| s.what.contains("unfinished") && s.reason.contains("running")),
        "{:?}",
        summary.skipped
    );
    let md = fs::read_to_string(out.join("report.md")).unwrap();

    // The groups table names what differs.
    let groups = section(&md, "### Configuration groups");
    for key in [
        "`run.max_evaluations`",
        "`run.stop_at_threshold`",
        "`run.threshold`",
        "`run.generations`",
    ] {
        assert!(groups.contains(key), "{key} not named:\n{groups}");
    }
    assert!(
        groups.contains("a baseline without an evaluation budget"),
        "the decoy baseline is in no comparison:\n{groups}"
    );

    // Set sizes: never pooled with the threshold-1000 decoy of the same role.
    let sizes = section(&md, "### Set-size series 1:");
    assert!(
        sizes.contains("| 1 | inc-1-g5000 | 3 | 1.00 ± 0.00 |"),
        "{sizes}"
    );
    // Two threshold-stop groups of size 16 that differ in `run.threshold` only: told apart by
    // their hashes.
    assert!(
        sizes
            .lines()
            .any(|l| l.starts_with("| 16 | inc-16-g5000-h") && l.contains(" | 3 | 2.00 ± 1.00 |")),
        "{sizes}"
    );
    assert!(sizes.contains("mean generations +60.00 %"), "{sizes}");
    assert!(sizes.contains("mean evaluations +200.00 %"), "{sizes}");
    // Default set = −(1001 − 3·seed): median −995, mean −995 with a bootstrap interval.
    assert!(
        sizes.contains("| 1 | 3 | -995.00 [3.00] | -995.00 [-998.00, -992.00] |"),
        "{sizes}"
    );
    // Handled well at 800, |M| = 1, slope 40: d ≤ 4 → 25 cells; |M| = 16, slope 20: 169.
    assert!(
        sizes.contains("| 25.00 [0.00] | 25 | 25.00 [25.00, 25.00] |"),
        "{sizes}"
    );
    assert!(
        sizes.contains("| 169.00 [0.00] | 169 | 169.00 [169.00, 169.00] |"),
        "{sizes}"
    );
    assert!(
        sizes.contains(
            "handled well (of 324): median count 25 → 169, the median-global run's 25 → 169, \
             mean share 7.7 % → 52.2 %"
        ),
        "{sizes}"
    );
    let second = section(&md, "### Set-size series 2:");
    assert!(
        second.contains("`run.threshold` (800.0 → 1000.0)"),
        "{second}"
    );

    // Equal evaluations: the generalist and the baseline of the same budget, not the decoy.
    let pair = section(
        &md,
        &format!(
            "### Baseline vs proposed at equal evaluations: inc-16-e{BUDGET} vs base-16-e{BUDGET}"
        ),
    );
    assert!(
        pair.contains(&format!(
            "`run.max_evaluations` = {BUDGET} = λ·|M|·B with λ = 18, |M| = 16, B = 10 baseline generations"
        )),
        "{pair}"
    );
    assert!(
        pair.contains("| proposed |") && pair.contains("| 2890.0 [2890, 2890] |"),
        "{pair}"
    );
    assert!(
        pair.contains("| baseline |")
            && pair.contains(&format!("| {BUDGET}.0 [{BUDGET}, {BUDGET}] |")),
        "{pair}"
    );
    assert!(pair.contains("| global fitness |"), "{pair}");
    assert!(
        pair.contains("Global set: the proposed method tends to the lower (better) fitness"),
        "{pair}"
    );
    assert!(
        !md.contains("### Baseline vs proposed at equal evaluations 2"),
        "one pair only"
    );

    // Schedules at the fixed budget, and the paper's ranking.
    let sched = section(
        &md,
        "### Training schedules at a fixed budget: inc-16-g200-nostop, random-16-g200-nostop, \
         walk1-16-g200-nostop, walk5-16-g200-nostop",
    );
    assert!(
        sched.contains("|M| = 16: every run ran all 200 generations"),
        "{sched}"
    );
    assert!(
        sched.contains(
            "`run.incremental_order` = param2_fastest, `run.walk_neighbourhood` = compass"
        ),
        "{sched}"
    );
    assert!(
        sched.contains(
            "Ranking by median global fitness (best first): incremental < walk1 < random < walk5. \
             The paper's ranking (incremental best, walk5 worst): reproduced"
        ),
        "{sched}"
    );
    assert!(sched.contains("| incremental | walk5 | 3 | 3 |"), "{sched}");

    // Figures, their data, the tidy tables.
    for f in FIGURES {
        for ext in ["png", "svg", "csv"] {
            let p = out.join(format!("cartpole-{f}.{ext}"));
            let len = fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
            assert!(len > 100, "{} missing or empty", p.display());
            assert!(
                summary.written.contains(&p),
                "{} not in summary",
                p.display()
            );
        }
    }
    assert!(
        out.join("cartpole-sets-2.svg").is_file(),
        "the second series' figure"
    );
    for t in ["runs.csv", "scores.csv"] {
        assert!(summary.written.contains(&out.join(t)), "{t}");
    }
    let png = fs::read(out.join("cartpole-sets.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(md.contains(
        "[PNG](cartpole-sets.png) [SVG](cartpole-sets.svg) [data (CSV)](cartpole-sets.csv)"
    ));
    assert!(md.contains("status is \"running\""));
}

/// `run → group` of a report's `runs.csv`.
fn group_labels(out: &Path) -> std::collections::BTreeMap<String, String> {
    let text = fs::read_to_string(out.join("runs.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].to_string(), f[2].to_string())
        })
        .collect()
}

#[test]
fn group_labels_come_from_the_configuration_not_the_place_in_the_report() {
    // Two studies that differ by one group (the first in report order, |M| = 1): every group
    // they share keeps its label, in the tables and in the text.
    let tmp = tempfile::tempdir().unwrap();
    let (all, fewer) = (tmp.path().join("all"), tmp.path().join("fewer"));
    for s in specs() {
        write_run(&all, &s);
        if !(s.tag == "sizes" && s.size == 1) {
            write_run(&fewer, &s);
        }
    }
    let (out_all, out_fewer) = (tmp.path().join("out-all"), tmp.path().join("out-fewer"));
    build(&all, &out_all, &ReportOptions::default()).unwrap();
    build(&fewer, &out_fewer, &ReportOptions::default()).unwrap();
    let (a, b) = (group_labels(&out_all), group_labels(&out_fewer));
    assert_eq!(a.len(), b.len() + 3);
    for (run, label) in &b {
        assert_eq!(&a[run], label, "{run} relabelled");
    }
    // What a label says: method, set size, budget.
    let run = |tag: &str, algo: &str, schedule: &str, size: usize| {
        a[&format!("{tag}/{algo}-{schedule}-{size}/run-1")].as_str()
    };
    assert_eq!(run("sizes", "generalist", "incremental", 1), "inc-1-g5000");
    assert_eq!(
        run("compare-evaluations", "baseline", "incremental", 16),
        format!("base-16-e{BUDGET}")
    );
    assert_eq!(
        run("compare-evaluations", "generalist", "incremental", 16),
        format!("inc-16-e{BUDGET}")
    );
    assert_eq!(
        run("compare-schedules", "generalist", "walk5", 16),
        "walk5-16-g200-nostop"
    );
    assert_eq!(
        run("baseline-threshold", "baseline", "incremental", 16),
        "base-16-g5000"
    );
    // Same role, another `run.threshold`: the hash tells them apart.
    let (x, y) = (
        run("sizes", "generalist", "incremental", 16),
        run("threshold-1000", "generalist", "incremental", 16),
    );
    assert!(x.starts_with("inc-16-g5000-h") && y.starts_with("inc-16-g5000-h") && x != y);
    let md = |out: &Path| fs::read_to_string(out.join("report.md")).unwrap();
    let pair = format!(
        "### Baseline vs proposed at equal evaluations: inc-16-e{BUDGET} vs base-16-e{BUDGET}"
    );
    assert!(md(&out_all).contains(&pair) && md(&out_fewer).contains(&pair));
}

#[test]
fn figures_are_readable_at_one_column_and_say_what_they_show() {
    let tmp = tempfile::tempdir().unwrap();
    let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
    study(&input);
    build(&input, &out, &ReportOptions::default()).unwrap();
    let svg = |f: &str| fs::read_to_string(out.join(format!("cartpole-{f}.svg"))).unwrap();
    for f in FIGURES {
        let text = svg(f);
        let width = attrs(&text, "width")[0];
        let sizes = attrs(&text, "font-size");
        assert!(!sizes.is_empty(), "{f}");
        for s in sizes {
            let pt = s / width * 3.3 * 72.0;
            assert!(
                pt >= 8.0,
                "{f}: text of {s} px in a {width} px figure is {pt:.1} pt at 3.3 in"
            );
        }
    }
    let sets = svg("sets");
    for needle in [
        "(a) default",
        "(b) local",
        "(c) global",
        "(d) reward ≥ 800",
        "handled well, of 324",
        "learning set size",
        "fitness (−reward)",
    ] {
        assert!(sets.contains(needle), "sets figure lacks {needle:?}");
    }
    let labels = svg_texts(&sets);
    assert!(
        labels.iter().any(|t| t == "1") && labels.iter().any(|t| t == "16"),
        "{labels:?}"
    );
    assert!(
        labels.iter().filter(|t| *t == "n = 3").count() >= 8,
        "runs under every box: {labels:?}"
    );
    let heat = svg("heatmaps");
    for needle in [
        "(e) |M| = 1",
        "(f) |M| = 16",
        "pole mass (kg)",
        "pole half-length (m)",
        "median",
        "learning set",
    ] {
        assert!(heat.contains(needle), "heatmap figure lacks {needle:?}");
    }
    let trends = svg("trends");
    assert!(trends.contains("generation") && trends.contains("generalist on M"));
    assert!(
        trends.contains("3 clusters"),
        "the seed-3 run has 3 clusters"
    );
    let base = svg("baseline");
    assert!(base.contains("evaluations (episodes)") && base.contains("baseline (median, IQR)"));
    let sch = svg("schedules");
    assert!(sch.contains("incremental") && sch.contains("walk5") && sch.contains("(b) global"));
    // One colour per meaning: the proposed method's blue is the incremental schedule's too,
    // the baseline's vermillion appears in the baseline figure only.
    assert!(base.contains("#D55E00") && !sch.contains("#D55E00") && !sets.contains("#D55E00"));
    assert!(sch.contains("#0072B2") && sets.contains("#0072B2"));
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("The cyan outline marks the learning set"));
    assert!(
        md.contains("both spent the budget of 2880 episodes without the threshold stop"),
        "{md}"
    );
}

/// Every CSV the report writes: `(file, its first line)`.
fn csv_files(out: &Path) -> Vec<(PathBuf, String)> {
    let mut v: Vec<(PathBuf, String)> = fs::read_dir(out)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .map(|p| {
            let text = fs::read_to_string(&p).unwrap();
            let head = text.lines().next().unwrap_or_default().to_string();
            (p, head)
        })
        .collect();
    v.sort();
    v
}

#[test]
fn tidy_tables_load_with_one_read_csv() {
    let tmp = tempfile::tempdir().unwrap();
    let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
    study(&input);
    build(&input, &out, &ReportOptions::default()).unwrap();
    let files = csv_files(&out);
    assert!(files.len() >= 2 + 5 + 3, "{files:?}");
    let runs = fs::read_to_string(out.join("runs.csv")).unwrap();
    assert!(runs.starts_with(
        "run,task,group,config_hash,algo,schedule,set_size,seed,stop_at_threshold,\
         max_evaluations,threshold,clusters,generations,evaluations,score,default_reward,\
         local_reward,global_reward,handled_level,handled_well,global_cells,default_unstable,\
         local_unstable,global_unstable,stop\n"
    ));
    assert_eq!(runs.lines().count(), 1 + 30);
    // These runs record no stop: the column is empty (a recorded one is checked below).
    assert!(runs.lines().skip(1).all(|l| l.ends_with(',')), "{runs}");
    assert!(
        runs.contains("\nsizes/generalist-incremental-1/run-1,cartpole,inc-1-g5000,"),
        "{runs}"
    );
    let scores = fs::read_to_string(out.join("scores.csv")).unwrap();
    assert!(scores.starts_with(
        "run,task,group,seed,set,i,j,pole_mass_kg,pole_half_length_m,first,nearest,best\n"
    ));
    // Each run's rows carry its seed, as runs.csv (and its manifest) has it.
    let pairs = |text: &str, seed_col: usize| {
        let mut p: Vec<(String, String)> = text
            .lines()
            .skip(1)
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                (f[0].to_string(), f[seed_col].to_string())
            })
            .collect();
        p.sort();
        p.dedup();
        p
    };
    let by_run = pairs(&runs, 7);
    assert!(
        by_run.iter().any(|(_, s)| s != "0" && s != "1"),
        "{by_run:?}"
    );
    assert_eq!(pairs(&scores, 3), by_run);
    // The dialect `pandas.read_csv` reads in one call, checked here in Rust (the Python suite
    // reads a report's tables with pandas itself: `crates/python/tests/test_report.py`): one
    // header of unique names, rows in every table, the same number of fields on every line,
    // `i`/`j` for cells, and whole numbers in them (what pandas reads as an int column; an
    // empty cell would make it float).
    for (p, head) in &files {
        let cols: Vec<&str> = head.split(',').collect();
        let mut unique = cols.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), cols.len(), "{}: {head}", p.display());
        assert!(
            !cols.iter().any(|c| c.contains(' ') || c.is_empty()),
            "{}",
            p.display()
        );
        assert!(
            !cols.contains(&"morph_i") && !cols.contains(&"x"),
            "{}",
            p.display()
        );
        let cells: Vec<usize> = ["i", "j"]
            .iter()
            .filter_map(|c| cols.iter().position(|h| h == c))
            .collect();
        let mut rdr = csv::Reader::from_path(p).unwrap();
        assert_eq!(rdr.headers().unwrap().len(), cols.len(), "{}", p.display());
        let mut rows = 0;
        for r in rdr.records() {
            let r = r.unwrap();
            assert_eq!(r.len(), cols.len(), "{}", p.display());
            for &k in &cells {
                assert!(
                    r[k].parse::<u64>().is_ok(),
                    "{}: `{}` = {:?} on line {} is not a cell index",
                    p.display(),
                    cols[k],
                    &r[k],
                    rows + 2
                );
            }
            rows += 1;
        }
        assert!(rows > 0, "{}: no rows", p.display());
    }
    // What the study holds, read from the tables: ten configurations of three seeds each, and
    // every run scored on the 324 bodies of the global set.
    let table = |name: &str| -> Vec<std::collections::HashMap<String, String>> {
        let mut rdr = csv::Reader::from_path(out.join(name)).unwrap();
        let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
        rdr.records()
            .map(|r| {
                header
                    .iter()
                    .cloned()
                    .zip(r.unwrap().iter().map(String::from))
                    .collect()
            })
            .collect()
    };
    let count_by = |rows: &[std::collections::HashMap<String, String>], col: &str| {
        let mut n = std::collections::BTreeMap::<String, usize>::new();
        for r in rows {
            *n.entry(r[col].clone()).or_default() += 1;
        }
        n
    };
    let run_rows = table("runs.csv");
    assert_eq!(count_by(&run_rows, "config_hash").len(), 10);
    assert_eq!(count_by(&run_rows, "group").values().max(), Some(&3));
    let score_rows = table("scores.csv");
    let global: Vec<_> = score_rows
        .iter()
        .filter(|r| r["set"] == "global")
        .cloned()
        .collect();
    let per_run = count_by(&global, "run");
    assert_eq!(per_run.len(), 30, "{per_run:?}");
    assert!(per_run.values().all(|&n| n == 324), "{per_run:?}");
}

#[test]
fn a_study_directory_reports_its_finished_runs_and_how_many_are_in() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("study");
    let all = specs();
    let dirs: Vec<PathBuf> = all.iter().map(|s| write_run(&input, s)).collect();
    // One planned run has not started, one is evolved but not scored yet.
    fs::remove_dir_all(&dirs[0]).unwrap();
    fs::remove_file(dirs[1].join("eval/global-scores.csv")).unwrap();
    let planned: Vec<runfmt::PlannedRun<ConfigDoc>> = all
        .iter()
        .zip(&dirs)
        .enumerate()
        .map(|(k, (s, d))| runfmt::PlannedRun {
            index: k,
            dir: d.strip_prefix(&input).unwrap().display().to_string(),
            group: format!("{} · size {} · {}", s.tag, s.size, s.schedule),
            evaluate: SetKind::TEST_SETS.to_vec(),
            evaluate_bodies: Vec::new(),
            config: ConfigDoc(config(s)),
        })
        .collect();
    runfmt::StudyPlan::new(registry::CARTPOLE, "custom", planned)
        .write(&input)
        .unwrap();
    let out = input.join("report");
    let summary = build(&input, &out, &ReportOptions::default()).unwrap();
    let p = summary.study.as_ref().unwrap();
    assert_eq!((p.planned, p.reported), (30, 28));
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("28 of 30 planned runs are finished, scored and in this report"),
        "{md}"
    );
    assert!(md.contains("evolved, not yet scored on global"), "{md}");
    assert_eq!(summary.runs, 28);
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
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("skipped — no global-set scores."));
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

/// Rewrite `dir`'s manifest with `edit` applied to its configuration and the hash to match.
fn edit_config(dir: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let mut m: runfmt::Manifest<ConfigDoc> = runfmt::Manifest::read(dir).unwrap();
    edit(&mut m.config.0);
    m.rehash().unwrap();
    m.write(dir).unwrap();
}

#[test]
fn runs_pool_by_the_typed_configuration_and_an_unreadable_one_is_never_merged() {
    let tmp = tempfile::tempdir().unwrap();
    let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
    write_run(&input, &Spec::default());
    // Another task's options and the layout of every task's options: the same configuration.
    let extra = write_run(
        &input,
        &Spec {
            seed: 2,
            ..Spec::default()
        },
    );
    edit_config(&extra, |c| {
        c["options"]["walker2d"] = serde_json::json!({"healthy_reward": 3.0});
        c["options"]["cartpole"] = serde_json::json!({});
    });
    // A field left out takes the task's default: the same configuration.
    let short = write_run(
        &input,
        &Spec {
            seed: 3,
            ..Spec::default()
        },
    );
    edit_config(&short, |c| {
        c["run"].as_object_mut().unwrap().remove("split");
    });
    let summary = build(&input, &out, &ReportOptions::default()).unwrap();
    assert_eq!(
        (summary.runs, summary.groups),
        (3, 1),
        "{:?}",
        summary.skipped
    );
    // A real difference: another group.
    let other = write_run(
        &input,
        &Spec {
            seed: 4,
            ..Spec::default()
        },
    );
    edit_config(&other, |c| {
        c["run"]["split"] = serde_json::json!("nonstrict")
    });
    let summary = build(&input, &out, &ReportOptions::default()).unwrap();
    assert_eq!(
        (summary.runs, summary.groups),
        (4, 2),
        "{:?}",
        summary.skipped
    );
    // A configuration this build cannot read: left out with the reason, an error when strict.
    let bad = write_run(
        &input,
        &Spec {
            seed: 5,
            ..Spec::default()
        },
    );
    edit_config(&bad, |c| {
        c["options"]["cartpole"] = serde_json::json!({"pole_colour": "red"})
    });
    let summary = build(&input, &out, &ReportOptions::default()).unwrap();
    assert_eq!((summary.runs, summary.groups), (4, 2));
    let why = summary
        .skipped
        .iter()
        .find(|s| s.what.contains("run-5"))
        .unwrap_or_else(|| panic!("{:?}", summary.skipped));
    assert!(
        why.reason.contains("pooled with no group") && why.reason.contains("pole_colour"),
        "{}",
        why.reason
    );
    let strict = ReportOptions {
        strict: true,
        ..ReportOptions::default()
    };
    let e = build(&input, &out, &strict).unwrap_err().to_string();
    assert!(
        e.contains("manifest.json") && e.contains("pole_colour"),
        "{e}"
    );
}

#[test]
fn score_and_handled_level_options_change_the_numbers() {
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
    assert!(md.contains("cartpole 1000; set by `--handled`"), "{md}");
    // best = nearest + 5 = 1003 on the default cell (seed 1).
    assert!(md.contains("| 1 | 1 | -1003.00 [0.00] |"), "{md}");
    // reward ≥ 1000 only where distance 0 (1003) → 1 cell.
    assert!(
        md.contains("| 1.00 [0.00] | 1 | 1.00 [1.00, 1.00] |"),
        "{md}"
    );
    let sets = fs::read_to_string(out.join("cartpole-sets.svg")).unwrap();
    assert!(sets.contains("(d) reward ≥ 1000"));
}

#[test]
fn compare_sets_two_run_sets_side_by_side_and_names_what_differs() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    for seed in 1..=4u64 {
        for (root, threshold, slope) in [(&a, 800.0, 20.0), (&b, 1000.0, 10.0)] {
            for size in [1, 16] {
                write_run(
                    root,
                    &Spec {
                        size,
                        seed,
                        threshold,
                        slope,
                        ..Spec::default()
                    },
                );
            }
        }
    }
    let out = tmp.path().join("cmp");
    let c = report::compare::compare(&a, &b, &out, &ReportOptions::default()).unwrap();
    assert_eq!(c.matched, 2);
    assert_eq!(c.differs, ["run.threshold"]);
    let md = &c.markdown;
    assert!(md.contains("- `run.threshold`: A 800.0, B 1000.0"), "{md}");
    assert!(
        md.contains("| cartpole · size 16 · generalist · incremental | global fitness | 4 | 4 |"),
        "{md}"
    );
    assert!(
        md.contains("| 0.00 |") || md.contains("| 1.00 |"),
        "Â12 of separated samples: {md}"
    );
    assert!(out.join("compare.csv").is_file() && out.join("compare.md").is_file());
}

#[test]
fn unstable_scores_never_reach_a_mean_and_are_counted_apart() {
    let tmp = tempfile::tempdir().unwrap();
    let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
    for size in [1, 16] {
        for seed in 1..=3 {
            write_run(
                &input,
                &Spec {
                    size,
                    seed,
                    unstable_global: if (size, seed) == (16, 2) { 2 } else { 0 },
                    ..Spec::default()
                },
            );
        }
    }
    build(&input, &out, &ReportOptions::default()).unwrap();
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(!md.contains("inf"), "an infinity reached the report:\n{md}");
    assert!(
        md.contains("Unstable episodes: 2 morphology score(s) of 1 run(s) were −∞"),
        "{md}"
    );
    assert!(md.contains("(default 0, local 0, global 2)"), "{md}");
    let runs = fs::read_to_string(out.join("runs.csv")).unwrap();
    let head: Vec<&str> = runs.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let row = runs
        .lines()
        .find(|l| l.contains("generalist-incremental-16/run-2"))
        .unwrap();
    let f: Vec<&str> = row.split(',').collect();
    assert_eq!(f[col("global_unstable")], "2", "{row}");
    // The run's global reward is the mean over its 322 finite morphologies.
    let grid = GridSpec::new(registry::CARTPOLE, GridPreset::Reference);
    let finite: Vec<f64> = grid
        .global()
        .into_iter()
        .skip(2)
        .map(|p| {
            let dist = (p.i.saturating_sub(3)).max(p.j.saturating_sub(3)) as f64;
            1001.0 - 40.0 * dist - 6.0
        })
        .collect();
    let mean = finite.iter().sum::<f64>() / finite.len() as f64;
    let got: f64 = f[col("global_reward")].parse().unwrap();
    assert!((got - mean).abs() < 1e-9, "{got} vs {mean}");
}

/// CartPole's `cart-mass` lattice 0.1:0.1:2 × 0.5:0.2:2 × 1:1:2 (8 bodies), as a run's
/// configuration stores it.
fn cart_lattice() -> Vec<Vec<f64>> {
    let mut v = Vec::new();
    for m in [0.1, 0.2] {
        for l in [0.5, 0.7] {
            for c in [1.0, 2.0] {
                v.push(vec![m, l, c]);
            }
        }
    }
    v
}

/// Make the run in `dir` one learned on `bodies` of CartPole's `space`: its configuration
/// holds them (the set size their number), its grid scores are gone.
fn learn_on_bodies(dir: &Path, space: &str, bodies: &[Vec<f64>]) {
    let mut m: runfmt::Manifest<ConfigDoc> = runfmt::Manifest::read(dir).unwrap();
    let c = &mut m.config.0;
    c["set_size"] = serde_json::json!(bodies.len());
    c["bodies"] = serde_json::json!({
        "space": space,
        "source": {"lattice": {"axes": [
            {"start": 0.1, "step": 0.1, "count": 2},
            {"start": 0.5, "step": 0.2, "count": 2},
            {"start": 1.0, "step": 1.0, "count": 2}
        ]}},
        "bodies": bodies,
    });
    m.set_size = bodies.len();
    m.rehash().unwrap();
    m.write(dir).unwrap();
    for set in SetKind::TEST_SETS {
        let _ = fs::remove_file(dir.join(format!("eval/{set}-scores.csv")));
    }
}

/// Write `dir`'s scores on the body set `name` of CartPole's `space`: every score the
/// `reward` of the body.
fn score_bodies(
    dir: &Path,
    name: &str,
    space: &str,
    bodies: &[Vec<f64>],
    reward: impl Fn(&[f64]) -> f64,
) {
    use runfmt::Field::{Int, Num};
    let info = registry::CARTPOLE.info();
    let (k, sp) = info.space(space).unwrap();
    let mut header = vec!["body".to_string()];
    header.extend(sp.params.iter().map(|p| p.column_with_unit()));
    header.extend(runfmt::SCORE_COLUMNS.iter().map(|c| c.to_string()));
    let rows: Vec<Vec<runfmt::Field>> = bodies
        .iter()
        .enumerate()
        .map(|(b, v)| {
            let r = reward(v);
            let mut row = vec![Int(b as u64)];
            row.extend(v.iter().map(|&x| Num(x)));
            row.extend([Num(r), Num(r), Num(r), Int(0), Int(0)]);
            row
        })
        .collect();
    fs::create_dir_all(dir.join("eval")).unwrap();
    runfmt::write_table(
        &dir.join(runfmt::paths::body_scores(name, false)),
        &header,
        &rows,
    )
    .unwrap();
    let set = morph::BodySet::parse_csv(
        registry::CARTPOLE,
        k,
        &format!(
            "{}\n{}",
            header[1..=bodies[0].len()].join(","),
            bodies
                .iter()
                .map(|b| b.iter().map(f64::to_string).collect::<Vec<_>>().join(","))
                .collect::<Vec<_>>()
                .join("\n")
        ),
        &format!("{name}.csv"),
    )
    .unwrap();
    let about = runfmt::BodySetAbout {
        task: registry::CARTPOLE,
        space: space.into(),
        source: set.source,
        bodies: bodies.len(),
        nearest: "span".into(),
    };
    fs::write(
        dir.join(runfmt::paths::body_about(name, false)),
        serde_json::to_vec(&about).unwrap(),
    )
    .unwrap();
}

/// A reward that depends on every parameter of a cart-mass body (and on the run's seed).
fn cart_reward(seed: u64) -> impl Fn(&[f64]) -> f64 {
    move |v: &[f64]| {
        900.0 - 1000.0 * v[0] - 100.0 * v[1] - 30.0 * v.get(2).unwrap_or(&1.0) - seed as f64
    }
}

/// Runs learned on a body set and runs scored on body sets, whose sets disagree: a run with
/// no body-set scores, groups scored on different sets, two different sets of one name.
fn body_study(root: &Path) -> Vec<PathBuf> {
    let lattice = cart_lattice();
    let unseen = vec![
        vec![0.15, 0.6, 1.5],
        vec![0.15, 0.6, 2.5],
        vec![0.25, 0.6, 1.5],
    ];
    let other_unseen = vec![vec![0.3, 0.9], vec![0.4, 0.9], vec![0.3, 1.1]];
    let mut dirs = Vec::new();
    for seed in 1..=3u64 {
        for schedule in ["incremental", "random"] {
            let d = write_run(
                root,
                &Spec {
                    tag: "bodies",
                    schedule,
                    size: 1,
                    seed,
                    ..Spec::default()
                },
            );
            learn_on_bodies(&d, "cart-mass", &lattice);
            score_bodies(&d, "learning", "cart-mass", &lattice, cart_reward(seed));
            score_bodies(
                &d,
                "default",
                "cart-mass",
                &[vec![0.1, 0.5, 1.0]],
                cart_reward(seed),
            );
            // The incremental runs are scored on `unseen`, the random ones on `other`.
            if schedule == "incremental" {
                score_bodies(&d, "unseen", "cart-mass", &unseen, cart_reward(seed));
            } else {
                score_bodies(&d, "other", "cart-mass", &unseen, cart_reward(seed + 5));
            }
            dirs.push(d);
        }
        // Runs on the grid, also scored on a set named `unseen` of other bodies (of the
        // paper's space).
        let d = write_run(
            root,
            &Spec {
                tag: "grid",
                seed,
                ..Spec::default()
            },
        );
        score_bodies(&d, "unseen", "paper", &other_unseen, cart_reward(seed));
        dirs.push(d);
    }
    // A run of the incremental body-set group that was never scored.
    let d = write_run(
        root,
        &Spec {
            tag: "bodies",
            size: 1,
            seed: 4,
            ..Spec::default()
        },
    );
    learn_on_bodies(&d, "cart-mass", &lattice);
    dirs.push(d);
    dirs
}

/// The `####` section that starts with `heading`, up to the next heading.
fn subsection<'a>(md: &'a str, heading: &str) -> &'a str {
    let start = md
        .find(heading)
        .unwrap_or_else(|| panic!("no section {heading:?} in\n{md}"));
    let rest = &md[start + heading.len()..];
    let end = rest.find("\n#").map_or(rest.len(), |e| e + 1);
    &rest[..end]
}

#[test]
fn body_set_runs_are_reported_on_the_sets_they_were_scored_on_and_nothing_else() {
    let tmp = tempfile::tempdir().unwrap();
    let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
    body_study(&input);
    let summary = build(&input, &out, &ReportOptions::default()).unwrap();
    keep(&out);
    // Every run is in: 4 + 3 learned on the lattice, 3 on the grid.
    assert_eq!(
        (summary.runs, summary.groups),
        (10, 3),
        "{:?}",
        summary.skipped
    );
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        !md.contains("the report covers runs on the paper's grid"),
        "{md}"
    );
    // The unscored run is named, and in no table.
    assert!(
        md.contains("Learned on a body set but not scored on any (`bodies/generalist-incremental-1/run-4` (inc-8bodies-g5000))"),
        "{md}"
    );
    let learning = subsection(&md, "#### `bodies-learning`: 8 bodies of space `cart-mass`");
    assert!(
        learning.contains("| inc-8bodies-g5000 | 3 of 4 |"),
        "{learning}"
    );
    assert!(
        learning.contains("| random-8bodies-g5000 | 3 of 3 |"),
        "{learning}"
    );
    assert!(
        learning.contains("| yes |") && !learning.contains("| no |"),
        "{learning}"
    );
    // Two sets named `unseen`: two sets, each with its own groups, never pooled.
    let labels: Vec<&str> = md
        .lines()
        .filter_map(|l| l.strip_prefix("#### `bodies-unseen-h"))
        .collect();
    assert_eq!(labels.len(), 2, "{md}");
    assert!(!md.contains("#### `bodies-unseen`:"), "{md}");
    for l in &labels {
        let s = subsection(&md, &format!("#### `bodies-unseen-h{l}"));
        let groups = ["inc-8bodies-g5000", "inc-1-g5000"]
            .iter()
            .filter(|g| s.contains(&format!("| {g} |")))
            .count();
        assert_eq!(groups, 1, "{s}");
        assert!(s.contains("One group was scored on this set"), "{s}");
    }
    let other = subsection(&md, "#### `bodies-other`");
    assert!(
        other.contains("| random-8bodies-g5000 | 3 of 3 |"),
        "{other}"
    );
    assert!(!other.contains("inc-8bodies"), "{other}");
    // The schedules of the lattice runs are compared on the sets both were scored on only.
    let sched = section(&md, "### Training schedules");
    assert!(
        sched.contains("bodies-learning set:") && sched.contains("bodies-default set:"),
        "{sched}"
    );
    for absent in [
        "bodies-other set:",
        "bodies-unseen",
        "local set:",
        "global set:",
    ] {
        assert!(!sched.contains(absent), "{absent}: {sched}");
    }
    // The groups table says what each group learned on; the lattice groups are in no
    // set-size series, the grid group is.
    let groups = section(&md, "### Configuration groups");
    assert!(
        groups.contains(
            "| inc-8bodies-g5000 | 4 | 8 | generalist | incremental | 8 bodies of cart-mass \
             (lattice 0.1:0.1:2,0.5:0.2:2,1:1:2) |"
        ) && groups.contains("| inc-1-g5000 | 3 | 1 | generalist | incremental | grid |"),
        "{groups}"
    );
    assert!(md.contains("### Set-size series: inc-1-g5000 "), "{md}");
    // The tables: every parameter column, the sets named, the grid rows as before.
    let scores = fs::read_to_string(out.join("scores.csv")).unwrap();
    assert!(
        scores.starts_with(
            "run,task,group,seed,set,space,i,j,pole_mass_kg,pole_half_length_m,cart_mass_kg,\
             first,nearest,best\n"
        ),
        "{}",
        scores.lines().next().unwrap()
    );
    let rows = |set: &str| {
        scores
            .lines()
            .filter(|l| l.split(',').nth(4) == Some(set))
            .count()
    };
    assert_eq!(rows("bodies-learning"), 6 * 8);
    assert_eq!(rows("bodies-other"), 3 * 3);
    assert_eq!(rows("global"), 3 * 324);
    let heavy = scores
        .lines()
        .find(|l| l.contains(",bodies-other,"))
        .unwrap();
    assert!(heavy.contains(",cart-mass,0,,0.15,0.6,1.5,"), "{heavy}");
    let grid_row = scores.lines().find(|l| l.contains(",global,")).unwrap();
    assert!(
        grid_row.contains(",global,paper,0,0,0.1,0.5,,"),
        "{grid_row}"
    );
    let runs = fs::read_to_string(out.join("runs.csv")).unwrap();
    assert!(
        runs.lines()
            .next()
            .unwrap()
            .ends_with(",space,learning_bodies,body_sets"),
        "{runs}"
    );
    let run4 = runs.lines().find(|l| l.contains("run-4")).unwrap();
    assert!(
        run4.ends_with(
            ",cart-mass,\"8 bodies of cart-mass (lattice 0.1:0.1:2,0.5:0.2:2,1:1:2)\",0"
        ),
        "{run4}"
    );
    let sets = fs::read_to_string(out.join("body-sets.csv")).unwrap();
    assert_eq!(sets.lines().count(), 1 + 6 * 3 + 3);
    // The figures of a 3-parameter set: marginals per parameter and a slice.
    for f in [
        "cartpole-bodies-learning-marginals",
        "cartpole-bodies-learning-slice",
        "cartpole-bodies-other-marginals",
    ] {
        for ext in ["png", "svg", "csv"] {
            assert!(out.join(format!("{f}.{ext}")).is_file(), "{f}.{ext}");
        }
    }
    // The default slice holds the third parameter at the set's most common value (a tie of
    // 1.0 and 2.0 kg: the one nearest gym's 1.0), and says so in the figure.
    let slice = fs::read_to_string(out.join("cartpole-bodies-learning-slice.csv")).unwrap();
    let svg = fs::read_to_string(out.join("cartpole-bodies-learning-slice.svg")).unwrap();
    let texts = svg_texts(&svg).join(" ");
    assert!(
        texts.contains("cart_mass = 1 kg") && texts.contains("most common value"),
        "{texts}"
    );
    // 2 groups × 4 bodies on the slice.
    assert_eq!(slice.lines().count(), 1 + 2 * 4, "{slice}");
    // Each marginal panel says how many bodies stand behind each value (2 × 2 × 2: 4).
    let msvg = fs::read_to_string(out.join("cartpole-bodies-learning-marginals.svg")).unwrap();
    let mtexts = svg_texts(&msvg).join(" ");
    assert_eq!(
        mtexts.matches("4 bodies at each value").count(),
        3,
        "{mtexts}"
    );
    let marg = fs::read_to_string(out.join("cartpole-bodies-learning-marginals.csv")).unwrap();
    // Per parameter and value: the median over the group's runs of each run's mean.
    let median = marg
        .lines()
        .find(|l| l.starts_with("cart_mass_kg,2,4,inc-8bodies-g5000,,"))
        .unwrap();
    // Runs 1–3 at cart mass 2: mean over (m, l) of 900 − 1000m − 100l − 60 − seed
    // = 900 − 150 − 60 − 60 − seed; the median seed is 2: 628.
    assert!(median.contains(",-628,"), "{median}");
}

#[test]
fn a_slice_can_be_chosen_and_a_set_with_one_varying_parameter_has_none() {
    let tmp = tempfile::tempdir().unwrap();
    let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
    body_study(&input);
    let spec: report::SliceSpec = "cart_mass_kg,pole_mass@pole_half_length=0.7"
        .parse()
        .unwrap();
    let opts = ReportOptions {
        slice: Some(spec),
        ..ReportOptions::default()
    };
    build(&input, &out, &opts).unwrap();
    let slice = fs::read_to_string(out.join("cartpole-bodies-learning-slice.csv")).unwrap();
    let mut rdr = csv::Reader::from_reader(slice.as_bytes());
    let head = rdr.headers().unwrap().clone();
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let half = col("pole_half_length_m");
    for r in rdr.records() {
        assert_eq!(&r.unwrap()[half], "0.7");
    }
    let svg = fs::read_to_string(out.join("cartpole-bodies-learning-slice.svg")).unwrap();
    let texts = svg_texts(&svg).join(" ");
    assert!(
        texts.contains("cart mass (kg)") && texts.contains("pole_half_length = 0.7 m"),
        "{texts}"
    );
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    // A set whose bodies all have another half-length: no slice, and why.
    assert!(
        md.contains(
            "Figure `cartpole-bodies-other-slice`: skipped — --slice holds pole_half_length = \
             0.7, but every body of the set has pole_half_length = 0.6"
        ),
        "{md}"
    );
    // The paper-space set has neither parameter: the default slice, and the report says why.
    assert!(
        md.contains(
            "--slice cart_mass_kg,pole_mass: `cart_mass_kg` is not a parameter of space \
             `paper` (pole_mass, pole_half_length): the default slice is drawn"
        ),
        "{md}"
    );
    // A set in which one parameter varies: marginals, no slice, with the reason.
    let one = input.join("grid/generalist-incremental-1/run-1");
    score_bodies(
        &one,
        "line",
        "cart-mass",
        &[vec![0.1, 0.5, 1.0], vec![0.1, 0.5, 2.0]],
        cart_reward(1),
    );
    // A sample: every value once, so nothing can be held at a common value: every body is
    // drawn at its x, y, and the figure says the third parameter is not held.
    let spread: Vec<Vec<f64>> = (0..5)
        .map(|k| {
            let k = k as f64;
            vec![
                0.1 + 0.03 * k,
                0.5 + 0.07 * ((k * 3.0) % 5.0),
                0.8 + 0.11 * k,
            ]
        })
        .collect();
    score_bodies(&one, "spread", "cart-mass", &spread, cart_reward(1));
    build(&input, &out, &ReportOptions::default()).unwrap();
    let slice = fs::read_to_string(out.join("cartpole-bodies-spread-slice.csv")).unwrap();
    assert_eq!(slice.lines().count(), 1 + 5, "{slice}");
    let svg = fs::read_to_string(out.join("cartpole-bodies-spread-slice.svg")).unwrap();
    let texts = svg_texts(&svg).join(" ");
    assert!(
        texts.contains("not held") && texts.contains("cart_mass"),
        "{texts}"
    );
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("Figure `cartpole-bodies-line-slice`: skipped — only one parameter varies in the set (cart_mass)"),
        "{md}"
    );
    assert!(out.join("cartpole-bodies-line-marginals.png").is_file());
    let bad: Result<report::SliceSpec, _> = "cart_mass".parse();
    assert!(bad.is_err());
    let bad: Result<report::SliceSpec, _> = "a,b@c".parse();
    assert!(bad.is_err());
}

#[test]
fn compare_puts_body_sets_side_by_side_only_when_both_were_scored_on_them() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let lattice = cart_lattice();
    for seed in 1..=3u64 {
        for (root, shift, unseen) in [
            (&a, 0u64, vec![vec![0.15, 0.6, 1.5]]),
            (&b, 9, vec![vec![0.25, 0.6, 1.5]]),
        ] {
            let d = write_run(
                root,
                &Spec {
                    size: 1,
                    seed,
                    ..Spec::default()
                },
            );
            learn_on_bodies(&d, "cart-mass", &lattice);
            score_bodies(
                &d,
                "learning",
                "cart-mass",
                &lattice,
                cart_reward(seed + shift),
            );
            score_bodies(&d, "unseen", "cart-mass", &unseen, cart_reward(seed));
        }
    }
    let c = report::compare::compare(&a, &b, &tmp.path().join("cmp"), &ReportOptions::default())
        .unwrap();
    let md = &c.markdown;
    assert_eq!(c.matched, 1, "{md}");
    assert!(md.contains("| bodies-learning fitness | 3 | 3 |"), "{md}");
    // `unseen` holds other bodies in B: not compared.
    assert!(!md.contains("bodies-unseen"), "{md}");
    assert!(!md.contains("global fitness"), "{md}");
}

#[test]
fn a_baseline_pair_learned_on_a_body_set_is_compared_on_its_body_sets() {
    let tmp = tempfile::tempdir().unwrap();
    let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
    let lattice = cart_lattice();
    for seed in 1..=3u64 {
        for (algo, shift) in [("generalist", 0), ("baseline", 20)] {
            let d = write_run(
                &input,
                &Spec {
                    tag: "compare-evaluations",
                    algo,
                    size: 1,
                    seed,
                    stop: false,
                    max_evaluations: Some(BUDGET),
                    generations: 10,
                    evaluations: BUDGET,
                    ..Spec::default()
                },
            );
            learn_on_bodies(&d, "cart-mass", &lattice);
            score_bodies(
                &d,
                "learning",
                "cart-mass",
                &lattice,
                cart_reward(seed + shift),
            );
            // Only the generalist's runs are scored on `far`.
            if algo == "generalist" {
                score_bodies(&d, "far", "cart-mass", &lattice[..2], cart_reward(seed));
            }
        }
    }
    build(&input, &out, &ReportOptions::default()).unwrap();
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    let pair = section(&md, "### Baseline vs proposed");
    assert!(pair.contains("| bodies-learning fitness |"), "{pair}");
    for absent in ["global fitness", "local fitness", "bodies-far"] {
        assert!(!pair.contains(absent), "{absent}: {pair}");
    }
    assert!(pair.contains("(b) `bodies-learning` fitness"), "{pair}");
    let fig = fs::read_to_string(out.join("cartpole-baseline.svg")).unwrap();
    assert!(
        svg_texts(&fig)
            .iter()
            .any(|t| t.contains("(b) bodies-learning set")),
        "{:?}",
        svg_texts(&fig)
    );
}

/// The verdict cell of the claim row that starts with `claim` in `md`.
fn verdict_of<'a>(md: &'a str, claim: &str) -> &'a str {
    let line = md
        .lines()
        .find(|l| l.starts_with(&format!("| {claim} |")))
        .unwrap_or_else(|| panic!("no claim {claim:?} in\n{md}"));
    line.trim_end_matches('|')
        .rsplit('|')
        .next()
        .map(str::trim)
        .unwrap()
}

#[test]
fn verdicts_are_computed_from_the_runs_and_follow_the_data_either_way() {
    // Five runs at |M| = 1 and at |M| = 16; `slope16` decides which side has the better
    // global fitness, `gens16` which used more generations, `stop16` how the 16 ended.
    let report = |slope16: f64, gens16: u64, stop16: Option<runfmt::EndReason>| -> String {
        let tmp = tempfile::tempdir().unwrap();
        let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
        for seed in 1..=5u64 {
            write_run(
                &input,
                &Spec {
                    seed,
                    generations: 40 + seed,
                    ..Spec::default()
                },
            );
            let dir = write_run(
                &input,
                &Spec {
                    size: 16,
                    seed,
                    generations: gens16 + seed,
                    slope: slope16,
                    ..Spec::default()
                },
            );
            if let Some(reason) = stop16 {
                let mut m = runfmt::Manifest::<ConfigDoc>::read(&dir).unwrap();
                if let Some(s) = m.summary.as_mut() {
                    s.stop = Some(runfmt::RunStop {
                        reason,
                        cluster: 0,
                        patience: 300,
                        generation_budget: 5000,
                        generations_left: 0,
                        episode_budget: None,
                        episodes_left: None,
                    });
                }
                m.write(&dir).unwrap();
            }
        }
        build(&input, &out, &ReportOptions::default()).unwrap();
        let md = fs::read_to_string(out.join("report.md")).unwrap();
        let runs = fs::read_to_string(out.join("runs.csv")).unwrap();
        format!("{md}\n---runs.csv---\n{runs}")
    };
    let md = report(5.0, 80, None);
    assert!(
        md.contains("#### Verdicts: set-size series, |M| = 1 → 16"),
        "{md}"
    );
    assert_eq!(
        verdict_of(&md, "more bodies → better global fitness"),
        "holds"
    );
    assert_eq!(verdict_of(&md, "more bodies → more generations"), "holds");
    // Every run ended with one cluster on both sides.
    assert_eq!(
        verdict_of(&md, "more bodies → more clusters"),
        "cannot be decided: the samples are identical (every run 1)"
    );
    assert!(md.contains("inc-16-g5000: not recorded 5"), "{md}");

    // The other way round: |M| = 16 worse on the global set, fewer generations.
    let md = report(400.0, 10, None);
    assert_eq!(
        verdict_of(&md, "more bodies → better global fitness"),
        "does not hold"
    );
    assert_eq!(
        verdict_of(&md, "more bodies → more generations"),
        "does not hold"
    );

    // Runs that all ended by the budget cap: generations measure the cap.
    let md = report(5.0, 80, Some(runfmt::EndReason::GenerationBudget));
    assert_eq!(
        verdict_of(&md, "more bodies → more generations"),
        "cannot be decided: every run of size 16 ended by the budget cap (the count measures \
         the cap)"
    );
    assert!(md.contains("inc-16-g5000: budget 5"), "{md}");
    // runs.csv says why each run ended.
    let stops: Vec<&str> = md
        .split("\n---runs.csv---\n")
        .nth(1)
        .unwrap()
        .lines()
        .filter(|l| l.contains(",inc-16-g5000,"))
        .map(|l| l.rsplit(',').next().unwrap())
        .collect();
    assert_eq!(stops, ["generation_budget"; 5]);
    assert!(md.contains("The sides ended differently"), "{md}");
    // Fitness claims are not touched by how the runs ended.
    assert_eq!(
        verdict_of(&md, "more bodies → better global fitness"),
        "holds"
    );
}

#[test]
fn the_set_size_series_says_whether_its_one_body_runs_reach_the_tasks_learning_floor() {
    // Walker2d's floor (`registry::MediumBudget`) is a median default-body reward of 1,000.
    let floor = registry::WALKER2D.info().study.medium.unwrap().floor;
    assert_eq!(floor, 1000);
    let report = |task: registry::Task, base: f64| -> String {
        let tmp = tempfile::tempdir().unwrap();
        let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
        for seed in 1..=3u64 {
            for size in [1, 16] {
                write_run(
                    &input,
                    &Spec {
                        task,
                        size,
                        seed,
                        base,
                        ..Spec::default()
                    },
                );
            }
        }
        build(&input, &out, &ReportOptions::default()).unwrap();
        fs::read_to_string(out.join("report.md")).unwrap()
    };
    // The seeds' rewards on the default body are base − 3, − 6, − 9: median base − 6.
    let md = report(registry::WALKER2D, 1306.0);
    assert!(
        md.contains(
            "Learning floor (the task's `--budget medium` floor): the inc-1-g5000 runs' median \
             default-body reward is 1300.00 against 1000: met, they learned the task."
        ),
        "{md}"
    );
    let md = report(registry::WALKER2D, 1005.0);
    assert!(
        md.contains("median default-body reward is 999.00 against 1000: not met: they have not"),
        "{md}"
    );
    // CartPole has no medium budget, hence no floor.
    let md = report(registry::CARTPOLE, 1001.0);
    assert!(md.contains("#### Verdicts: set-size series"), "{md}");
    assert!(!md.contains("Learning floor"), "{md}");
}

#[test]
fn a_learning_set_series_compares_its_sets_on_the_bodies_they_share_and_follows_the_data() {
    // Five runs learned on `few` (2 bodies) and five on `many` (the 8-body lattice), all
    // scored on `unseen` and the default body; `gain` is what `many` gains on `unseen`.
    let few = vec![vec![0.1, 0.5, 1.0], vec![0.2, 0.5, 1.0]];
    let many = cart_lattice();
    let unseen = vec![vec![0.15, 0.6, 1.5], vec![0.25, 0.6, 1.5]];
    let report = |gain: f64| -> String {
        let tmp = tempfile::tempdir().unwrap();
        let (input, out) = (tmp.path().join("runs"), tmp.path().join("out"));
        for seed in 1..=5u64 {
            for (name, bodies, plus, gens) in [("few", &few, 0.0, 20), ("many", &many, gain, 60)] {
                let d = write_run(
                    &input,
                    &Spec {
                        tag: name,
                        seed,
                        generations: gens + seed,
                        ..Spec::default()
                    },
                );
                learn_on_bodies(&d, "cart-mass", bodies);
                edit_config(&d, |c| c["bodies"]["name"] = serde_json::json!(name));
                let reward = cart_reward(seed);
                score_bodies(&d, "learning", "cart-mass", bodies, &reward);
                score_bodies(&d, "default", "cart-mass", &[vec![0.1, 0.5, 1.0]], &reward);
                score_bodies(&d, "unseen", "cart-mass", &unseen, |v: &[f64]| {
                    reward(v) + plus
                });
            }
        }
        build(&input, &out, &ReportOptions::default()).unwrap();
        fs::read_to_string(out.join("report.md")).unwrap()
    };
    let md = report(50.0);
    let series = section(&md, "### Learning-set series: ");
    assert!(
        series.starts_with("inc-few-2bodies-g5000, inc-many-8bodies-g5000 "),
        "{series}"
    );
    assert!(
        series.contains("(`bodies-default`, `bodies-unseen`)"),
        "the sets both groups were scored on, not their learning sets: {series}"
    );
    assert!(
        series.contains("Fitness on `bodies-unseen` between the groups:"),
        "{series}"
    );
    assert!(
        md.contains(
            "#### Verdicts: learning-set series, inc-few-2bodies-g5000 → inc-many-8bodies-g5000"
        ),
        "{md}"
    );
    assert_eq!(
        verdict_of(&md, "more bodies → better fitness on `bodies-unseen`"),
        "holds"
    );
    assert_eq!(verdict_of(&md, "more bodies → more generations"), "holds");
    // Both sides scored alike on the default body.
    assert!(
        verdict_of(
            &md,
            "fewer bodies → better default-body fitness (specialists)"
        )
        .starts_with("cannot be decided"),
        "{md}"
    );
    // The groups' own learning sets are labelled by their names and compared with nothing.
    assert!(md.contains("#### `bodies-learning-many`: 8 bodies"), "{md}");
    assert!(
        !md.contains("more bodies → better fitness on `bodies-learning"),
        "{md}"
    );
    // The groups table names the sets and puts both in the series.
    let groups = section(&md, "### Configuration groups");
    assert!(
        groups.contains("`few`: 2 bodies of cart-mass") && groups.contains("learning-set series"),
        "{groups}"
    );

    // The data the other way: `many` worse on `unseen`.
    let md = report(-50.0);
    assert_eq!(
        verdict_of(&md, "more bodies → better fitness on `bodies-unseen`"),
        "does not hold"
    );
}
