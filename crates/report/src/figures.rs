//! The paper's figures, built from grouped run metrics.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use morph::{GridSpec, GLOBAL_SIDE};
use registry::Task;

use crate::plot::{self, BoxPanel, Figure, HeatPanel, LinePanel, Panel, Series};
use crate::{stats, Error, HeatmapStat, ReportOptions, RunMetrics};

/// The y-axis label of every fitness axis.
pub(crate) const FITNESS: &str = "fitness (−reward, lower is better)";

/// Runs of one group, with its set size.
pub(crate) type SizedGroup<'a> = (usize, &'a [RunMetrics]);

/// All a task's runs, arranged for the figures and tables.
pub(crate) struct TaskData<'a> {
    pub task: Task,
    /// The schedule of the main generalist runs.
    pub schedule: String,
    /// Main generalist runs per set size, ascending.
    pub main: Vec<SizedGroup<'a>>,
    /// Baseline runs per set size, ascending.
    pub baseline: Vec<SizedGroup<'a>>,
    /// Generalist runs per set size, then per schedule.
    pub by_schedule: BTreeMap<usize, Vec<(String, &'a [RunMetrics])>>,
}

/// Either the files written or why the figure was left out.
pub(crate) enum Outcome {
    Written(Vec<PathBuf>),
    Skipped(String),
}

fn values(runs: &[RunMetrics], set: usize) -> Vec<f64> {
    runs.iter().filter_map(|r| r.fitness[set]).collect()
}

pub(crate) fn set_values(runs: &[RunMetrics], set: usize) -> Vec<f64> {
    values(runs, set)
}

pub(crate) fn handled_values(runs: &[RunMetrics]) -> Vec<f64> {
    runs.iter()
        .filter_map(|r| r.handled.map(|h| h as f64))
        .collect()
}

/// Panels (a)–(d): fitness on default/local/global per set size, and the handled-well count.
pub(crate) fn sets_figure(td: &TaskData, stem: &Path) -> Result<Outcome, Error> {
    let any = td
        .main
        .iter()
        .any(|(_, runs)| runs.iter().any(|r| r.fitness.iter().any(Option::is_some)));
    if !any {
        return Ok(Outcome::Skipped(
            "no generalist runs with eval scores".into(),
        ));
    }
    let cats: Vec<String> = td.main.iter().map(|(n, _)| n.to_string()).collect();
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
            values: td.main.iter().map(|(_, r)| values(r, k)).collect(),
        }));
    }
    let thr = td
        .main
        .iter()
        .flat_map(|(_, r)| r.iter().map(|m| m.threshold))
        .next()
        .unwrap_or_else(|| td.task.info().threshold);
    panels.push(Panel::Box(BoxPanel {
        title: format!("(d) handled well (reward ≥ {thr})"),
        x_label: "learning set size".into(),
        y_label: "global morphologies handled well".into(),
        categories: cats,
        values: td.main.iter().map(|(_, r)| handled_values(r)).collect(),
    }));
    let fig = Figure::Grid {
        panels,
        cols: 2,
        panel_size: (620, 460),
    };
    Ok(Outcome::Written(plot::save(&fig, stem)?))
}

fn grid_of(runs: &[RunMetrics]) -> Option<GridSpec> {
    runs.first().map(|r| r.run.manifest.grid)
}

fn heat_panel(
    title: String,
    task: Task,
    size: usize,
    runs: &[RunMetrics],
    stat: HeatmapStat,
) -> Option<HeatPanel> {
    let grid = grid_of(runs)?;
    let mut side = GLOBAL_SIDE;
    for r in runs {
        for &(i, j, _) in &r.global_cells {
            side = side.max(i + 1).max(j + 1);
        }
    }
    let mut per_cell: Vec<Vec<f64>> = vec![Vec::new(); side * side];
    for r in runs {
        for &(i, j, v) in &r.global_cells {
            per_cell[i * side + j].push(v);
        }
    }
    if per_cell.iter().all(Vec::is_empty) {
        return None;
    }
    let cells = per_cell
        .iter()
        .map(|v| match stat {
            HeatmapStat::Median => stats::median(v),
            HeatmapStat::Mean => stats::mean(v),
        })
        .collect();
    let outline = grid
        .learning(size)
        .map(|pts| pts.iter().map(|p| (p.i, p.j)).collect())
        .unwrap_or_default();
    let names = task.info().params.map(|p| p.label());
    Some(HeatPanel {
        title,
        x_name: names[0].to_string(),
        y_name: names[1].to_string(),
        start: grid.start,
        step: grid.step,
        side,
        cells,
        outline,
    })
}

/// Panels (e)/(f): global-set heatmaps for the smallest and largest set size.
pub(crate) fn heatmap_figure(
    td: &TaskData,
    opts: &ReportOptions,
    stem: &Path,
) -> Result<Outcome, Error> {
    let with_global: Vec<&SizedGroup> = td
        .main
        .iter()
        .filter(|(_, r)| r.iter().any(|m| !m.global_cells.is_empty()))
        .collect();
    let (Some(small), Some(large)) = (with_global.first(), with_global.last()) else {
        return Ok(Outcome::Skipped("no global-set scores".into()));
    };
    let stat = opts.heatmap_stat.name();
    let mut panels = Vec::new();
    for (label, g) in [("(e)", small), ("(f)", large)] {
        let title = format!("{label} |M| = {}: {stat} over {} runs", g.0, g.1.len());
        if let Some(p) = heat_panel(title, td.task, g.0, g.1, opts.heatmap_stat) {
            panels.push(p);
        }
    }
    let fig = Figure::Heat {
        panels,
        colorbar_label: FITNESS.into(),
    };
    Ok(Outcome::Written(plot::save(&fig, stem)?))
}

/// Fitness trends of the first `opts.trend_runs` runs at the largest set size.
pub(crate) fn trends_figure(
    td: &TaskData,
    opts: &ReportOptions,
    stem: &Path,
) -> Result<Outcome, Error> {
    let Some((size, runs)) = td
        .main
        .iter()
        .rev()
        .find(|(_, r)| r.iter().any(|m| !m.run.generations.is_empty()))
    else {
        return Ok(Outcome::Skipped("no generations.csv rows".into()));
    };
    let chosen: Vec<&RunMetrics> = runs
        .iter()
        .filter(|m| !m.run.generations.is_empty())
        .take(opts.trend_runs.max(1))
        .collect();
    let mut panels = Vec::new();
    for m in &chosen {
        let g = &m.run.generations;
        let vlines = g
            .windows(2)
            .filter(|w| w[1].cluster != w[0].cluster)
            .map(|w| w[1].generation as f64 - 0.5)
            .collect();
        let clusters = m.run.cluster_count().unwrap_or(1);
        panels.push(Panel::Line(LinePanel {
            title: format!(
                "|M| = {size}, seed {}: {clusters} cluster{}",
                m.run.manifest.seed,
                if clusters == 1 { "" } else { "s" }
            ),
            x_label: "generation".into(),
            y_label: FITNESS.into(),
            series: vec![
                Series {
                    name: "generalist mean on M".into(),
                    colour: 0,
                    points: g
                        .iter()
                        .map(|r| (r.generation as f64, -r.generalist_mean))
                        .collect(),
                    band: Vec::new(),
                },
                Series {
                    name: "population best".into(),
                    colour: 1,
                    points: g
                        .iter()
                        .map(|r| (r.generation as f64, -r.pop_best))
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
        panel_size: (900, 300),
    };
    Ok(Outcome::Written(plot::save(&fig, stem)?))
}

/// Median and IQR over runs of the generalist fitness on M, on a common evaluation axis.
/// A run's value at e is that of its last row with `evaluations ≤ e`; after its last row it
/// keeps its final value (the run had stopped); before its first row it has none.
fn evaluation_curve(runs: &[RunMetrics], xs: &[f64]) -> Series {
    let mut points = Vec::new();
    let mut band = Vec::new();
    for &x in xs {
        let vals: Vec<f64> = runs
            .iter()
            .filter_map(|m| {
                let g = &m.run.generations;
                let k = g.partition_point(|r| (r.evaluations as f64) <= x);
                (k > 0).then(|| -g[k - 1].generalist_mean)
            })
            .collect();
        if let Some([q1, q2, q3]) = stats::quartiles(&vals) {
            points.push((x, q2));
            band.push((x, q1, q3));
        }
    }
    Series {
        name: String::new(),
        colour: 0,
        points,
        band,
    }
}

/// Baseline against the proposed algorithm at one set size.
pub(crate) fn baseline_figure(
    size: usize,
    proposed: &[RunMetrics],
    baseline: &[RunMetrics],
    test_line: &str,
    stem: &Path,
) -> Result<Outcome, Error> {
    let max_e = proposed
        .iter()
        .chain(baseline)
        .filter_map(|m| m.run.generations.last().map(|r| r.evaluations))
        .max()
        .unwrap_or(0) as f64;
    let mut panels = Vec::new();
    if max_e > 0.0 {
        let n = 150;
        let xs: Vec<f64> = (0..=n).map(|k| max_e * k as f64 / n as f64).collect();
        let mut a = evaluation_curve(proposed, &xs);
        a.name = "proposed (median, IQR)".into();
        let mut b = evaluation_curve(baseline, &xs);
        b.name = "baseline (median, IQR)".into();
        b.colour = 1;
        panels.push(Panel::Line(LinePanel {
            title: format!("(a) generalist on M, |M| = {size}"),
            x_label: "evaluations".into(),
            y_label: FITNESS.into(),
            series: vec![a, b],
            vlines: Vec::new(),
        }));
    }
    panels.push(Panel::Box(BoxPanel {
        title: format!("(b) global set, {test_line}"),
        x_label: "algorithm".into(),
        y_label: FITNESS.into(),
        categories: vec!["proposed".into(), "baseline".into()],
        values: vec![values(proposed, 2), values(baseline, 2)],
    }));
    let fig = Figure::Grid {
        panels,
        cols: 2,
        panel_size: (680, 480),
    };
    Ok(Outcome::Written(plot::save(&fig, stem)?))
}

/// Local and global fitness per schedule at one set size.
pub(crate) fn schedules_figure(
    size: usize,
    groups: &[(String, &[RunMetrics])],
    stem: &Path,
) -> Result<Outcome, Error> {
    let cats: Vec<String> = groups.iter().map(|(s, _)| s.clone()).collect();
    let panels = [(1, "(a) local"), (2, "(b) global")]
        .iter()
        .map(|&(k, t)| {
            Panel::Box(BoxPanel {
                title: format!("{t}, |M| = {size}"),
                x_label: "schedule".into(),
                y_label: FITNESS.into(),
                categories: cats.clone(),
                values: groups.iter().map(|(_, r)| values(r, k)).collect(),
            })
        })
        .collect();
    let fig = Figure::Grid {
        panels,
        cols: 2,
        panel_size: (620, 460),
    };
    Ok(Outcome::Written(plot::save(&fig, stem)?))
}
