//! Layer 4 (figures): every figure drawn from groups of runs, each with its data as CSV beside it.
//!
//! The paper's figures and the body sets' figures, each drawn from groups of runs, each written
//! with the numbers it shows as a CSV beside it (`STEM.csv`).

use std::path::{Path, PathBuf};

use morph::{GridSpec, GLOBAL_SIDE};
use registry::Task;

use crate::analysis::bodysets::{self, BodySetReport};
use crate::error::Error;
use crate::figures::plot::{
    self, BoxPanel, Figure, HeatPanel, LegendEntry, LinePanel, Mark, Panel, PointPanel, Series,
    BASELINE, POPULATION, PROPOSED,
};
use crate::options::HeatmapStat;
use crate::runs::groups::Group;
use crate::runs::metrics::{handled_values, set_values, RunMetrics};
use crate::stats;
use crate::tables::bodies;
use crate::tables::tidy::{self, num, optf, Table};

/// A set a figure shows: one of the grid's (0 default, 1 local, 2 global) or a body set (by
/// key).
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum SetRef {
    Grid(usize),
    Body(String),
}

impl SetRef {
    /// A run's fitness on the set.
    pub fn of(&self, m: &RunMetrics) -> Option<f64> {
        match self {
            SetRef::Grid(k) => m.fitness[*k],
            SetRef::Body(key) => m.body_sets.iter().find(|b| &b.key == key)?.mean,
        }
    }

    /// The fitness of the runs that have it.
    pub fn values(&self, runs: &[RunMetrics]) -> Vec<f64> {
        runs.iter().filter_map(|m| self.of(m)).collect()
    }
}

/// The y-axis label of every fitness axis (the captions say fitness = −reward, lower better).
pub(crate) const FITNESS: &str = "fitness (−reward)";

/// Either the files written or why the figure was left out.
pub(crate) enum Outcome {
    Written(Vec<PathBuf>),
    Skipped(String),
}

/// Draw `fig` as `stem.png` and `stem.svg`, write `table` as `stem.csv`.
fn save(fig: &Figure, table: &Table, stem: &Path) -> Result<Outcome, Error> {
    let mut files = plot::save(fig, stem)?;
    files.push(table.write(&stem.with_extension("csv"))?);
    Ok(Outcome::Written(files))
}

/// Panels (a)–(d): fitness on default/local/global per set size, and the morphologies of the
/// global set handled well.
pub(crate) fn sets_figure(
    series: &[&Group],
    level: f64,
    global_cells: usize,
    stem: &Path,
) -> Result<Outcome, Error> {
    let any = series
        .iter()
        .any(|g| g.runs.iter().any(|r| r.fitness.iter().any(Option::is_some)));
    if !any {
        return Ok(Outcome::Skipped(
            "no generalist runs with eval scores".into(),
        ));
    }
    let cats: Vec<String> = series.iter().map(|g| g.set_size.to_string()).collect();
    let colours = vec![PROPOSED; cats.len()];
    let mut panels = Vec::new();
    for (k, title) in ["(a) default", "(b) local", "(c) global"]
        .iter()
        .enumerate()
    {
        panels.push(Panel::Box(BoxPanel {
            title: title.to_string(),
            x_label: "learning set size".into(),
            y_label: FITNESS.into(),
            categories: cats.clone(),
            values: series.iter().map(|g| set_values(&g.runs, k)).collect(),
            colours: colours.clone(),
        }));
    }
    panels.push(Panel::Box(BoxPanel {
        title: format!("(d) reward ≥ {}", num(level)),
        x_label: "learning set size".into(),
        y_label: format!("handled well, of {global_cells}"),
        categories: cats,
        values: series.iter().map(|g| handled_values(&g.runs)).collect(),
        colours,
    }));
    let fig = Figure::Grid {
        panels,
        cols: 2,
        panel_height: 700,
        legend: Vec::new(),
    };
    let mut cols: Vec<&str> = tidy::RUN_COLUMNS.to_vec();
    cols.extend([
        "default_fitness",
        "local_fitness",
        "global_fitness",
        "handled_level",
        "handled_well",
        "global_cells",
    ]);
    let mut t = Table::new(&cols);
    for g in series {
        for m in &g.runs {
            let mut row = tidy::run_fields(g, m);
            row.extend(m.fitness.iter().map(|f| optf(*f)));
            row.push(num(level));
            row.push(tidy::opt(m.handled));
            row.push(tidy::opt(m.run.scores[2].as_ref().map(Vec::len)));
            t.push(row);
        }
    }
    save(&fig, &t, stem)
}

/// The per-cell aggregate over a group's runs on the global set.
fn heat_cells(g: &Group, stat: HeatmapStat) -> (usize, Vec<Option<f64>>, Vec<usize>) {
    let mut side = GLOBAL_SIDE;
    for r in &g.runs {
        for &(i, j, _) in &r.global_cells {
            side = side.max(i + 1).max(j + 1);
        }
    }
    let mut per_cell: Vec<Vec<f64>> = vec![Vec::new(); side * side];
    for r in &g.runs {
        for &(i, j, v) in &r.global_cells {
            per_cell[i * side + j].push(v);
        }
    }
    let n = per_cell.iter().map(Vec::len).collect();
    let cells = per_cell
        .iter()
        .map(|v| match stat {
            HeatmapStat::Median => stats::median(v),
            HeatmapStat::Mean => stats::mean(v),
        })
        .collect();
    (side, cells, n)
}

/// Panels (e)/(f): global-set heatmaps for the smallest and largest set size of a series.
pub(crate) fn heatmap_figure(
    task: Task,
    series: &[&Group],
    stat: HeatmapStat,
    stem: &Path,
) -> Result<Outcome, Error> {
    let with_global: Vec<&&Group> = series
        .iter()
        .filter(|g| g.runs.iter().any(|m| !m.global_cells.is_empty()))
        .collect();
    let (Some(small), Some(large)) = (with_global.first(), with_global.last()) else {
        return Ok(Outcome::Skipped("no global-set scores".into()));
    };
    let params = task.info().params();
    let mut t = Table::new(&[
        "panel".to_string(),
        "group".into(),
        "set_size".into(),
        "i".into(),
        "j".into(),
        params[0].column_with_unit(),
        params[1].column_with_unit(),
        "statistic".into(),
        "fitness".into(),
        "runs".into(),
        "learning".into(),
    ]);
    let mut panels = Vec::new();
    let chosen: Vec<(&str, &Group)> = if small.id == large.id {
        vec![("(f)", large)]
    } else {
        vec![("(e)", small), ("(f)", large)]
    };
    for (label, g) in chosen {
        let Some(grid): Option<GridSpec> = g.runs.first().map(|r| r.run.manifest.grid) else {
            continue;
        };
        let (side, cells, n) = heat_cells(g, stat);
        let outline: Vec<(usize, usize)> = grid
            .learning(g.set_size)
            .map(|pts| pts.iter().map(|p| (p.i, p.j)).collect())
            .unwrap_or_default();
        for i in 0..side {
            for j in 0..side {
                let k = i * side + j;
                if n[k] == 0 {
                    continue;
                }
                let p = grid.point(i, j);
                t.push(vec![
                    label.trim_matches(|c| c == '(' || c == ')').to_string(),
                    g.id.clone(),
                    g.set_size.to_string(),
                    i.to_string(),
                    j.to_string(),
                    num(p.morph[0]),
                    num(p.morph[1]),
                    stat.name().into(),
                    optf(cells[k]),
                    n[k].to_string(),
                    outline.contains(&(i, j)).to_string(),
                ]);
            }
        }
        // Parameter 2 on x, parameter 1 on y, as the paper's Fig. 1 draws the Biped (leg
        // length on x, width on y) and as the incremental schedule walks (x fastest).
        let cells: Vec<Option<f64>> = (0..side * side)
            .map(|k| cells[(k % side) * side + k / side])
            .collect();
        panels.push(HeatPanel {
            title: format!(
                "{label} |M| = {}: {} of {} runs",
                g.set_size,
                stat.name(),
                g.runs.len()
            ),
            x_name: params[1].label(),
            y_name: params[0].label(),
            start: [grid.start[1], grid.start[0]],
            step: [grid.step[1], grid.step[0]],
            side,
            cells,
            outline: outline.iter().map(|&(i, j)| (j, i)).collect(),
        });
    }
    let fig = Figure::Heat {
        panels,
        colorbar_label: FITNESS.into(),
    };
    save(&fig, &t, stem)
}

/// Fitness trends of the first `n` runs (lowest seeds) of a group.
pub(crate) fn trends_figure(g: &Group, n: usize, stem: &Path) -> Result<Outcome, Error> {
    let chosen: Vec<&RunMetrics> = g
        .runs
        .iter()
        .filter(|m| !m.run.generations.is_empty())
        .take(n.max(1))
        .collect();
    if chosen.is_empty() {
        return Ok(Outcome::Skipped("no generations.csv rows".into()));
    }
    let mut cols: Vec<&str> = tidy::RUN_COLUMNS.to_vec();
    cols.extend([
        "generation",
        "cluster",
        "evaluations",
        "generalist_fitness",
        "pop_best_fitness",
    ]);
    let mut t = Table::new(&cols);
    let mut panels = Vec::new();
    for m in &chosen {
        let rows = &m.run.generations;
        for r in rows {
            let mut row = tidy::run_fields(g, m);
            row.extend([
                r.generation.to_string(),
                r.cluster.to_string(),
                r.evaluations.to_string(),
                num(-r.generalist_mean),
                num(-r.pop_best),
            ]);
            t.push(row);
        }
        let vlines = rows
            .windows(2)
            .filter(|w| w[1].cluster != w[0].cluster)
            .map(|w| w[1].generation as f64 - 0.5)
            .collect();
        let clusters = m.run.cluster_count().unwrap_or(1);
        panels.push(Panel::Line(LinePanel {
            title: format!(
                "|M| = {}, seed {}: {clusters} cluster{}",
                g.set_size,
                m.run.manifest.seed,
                if clusters == 1 { "" } else { "s" }
            ),
            x_label: "generation".into(),
            y_label: FITNESS.into(),
            series: vec![
                Series {
                    colour: POPULATION,
                    points: rows
                        .iter()
                        .map(|r| (r.generation as f64, -r.pop_best))
                        .collect(),
                    band: Vec::new(),
                    ..Series::default()
                },
                Series {
                    colour: PROPOSED,
                    points: rows
                        .iter()
                        .map(|r| (r.generation as f64, -r.generalist_mean))
                        .collect(),
                    band: Vec::new(),
                    ..Series::default()
                },
            ],
            vlines,
        }));
    }
    let fig = Figure::Grid {
        panels,
        cols: 1,
        panel_height: 460,
        legend: vec![
            LegendEntry {
                name: "generalist on M".into(),
                colour: PROPOSED,
                mark: Mark::Line,
            },
            LegendEntry {
                name: "population best".into(),
                colour: POPULATION,
                mark: Mark::Line,
            },
            LegendEntry {
                name: "restart (branching)".into(),
                colour: POPULATION,
                mark: Mark::Dashed,
            },
        ],
    };
    save(&fig, &t, stem)
}

/// Median and quartiles over runs of the kept controller's fitness on M, on a common
/// evaluation axis. A run's value at e is that of its last row with `evaluations ≤ e`; after
/// its last row it keeps its final value (the run had stopped); before its first row it has
/// none. Returns (x, median, q1, q3, runs) per x.
fn evaluation_curve(runs: &[RunMetrics], xs: &[f64]) -> Vec<(f64, f64, f64, f64, usize)> {
    let mut out = Vec::new();
    for &x in xs {
        let vals: Vec<f64> = runs
            .iter()
            .filter_map(|m| {
                // A run stands for its kept controller only up to the episodes it ran: a run
                // that stopped earlier is not drawn on to the others' budget.
                let g = &m.run.generations;
                let last = g.last()?.evaluations as f64;
                let k = g.partition_point(|r| (r.evaluations as f64) <= x);
                (k > 0 && x <= last)
                    .then(|| -g[k - 1].generalist_mean)
                    .filter(|f| f.is_finite())
            })
            .collect();
        if let Some([q1, q2, q3]) = stats::quartiles(&vals) {
            out.push((x, q2, q1, q3, vals.len()));
        }
    }
    out
}

/// The baseline against the proposed method at equal evaluations: the kept controller's
/// fitness on M against the episodes run, and the global-set fitness of the final controllers.
pub(crate) fn baseline_figure(
    proposed: &Group,
    baseline: &Group,
    final_set: (&str, &SetRef),
    stem: &Path,
) -> Result<Outcome, Error> {
    let (set_name, set) = final_set;
    let max_e = proposed
        .runs
        .iter()
        .chain(&baseline.runs)
        .filter_map(|m| m.run.generations.last().map(|r| r.evaluations))
        .max()
        .unwrap_or(0) as f64;
    let mut t = Table::new(&[
        "panel",
        "method",
        "group",
        "run",
        "evaluations",
        "fitness",
        "fitness_q1",
        "fitness_q3",
        "runs",
    ]);
    let methods = [
        ("proposed", proposed, PROPOSED),
        ("baseline", baseline, BASELINE),
    ];
    let mut panels = Vec::new();
    if max_e > 0.0 {
        let n = 200;
        let xs: Vec<f64> = (0..=n).map(|k| max_e * k as f64 / n as f64).collect();
        let mut series = Vec::new();
        for (name, g, colour) in methods {
            let curve = evaluation_curve(&g.runs, &xs);
            for &(x, med, q1, q3, runs) in &curve {
                t.push(vec![
                    "a".into(),
                    name.into(),
                    g.id.clone(),
                    String::new(),
                    num(x),
                    num(med),
                    num(q1),
                    num(q3),
                    runs.to_string(),
                ]);
            }
            series.push(Series {
                colour,
                points: curve.iter().map(|c| (c.0, c.1)).collect(),
                band: curve.iter().map(|c| (c.0, c.2, c.3)).collect(),
                ..Series::default()
            });
        }
        panels.push(Panel::Line(LinePanel {
            title: format!("(a) kept controller on M, |M| = {}", proposed.set_size),
            x_label: "evaluations (episodes)".into(),
            y_label: FITNESS.into(),
            series,
            vlines: Vec::new(),
        }));
    }
    for (name, g, _) in methods {
        for m in &g.runs {
            t.push(vec![
                "b".into(),
                name.into(),
                g.id.clone(),
                m.id.clone(),
                tidy::opt(m.run.total_evaluations()),
                optf(set.of(m)),
                String::new(),
                String::new(),
                String::new(),
            ]);
        }
    }
    panels.push(Panel::Box(BoxPanel {
        title: format!("(b) {set_name} set, final controllers"),
        x_label: "method".into(),
        y_label: FITNESS.into(),
        categories: vec!["proposed".into(), "baseline".into()],
        values: vec![set.values(&proposed.runs), set.values(&baseline.runs)],
        colours: vec![PROPOSED, BASELINE],
    }));
    let fig = Figure::Grid {
        panels,
        cols: 1,
        panel_height: 620,
        legend: vec![
            LegendEntry {
                name: "proposed (median, IQR)".into(),
                colour: PROPOSED,
                mark: Mark::Band,
            },
            LegendEntry {
                name: "baseline (median, IQR)".into(),
                colour: BASELINE,
                mark: Mark::Band,
            },
        ],
    };
    save(&fig, &t, stem)
}

/// Fitness per schedule at one set size and generation budget, one panel per set (`sets`:
/// title, the CSV column, each group's values): local and global for runs on the grid, the
/// body sets every group was scored on.
pub(crate) fn schedules_figure(
    groups: &[(&Group, String)],
    sets: &[(String, String, SetRef)],
    stem: &Path,
) -> Result<Outcome, Error> {
    let Some((first, _)) = groups.first() else {
        return Ok(Outcome::Skipped("no schedule groups".into()));
    };
    if sets.is_empty() {
        return Ok(Outcome::Skipped(
            "no set that every schedule group was scored on".into(),
        ));
    }
    let cats: Vec<String> = groups.iter().map(|(_, l)| l.clone()).collect();
    let colours: Vec<_> = groups
        .iter()
        .map(|(g, _)| plot::schedule_colour(g.schedule))
        .collect();
    let panels = sets
        .iter()
        .map(|(t, _, set)| {
            Panel::Box(BoxPanel {
                title: format!(
                    "{t}, |M| = {}, {} generations",
                    first.set_size, first.generations
                ),
                x_label: "schedule".into(),
                y_label: FITNESS.into(),
                categories: cats.clone(),
                values: groups.iter().map(|(g, _)| set.values(&g.runs)).collect(),
                colours: colours.clone(),
            })
        })
        .collect();
    let fig = Figure::Grid {
        panels,
        cols: 1,
        panel_height: 620,
        legend: Vec::new(),
    };
    let mut cols: Vec<&str> = tidy::RUN_COLUMNS.to_vec();
    cols.extend(["schedule", "label", "generations"]);
    cols.extend(sets.iter().map(|s| s.1.as_str()));
    let mut t = Table::new(&cols);
    for (g, label) in groups {
        for m in &g.runs {
            let mut row = tidy::run_fields(g, m);
            row.extend([
                g.schedule.name().to_string(),
                label.clone(),
                g.generations.to_string(),
            ]);
            for (_, _, set) in sets {
                row.push(optf(set.of(m)));
            }
            t.push(row);
        }
    }
    save(&fig, &t, stem)
}

/// A body set's marginals: one panel per parameter that varies in the set, fitness against
/// the parameter's value with the others pooled — each run's mean over the bodies at that
/// value (dots), the median over a group's runs (line) and their interquartile range (band),
/// one colour per group.
pub(crate) fn body_marginals_figure(
    task: Task,
    set: &BodySetReport,
    groups: &[Group],
    stem: &Path,
) -> Result<Outcome, Error> {
    if set.varying.is_empty() {
        return Ok(Outcome::Skipped(
            "no parameter varies in the set (one body, or all alike)".into(),
        ));
    }
    let mut t = Table::new(&[
        "parameter",
        "value",
        "bodies",
        "group",
        "run",
        "seed",
        "fitness",
        "runs",
        "median",
        "q1",
        "q3",
    ]);
    let info = task.info();
    let space = &info.spaces[set.space];
    let mut panels = Vec::new();
    for (n, &p) in set.varying.iter().enumerate() {
        let column = space.params[p].column_with_unit();
        let mut series = Vec::new();
        for (k, row) in set.rows.iter().enumerate() {
            let g = &groups[row.group];
            let m = bodies::marginal(g, &set.key, p);
            let colour = plot::group_colour(k);
            let mut ser = Series {
                colour,
                markers: true,
                ..Series::default()
            };
            // Each group's dots a little to the side of the others', so that they do not
            // hide each other (the table has the exact values).
            let span = m.values.last().map_or(0.0, |l| l.0) - m.values.first().map_or(0.0, |f| f.0);
            let dodge = span * 0.012 * (k as f64 - (set.rows.len() as f64 - 1.0) / 2.0);
            for (i, &(v, bodies)) in m.values.iter().enumerate() {
                for (run, seed, means) in &m.runs {
                    if let Some(f) = means[i] {
                        ser.dots.push((v + dodge, f));
                    }
                    t.push(vec![
                        column.clone(),
                        num(v),
                        bodies.to_string(),
                        g.id.clone(),
                        run.clone(),
                        seed.to_string(),
                        optf(means[i]),
                        String::new(),
                        String::new(),
                        String::new(),
                        String::new(),
                    ]);
                }
                let q = m.quartiles[i];
                if let Some([q1, q2, q3]) = q {
                    ser.points.push((v, q2));
                    ser.band.push((v, q1, q3));
                }
                t.push(vec![
                    column.clone(),
                    num(v),
                    bodies.to_string(),
                    g.id.clone(),
                    String::new(),
                    String::new(),
                    String::new(),
                    m.runs
                        .iter()
                        .filter(|r| r.2[i].is_some())
                        .count()
                        .to_string(),
                    optf(q.map(|q| q[1])),
                    optf(q.map(|q| q[0])),
                    optf(q.map(|q| q[2])),
                ]);
            }
            // With one run the band and the dots are the line itself.
            if m.runs.len() < 2 {
                ser.dots.clear();
                ser.band.clear();
            }
            series.push(ser);
        }
        let counts = set
            .rows
            .first()
            .map(|r| bodies::marginal(&groups[r.group], &set.key, p).values)
            .unwrap_or_default();
        panels.push(Panel::Line(LinePanel {
            title: format!(
                "({}) {}: {}",
                (b'a' + n as u8) as char,
                space.params[p].name,
                bodies_per_value(&counts)
            ),
            x_label: space.params[p].label(),
            y_label: FITNESS.into(),
            series,
            vlines: Vec::new(),
        }));
    }
    let legend = set
        .rows
        .iter()
        .enumerate()
        .map(|(k, r)| LegendEntry {
            name: r.id.clone(),
            colour: plot::group_colour(k),
            mark: Mark::Band,
        })
        .collect();
    let fig = Figure::Grid {
        panels,
        cols: 1,
        panel_height: 460,
        legend,
    };
    save(&fig, &t, stem)
}

/// How many bodies stand behind each value of a marginal, for its panel's title: one number
/// when every value has as many, else each value's (`bodies 0.1: 1, 0.4: 5`; the first and
/// last two of a long list: the figure's table has every count).
fn bodies_per_value(counts: &[(f64, usize)]) -> String {
    let Some(&(_, first)) = counts.first() else {
        return "no bodies".into();
    };
    let plural = |n: usize| if n == 1 { "body" } else { "bodies" };
    if counts.iter().all(|&(_, c)| c == first) {
        return format!("{first} {} at each value", plural(first));
    }
    let each = |&(v, c): &(f64, usize)| format!("{}: {c}", num(v));
    // Short enough for a panel's title line: the first and last two of a long list.
    let listed: Vec<String> = if counts.len() <= 4 {
        counts.iter().map(each).collect()
    } else {
        let mut l: Vec<String> = counts[..2].iter().map(each).collect();
        l.push("…".into());
        l.extend(counts[counts.len() - 2..].iter().map(each));
        l
    };
    format!("bodies {}", listed.join(", "))
}

/// Most groups a body set's slice figure shows (one panel each).
pub(crate) const SLICE_PANELS: usize = 4;

/// A body set's 2-D slice: for each group scored on it (up to [`SLICE_PANELS`]), the
/// statistic over its runs of each body's fitness at the body's two values, the bodies of the
/// slice only (the other varying parameters held, stated above the panels), the group's
/// learning bodies on the slice outlined.
pub(crate) fn body_slice_figure(
    task: Task,
    set: &BodySetReport,
    groups: &[Group],
    stat: HeatmapStat,
    stem: &Path,
) -> Result<Outcome, Error> {
    let slice = match &set.slice {
        Ok(s) => s,
        Err(why) => return Ok(Outcome::Skipped(why.clone())),
    };
    let info = task.info();
    let space = &info.spaces[set.space];
    let mut header: Vec<String> = ["panel", "group", "body"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    header.extend(space.params.iter().map(|p| p.column_with_unit()));
    header.extend(["statistic", "fitness", "runs", "learning"].map(String::from));
    let mut t = Table::new(&header);
    let mut panels = Vec::new();
    for (k, row) in set.rows.iter().take(SLICE_PANELS).enumerate() {
        let g = &groups[row.group];
        let cells = bodies::slice_cells(g, &set.key, &set.bodies, &slice.points, stat);
        let label = ((b'a' + k as u8) as char).to_string();
        let mut points = Vec::new();
        let mut outline = Vec::new();
        for (&b, &(v, n)) in slice.points.iter().zip(&cells) {
            let body = &set.bodies[b];
            let learned = row.learning.iter().any(|l| l == body);
            let (x, y) = (body[slice.x], body[slice.y]);
            points.push((x, y, v));
            if learned {
                outline.push((x, y));
            }
            let mut r = vec![label.clone(), g.id.clone(), b.to_string()];
            r.extend(body.iter().map(|v| num(*v)));
            r.extend([
                stat.name().to_string(),
                optf(v),
                n.to_string(),
                learned.to_string(),
            ]);
            t.push(r);
        }
        panels.push(PointPanel {
            title: format!(
                "({label}) {}, {} run{}",
                g.id,
                row.runs,
                if row.runs == 1 { "" } else { "s" }
            ),
            x_name: space.params[slice.x].label(),
            y_name: space.params[slice.y].label(),
            points,
            outline,
        });
    }
    let mut note = vec![format!(
        "{}: {} of its {} bodies on the slice; per body the {} over each group's runs",
        set.label,
        slice.points.len(),
        set.bodies.len(),
        stat.name()
    )];
    if !slice.held.is_empty() {
        note.push(format!(
            "held{}: {}",
            if slice.from_flag {
                " (--slice, else the set's most common value)"
            } else {
                " at the set's most common value"
            },
            bodysets::describe_held(space, &slice.held)
        ));
    }
    if !slice.projected.is_empty() {
        let names: Vec<&str> = slice
            .projected
            .iter()
            .map(|&p| space.params[p].column)
            .collect();
        note.push(format!(
            "not held (each value is one body's): {}; every body at its x, y",
            names.join(", ")
        ));
    }
    if slice.fixed > 0 {
        note.push(format!(
            "{} other parameter(s) take one value in the set",
            slice.fixed
        ));
    }
    let fig = Figure::Points {
        panels,
        colorbar_label: FITNESS.into(),
        note,
    };
    save(&fig, &t, stem)
}

#[cfg(test)]
mod tests {
    use super::bodies_per_value;

    #[test]
    fn a_marginal_panel_counts_the_bodies_behind_each_value() {
        assert_eq!(
            bodies_per_value(&[(0.1, 4), (0.2, 4)]),
            "4 bodies at each value"
        );
        assert_eq!(bodies_per_value(&[(0.1, 1)]), "1 body at each value");
        assert_eq!(
            bodies_per_value(&[(0.1, 3), (0.2, 5)]),
            "bodies 0.1: 3, 0.2: 5"
        );
        let long: Vec<(f64, usize)> = (1..=10).map(|k| (k as f64, k)).collect();
        assert_eq!(
            bodies_per_value(&long),
            "bodies 1: 1, 2: 2, …, 9: 9, 10: 10"
        );
        assert_eq!(bodies_per_value(&[]), "no bodies");
    }
}
