//! `report.md`: the groups, the paper's comparisons with their tests and intervals, links to
//! the figures and tables.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use registry::Task;

use crate::figures::{self, Outcome};
use crate::groups::{self, Group, Pair, Schedules, Series, TaskPlan};
use crate::{stats, tidy, Error, ReportOptions, RunMetrics, Skipped, Summary};

const SET_NAMES: [&str; 3] = ["default", "local", "global"];

pub(crate) fn f2(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_string(), |v| format!("{v:.2}"))
}

pub(crate) fn fp(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.2e}")
    } else {
        format!("{p:.4}")
    }
}

/// The finite values of `v`, and how many were not finite.
fn finite(v: &[f64]) -> (Vec<f64>, usize) {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len() - f.len();
    (f, n)
}

/// ` (k non-finite left out)` when k > 0.
fn left_out(k: usize) -> String {
    if k == 0 {
        String::new()
    } else {
        format!(" ({k} non-finite left out)")
    }
}

/// `median [IQR]` of the finite values (a statistic never sees ±∞; it says how many it left
/// out).
pub(crate) fn med_iqr(v: &[f64]) -> String {
    let (v, k) = finite(v);
    match stats::quartiles(&v) {
        Some([a, m, b]) => format!("{m:.2} [{:.2}]{}", b - a, left_out(k)),
        None => format!("–{}", left_out(k)),
    }
}

/// `mean [lo, hi]` with the bootstrap 95 % interval, of the finite values.
pub(crate) fn mean_ci(v: &[f64]) -> String {
    let (v, k) = finite(v);
    match stats::bootstrap_mean(&v) {
        Some((m, [lo, hi])) => format!("{m:.2} [{lo:.2}, {hi:.2}]{}", left_out(k)),
        None => format!("–{}", left_out(k)),
    }
}

/// A paragraph on the morphology scores left out of the runs' set means because an episode
/// went unstable (scored −∞), or nothing when there were none.
fn unstable_note<'a>(md: &mut String, runs: impl IntoIterator<Item = &'a RunMetrics>) {
    let (mut per, mut hit) = ([0usize; 3], 0usize);
    for r in runs {
        hit += usize::from(r.left_out.iter().any(|&k| k > 0));
        for (p, k) in per.iter_mut().zip(r.left_out) {
            *p += k;
        }
    }
    let total: usize = per.iter().sum();
    if total > 0 {
        let _ = writeln!(
            md,
            "Unstable episodes: {total} morphology score(s) of {hit} run(s) were −∞ (the \
             simulation went unstable) and are left out of those runs' set means above \
             (default {}, local {}, global {}); `runs.csv` counts them per run \
             (`default_unstable`, `local_unstable`, `global_unstable`).\n",
            per[0], per[1], per[2]
        );
    }
}

/// The handled-well count of the run with the median global fitness (the lower median for
/// an even number of runs): the paper's counts are one controller's, not a mean.
fn median_run_handled(runs: &[RunMetrics]) -> Option<usize> {
    let mut v: Vec<(f64, usize)> = runs
        .iter()
        .filter_map(|r| Some((r.fitness[2]?, r.handled?)))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mid = v.len().checked_sub(1)? / 2;
    v.get(mid).map(|x| x.1)
}

fn mean_std(v: &[f64]) -> String {
    match (stats::mean(v), stats::std_sample(v)) {
        (Some(m), Some(s)) => format!("{m:.2} ± {s:.2}"),
        _ => "–".into(),
    }
}

/// `+72.10 % [50.20, 98.00]`.
pub(crate) fn increase_ci(a: &[f64], b: &[f64]) -> String {
    match stats::bootstrap_relative_increase(a, b) {
        Some((p, [lo, hi])) => format!("{p:+.2} % [95 % CI {lo:+.2}, {hi:+.2}]"),
        None => "–".into(),
    }
}

/// One row of a pairwise test table.
#[derive(Clone, Debug)]
pub(crate) struct PairTest {
    pub a: String,
    pub b: String,
    pub na: usize,
    pub nb: usize,
    pub mwu: Option<stats::MannWhitney>,
    pub holm: Option<f64>,
    pub a12: Option<f64>,
}

/// All pairs (in order) with MWU, Holm over the pairs that could be tested, and Â12.
pub(crate) fn pairwise(samples: &[(String, Vec<f64>)]) -> Vec<PairTest> {
    let mut rows = Vec::new();
    for x in 0..samples.len() {
        for y in x + 1..samples.len() {
            let (a, xa) = &samples[x];
            let (b, yb) = &samples[y];
            rows.push(test(a, xa, b, yb));
        }
    }
    holm_fill(&mut rows);
    rows
}

pub(crate) fn test(a: &str, xa: &[f64], b: &str, yb: &[f64]) -> PairTest {
    PairTest {
        a: a.to_string(),
        b: b.to_string(),
        na: xa.len(),
        nb: yb.len(),
        mwu: stats::mann_whitney_u(xa, yb),
        holm: None,
        a12: stats::a12(xa, yb),
    }
}

/// Holm-adjust the p-values of the rows that could be tested.
pub(crate) fn holm_fill(rows: &mut [PairTest]) {
    let tested: Vec<usize> = (0..rows.len()).filter(|&k| rows[k].mwu.is_some()).collect();
    let ps: Vec<f64> = tested
        .iter()
        .filter_map(|&k| rows[k].mwu.map(|m| m.p))
        .collect();
    for (&k, adj) in tested.iter().zip(stats::holm(&ps)) {
        rows[k].holm = Some(adj);
    }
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

/// Where the report's files go and what it has written.
struct Sink<'a> {
    out: &'a Path,
    summary: &'a mut Summary,
}

impl Sink<'_> {
    fn rel(&self, p: &Path) -> String {
        p.strip_prefix(self.out)
            .unwrap_or(p)
            .to_string_lossy()
            .into_owned()
    }

    /// A figure's links, image and caption (or why it was left out).
    fn figure(&mut self, md: &mut String, outcome: Outcome, name: &str, caption: &str) {
        match outcome {
            Outcome::Written(paths) => {
                let find = |ext: &str| {
                    paths
                        .iter()
                        .find(|p| p.extension().is_some_and(|e| e == ext))
                        .map(|p| self.rel(p))
                };
                let (png, svg, csv) = (find("png"), find("svg"), find("csv"));
                if let Some(p) = &png {
                    let _ = writeln!(md, "![{name}]({p})\n");
                }
                let _ = write!(md, "*Figure `{name}`.* {caption}");
                for (label, f) in [("PNG", &png), ("SVG", &svg), ("data (CSV)", &csv)] {
                    if let Some(f) = f {
                        let _ = write!(md, " [{label}]({f})");
                    }
                }
                md.push_str("\n\n");
                self.summary.written.extend(paths);
            }
            Outcome::Skipped(reason) => {
                let _ = writeln!(md, "- Figure `{name}`: skipped — {reason}.\n");
                self.summary.skipped.push(Skipped {
                    what: format!("figure {name}"),
                    reason,
                });
            }
        }
    }
}

/// The level at which a morphology of `task` counts as handled well.
fn level(task: Task, opts: &ReportOptions) -> f64 {
    opts.handled.unwrap_or_else(|| task.info().threshold)
}

/// Size of the global set the runs of `gs` were scored on.
fn global_cells<'a>(gs: impl IntoIterator<Item = &'a Group>) -> usize {
    gs.into_iter()
        .flat_map(|g| g.runs.iter())
        .filter_map(|m| m.run.scores[2].as_ref().map(Vec::len))
        .max()
        .unwrap_or(morph::GLOBAL_SIDE * morph::GLOBAL_SIDE)
}

/// The labels of groups `idx`: `inc-1-g400, inc-16-g400`.
fn ids(groups: &[Group], idx: &[usize]) -> String {
    let names: Vec<&str> = idx.iter().map(|&k| groups[k].id.as_str()).collect();
    names.join(", ")
}

/// The file-name suffix of the k-th comparison of a kind (`""`, `-2`, `-3`, …).
fn suffix(k: usize) -> String {
    if k == 0 {
        String::new()
    } else {
        format!("-{}", k + 1)
    }
}

pub(crate) fn write(
    groups: &[Group],
    out: &Path,
    opts: &ReportOptions,
    summary: &mut Summary,
) -> Result<String, Error> {
    let plans = groups::plan(groups);
    let mut md = String::new();
    let _ = writeln!(md, "# Generalist controllers: report\n");
    let _ = writeln!(
        md,
        "Computed by the `report` crate from {} finished run(s) in {} configuration group(s).\n",
        summary.runs,
        groups.len()
    );
    if let Some(p) = &summary.study {
        let _ = writeln!(
            md,
            "**Study progress** (`study.json`): {} of {} planned runs are finished, scored and \
             in this report{}.\n",
            p.reported,
            p.planned,
            if p.reported < p.planned {
                "; the others are left out until they are"
            } else {
                ""
            }
        );
        if p.reported < p.planned {
            let _ = writeln!(
                md,
                "| planned group | planned | in the report |\n|---|---:|---:|"
            );
            for (g, n, k) in &p.groups {
                let _ = writeln!(md, "| {g} | {n} | {k} |");
            }
            md.push('\n');
        }
    }
    let levels: Vec<String> = plans
        .iter()
        .map(|p| format!("{} {}", p.task, tidy::num(level(p.task, opts))))
        .collect();
    let _ = writeln!(
        md,
        "- Fitness = −reward, as in the paper: lower is better.\n\
         - Score: `{score}` (the `{score}` column of `eval/SET-scores.csv`; `first` = first \
         cluster's controller, `nearest` = controller owning the nearest learning cell, `best` = \
         best controller of the ensemble). A run's fitness on a set is the mean over the set's \
         morphologies.\n\
         - Handled well: a morphology of the global set with reward ≥ a fixed level per task ({}; \
         {}), whatever the runs were trained to.\n\
         - Groups: runs are pooled only when their whole configuration but `run.seed` is the \
         same; each section names the groups it uses.\n\
         - Heatmaps: per cell, the {} over runs of the fitness.\n\
         - Tests: two-sided Mann–Whitney U (scipy's defaults: exact when a sample has ≤ 8 \
         values and there are no ties, otherwise normal approximation with tie and continuity \
         correction); Holm-adjusted within each table; Vargha–Delaney Â12 = P(A > B) + ½·P(A = B) \
         on fitness (below 0.5: A tends to lower, i.e. better, fitness).\n\
         - Means carry percentile-bootstrap 95 % intervals (10,000 resamples, SplitMix64 seeded \
         with {} for every interval, numpy's linear percentiles), medians their interquartile \
         range.\n\
         - Standard deviations are sample standard deviations (n − 1).\n",
        levels.join(", "),
        if opts.handled.is_some() {
            "set by `--handled`"
        } else {
            "the task's paper threshold; `generalist report --handled R` sets another"
        },
        opts.heatmap_stat.name(),
        stats::BOOTSTRAP_SEED,
        score = opts.score,
    );
    if groups.is_empty() {
        let _ = writeln!(md, "No finished runs were found.\n");
    }
    table_1(&mut md, groups, &plans);

    let mut sink = Sink { out, summary };
    for plan in &plans {
        task_section(&mut md, groups, plan, opts, &mut sink)?;
    }

    let _ = writeln!(md, "## Tables\n");
    let runs = out.join("runs.csv");
    let scores = out.join("scores.csv");
    let rt = tidy::runs_table(groups, opts.score);
    let st = tidy::scores_table(groups);
    sink.summary.written.push(rt.write(&runs)?);
    sink.summary.written.push(st.write(&scores)?);
    let _ = writeln!(
        md,
        "- [runs.csv](runs.csv): one row per run ({} rows): its directory, task, group, \
         configuration hash (without the seed), algorithm, schedule, set size, seed, clusters, \
         generations, evaluations, mean reward on the default, local and global sets (score \
         `{}`), morphologies handled well.\n\
         - [scores.csv](scores.csv): one row per run × set × morphology ({} rows): the cell \
         `i`, `j`, the body parameters with their units, the three scores `first`, `nearest`, \
         `best` (rewards).\n\
         - Beside every figure, `FIGURE.csv` holds the numbers it shows.\n",
        rt.len(),
        opts.score,
        st.len()
    );

    let skipped = &sink.summary.skipped;
    if !skipped.is_empty() {
        let _ = writeln!(md, "## Skipped\n");
        let mut by: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
        for s in skipped {
            by.entry(s.reason.as_str())
                .or_default()
                .push(s.what.as_str());
        }
        for (reason, whats) in by {
            if whats.len() <= 3 {
                for w in whats {
                    let _ = writeln!(md, "- `{w}`: {reason}");
                }
            } else {
                let shown: Vec<String> = whats.iter().take(3).map(|w| format!("`{w}`")).collect();
                let _ = writeln!(
                    md,
                    "- {} runs or files: {reason} ({}, …)",
                    whats.len(),
                    shown.join(", ")
                );
            }
        }
        md.push('\n');
    }
    Ok(md)
}

/// Table 1 (clusters per set size), one row per set-size series.
fn table_1(md: &mut String, groups: &[Group], plans: &[TaskPlan]) {
    let rows: Vec<(String, &Series)> = plans
        .iter()
        .flat_map(|p| {
            p.series.iter().enumerate().map(move |(k, s)| {
                let name = if p.series.len() > 1 {
                    format!("{} (series {})", p.task, k + 1)
                } else {
                    p.task.to_string()
                };
                (name, s)
            })
        })
        .collect();
    if rows.is_empty() {
        return;
    }
    let mut sizes: Vec<usize> = rows
        .iter()
        .flat_map(|(_, s)| s.groups.iter().map(|&k| groups[k].set_size))
        .collect();
    sizes.sort_unstable();
    sizes.dedup();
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
    for (name, series) in rows {
        let _ = write!(md, "| {name} |");
        for s in &sizes {
            let cell = series
                .groups
                .iter()
                .find(|&&k| groups[k].set_size == *s)
                .map(|&k| mean_std(&clusters(&groups[k].runs)))
                .unwrap_or_else(|| "–".into());
            let _ = write!(md, " {cell} |");
        }
        md.push('\n');
    }
    md.push('\n');
}

fn clusters(runs: &[RunMetrics]) -> Vec<f64> {
    runs.iter()
        .filter_map(|m| m.run.cluster_count().map(|c| c as f64))
        .collect()
}

fn generations(runs: &[RunMetrics]) -> Vec<f64> {
    runs.iter()
        .filter_map(|m| m.run.total_generations().map(|v| v as f64))
        .collect()
}

fn evaluations(runs: &[RunMetrics]) -> Vec<f64> {
    runs.iter()
        .filter_map(|m| m.run.total_evaluations().map(|v| v as f64))
        .collect()
}

fn task_section(
    md: &mut String,
    groups: &[Group],
    plan: &TaskPlan,
    opts: &ReportOptions,
    sink: &mut Sink<'_>,
) -> Result<(), Error> {
    let task = plan.task;
    let info = task.info();
    let mine = plan.groups.iter().map(|&k| &groups[k]);
    let n_global = global_cells(mine);
    let _ = writeln!(md, "## {task}\n");
    let _ = writeln!(
        md,
        "Body parameters: {} × {}. Handled well: reward ≥ {} on the global set of {n_global} \
         morphologies.\n",
        info.params[0].label(),
        info.params[1].label(),
        tidy::num(level(task, opts)),
    );
    groups_table(md, groups, plan);
    for (k, s) in plan.series.iter().enumerate() {
        series_section(md, groups, plan, k, s, opts, n_global, sink)?;
    }
    for (k, p) in plan.pairs.iter().enumerate() {
        pair_section(md, groups, plan, k, p, opts, sink)?;
    }
    for (k, s) in plan.schedules.iter().enumerate() {
        schedule_section(md, groups, plan, k, s, sink)?;
    }
    if plan.series.is_empty() && plan.pairs.is_empty() && plan.schedules.is_empty() {
        let _ = writeln!(
            md,
            "None of this task's groups forms one of the paper's comparisons (see the groups \
             table).\n"
        );
    }
    Ok(())
}

/// The task's groups: what differs between them, what they have in common, where each is used.
fn groups_table(md: &mut String, groups: &[Group], plan: &TaskPlan) {
    let _ = writeln!(md, "### Configuration groups\n");
    let varying: Vec<&str> = plan
        .varying
        .iter()
        .map(String::as_str)
        .filter(|k| !matches!(*k, "set_size" | "run.algo" | "run.schedule"))
        .collect();
    if plan.groups.len() > 1 {
        let _ = writeln!(
            md,
            "What differs between the groups: {}.\n",
            code_list(&plan.varying)
        );
    }
    let _ = write!(md, "| group | runs | set size | algorithm | schedule |");
    for k in &varying {
        let _ = write!(md, " `{k}` |");
    }
    let _ = writeln!(md, " config hash | used in |");
    let _ = write!(md, "|---|---:|---:|---|---|");
    for _ in &varying {
        md.push_str("---|");
    }
    md.push_str("---|---|\n");
    for &k in &plan.groups {
        let g = &groups[k];
        let uses = plan.uses(k);
        let _ = write!(
            md,
            "| {} | {} | {} | {} | {} |",
            g.id,
            g.runs.len(),
            g.set_size,
            g.algo,
            tidy::schedule_name(g)
        );
        for key in &varying {
            let _ = write!(md, " {} |", g.value(key));
        }
        let _ = writeln!(
            md,
            " `{}` | {} |",
            g.short_hash(),
            if uses.is_empty() {
                "—".to_string()
            } else {
                uses.join(", ")
            }
        );
    }
    md.push('\n');
    if let Some(&first) = plan.groups.first() {
        let g = &groups[first];
        let mut common = Vec::new();
        let keys = [
            "grid",
            "network",
            "reset",
            "n_step",
            "run.threshold",
            "run.stop_at_threshold",
            "run.max_evaluations",
            "run.generations",
            "run.incremental_order",
            "run.walk_neighbourhood",
            "run.patience",
            "run.split",
            "run.refresh_after_split",
            "run.popsize",
            "run.stdev_init",
        ];
        for key in keys {
            if !plan
                .varying
                .iter()
                .any(|v| v == key || v.starts_with(&format!("{key}.")))
            {
                let v = groups::get(&g.config, key);
                if v.is_some() {
                    let text = match v {
                        Some(serde_json::Value::Object(_)) => {
                            serde_json::to_string(&v).unwrap_or_default()
                        }
                        _ => groups::show(v),
                    };
                    common.push(format!("`{key}` = {text}"));
                }
            }
        }
        if !common.is_empty() {
            let _ = writeln!(md, "Common to every group: {}.\n", common.join(", "));
        }
    }
    if !plan.unused.is_empty() {
        let _ = writeln!(md, "Groups in no comparison:\n");
        for (k, why) in &plan.unused {
            let g = &groups[*k];
            let _ = writeln!(md, "- {} ({}): {why}.", g.id, g.label());
        }
        md.push('\n');
    }
}

#[allow(clippy::too_many_arguments)]
fn series_section(
    md: &mut String,
    groups: &[Group],
    plan: &TaskPlan,
    k: usize,
    series: &Series,
    opts: &ReportOptions,
    n_global: usize,
    sink: &mut Sink<'_>,
) -> Result<(), Error> {
    let t = plan.task.name();
    let gs: Vec<&Group> = series.groups.iter().map(|&i| &groups[i]).collect();
    let _ = writeln!(
        md,
        "### Set-size series{}: {} (generalist, incremental schedule, threshold stop)\n",
        groups::nth(k, plan.series.len()),
        ids(groups, &series.groups)
    );
    if k > 0 {
        let first = &groups[plan.series[0].groups[0]];
        let diff = groups::diff_shown(
            &groups::without(&first.config, &["set_size"]),
            &groups::without(&gs[0].config, &["set_size"]),
        );
        let text: Vec<String> = diff
            .iter()
            .map(|(key, a, b)| format!("`{key}` ({a} → {b})"))
            .collect();
        let _ = writeln!(
            md,
            "Differs from set-size series 1 in {}.\n",
            text.join(", ")
        );
    }
    let _ = writeln!(
        md,
        "The groups differ only in `set_size`; every run stops a cluster when its generalist \
         reaches the training threshold `run.threshold` = {}.\n",
        gs[0].value("run.threshold")
    );
    let _ = writeln!(
        md,
        "| set size | group | runs | clusters (mean ± std) | generations median [IQR] | \
         generations mean [95 % CI] | evaluations mean [95 % CI] |\n|---:|---|---:|---:|---:|---:|---:|"
    );
    for g in &gs {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} |",
            g.set_size,
            g.id,
            g.runs.len(),
            mean_std(&clusters(&g.runs)),
            med_iqr(&generations(&g.runs)),
            mean_ci(&generations(&g.runs)),
            mean_ci(&evaluations(&g.runs)),
        );
    }
    md.push('\n');
    if let (Some(a), Some(b)) = (gs.first(), gs.last()) {
        if a.set_size != b.set_size {
            let ha = figures::handled_values(&a.runs);
            let hb = figures::handled_values(&b.runs);
            let share = |v: &[f64]| {
                stats::mean(v).map_or("–".into(), |m| {
                    format!("{:.1} %", 100.0 * m / n_global as f64)
                })
            };
            let count = |v: &[f64]| stats::median(v).map_or("–".into(), |m| format!("{m}"));
            let run =
                |g: &Group| median_run_handled(&g.runs).map_or("–".into(), |c| c.to_string());
            let _ = writeln!(
                md,
                "From |M| = {} to |M| = {}: mean generations {}, mean evaluations {}; global \
                 morphologies handled well (of {n_global}): median count {} → {}, the \
                 median-global run's {} → {}, mean share {} → {}.\n",
                a.set_size,
                b.set_size,
                increase_ci(&generations(&a.runs), &generations(&b.runs)),
                increase_ci(&evaluations(&a.runs), &evaluations(&b.runs)),
                count(&ha),
                count(&hb),
                run(a),
                run(b),
                share(&ha),
                share(&hb),
            );
        }
    }
    let _ = writeln!(
        md,
        "Fitness per learning-set size (median [IQR] and mean [95 % CI] over runs); handled \
         well: global morphologies with reward ≥ {} (of {n_global}).\n",
        tidy::num(level(plan.task, opts))
    );
    let _ = writeln!(
        md,
        "| set size | runs | default median | default mean | local median | local mean | \
         global median | global mean | handled well median | handled well, median-global run | \
         handled well mean |\n\
         |---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for g in &gs {
        let mut row = format!("| {} | {} |", g.set_size, g.runs.len());
        for s in 0..3 {
            let v = figures::set_values(&g.runs, s);
            let _ = write!(row, " {} | {} |", med_iqr(&v), mean_ci(&v));
        }
        let h = figures::handled_values(&g.runs);
        let _ = write!(
            row,
            " {} | {} | {} |",
            med_iqr(&h),
            median_run_handled(&g.runs).map_or("–".into(), |c| c.to_string()),
            mean_ci(&h)
        );
        let _ = writeln!(md, "{row}");
    }
    md.push('\n');
    let _ = writeln!(
        md,
        "Handled well is given three ways: the median count over runs and the count of the \
         run with the median global fitness (the paper's counts are whole numbers: one of \
         these), and the mean.\n"
    );
    unstable_note(md, gs.iter().flat_map(|g| &g.runs));
    if gs.len() >= 2 {
        let _ = writeln!(md, "Pairwise tests between set sizes:\n");
        for (s, set) in SET_NAMES.iter().enumerate() {
            let samples: Vec<(String, Vec<f64>)> = gs
                .iter()
                .map(|g| (g.set_size.to_string(), figures::set_values(&g.runs, s)))
                .collect();
            let _ = writeln!(md, "{set} set:\n");
            pair_table(md, "size", &pairwise(&samples));
        }
        let samples: Vec<(String, Vec<f64>)> = gs
            .iter()
            .map(|g| (g.set_size.to_string(), figures::handled_values(&g.runs)))
            .collect();
        let _ = writeln!(md, "handled well (count; Â12 > 0.5: A handles more):\n");
        pair_table(md, "size", &pairwise(&samples));
    }
    let stem = |n: &str| sink.out.join(format!("{t}-{n}{}", suffix(k)));
    let lv = level(plan.task, opts);
    let o = figures::sets_figure(&gs, lv, n_global, &stem("sets"))?;
    let sizes: Vec<String> = gs.iter().map(|g| g.set_size.to_string()).collect();
    sink.figure(
        md,
        o,
        &format!("{t}-sets{}", suffix(k)),
        &format!(
            "(a)–(c) fitness (−reward, lower is better) of the runs' ensembles on the default, \
             local and global sets per learning-set size ({}), one box per group ({}), the \
             number of runs under each box; (d) global morphologies handled well (reward ≥ \
             {}) of {n_global}.",
            sizes.join(", "),
            ids(groups, &series.groups),
            tidy::num(lv),
        ),
    );
    let o = figures::heatmap_figure(plan.task, &gs, opts.heatmap_stat, &stem("heatmaps"))?;
    let (small, large) = (gs[0], gs[gs.len() - 1]);
    sink.figure(
        md,
        o,
        &format!("{t}-heatmaps{}", suffix(k)),
        &format!(
            "(e)/(f) the {} over runs of the fitness on each global-set cell for the smallest \
             and largest set size (|M| = {} and {}), on one colour scale (bright = low fitness = \
             good). The cyan outline marks the learning set: the cells the runs were trained on.",
            opts.heatmap_stat.name(),
            small.set_size,
            large.set_size
        ),
    );
    let o = figures::trends_figure(large, opts.trend_runs, &stem("trends"))?;
    sink.figure(
        md,
        o,
        &format!("{t}-trends{}", suffix(k)),
        &format!(
            "Fitness trends of the {} lowest-seed runs at |M| = {} ({}): the generalist's mean \
             fitness on M and the population's best on the generation's morphology; dashed \
             lines mark restarts after branching.",
            opts.trend_runs.min(large.runs.len()),
            large.set_size,
            large.id
        ),
    );
    Ok(())
}

fn pair_section(
    md: &mut String,
    groups: &[Group],
    plan: &TaskPlan,
    k: usize,
    pair: &Pair,
    opts: &ReportOptions,
    sink: &mut Sink<'_>,
) -> Result<(), Error> {
    let t = plan.task.name();
    let (p, b) = (&groups[pair.proposed], &groups[pair.baseline]);
    let (pe, be) = (evaluations(&p.runs), evaluations(&b.runs));
    let (gen_p, gen_b) = (
        (p.popsize() + 2 * p.set_size) as u64,
        (b.popsize() * b.set_size) as u64,
    );
    let equal = spent_budget(&pe, pair.budget, gen_p) && spent_budget(&be, pair.budget, gen_b);
    let _ = writeln!(
        md,
        "### Baseline vs proposed {}{}: {} vs {}\n",
        if equal {
            "at equal evaluations"
        } else {
            "under one episode budget, not at equal evaluations"
        },
        groups::nth(k, plan.pairs.len()),
        p.id,
        b.id
    );
    let lambda = b.popsize();
    let per_gen = (lambda * b.set_size) as u64;
    let in_gens = if per_gen > 0 && pair.budget.is_multiple_of(per_gen) {
        format!(
            " = λ·|M|·B with λ = {lambda}, |M| = {}, B = {} baseline generations",
            b.set_size,
            pair.budget / per_gen
        )
    } else {
        String::new()
    };
    let (mp, mb) = (
        stats::mean(&pe).unwrap_or(0.0),
        stats::mean(&be).unwrap_or(0.0),
    );
    let _ = writeln!(
        md,
        "Both methods were given the episode budget `run.max_evaluations` = {}{in_gens}, \
         without the threshold stop (`run.stop_at_threshold` = false), on the same {} learning \
         morphologies; a run stops after the generation that reaches the budget, or at \
         `run.generations` (proposed {}, baseline {}). The proposed method spends λ + |M| = {} \
         episodes a generation, the baseline λ·|M| = {per_gen}. Measured (the runs' own \
         counts): the proposed method used {mp:.0} episodes on average, the baseline {mb:.0}.\n",
        pair.budget,
        p.set_size,
        p.generations,
        b.generations,
        p.popsize() + p.set_size,
    );
    if equal {
        let _ = writeln!(
            md,
            "Every run of both methods spent the budget (it stopped in the generation that \
             reached it): the comparison is at equal evaluations.\n"
        );
    } else {
        let short = |name: &str, g: &Group, v: &[f64]| -> Option<String> {
            let n = v.iter().filter(|&&e| e < pair.budget as f64).count();
            (n > 0).then(|| {
                let capped = g
                    .runs
                    .iter()
                    .filter(|m| {
                        m.run.total_generations() == Some(g.generations as u64)
                            && m.run.total_evaluations().unwrap_or(0) < pair.budget
                    })
                    .count();
                let mut why = Vec::new();
                if capped > 0 {
                    why.push(format!(
                        "{capped} at the generation cap `run.generations` = {}",
                        g.generations
                    ));
                }
                if n > capped {
                    why.push(format!(
                        "{} when a cluster found no outliers and no morphology was left to \
                         branch on (the paper's \"n′ = n: break\")",
                        n - capped
                    ));
                }
                format!(
                    "{n} of {} {name} runs ended before the budget ({})",
                    v.len(),
                    why.join(", ")
                )
            })
        };
        let mut why: Vec<String> = [short("proposed", p, &pe), short("baseline", b, &be)]
            .into_iter()
            .flatten()
            .collect();
        if why.is_empty() {
            why.push(format!(
                "every run reached the budget, but some overshot it by more than one generation \
                 ({mp:.0} against {mb:.0} on average)"
            ));
        }
        let _ = writeln!(
            md,
            "**Not at equal evaluations**: {}. The tests below compare the controllers each \
             method ended with, at the evaluations measured above. (The paper's Fig. 5 is read \
             the same way: its proposed runs ended at about 1.7e+5 evaluations, its baseline at \
             about 2.9e+5.)\n",
            why.join("; ")
        );
    }
    let _ = writeln!(
        md,
        "| method | group | runs | budget | evaluations used: mean [min, max] | generations: mean [min, max] |\n\
         |---|---|---:|---:|---:|---:|"
    );
    let span = |v: &[f64]| centre_range(stats::mean(v), v, 1);
    for (name, g) in [("proposed", p), ("baseline", b)] {
        let _ = writeln!(
            md,
            "| {name} | {} | {} | {} | {} | {} |",
            g.id,
            g.runs.len(),
            pair.budget,
            span(&evaluations(&g.runs)),
            span(&generations(&g.runs)),
        );
    }
    md.push('\n');
    let mut rows = Vec::new();
    let mut samples = Vec::new();
    for (s, set) in SET_NAMES.iter().enumerate() {
        let (xa, yb) = (
            figures::set_values(&p.runs, s),
            figures::set_values(&b.runs, s),
        );
        rows.push(test(&format!("{set} fitness"), &xa, "", &yb));
        samples.push((xa, yb));
    }
    let (ha, hb) = (
        figures::handled_values(&p.runs),
        figures::handled_values(&b.runs),
    );
    rows.push(test(
        &format!("handled well (≥ {})", tidy::num(level(plan.task, opts))),
        &ha,
        "",
        &hb,
    ));
    samples.push((ha, hb));
    holm_fill(&mut rows);
    let _ = writeln!(
        md,
        "| measure | proposed median [IQR] | proposed mean [95 % CI] | baseline median [IQR] | \
         baseline mean [95 % CI] | U (proposed) | p | p (Holm) | Â12 (proposed > baseline) |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for (r, (xa, yb)) in rows.iter().zip(&samples) {
        let (u, pv) = r.mwu.map_or(("–".into(), "–".into()), |m| {
            (format!("{:.1}", m.u), fp(m.p))
        });
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {u} | {pv} | {} | {} |",
            r.a,
            med_iqr(xa),
            mean_ci(xa),
            med_iqr(yb),
            mean_ci(yb),
            r.holm.map_or("–".into(), fp),
            f2(r.a12),
        );
    }
    md.push('\n');
    unstable_note(md, p.runs.iter().chain(&b.runs));
    if let (Some(m), Some(a)) = (rows[2].mwu, rows[2].a12) {
        let better = if a < 0.5 { "proposed" } else { "baseline" };
        let _ = writeln!(
            md,
            "Global set: the {better} method tends to the lower (better) fitness (Â12 = {a:.2}, \
             p = {}{}).\n",
            fp(m.p),
            if m.p < 0.05 {
                ""
            } else {
                ", not significant at α = 0.05"
            }
        );
    }
    let o = figures::baseline_figure(p, b, &sink.out.join(format!("{t}-baseline{}", suffix(k))))?;
    sink.figure(
        md,
        o,
        &format!("{t}-baseline{}", suffix(k)),
        &format!(
            "Baseline against the proposed method {} ({} vs {}): {}. (a) Fitness on M of the \
             controller each method keeps, against the episodes run so far (`generations.csv`; \
             median and IQR over the runs that had got that far; each run is drawn up to its \
             own last episode). (b) Global-set fitness of the final controllers, the number of \
             runs under each box.",
            if equal {
                "at equal evaluations"
            } else {
                "under one episode budget, not at equal evaluations"
            },
            p.id,
            b.id,
            if equal {
                format!(
                    "both spent the budget of {} episodes without the threshold stop (means \
                     {mp:.0} and {mb:.0})",
                    pair.budget
                )
            } else {
                format!(
                    "given {} episodes each, the proposed method used {mp:.0} on average and the \
                     baseline {mb:.0}",
                    pair.budget
                )
            }
        ),
    );
    Ok(())
}

fn schedule_section(
    md: &mut String,
    groups: &[Group],
    plan: &TaskPlan,
    k: usize,
    cmp: &Schedules,
    sink: &mut Sink<'_>,
) -> Result<(), Error> {
    let t = plan.task.name();
    let members: Vec<&Group> = cmp.groups.iter().map(|&i| &groups[i]).collect();
    let all_runs = || members.iter().flat_map(|g| &g.runs);
    // A fixed budget only when the data show it: every run ran every generation it was given.
    let fixed = all_runs().count() > 0
        && all_runs().all(|m| m.run.total_generations() == Some(cmp.generations as u64));
    let stop = members[0].stop_at_threshold;
    let _ = writeln!(
        md,
        "### Training schedules {}{}: {}\n",
        if fixed {
            "at a fixed budget"
        } else {
            "each to its own stop"
        },
        groups::nth(k, plan.schedules.len()),
        ids(groups, &cmp.groups)
    );
    let first = members[0];
    let switches: Vec<String> = ["run.incremental_order", "run.walk_neighbourhood"]
        .iter()
        .filter(|key| !cmp.varying.iter().any(|v| v == *key))
        .map(|key| format!("`{key}` = {}", first.value(key)))
        .collect();
    let gens: Vec<f64> = all_runs()
        .filter_map(|m| m.run.total_generations().map(|g| g as f64))
        .collect();
    let design = if fixed {
        format!(
            "every run ran all {} generations ({}), so every schedule has gone through the \
             learning set as often before it is compared",
            cmp.generations,
            if stop {
                "none reached the threshold"
            } else {
                "no threshold stop, no evaluation budget"
            }
        )
    } else {
        format!(
            "not a fixed budget: the runs ran {} generations (median; range {} … {}) of at most \
             {}, {}",
            stats::median(&gens).map_or("–".into(), |m| format!("{m}")),
            gens.iter().copied().reduce(f64::min).unwrap_or(0.0),
            gens.iter().copied().reduce(f64::max).unwrap_or(0.0),
            cmp.generations,
            if stop {
                "each stopping a cluster at the threshold `run.threshold` = ".to_string()
                    + &first.value("run.threshold")
                    + " or when no outlier was left, as the paper's runs"
            } else {
                "ending on their clusters' stops".into()
            }
        )
    };
    let _ = writeln!(
        md,
        "|M| = {}: {design}; the groups differ only in `run.schedule`{}. Schedule switches: \
         {}.\n",
        cmp.set_size,
        if cmp.varying.is_empty() {
            String::new()
        } else {
            format!(" and {}", code_list(&cmp.varying))
        },
        if switches.is_empty() {
            "in the labels".to_string()
        } else {
            switches.join(", ")
        }
    );
    let _ = writeln!(
        md,
        "| group | schedule | runs | generations median [min, max] | evaluations median [min, max] |\n|---|---|---:|---:|---:|"
    );
    let range = |v: &[f64]| centre_range(stats::median(v), v, 0);
    for g in &members {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            g.id,
            g.schedule.name(),
            g.runs.len(),
            range(&generations(&g.runs)),
            range(&evaluations(&g.runs)),
        );
    }
    md.push('\n');
    let labelled: Vec<(&Group, String)> = cmp
        .groups
        .iter()
        .map(|&i| {
            let g = &groups[i];
            let extra: Vec<String> = cmp.varying.iter().map(|key| g.value(key)).collect();
            let label = if extra.is_empty() {
                g.schedule.name().to_string()
            } else {
                format!("{} ({})", g.schedule.name(), extra.join(", "))
            };
            (g, label)
        })
        .collect();
    unstable_note(md, all_runs());
    for (s, set) in [(1usize, "local"), (2, "global")] {
        let samples: Vec<(String, Vec<f64>)> = labelled
            .iter()
            .map(|(g, l)| (l.clone(), figures::set_values(&g.runs, s)))
            .collect();
        let _ = writeln!(
            md,
            "{set} set:\n\n| schedule | group | runs | median [IQR] | mean [95 % CI] |\n|---|---|---:|---:|---:|"
        );
        for ((g, _), (l, v)) in labelled.iter().zip(&samples) {
            let _ = writeln!(
                md,
                "| {l} | {} | {} | {} | {} |",
                g.id,
                v.len(),
                med_iqr(v),
                mean_ci(v)
            );
        }
        md.push('\n');
        pair_table(md, "schedule", &pairwise(&samples));
        ranking(md, set, &labelled, s);
    }
    let o = figures::schedules_figure(
        &labelled,
        &sink.out.join(format!("{t}-schedules{}", suffix(k))),
    )?;
    sink.figure(
        md,
        o,
        &format!("{t}-schedules{}", suffix(k)),
        &format!(
            "Local (a) and global (b) fitness per training schedule at |M| = {}, {} ({}), the \
             number of runs under each box; one colour per schedule, the incremental one in the \
             proposed method's colour.",
            cmp.set_size,
            if fixed {
                format!("after all {} generations of every run", cmp.generations)
            } else {
                format!(
                    "each run to its own stop within {} generations{}",
                    cmp.generations,
                    if stop { " (threshold stop)" } else { "" }
                )
            },
            ids(groups, &cmp.groups)
        ),
    );
    Ok(())
}

/// The schedules ranked by median fitness on set `s`, against the paper's ranking.
fn ranking(md: &mut String, set: &str, labelled: &[(&Group, String)], s: usize) {
    let mut ranked: Vec<(f64, &str, evo::ScheduleKind)> = labelled
        .iter()
        .filter_map(|(g, l)| {
            stats::median(&figures::set_values(&g.runs, s)).map(|m| (m, l.as_str(), g.schedule))
        })
        .collect();
    if ranked.len() < 2 {
        return;
    }
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0));
    let order: Vec<&str> = ranked.iter().map(|r| r.1).collect();
    let best = ranked[0].2;
    let worst = ranked[ranked.len() - 1].2;
    let has = |k: evo::ScheduleKind| ranked.iter().any(|r| r.2 == k);
    let verdict = if has(evo::ScheduleKind::Incremental) && has(evo::ScheduleKind::Walk5) {
        let inc = best == evo::ScheduleKind::Incremental;
        let w5 = worst == evo::ScheduleKind::Walk5;
        match (inc, w5) {
            (true, true) => "reproduced: incremental best, walk5 worst".to_string(),
            (true, false) => "half reproduced: incremental best, but walk5 not worst".into(),
            (false, true) => "half reproduced: walk5 worst, but incremental not best".into(),
            (false, false) => "not reproduced: incremental not best, walk5 not worst".into(),
        }
    } else {
        "cannot be checked (incremental or walk5 missing)".into()
    };
    let values = |k: evo::ScheduleKind| {
        labelled
            .iter()
            .find(|(g, _)| g.schedule == k)
            .map(|(g, _)| figures::set_values(&g.runs, s))
            .unwrap_or_default()
    };
    let apart = stats::mann_whitney_u(
        &values(evo::ScheduleKind::Incremental),
        &values(evo::ScheduleKind::Walk5),
    )
    .map_or_else(String::new, |m| {
        format!(" (incremental vs walk5: p = {} unadjusted)", fp(m.p))
    });
    let _ = writeln!(
        md,
        "Ranking by median {set} fitness (best first): {}. The paper's ranking (incremental \
         best, walk5 worst): {verdict}{apart}.\n",
        order.join(" < ")
    );
}

/// `centre [min, max]` of `v`, the centre with `decimals` decimals, or `–` when empty.
fn centre_range(centre: Option<f64>, v: &[f64], decimals: usize) -> String {
    match (
        centre,
        v.iter().copied().reduce(f64::min),
        v.iter().copied().reduce(f64::max),
    ) {
        (Some(m), Some(lo), Some(hi)) => format!("{m:.decimals$} [{lo:.0}, {hi:.0}]"),
        _ => "–".into(),
    }
}

/// Whether a group's runs all spent the shared `budget`: each used at least the budget and
/// stopped within the generation that reached it (`per_gen` episodes, plus the re-scoring of
/// a split).
pub(crate) fn spent_budget(v: &[f64], budget: u64, per_gen: u64) -> bool {
    !v.is_empty()
        && v.iter()
            .all(|&e| e >= budget as f64 && e <= (budget + per_gen) as f64)
}

/// `items` as inline code, comma-separated: `` `a`, `b` ``.
fn code_list(items: &[String]) -> String {
    items
        .iter()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ")
}
