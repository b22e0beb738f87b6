//! Layer 5 (document): `report.md`, written from the computed analysis and the files' links alone.
//!
//! `report.md` from values already computed ([`crate::analysis`]) and files already written
//! ([`crate::document::files`]): the groups, the paper's comparisons with their tests and intervals,
//! links to the figures and tables. Only text here: no statistic, no file.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::analysis::bodysets::{self, BodySetReport};
use crate::analysis::samples::{MeanCi, MedIqr, PairTest};
use crate::analysis::sections::{
    Analysis, BodySeriesReport, Claims, PairReport, ScheduleReport, SeriesReport, TaskReport,
    Unstable, Verdict, SET_NAMES,
};
use crate::document::files::{FigureFiles, TaskFiles, Written};
use crate::options::ReportOptions;
use crate::stats;
use crate::summary::Summary;
use crate::tables::{bodies, tidy};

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

/// ` (k non-finite left out)` when k > 0.
fn left_out(k: usize) -> String {
    if k == 0 {
        String::new()
    } else {
        format!(" ({k} non-finite left out)")
    }
}

/// `median [IQR]`, and how many values were left out.
pub(crate) fn med_iqr(v: &MedIqr) -> String {
    match v.quartiles {
        Some([a, m, b]) => format!("{m:.2} [{:.2}]{}", b - a, left_out(v.left_out)),
        None => format!("–{}", left_out(v.left_out)),
    }
}

/// `mean [lo, hi]` with the bootstrap 95 % interval, and how many values were left out.
pub(crate) fn mean_ci(v: &MeanCi) -> String {
    match v.mean {
        Some((m, [lo, hi])) => format!("{m:.2} [{lo:.2}, {hi:.2}]{}", left_out(v.left_out)),
        None => format!("–{}", left_out(v.left_out)),
    }
}

/// `mean ± std`.
fn mean_std(v: Option<(f64, f64)>) -> String {
    match v {
        Some((m, s)) => format!("{m:.2} ± {s:.2}"),
        None => "–".into(),
    }
}

/// `+72.10 % [95 % CI +50.20, +98.00]`.
fn increase_ci(v: Option<(f64, [f64; 2])>) -> String {
    match v {
        Some((p, [lo, hi])) => format!("{p:+.2} % [95 % CI {lo:+.2}, {hi:+.2}]"),
        None => "–".into(),
    }
}

/// `centre [min, max]`, the centre with `decimals` decimals, or `–`.
fn centre_range(v: Option<(f64, f64, f64)>, decimals: usize) -> String {
    match v {
        Some((m, lo, hi)) => format!("{m:.decimals$} [{lo:.0}, {hi:.0}]"),
        None => "–".into(),
    }
}

/// `items` as inline code, comma-separated: `` `a`, `b` ``.
fn code_list(items: &[String]) -> String {
    items
        .iter()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A paragraph on the morphology scores left out of the runs' set means because an episode
/// went unstable (scored −∞), or nothing when there were none.
fn unstable_note(md: &mut String, u: &Unstable) {
    let total = u.total();
    if total > 0 {
        let _ = writeln!(
            md,
            "Unstable episodes: {total} morphology score(s) of {} run(s) were −∞ (the \
             simulation went unstable) and are left out of those runs' set means above \
             (default {}, local {}, global {}); `runs.csv` counts them per run \
             (`default_unstable`, `local_unstable`, `global_unstable`).\n",
            u.runs, u.per_set[0], u.per_set[1], u.per_set[2]
        );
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

/// `s` as a table cell's text: a `|` in it would end the cell.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// A figure's links, image and caption (or why it was left out).
fn figure(md: &mut String, f: &FigureFiles, caption: &str) {
    let name = &f.name;
    match &f.files {
        Ok(links) => {
            if let Some(p) = &links.png {
                let _ = writeln!(md, "![{name}]({p})\n");
            }
            let _ = write!(md, "*Figure `{name}`.* {caption}");
            for (label, f) in [
                ("PNG", &links.png),
                ("SVG", &links.svg),
                ("data (CSV)", &links.csv),
            ] {
                if let Some(f) = f {
                    let _ = write!(md, " [{label}]({f})");
                }
            }
            md.push_str("\n\n");
        }
        Err(reason) => {
            let _ = writeln!(md, "- Figure `{name}`: skipped — {reason}.\n");
        }
    }
}

/// The whole `report.md`.
pub(crate) fn report(
    a: &Analysis,
    written: &Written,
    opts: &ReportOptions,
    summary: &Summary,
) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Generalist controllers: report\n");
    let _ = writeln!(
        md,
        "Computed by the `report` crate from {} finished run(s) in {} configuration group(s).\n",
        summary.runs, summary.groups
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
    let levels: Vec<String> = a
        .levels
        .iter()
        .map(|(task, level)| format!("{task} {}", tidy::num(*level)))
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
         - Standard deviations are sample standard deviations (n − 1).\n\
         - Verdicts on the paper's claims are computed, one per claim, from the two samples \
         (unadjusted two-sided Mann–Whitney U at 0.05, the direction of Â12 = P(B > A) + \
         ½·P(B = A)): *holds* (the paper's way, p < 0.05), *points the paper's way* (p ≥ 0.05), \
         *points the other way* (p ≥ 0.05), *does not hold* (the other way, p < 0.05), or \
         *cannot be decided* with the reason: a side with fewer than 2 runs, identical \
         samples, nothing handled well on either side, and for generations and clusters every \
         run of a side ended by the budget cap, or a patience below 30 generations.\n",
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
    if summary.groups == 0 {
        let _ = writeln!(md, "No finished runs were found.\n");
    }
    table_1(&mut md, a);

    for (task, files) in a.tasks.iter().zip(&written.tasks) {
        task_section(&mut md, task, files, opts);
    }

    let _ = writeln!(md, "## Tables\n");
    let _ = writeln!(
        md,
        "- [runs.csv](runs.csv): one row per run ({} rows): its directory, task, group, \
         configuration hash (without the seed), algorithm, schedule, set size, seed, clusters, \
         generations, evaluations, mean reward on the default, local and global sets (score \
         `{}`), morphologies handled well.\n\
         - [scores.csv](scores.csv): one row per run × set × morphology ({} rows): the run \
         and its `seed`, the cell `i`, `j`, the body parameters with their units, the three \
         scores `first`, `nearest`, `best` (rewards).\n\
         - Beside every figure, `FIGURE.csv` holds the numbers it shows.\n",
        written.runs_rows, opts.score, written.scores_rows
    );
    if let Some(n) = written.body_set_rows {
        let _ = writeln!(
            md,
            "Body sets: `runs.csv` also gives each run's learning body space (`space`), its \
             learning body set (`learning_bodies`, empty for the grid) and how many body sets \
             it was scored on; `scores.csv` holds a row per body of every body set a run was \
             scored on (`set` = `bodies-NAME`, `space`, the body's row as `i`, its values under \
             the columns of its space); [body-sets.csv](body-sets.csv) one row per run × body \
             set ({n} rows): the set, its space and bodies, the run's mean reward on it, bodies \
             handled well and left out.\n"
        );
    }

    let skipped = &summary.skipped;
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
    md
}

/// Table 1 (clusters per set size), one row per set-size series.
fn table_1(md: &mut String, a: &Analysis) {
    let Some(t) = &a.table_1 else {
        return;
    };
    let _ = writeln!(
        md,
        "## Table 1: number of clusters (mean ± std over runs)\n"
    );
    let _ = write!(md, "| task |");
    for s in &t.sizes {
        let _ = write!(md, " {s} |");
    }
    let _ = write!(md, "\n|---|");
    for _ in &t.sizes {
        md.push_str("---:|");
    }
    md.push('\n');
    for row in &t.rows {
        match row.series {
            Some(k) => {
                let _ = write!(md, "| {} (series {k}) |", row.task);
            }
            None => {
                let _ = write!(md, "| {} |", row.task);
            }
        }
        for cell in &row.cells {
            let _ = write!(md, " {} |", mean_std(*cell));
        }
        md.push('\n');
    }
    md.push('\n');
}

fn task_section(md: &mut String, t: &TaskReport, files: &TaskFiles, opts: &ReportOptions) {
    let _ = writeln!(md, "## {}\n", t.task);
    if t.has_grid {
        let _ = writeln!(
            md,
            "Body parameters: {} × {}. Handled well: reward ≥ {} on the global set of {} \
             morphologies.\n",
            t.params[0],
            t.params[1],
            tidy::num(t.level),
            t.n_global,
        );
    } else {
        let _ = writeln!(
            md,
            "No run of this task was scored on the paper's grid sets. Handled well: reward ≥ \
             {} on a body set's bodies.\n",
            tidy::num(t.level),
        );
    }
    groups_table(md, t);
    for (s, f) in t.series.iter().zip(&files.series) {
        series_section(md, t, s, f, opts);
        if let Some(c) = &s.claims {
            claims_section(
                md,
                &format!("set-size series{}, |M| = {} → {}", s.nth, s.small, s.large),
                c,
            );
        }
    }
    for (p, f) in t.pairs.iter().zip(&files.pairs) {
        pair_section(md, p, f);
        claims_section(
            md,
            &format!(
                "baseline vs proposed{}, {} vs {}",
                p.nth, p.baseline_id, p.proposed_id
            ),
            &p.claims,
        );
    }
    for (s, f) in t.schedules.iter().zip(&files.schedules) {
        schedule_section(md, s, f);
        claims_section(md, &format!("training schedules{}", s.nth), &s.claims);
    }
    for s in &t.body_series {
        body_series_section(md, s);
        if let Some(c) = &s.claims {
            claims_section(
                md,
                &format!("learning-set series{}, {} → {}", s.nth, s.small, s.large),
                c,
            );
        }
    }
    if t.series.is_empty()
        && t.body_series.is_empty()
        && t.pairs.is_empty()
        && t.schedules.is_empty()
    {
        let _ = writeln!(
            md,
            "None of this task's groups forms one of the paper's comparisons (see the groups \
             table).\n"
        );
    }
    body_sets_section(md, t, files, opts);
}

/// A learning-set series: its groups, their runs' ends, their fitness on the sets they share,
/// and the tests between them.
fn body_series_section(md: &mut String, s: &BodySeriesReport) {
    let _ = writeln!(
        md,
        "### Learning-set series{}: {} (generalist, incremental schedule, threshold stop)\n",
        s.nth, s.ids
    );
    let _ = writeln!(
        md,
        "The groups differ only in their learning body set (`bodies`, and `set_size` its \
         number of bodies): the body-set analogue of the set-size series. They are compared on \
         the body sets every group's runs were scored on{}; fitness is a run's mean over a \
         set's bodies of −reward (lower is better).\n",
        if s.shared.is_empty() {
            " — there are none, so only their generations and clusters are compared".to_string()
        } else {
            format!(
                " ({})",
                s.shared
                    .iter()
                    .map(|(_, l)| format!("`{l}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    let _ = write!(
        md,
        "| bodies | group | learning set | runs | clusters (mean ± std) | generations median \
         [IQR] | generations mean [95 % CI] | evaluations mean [95 % CI] |"
    );
    for (_, l) in &s.shared {
        let _ = write!(md, " `{l}` fitness median [IQR] |");
    }
    let _ = write!(md, "\n|---:|---|---|---:|---:|---:|---:|---:|");
    for _ in &s.shared {
        md.push_str("---:|");
    }
    md.push('\n');
    for r in &s.rows {
        let _ = write!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.bodies,
            r.id,
            cell(&r.set),
            r.runs,
            mean_std(r.clusters),
            med_iqr(&r.generations_median),
            mean_ci(&r.generations_mean),
            mean_ci(&r.evaluations_mean),
        );
        for f in &r.fitness {
            let _ = write!(md, " {} |", med_iqr(&f.0));
        }
        md.push('\n');
    }
    md.push('\n');
    for ((_, l), tests) in s.shared.iter().zip(&s.tests) {
        let _ = writeln!(md, "Fitness on `{l}` between the groups:\n");
        pair_table(md, "group", tests);
    }
    if s.claims.is_none() {
        let _ = writeln!(
            md,
            "Every group learned on as many bodies: no claim of the form \"more bodies → …\" \
             to decide.\n"
        );
    }
}

/// The paper's claims of one comparison with their computed verdicts, and how the runs of
/// each side ended. `docs/fidelity.md` copies these sections as they are (a test compares).
fn claims_section(md: &mut String, what: &str, c: &Claims) {
    if c.rows.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "#### Verdicts: {what}
"
    );
    let _ = writeln!(
        md,
        "| the paper's claim | A | B | median A | median B | p | Â12 (B > A) | runs A / B | \
         verdict |\n|---|---|---|---:|---:|---:|---:|---:|---|"
    );
    for r in &c.rows {
        let d = &r.decision;
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} / {} | {} |",
            cell(&r.claim),
            cell(&r.sides[0]),
            cell(&r.sides[1]),
            f2(d.medians[0]),
            f2(d.medians[1]),
            d.p.map_or_else(|| "–".into(), fp),
            f2(d.a12),
            d.n[0],
            d.n[1],
            cell(&d.verdict.words()),
        );
    }
    if let Some(f) = &c.floor {
        let _ = writeln!(
            md,
            "\nLearning floor (the task's `--budget medium` floor): the {} runs' median \
             default-body reward is {} against {}: {}.",
            f.group,
            f2(Some(f.median)),
            f.floor,
            if f.met() {
                "met, they learned the task"
            } else {
                "not met: they have not learned the task, so these claims compare controllers \
                 that do not do it"
            }
        );
    }
    let ends: Vec<String> = c
        .ends
        .iter()
        .map(|(id, e)| format!("{id}: {}", e.describe()))
        .collect();
    let _ = writeln!(
        md,
        "\nRuns ended by (budget, threshold, stagnation): {}.{}\n",
        ends.join("; "),
        if c.ended_differently() {
            " The sides ended differently: their generations, clusters and evaluations measure \
             different stops."
        } else {
            ""
        }
    );
}

/// The task's body sets: per set, the groups scored on it, their tests, the marginals and the
/// slice.
fn body_sets_section(md: &mut String, t: &TaskReport, files: &TaskFiles, opts: &ReportOptions) {
    if t.body_sets.is_empty() && t.unscored.is_empty() {
        return;
    }
    let _ = writeln!(md, "### Body sets\n");
    let _ = writeln!(
        md,
        "Bodies beyond the paper's grid: each run's scores on a body set \
         (`eval/bodies-NAME-scores.csv`; a run learned on a body set has its learning and \
         default bodies as `bodies-learning` and `bodies-default`). A body set is its name and \
         its bodies: runs are pooled and groups compared on a set only when they were scored \
         on the same bodies of the same space, and each table holds only the groups scored on \
         it. A run's fitness on a set is the mean over the set's bodies of −reward (score \
         `{}`); handled well: bodies with reward ≥ {}.\n",
        opts.score,
        tidy::num(t.level)
    );
    if !t.unscored.is_empty() {
        let runs: Vec<String> = t
            .unscored
            .iter()
            .map(|(r, g)| format!("`{r}` ({g})"))
            .collect();
        let _ = writeln!(
            md,
            "Learned on a body set but not scored on any ({}): in `runs.csv` only, in no table \
             below; score them with `generalist evaluate RUN --set learning,default`.\n",
            runs.join(", ")
        );
    }
    for (b, f) in t.body_sets.iter().zip(&files.body_sets) {
        body_set_section(md, t, b, f, opts);
    }
}

fn body_set_section(
    md: &mut String,
    t: &TaskReport,
    b: &BodySetReport,
    files: &[FigureFiles; 2],
    opts: &ReportOptions,
) {
    let info = t.task.info();
    let space = &info.spaces[b.space];
    let _ = writeln!(
        md,
        "#### `{}`: {} of space `{}`{}\n",
        b.label,
        match b.bodies.len() {
            1 => "1 body".to_string(),
            n => format!("{n} bodies"),
        },
        space.name,
        b.source
            .as_ref()
            .map_or_else(String::new, |s| format!(" ({s})"))
    );
    let varying: Vec<String> = b
        .varying
        .iter()
        .map(|&p| {
            format!(
                "{} ({} values)",
                space.params[p].label(),
                bodies::distinct(&b.bodies, p).len()
            )
        })
        .collect();
    let fixed = space.params.len() - b.varying.len();
    let _ = writeln!(
        md,
        "{}{}.\n",
        if varying.is_empty() {
            "No parameter varies in the set".to_string()
        } else {
            format!("Varying in the set: {}", varying.join(", "))
        },
        if fixed == 0 {
            String::new()
        } else {
            format!(
                "; {fixed} other parameter(s) of the space take one value in it ({})",
                (0..space.params.len())
                    .filter(|p| !b.varying.contains(p))
                    .map(|p| format!(
                        "{} {} {}",
                        space.params[p].column,
                        tidy::num(b.bodies[0][p]),
                        space.params[p].unit
                    ))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    let n = b.bodies.len();
    let _ = writeln!(
        md,
        "| group | runs scored | fitness median [IQR] | fitness mean [95 % CI] | handled well \
         (of {n}) median [IQR] | handled well mean [95 % CI] | learned on these bodies |\n\
         |---|---:|---:|---:|---:|---:|---|"
    );
    for r in &b.rows {
        let _ = writeln!(
            md,
            "| {} | {} of {} | {} | {} | {} | {} | {} |",
            r.id,
            r.runs,
            r.of,
            med_iqr(&r.fitness.0),
            mean_ci(&r.fitness.1),
            med_iqr(&r.handled),
            mean_ci(&r.handled_mean),
            if r.learned { "yes" } else { "no" }
        );
    }
    md.push('\n');
    if b.left_out > 0 {
        let _ = writeln!(
            md,
            "Unstable episodes: {} body score(s) of {} run(s) were −∞ and are left out of \
             those runs' means.\n",
            b.left_out, b.left_out_runs
        );
    }
    match &b.tests {
        Some([fit, handled]) => {
            let _ = writeln!(md, "Fitness between the groups scored on this set:\n");
            pair_table(md, "group", fit);
            if b.handled_varies {
                let _ = writeln!(md, "Handled well (count; Â12 > 0.5: A handles more):\n");
                pair_table(md, "group", handled);
            } else {
                let _ = writeln!(
                    md,
                    "Handled well: every run handled the same number of bodies (the table \
                     above), nothing to test.\n"
                );
            }
        }
        None => {
            let _ = writeln!(
                md,
                "One group was scored on this set: nothing to compare it with.\n"
            );
        }
    }
    let groups: Vec<&str> = b.rows.iter().map(|r| r.id.as_str()).collect();
    figure(
        md,
        &files[0],
        &format!(
            "Marginals of `{}`: fitness (−reward, lower is better) against each parameter that \
             varies in the set, the other parameters pooled: per run the mean over the set's \
             bodies at that value (dots), the median over the group's runs (line) and their \
             interquartile range (band; both only with two or more runs); one colour per group \
             ({}).",
            b.label,
            groups.join(", ")
        ),
    );
    if let Some(note) = &b.slice_note {
        let _ = writeln!(md, "{note}.\n");
    }
    let slice_caption = match &b.slice {
        Ok(s) => {
            let held = if s.held.is_empty() {
                String::new()
            } else {
                format!(
                    "; held {}: {}",
                    if s.from_flag {
                        "by --slice or else at the set's most common value"
                    } else {
                        "at the set's most common value"
                    },
                    bodysets::describe_held(space, &s.held)
                )
            };
            let held = if s.projected.is_empty() {
                held
            } else {
                format!(
                    "{held}; not held, as each of their values is one body's (every body drawn \
                     at its x, y): {}",
                    s.projected
                        .iter()
                        .map(|&p| space.params[p].column)
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            };
            let shown = if b.rows.len() > crate::figures::draw::SLICE_PANELS {
                format!(
                    " (the first {} of the {} groups scored on it)",
                    crate::figures::draw::SLICE_PANELS,
                    b.rows.len()
                )
            } else {
                String::new()
            };
            format!(
                "A 2-D slice of `{}`: {} on x, {} on y, the {} of its bodies that lie on it{held}; \
                 per body the {} over the group's runs of its fitness, one panel per group{shown}, \
                 one colour scale (bright = low fitness = good; grey: no finite score). Cells when \
                 the bodies fill at least half the lattice of their values, else a disc per body; \
                 cyan: the group's learning bodies on the slice. `--slice X,Y[@P=V,…]` draws \
                 another.",
                b.label,
                space.params[s.x].label(),
                space.params[s.y].label(),
                s.points.len(),
                opts.heatmap_stat.name()
            )
        }
        Err(_) => String::new(),
    };
    figure(md, &files[1], &slice_caption);
}

/// The task's groups: what differs between them, what they have in common, where each is used.
fn groups_table(md: &mut String, t: &TaskReport) {
    let g = &t.groups;
    let _ = writeln!(md, "### Configuration groups\n");
    if g.rows.len() > 1 {
        let _ = writeln!(
            md,
            "What differs between the groups: {}.\n",
            code_list(&g.varying)
        );
    }
    let _ = write!(md, "| group | runs | set size | algorithm | schedule |");
    for k in &g.columns {
        let _ = write!(md, " `{k}` |");
    }
    let _ = writeln!(md, " config hash | used in |");
    let _ = write!(md, "|---|---:|---:|---|---|");
    for _ in &g.columns {
        md.push_str("---|");
    }
    md.push_str("---|---|\n");
    for r in &g.rows {
        let _ = write!(
            md,
            "| {} | {} | {} | {} | {} |",
            r.id, r.runs, r.set_size, r.algo, r.schedule
        );
        for v in &r.values {
            let _ = write!(md, " {v} |");
        }
        let _ = writeln!(
            md,
            " `{}` | {} |",
            r.short_hash,
            if r.uses.is_empty() {
                "—".to_string()
            } else {
                r.uses.join(", ")
            }
        );
    }
    md.push('\n');
    if !g.common.is_empty() {
        let common: Vec<String> = g
            .common
            .iter()
            .map(|(key, text)| format!("`{key}` = {text}"))
            .collect();
        let _ = writeln!(md, "Common to every group: {}.\n", common.join(", "));
    }
    if !g.unused.is_empty() {
        let _ = writeln!(md, "Groups in no comparison:\n");
        for (id, label, why) in &g.unused {
            let _ = writeln!(md, "- {id} ({label}): {why}.");
        }
        md.push('\n');
    }
}

fn series_section(
    md: &mut String,
    t: &TaskReport,
    s: &SeriesReport,
    files: &[FigureFiles; 3],
    opts: &ReportOptions,
) {
    let n_global = t.n_global;
    let _ = writeln!(
        md,
        "### Set-size series{}: {} (generalist, incremental schedule, threshold stop)\n",
        s.nth, s.ids
    );
    if let Some(diff) = &s.differs {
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
        s.threshold
    );
    let _ = writeln!(
        md,
        "| set size | group | runs | clusters (mean ± std) | generations median [IQR] | \
         generations mean [95 % CI] | evaluations mean [95 % CI] |\n|---:|---|---:|---:|---:|---:|---:|"
    );
    for r in &s.rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} |",
            r.set_size,
            r.id,
            r.runs,
            mean_std(r.clusters),
            med_iqr(&r.generations_median),
            mean_ci(&r.generations_mean),
            mean_ci(&r.evaluations_mean),
        );
    }
    md.push('\n');
    if let Some(c) = &s.change {
        let share = |v: Option<f64>| v.map_or("–".into(), |m| format!("{m:.1} %"));
        let count = |v: Option<f64>| v.map_or("–".into(), |m| format!("{m}"));
        let run = |v: Option<usize>| v.map_or("–".into(), |c| c.to_string());
        let _ = writeln!(
            md,
            "From |M| = {} to |M| = {}: mean generations {}, mean evaluations {}; global \
             morphologies handled well (of {n_global}): median count {} → {}, the \
             median-global run's {} → {}, mean share {} → {}.\n",
            c.from,
            c.to,
            increase_ci(c.generations),
            increase_ci(c.evaluations),
            count(c.count[0]),
            count(c.count[1]),
            run(c.median_run[0]),
            run(c.median_run[1]),
            share(c.share[0]),
            share(c.share[1]),
        );
    }
    let _ = writeln!(
        md,
        "Fitness per learning-set size (median [IQR] and mean [95 % CI] over runs); handled \
         well: global morphologies with reward ≥ {} (of {n_global}).\n",
        tidy::num(t.level)
    );
    let _ = writeln!(
        md,
        "| set size | runs | default median | default mean | local median | local mean | \
         global median | global mean | handled well median | handled well, median-global run | \
         handled well mean |\n\
         |---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for r in &s.fitness {
        let mut row = format!("| {} | {} |", r.set_size, r.runs);
        for (m, c) in &r.sets {
            let _ = write!(row, " {} | {} |", med_iqr(m), mean_ci(c));
        }
        let _ = write!(
            row,
            " {} | {} | {} |",
            med_iqr(&r.handled),
            r.handled_run.map_or("–".into(), |c| c.to_string()),
            mean_ci(&r.handled_mean)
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
    unstable_note(md, &s.unstable);
    if let Some(tests) = &s.tests {
        let _ = writeln!(md, "Pairwise tests between set sizes:\n");
        for (set, rows) in SET_NAMES.iter().zip(tests) {
            let _ = writeln!(md, "{set} set:\n");
            pair_table(md, "size", rows);
        }
        let _ = writeln!(md, "handled well (count; Â12 > 0.5: A handles more):\n");
        pair_table(md, "size", &tests[3]);
    }
    let sizes: Vec<String> = s.sizes.iter().map(usize::to_string).collect();
    figure(
        md,
        &files[0],
        &format!(
            "(a)–(c) fitness (−reward, lower is better) of the runs' ensembles on the default, \
             local and global sets per learning-set size ({}), one box per group ({}), the \
             number of runs under each box; (d) global morphologies handled well (reward ≥ \
             {}) of {n_global}.",
            sizes.join(", "),
            s.ids,
            tidy::num(t.level),
        ),
    );
    figure(
        md,
        &files[1],
        &format!(
            "(e)/(f) the {} over runs of the fitness on each global-set cell for the smallest \
             and largest set size (|M| = {} and {}), on one colour scale (bright = low fitness = \
             good). The cyan outline marks the learning set: the cells the runs were trained on.",
            opts.heatmap_stat.name(),
            s.small,
            s.large
        ),
    );
    figure(
        md,
        &files[2],
        &format!(
            "Fitness trends of the {} lowest-seed runs at |M| = {} ({}): the generalist's mean \
             fitness on M and the population's best on the generation's morphology; dashed \
             lines mark restarts after branching.",
            s.trend_runs, s.large, s.large_id
        ),
    );
}

fn pair_section(md: &mut String, p: &PairReport, file: &FigureFiles) {
    let _ = writeln!(
        md,
        "### Baseline vs proposed {}{}: {} vs {}\n",
        if p.equal {
            "at equal evaluations"
        } else {
            "under one episode budget, not at equal evaluations"
        },
        p.nth,
        p.proposed_id,
        p.baseline_id
    );
    let lambda = p.lambda;
    let per_gen = p.per_gen;
    let in_gens = match p.budget_generations {
        Some(b) => format!(
            " = λ·|M|·B with λ = {lambda}, |M| = {}, B = {b} baseline generations",
            p.baseline_set_size,
        ),
        None => String::new(),
    };
    let [mp, mb] = p.mean_evaluations;
    let _ = writeln!(
        md,
        "Both methods were given the episode budget `run.max_evaluations` = {}{in_gens}, \
         without the threshold stop (`run.stop_at_threshold` = false), on the same {} learning \
         morphologies; a run stops after the generation that reaches the budget, or at \
         `run.generations` (proposed {}, baseline {}). The proposed method spends λ + |M| = {} \
         episodes a generation, the baseline λ·|M| = {per_gen}. Measured (the runs' own \
         counts): the proposed method used {mp:.0} episodes on average, the baseline {mb:.0}.\n",
        p.budget, p.set_size, p.proposed_generations, p.baseline_generations, p.proposed_per_gen,
    );
    if p.equal {
        let _ = writeln!(
            md,
            "Every run of both methods spent the budget (it stopped in the generation that \
             reached it): the comparison is at equal evaluations.\n"
        );
    } else {
        let mut why: Vec<String> = p
            .short
            .iter()
            .map(|s| {
                let mut why = Vec::new();
                if s.capped > 0 {
                    why.push(format!(
                        "{} at the generation cap `run.generations` = {}",
                        s.capped, s.generations
                    ));
                }
                if s.ended > s.capped {
                    why.push(format!(
                        "{} when a cluster found no outliers and no morphology was left to \
                         branch on (the paper's \"n′ = n: break\")",
                        s.ended - s.capped
                    ));
                }
                format!(
                    "{} of {} {} runs ended before the budget ({})",
                    s.ended,
                    s.of,
                    s.name,
                    why.join(", ")
                )
            })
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
    for m in &p.methods {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            m.name,
            m.id,
            m.runs,
            p.budget,
            centre_range(m.evaluations, 1),
            centre_range(m.generations, 1),
        );
    }
    md.push('\n');
    let _ = writeln!(
        md,
        "| measure | proposed median [IQR] | proposed mean [95 % CI] | baseline median [IQR] | \
         baseline mean [95 % CI] | U (proposed) | p | p (Holm) | Â12 (proposed > baseline) |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for m in &p.measures {
        let r = &m.test;
        let (u, pv) = r.mwu.map_or(("–".into(), "–".into()), |m| {
            (format!("{:.1}", m.u), fp(m.p))
        });
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {u} | {pv} | {} | {} |",
            r.a,
            med_iqr(&m.proposed.0),
            mean_ci(&m.proposed.1),
            med_iqr(&m.baseline.0),
            mean_ci(&m.baseline.1),
            r.holm.map_or("–".into(), fp),
            f2(r.a12),
        );
    }
    md.push('\n');
    unstable_note(md, &p.unstable);
    if let Some((a, pv)) = p.global {
        let better = if a < 0.5 { "proposed" } else { "baseline" };
        let _ = writeln!(
            md,
            "Global set: the {better} method tends to the lower (better) fitness (Â12 = {a:.2}, \
             p = {}{}).\n",
            fp(pv),
            if pv < 0.05 {
                ""
            } else {
                ", not significant at α = 0.05"
            }
        );
    }
    figure(
        md,
        file,
        &format!(
            "Baseline against the proposed method {} ({} vs {}): {}. (a) Fitness on M of the \
             controller each method keeps, against the episodes run so far (`generations.csv`; \
             median and IQR over the runs that had got that far; each run is drawn up to its \
             own last episode). (b) {} fitness of the final controllers, the number of runs \
             under each box.",
            if p.equal {
                "at equal evaluations"
            } else {
                "under one episode budget, not at equal evaluations"
            },
            p.proposed_id,
            p.baseline_id,
            if p.equal {
                format!(
                    "both spent the budget of {} episodes without the threshold stop (means \
                     {mp:.0} and {mb:.0})",
                    p.budget
                )
            } else {
                format!(
                    "given {} episodes each, the proposed method used {mp:.0} on average and the \
                     baseline {mb:.0}",
                    p.budget
                )
            },
            // The set panel (b) shows, as `files` chose it.
            match (p.grid, p.body_sets.first()) {
                (false, Some((label, _))) => format!("`{label}`"),
                _ => "Global-set".to_string(),
            }
        ),
    );
}

/// The sets of a schedules figure's panels: `Local (a) and global (b)`, `Local (a), global (b)
/// and bodies-unseen (c)`.
fn schedule_panels(c: &ScheduleReport) -> String {
    let names: Vec<String> = c
        .sets
        .iter()
        .enumerate()
        .map(|(k, s)| format!("{} ({})", s.name, (b'a' + k as u8) as char))
        .collect();
    let text = match names.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
    };
    let mut chars = text.chars();
    chars
        .next()
        .map_or_else(String::new, |f| f.to_uppercase().chain(chars).collect())
}

fn schedule_section(md: &mut String, c: &ScheduleReport, file: &FigureFiles) {
    let _ = writeln!(
        md,
        "### Training schedules {}{}: {}\n",
        if c.fixed {
            "at a fixed budget"
        } else {
            "each to its own stop"
        },
        c.nth,
        c.ids
    );
    let design = if c.fixed {
        format!(
            "every run ran all {} generations ({}), so every schedule has gone through the \
             learning set as often before it is compared",
            c.generations,
            if c.stop {
                "none reached the threshold"
            } else {
                "no threshold stop, no evaluation budget"
            }
        )
    } else {
        let (median, lo, hi) = c.ran;
        format!(
            "not a fixed budget: the runs ran {} generations (median; range {} … {}) of at most \
             {}, {}",
            median.map_or("–".into(), |m| format!("{m}")),
            lo,
            hi,
            c.generations,
            if c.stop {
                "each stopping a cluster at the threshold `run.threshold` = ".to_string()
                    + &c.threshold
                    + " or when no outlier was left, as the paper's runs"
            } else {
                "ending on their clusters' stops".into()
            }
        )
    };
    let switches: Vec<String> = c
        .switches
        .iter()
        .map(|(key, value)| format!("`{key}` = {value}"))
        .collect();
    let _ = writeln!(
        md,
        "|M| = {}: {design}; the groups differ only in `run.schedule`{}. Schedule switches: \
         {}.\n",
        c.set_size,
        if c.varying.is_empty() {
            String::new()
        } else {
            format!(" and {}", code_list(&c.varying))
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
    for r in &c.rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            r.id,
            r.schedule,
            r.runs,
            centre_range(r.generations, 0),
            centre_range(r.evaluations, 0),
        );
    }
    md.push('\n');
    unstable_note(md, &c.unstable);
    for set in &c.sets {
        let _ = writeln!(
            md,
            "{} set:\n\n| schedule | group | runs | median [IQR] | mean [95 % CI] |\n|---|---|---:|---:|---:|",
            set.name
        );
        for (l, id, n, m, ci) in &set.rows {
            let _ = writeln!(
                md,
                "| {l} | {id} | {n} | {} | {} |",
                med_iqr(m),
                mean_ci(ci)
            );
        }
        md.push('\n');
        pair_table(md, "schedule", &set.tests);
        if let Some(r) = &set.ranking {
            let verdict = match r.verdict {
                Verdict::Reproduced => "reproduced: incremental best, walk5 worst",
                Verdict::IncrementalBestOnly => {
                    "half reproduced: incremental best, but walk5 not worst"
                }
                Verdict::Walk5WorstOnly => "half reproduced: walk5 worst, but incremental not best",
                Verdict::Neither => "not reproduced: incremental not best, walk5 not worst",
                Verdict::Unchecked => "cannot be checked (incremental or walk5 missing)",
            };
            let apart = r.apart.map_or_else(String::new, |p| {
                format!(" (incremental vs walk5: p = {} unadjusted)", fp(p))
            });
            let _ = writeln!(
                md,
                "Ranking by median {} fitness (best first): {}. The paper's ranking (incremental \
                 best, walk5 worst): {verdict}{apart}.\n",
                set.name,
                r.order.join(" < ")
            );
        }
    }
    figure(
        md,
        file,
        &format!(
            "{} fitness per training schedule at |M| = {}, {} ({}), the number of runs under \
             each box; one colour per schedule, the incremental one in the proposed method's \
             colour.",
            schedule_panels(c),
            c.set_size,
            if c.fixed {
                format!("after all {} generations of every run", c.generations)
            } else {
                format!(
                    "each run to its own stop within {} generations{}",
                    c.generations,
                    if c.stop { " (threshold stop)" } else { "" }
                )
            },
            c.ids
        ),
    );
}
