//! `report.md`: the tables, the tests and links to the figures.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use registry::Task;

use crate::figures::{self, Outcome, SizedGroup, TaskData};
use crate::{stats, Error, GroupKey, ReportOptions, RunMetrics, Skipped, Summary};

/// Runs per schedule at one set size.
type ScheduleGroups<'a> = Vec<(String, &'a [RunMetrics])>;

const SET_NAMES: [&str; 3] = ["default", "local", "global"];

/// Schedules in the paper's order; others follow alphabetically.
fn schedule_rank(s: &str) -> (usize, String) {
    let k = ["incremental", "random", "walk1", "walk5"]
        .iter()
        .position(|x| *x == s)
        .unwrap_or(4);
    (k, s.to_string())
}

fn arrange<'a>(task: Task, groups: &'a BTreeMap<GroupKey, Vec<RunMetrics>>) -> TaskData<'a> {
    let mine = || groups.iter().filter(move |(k, _)| k.task == task);
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for (k, v) in mine().filter(|(k, _)| k.algo != "baseline") {
        *counts.entry(k.schedule.as_str()).or_default() += v.len();
    }
    let schedule = if counts.contains_key("incremental") {
        "incremental".to_string()
    } else {
        counts
            .iter()
            .max_by(|a, b| a.1.cmp(b.1).then_with(|| b.0.cmp(a.0)))
            .map(|(s, _)| s.to_string())
            .unwrap_or_else(|| "incremental".to_string())
    };
    let mut main: Vec<SizedGroup> = mine()
        .filter(|(k, _)| k.algo != "baseline" && k.schedule == schedule)
        .map(|(k, v)| (k.set_size, v.as_slice()))
        .collect();
    main.sort_by_key(|g| g.0);
    let mut baseline: Vec<SizedGroup> = mine()
        .filter(|(k, _)| k.algo == "baseline")
        .map(|(k, v)| (k.set_size, v.as_slice()))
        .collect();
    baseline.sort_by_key(|g| g.0);
    let mut by_schedule: BTreeMap<usize, Vec<(String, &[RunMetrics])>> = BTreeMap::new();
    for (k, v) in mine().filter(|(k, _)| k.algo != "baseline") {
        by_schedule
            .entry(k.set_size)
            .or_default()
            .push((k.schedule.clone(), v.as_slice()));
    }
    for v in by_schedule.values_mut() {
        v.sort_by_key(|(s, _)| schedule_rank(s));
    }
    TaskData {
        task,
        schedule,
        main,
        baseline,
        by_schedule,
    }
}

fn f2(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_string(), |v| format!("{v:.2}"))
}

fn fp(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.2e}")
    } else {
        format!("{p:.4}")
    }
}

/// One row of a pairwise test table.
struct PairTest {
    a: String,
    b: String,
    na: usize,
    nb: usize,
    mwu: Option<stats::MannWhitney>,
    holm: Option<f64>,
    a12: Option<f64>,
}

/// All pairs (in order) with MWU, Holm over the pairs that could be tested, and Â12.
fn pairwise(samples: &[(String, Vec<f64>)]) -> Vec<PairTest> {
    let mut rows = Vec::new();
    for x in 0..samples.len() {
        for y in x + 1..samples.len() {
            let (a, xa) = &samples[x];
            let (b, yb) = &samples[y];
            rows.push(PairTest {
                a: a.clone(),
                b: b.clone(),
                na: xa.len(),
                nb: yb.len(),
                mwu: stats::mann_whitney_u(xa, yb),
                holm: None,
                a12: stats::a12(xa, yb),
            });
        }
    }
    let tested: Vec<usize> = (0..rows.len()).filter(|&k| rows[k].mwu.is_some()).collect();
    let ps: Vec<f64> = tested
        .iter()
        .filter_map(|&k| rows[k].mwu.map(|m| m.p))
        .collect();
    for (&k, adj) in tested.iter().zip(stats::holm(&ps)) {
        rows[k].holm = Some(adj);
    }
    rows
}

fn pair_table(md: &mut String, first: &str, rows: &[PairTest]) {
    let _ = writeln!(
        md,
        "| {first} A | {first} B | n A | n B | U (A) | p | p (Holm) | Â12 (A > B) |"
    );
    let _ = writeln!(md, "|---|---|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        let (u, p) = r.mwu.map_or(("–".into(), "–".into()), |m| {
            (format!("{:.1}", m.u), fp(m.p))
        });
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.a,
            r.b,
            r.na,
            r.nb,
            u,
            p,
            r.holm.map_or("–".into(), fp),
            f2(r.a12),
        );
    }
    md.push('\n');
}

fn mean_std(v: &[f64]) -> String {
    match (stats::mean(v), stats::std_sample(v)) {
        (Some(m), Some(s)) => format!("{m:.2} ± {s:.2}"),
        _ => "–".into(),
    }
}

fn rel_increase(a: Option<f64>, b: Option<f64>) -> String {
    match (a, b) {
        (Some(a), Some(b)) if a != 0.0 => format!("{:+.2}%", (b / a - 1.0) * 100.0),
        _ => "–".into(),
    }
}

fn figure_line(
    md: &mut String,
    outcome: Outcome,
    label: &str,
    name: &str,
    out: &Path,
    summary: &mut Summary,
    files: &mut Vec<PathBuf>,
) {
    match outcome {
        Outcome::Written(paths) => {
            let rel = |p: &PathBuf| {
                p.strip_prefix(out)
                    .unwrap_or(p)
                    .to_string_lossy()
                    .into_owned()
            };
            let png = paths
                .iter()
                .find(|p| p.extension().is_some_and(|e| e == "png"));
            let svg = paths
                .iter()
                .find(|p| p.extension().is_some_and(|e| e == "svg"));
            let _ = write!(md, "- {label}:");
            if let Some(p) = png {
                let _ = write!(md, " [PNG]({})", rel(p));
            }
            if let Some(p) = svg {
                let _ = write!(md, " [SVG]({})", rel(p));
            }
            md.push('\n');
            if let Some(p) = png {
                let _ = writeln!(md, "\n  ![{label}]({})\n", rel(p));
            }
            files.extend(paths);
        }
        Outcome::Skipped(reason) => {
            let _ = writeln!(md, "- {label}: skipped — {reason}.");
            summary.skipped.push(Skipped {
                what: format!("figure {name}"),
                reason,
            });
        }
    }
}

pub(crate) fn write(
    groups: &BTreeMap<GroupKey, Vec<RunMetrics>>,
    out: &Path,
    opts: &ReportOptions,
    summary: &mut Summary,
    files: &mut Vec<PathBuf>,
) -> Result<String, Error> {
    let tasks: BTreeSet<Task> = groups.keys().map(|k| k.task).collect();
    let data: Vec<TaskData> = tasks.iter().map(|&t| arrange(t, groups)).collect();
    let mut md = String::new();
    let _ = writeln!(md, "# Generalist controllers: report\n");
    let _ = writeln!(
        md,
        "Computed by the `report` crate from {} finished run(s) in {} group(s) \
         (task × algorithm × schedule × learning-set size).\n",
        summary.runs,
        groups.len()
    );
    let _ = writeln!(
        md,
        "- Fitness = −reward, as in the paper: lower is better.\n\
         - Score: `{}` (the `{}` column of `eval/SET-scores.csv`; `first` = first cluster's \
         controller, `nearest` = controller owning the nearest learning cell, `best` = best \
         controller of the ensemble). A run's fitness on a set is the mean over the set's \
         morphologies.\n\
         - Handled well: reward ≥ {}.\n\
         - Heatmaps: per cell, the {} over runs of the fitness.\n\
         - Tests: two-sided Mann–Whitney U (scipy's defaults: exact when a sample has ≤ 8 \
         values and there are no ties, otherwise normal approximation with tie and continuity \
         correction); Holm-adjusted within each table; Vargha–Delaney Â12 = P(A > B) + ½·P(A = B) \
         on fitness (below 0.5: A tends to lower, i.e. better, fitness).\n\
         - Standard deviations are sample standard deviations (n − 1).\n",
        opts.score,
        opts.score,
        opts.handled.map_or(
            "the task's paper threshold (800 / 280 / 1800 / 1800)".to_string(),
            |t| t.to_string()
        ),
        opts.heatmap_stat.name(),
    );

    if groups.is_empty() {
        let _ = writeln!(md, "No finished runs were found.\n");
    }

    // Table 1: clusters.
    let sizes: BTreeSet<usize> = data
        .iter()
        .flat_map(|d| d.main.iter().map(|g| g.0))
        .collect();
    if !data.is_empty() {
        let _ = writeln!(
            md,
            "## Table 1: number of clusters (mean ± std over runs)\n"
        );
        let _ = write!(md, "| task |");
        for s in &sizes {
            let _ = write!(md, " {s} |");
        }
        let _ = write!(md, "\n|---|");
        for _ in &sizes {
            md.push_str("---:|");
        }
        md.push('\n');
        for d in &data {
            let _ = write!(md, "| {} |", d.task);
            for s in &sizes {
                let cell = d
                    .main
                    .iter()
                    .find(|g| g.0 == *s)
                    .map(|g| {
                        let v: Vec<f64> =
                            g.1.iter()
                                .filter_map(|m| m.run.cluster_count().map(|c| c as f64))
                                .collect();
                        mean_std(&v)
                    })
                    .unwrap_or_else(|| "–".into());
                let _ = write!(md, " {cell} |");
            }
            md.push('\n');
        }
        md.push('\n');

        let _ = writeln!(md, "## Generations and evaluations\n");
        let _ = writeln!(
            md,
            "| task | set size | runs | mean generations | mean evaluations |\n|---|---:|---:|---:|---:|"
        );
        let mut increases = String::new();
        for d in &data {
            let mut means = Vec::new();
            for (size, runs) in &d.main {
                let g: Vec<f64> = runs
                    .iter()
                    .filter_map(|m| m.run.total_generations().map(|v| v as f64))
                    .collect();
                let e: Vec<f64> = runs
                    .iter()
                    .filter_map(|m| m.run.total_evaluations().map(|v| v as f64))
                    .collect();
                let (mg, me) = (stats::mean(&g), stats::mean(&e));
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | {} |",
                    d.task,
                    size,
                    runs.len(),
                    f2(mg),
                    f2(me)
                );
                means.push((*size, mg, me));
            }
            if let (Some(a), Some(b)) = (means.first(), means.last()) {
                if a.0 != b.0 {
                    let _ = writeln!(
                        increases,
                        "- {}: from |M| = {} to |M| = {}: generations {}, evaluations {}",
                        d.task,
                        a.0,
                        b.0,
                        rel_increase(a.1, b.1),
                        rel_increase(a.2, b.2)
                    );
                }
            }
        }
        md.push('\n');
        if !increases.is_empty() {
            let _ = writeln!(
                md,
                "Relative increase of the mean from the smallest to the largest set size:\n\n{increases}"
            );
        }
    }

    for d in &data {
        task_section(&mut md, d, out, opts, summary, files)?;
    }

    if !summary.skipped.is_empty() {
        let _ = writeln!(md, "## Skipped\n");
        for s in &summary.skipped {
            let _ = writeln!(md, "- `{}`: {}", s.what, s.reason);
        }
        md.push('\n');
    }
    Ok(md)
}

fn task_section(
    md: &mut String,
    d: &TaskData,
    out: &Path,
    opts: &ReportOptions,
    summary: &mut Summary,
    files: &mut Vec<PathBuf>,
) -> Result<(), Error> {
    let t = d.task.name();
    let _ = writeln!(md, "## {t}\n");
    if d.main.is_empty() {
        let _ = writeln!(md, "No generalist runs.\n");
    } else {
        let _ = writeln!(
            md,
            "Generalist runs of schedule `{}`. Parameters: {} × {}.\n",
            d.schedule,
            d.task.info().params[0].label(),
            d.task.info().params[1].label()
        );
    }

    let _ = writeln!(md, "### Figures\n");
    let stem = |n: &str| out.join(format!("{t}-{n}"));
    type Draw<'a> = &'a dyn Fn(&Path) -> Result<Outcome, Error>;
    let generalist_figures: [(&str, &str, Draw<'_>); 3] = [
        (
            "sets",
            "(a)–(d) fitness per learning-set size and morphologies handled well",
            &|p| figures::sets_figure(d, p),
        ),
        (
            "heatmaps",
            "(e)/(f) global-set heatmaps, smallest and largest set size",
            &|p| figures::heatmap_figure(d, opts, p),
        ),
        (
            "trends",
            "fitness trends at the largest set size (dashed: restart after branching)",
            &|p| figures::trends_figure(d, opts, p),
        ),
    ];
    for (name, label, draw) in generalist_figures {
        let o = if d.main.is_empty() {
            Outcome::Skipped("no generalist runs".into())
        } else {
            draw(&stem(name))?
        };
        figure_line(md, o, label, &format!("{t}-{name}"), out, summary, files);
    }

    // Baseline.
    let common = d
        .baseline
        .iter()
        .rev()
        .find_map(|(s, b)| d.main.iter().find(|g| g.0 == *s).map(|g| (*s, g.1, *b)));
    let mut baseline_md = String::new();
    let o = match (d.baseline.is_empty(), common) {
        (true, _) => Outcome::Skipped("no baseline runs".into()),
        (false, None) => {
            Outcome::Skipped("no set size with both baseline and generalist runs".into())
        }
        (false, Some((size, prop, base))) => {
            let (xa, yb) = (figures::set_values(prop, 2), figures::set_values(base, 2));
            let test = stats::mann_whitney_u(&xa, &yb);
            let a12 = stats::a12(&xa, &yb);
            let line = test.map_or("MWU: –".to_string(), |m| format!("MWU p = {}", fp(m.p)));
            let _ = writeln!(
                baseline_md,
                "At |M| = {size}: global-set fitness, proposed (n = {}) median {} [IQR {}] vs \
                 baseline (n = {}) median {} [IQR {}]; U = {}, p = {}, Â12 (proposed > baseline) \
                 = {}.\n",
                xa.len(),
                f2(stats::median(&xa)),
                f2(stats::iqr(&xa)),
                yb.len(),
                f2(stats::median(&yb)),
                f2(stats::iqr(&yb)),
                test.map_or("–".into(), |m| format!("{:.1}", m.u)),
                test.map_or("–".into(), |m| fp(m.p)),
                f2(a12),
            );
            let ev = |runs: &[RunMetrics]| {
                let v: Vec<f64> = runs
                    .iter()
                    .filter_map(|m| m.run.total_evaluations().map(|e| e as f64))
                    .collect();
                f2(stats::mean(&v))
            };
            let _ = writeln!(
                baseline_md,
                "Mean evaluations per run: proposed {}, baseline {}.\n",
                ev(prop),
                ev(base)
            );
            figures::baseline_figure(size, prop, base, &line, &stem("baseline"))?
        }
    };
    figure_line(
        md,
        o,
        "baseline vs proposed at equal evaluations",
        &format!("{t}-baseline"),
        out,
        summary,
        files,
    );

    // Schedules.
    let several: Vec<(usize, &ScheduleGroups)> = d
        .by_schedule
        .iter()
        .filter(|(_, v)| v.len() >= 2)
        .map(|(s, v)| (*s, v))
        .collect();
    let chosen = several
        .iter()
        .find(|(s, _)| *s == opts.schedule_set_size)
        .or_else(|| several.last());
    let mut schedule_md = String::new();
    let o = match chosen {
        None => Outcome::Skipped("runs of fewer than two schedules at every set size".into()),
        Some((size, groups)) => {
            if *size != opts.schedule_set_size {
                let _ = writeln!(
                    schedule_md,
                    "No set size {} with several schedules; using |M| = {size}.\n",
                    opts.schedule_set_size
                );
            }
            for (k, set) in [(1usize, "local"), (2, "global")] {
                let samples: Vec<(String, Vec<f64>)> = groups
                    .iter()
                    .map(|(s, r)| (s.clone(), figures::set_values(r, k)))
                    .collect();
                let _ = writeln!(schedule_md, "{set} set, |M| = {size}:\n");
                let _ = writeln!(
                    schedule_md,
                    "| schedule | runs | median | IQR |\n|---|---:|---:|---:|"
                );
                for (s, v) in &samples {
                    let _ = writeln!(
                        schedule_md,
                        "| {s} | {} | {} | {} |",
                        v.len(),
                        f2(stats::median(v)),
                        f2(stats::iqr(v))
                    );
                }
                schedule_md.push('\n');
                pair_table(&mut schedule_md, "schedule", &pairwise(&samples));
            }
            figures::schedules_figure(*size, groups, &stem("schedules"))?
        }
    };
    figure_line(
        md,
        o,
        "training schedules compared",
        &format!("{t}-schedules"),
        out,
        summary,
        files,
    );
    md.push('\n');

    if !d.main.is_empty() {
        let _ = writeln!(
            md,
            "### Fitness per learning-set size (median [IQR] over runs)\n"
        );
        let _ = writeln!(
            md,
            "| set size | runs | default | local | global | handled well |\n|---:|---:|---:|---:|---:|---:|"
        );
        for (size, runs) in &d.main {
            let mut row = format!("| {size} | {} |", runs.len());
            for k in 0..3 {
                let v = figures::set_values(runs, k);
                let _ = write!(row, " {} [{}] |", f2(stats::median(&v)), f2(stats::iqr(&v)));
            }
            let h = figures::handled_values(runs);
            let _ = write!(row, " {} [{}] |", f2(stats::median(&h)), f2(stats::iqr(&h)));
            let _ = writeln!(md, "{row}");
        }
        md.push('\n');
        let global_size = d
            .main
            .iter()
            .flat_map(|(_, r)| {
                r.iter()
                    .filter_map(|m| m.run.scores[2].as_ref().map(Vec::len))
            })
            .max();
        if let Some(n) = global_size {
            let _ = writeln!(
                md,
                "Handled well counts morphologies of the global set ({n} cells) with reward ≥ \
                 threshold.\n"
            );
        }
        if d.main.len() >= 2 {
            let _ = writeln!(md, "### Pairwise tests between set sizes\n");
            for (k, set) in SET_NAMES.iter().enumerate() {
                let samples: Vec<(String, Vec<f64>)> = d
                    .main
                    .iter()
                    .map(|(s, r)| (s.to_string(), figures::set_values(r, k)))
                    .collect();
                let _ = writeln!(md, "{set} set:\n");
                pair_table(md, "size", &pairwise(&samples));
            }
        }
    }
    if !baseline_md.is_empty() {
        let _ = writeln!(md, "### Baseline vs proposed\n\n{baseline_md}");
    }
    if !schedule_md.is_empty() {
        let _ = writeln!(md, "### Training schedules\n\n{schedule_md}");
    }
    Ok(())
}
