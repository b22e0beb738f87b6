//! The paper's figures, each drawn from groups of runs, each written with the numbers it shows
//! as a CSV beside it (`STEM.csv`).

use std::path::{Path, PathBuf};

use morph::{GridSpec, GLOBAL_SIDE};
use registry::Task;

use crate::groups::Group;
use crate::plot::{
    self, BoxPanel, Figure, HeatPanel, LegendEntry, LinePanel, Mark, Panel, Series, BASELINE,
    POPULATION, PROPOSED,
};
use crate::tidy::{self, num, optf, Table};
use crate::{stats, Error, HeatmapStat, RunMetrics};

/// The y-axis label of every fitness axis (the captions say fitness = −reward, lower better).
pub(crate) const FITNESS: &str = "fitness (−reward)";

/// Either the files written or why the figure was left out.
pub(crate) enum Outcome {
    Written(Vec<PathBuf>),
    Skipped(String),
}

/// A run's fitness on set `k` (0 default, 1 local, 2 global), over the runs that have it.
pub(crate) fn set_values(runs: &[RunMetrics], k: usize) -> Vec<f64> {
    runs.iter().filter_map(|r| r.fitness[k]).collect()
}

/// Global morphologies handled well, per run.
pub(crate) fn handled_values(runs: &[RunMetrics]) -> Vec<f64> {
    runs.iter()
        .filter_map(|r| r.handled.map(|h| h as f64))
        .collect()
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
                },
                Series {
                    colour: PROPOSED,
                    points: rows
                        .iter()
                        .map(|r| (r.generation as f64, -r.generalist_mean))
                        .collect(),
                    band: Vec::new(),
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
    stem: &Path,
) -> Result<Outcome, Error> {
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
                optf(m.fitness[2]),
                String::new(),
                String::new(),
                String::new(),
            ]);
        }
    }
    panels.push(Panel::Box(BoxPanel {
        title: "(b) global set, final controllers".into(),
        x_label: "method".into(),
        y_label: FITNESS.into(),
        categories: vec!["proposed".into(), "baseline".into()],
        values: vec![set_values(&proposed.runs, 2), set_values(&baseline.runs, 2)],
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

/// Local and global fitness per schedule at one set size and generation budget.
pub(crate) fn schedules_figure(groups: &[(&Group, String)], stem: &Path) -> Result<Outcome, Error> {
    let Some((first, _)) = groups.first() else {
        return Ok(Outcome::Skipped("no schedule groups".into()));
    };
    let cats: Vec<String> = groups.iter().map(|(_, l)| l.clone()).collect();
    let colours: Vec<_> = groups
        .iter()
        .map(|(g, _)| plot::schedule_colour(g.schedule))
        .collect();
    let panels = [(1, "(a) local"), (2, "(b) global")]
        .iter()
        .map(|&(k, t)| {
            Panel::Box(BoxPanel {
                title: format!(
                    "{t}, |M| = {}, {} generations",
                    first.set_size, first.generations
                ),
                x_label: "schedule".into(),
                y_label: FITNESS.into(),
                categories: cats.clone(),
                values: groups.iter().map(|(g, _)| set_values(&g.runs, k)).collect(),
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
    cols.extend([
        "schedule",
        "label",
        "generations",
        "local_fitness",
        "global_fitness",
    ]);
    let mut t = Table::new(&cols);
    for (g, label) in groups {
        for m in &g.runs {
            let mut row = tidy::run_fields(g, m);
            row.extend([
                g.schedule.name().to_string(),
                label.clone(),
                g.generations.to_string(),
                optf(m.fitness[1]),
                optf(m.fitness[2]),
            ]);
            t.push(row);
        }
    }
    save(&fig, &t, stem)
}
