//! The files of a report besides `report.md`: every figure (PNG, SVG and its data as CSV) and
//! the tidy tables `runs.csv` and `scores.csv`, written from the groups and the computed
//! [`Analysis`]; what was written (or why a figure was left out) goes into the [`Summary`] and
//! back to [`crate::render`] as links.

use std::path::Path;

use crate::analysis::Analysis;
use crate::figures::{self, Outcome};
use crate::groups::Group;
use crate::{tidy, Error, ReportOptions, Skipped, Summary};

/// A figure as the report links it: its name and its files relative to the report, or why it
/// was left out.
#[derive(Clone, Debug)]
pub(crate) struct FigureFiles {
    pub name: String,
    pub files: Result<Links, String>,
}

/// A figure's files, relative to the report directory.
#[derive(Clone, Debug, Default)]
pub(crate) struct Links {
    pub png: Option<String>,
    pub svg: Option<String>,
    pub csv: Option<String>,
}

/// The figures of one task.
#[derive(Clone, Debug, Default)]
pub(crate) struct TaskFiles {
    /// Per set-size series: the sets, heatmaps and trends figures.
    pub series: Vec<[FigureFiles; 3]>,
    /// Per baseline-vs-proposed pair.
    pub pairs: Vec<FigureFiles>,
    /// Per schedule comparison.
    pub schedules: Vec<FigureFiles>,
}

/// Everything written.
#[derive(Clone, Debug, Default)]
pub(crate) struct Written {
    /// Per task of [`Analysis::tasks`].
    pub tasks: Vec<TaskFiles>,
    /// Rows of `runs.csv` and of `scores.csv`.
    pub runs_rows: usize,
    pub scores_rows: usize,
}

/// The file-name suffix of the k-th comparison of a kind (`""`, `-2`, `-3`, …).
fn suffix(k: usize) -> String {
    if k == 0 {
        String::new()
    } else {
        format!("-{}", k + 1)
    }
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

    /// Record a figure's files in the summary (or why it was left out) and return its links.
    fn figure(&mut self, outcome: Outcome, name: String) -> FigureFiles {
        match outcome {
            Outcome::Written(paths) => {
                let find = |ext: &str| {
                    paths
                        .iter()
                        .find(|p| p.extension().is_some_and(|e| e == ext))
                        .map(|p| self.rel(p))
                };
                let links = Links {
                    png: find("png"),
                    svg: find("svg"),
                    csv: find("csv"),
                };
                self.summary.written.extend(paths);
                FigureFiles {
                    name,
                    files: Ok(links),
                }
            }
            Outcome::Skipped(reason) => {
                self.summary.skipped.push(Skipped {
                    what: format!("figure {name}"),
                    reason: reason.clone(),
                });
                FigureFiles {
                    name,
                    files: Err(reason),
                }
            }
        }
    }
}

/// Write every figure and the tidy tables into `out`, in the report's order.
pub(crate) fn write(
    groups: &[Group],
    analysis: &Analysis,
    out: &Path,
    opts: &ReportOptions,
    summary: &mut Summary,
) -> Result<Written, Error> {
    let mut sink = Sink { out, summary };
    let mut written = Written::default();
    for task in &analysis.tasks {
        let t = task.task.name();
        let mut files = TaskFiles::default();
        for s in &task.series {
            let gs: Vec<&Group> = s.groups.iter().map(|&i| &groups[i]).collect();
            let name = |n: &str| format!("{t}-{n}{}", suffix(s.k));
            let stem = |n: &str| out.join(name(n));
            let sets = figures::sets_figure(&gs, task.level, task.n_global, &stem("sets"))?;
            let sets = sink.figure(sets, name("sets"));
            let heat =
                figures::heatmap_figure(task.task, &gs, opts.heatmap_stat, &stem("heatmaps"))?;
            let heat = sink.figure(heat, name("heatmaps"));
            let large = gs[gs.len() - 1];
            let trends = figures::trends_figure(large, opts.trend_runs, &stem("trends"))?;
            let trends = sink.figure(trends, name("trends"));
            files.series.push([sets, heat, trends]);
        }
        for p in &task.pairs {
            let name = format!("{t}-baseline{}", suffix(p.k));
            let o = figures::baseline_figure(
                &groups[p.proposed],
                &groups[p.baseline],
                &out.join(&name),
            )?;
            files.pairs.push(sink.figure(o, name));
        }
        for c in &task.schedules {
            let name = format!("{t}-schedules{}", suffix(c.k));
            let labelled: Vec<(&Group, String)> = c
                .labelled
                .iter()
                .map(|(g, l)| (&groups[*g], l.clone()))
                .collect();
            let o = figures::schedules_figure(&labelled, &out.join(&name))?;
            files.schedules.push(sink.figure(o, name));
        }
        written.tasks.push(files);
    }
    let rt = tidy::runs_table(groups, opts.score);
    let st = tidy::scores_table(groups);
    sink.summary.written.push(rt.write(&out.join("runs.csv"))?);
    sink.summary
        .written
        .push(st.write(&out.join("scores.csv"))?);
    written.runs_rows = rt.len();
    written.scores_rows = st.len();
    Ok(written)
}
