//! Layer 5 (document): the files of a report besides `report.md`: the figures and the tidy tables.
//!
//! The files of a report besides `report.md`: every figure (PNG, SVG and its data as CSV) and
//! the tidy tables `runs.csv` and `scores.csv`, written from the groups and the computed
//! [`Analysis`]; what was written (or why a figure was left out) goes into the [`Summary`] and
//! back to [`crate::document::render`] as links.

use std::path::Path;

use crate::analysis::sections::Analysis;
use crate::error::Error;
use crate::figures::draw::{self, Outcome, SetRef};
use crate::options::ReportOptions;
use crate::runs::groups::Group;
use crate::summary::{Skipped, Summary};
use crate::tables::tidy;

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
    /// Per body set of [`crate::analysis::sections::TaskReport::body_sets`]: marginals, slice.
    pub body_sets: Vec<[FigureFiles; 2]>,
}

/// Everything written.
#[derive(Clone, Debug, Default)]
pub(crate) struct Written {
    /// Per task of [`Analysis::tasks`].
    pub tasks: Vec<TaskFiles>,
    /// Rows of `runs.csv` and of `scores.csv`.
    pub runs_rows: usize,
    pub scores_rows: usize,
    /// Rows of `body-sets.csv`, when it was written.
    pub body_set_rows: Option<usize>,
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
            let sets = draw::sets_figure(&gs, task.level, task.n_global, &stem("sets"))?;
            let sets = sink.figure(sets, name("sets"));
            let heat = draw::heatmap_figure(task.task, &gs, opts.heatmap_stat, &stem("heatmaps"))?;
            let heat = sink.figure(heat, name("heatmaps"));
            let large = gs[gs.len() - 1];
            let trends = draw::trends_figure(large, opts.trend_runs, &stem("trends"))?;
            let trends = sink.figure(trends, name("trends"));
            files.series.push([sets, heat, trends]);
        }
        for p in &task.pairs {
            let name = format!("{t}-baseline{}", suffix(p.k));
            // Panel (b): the global set, or for a pair learned on a body set the first body
            // set both were scored on.
            let (set_name, set) = match (p.grid, p.body_sets.first()) {
                (false, Some((label, key))) => (label.clone(), SetRef::Body(key.clone())),
                _ => ("global".to_string(), SetRef::Grid(2)),
            };
            let o = draw::baseline_figure(
                &groups[p.proposed],
                &groups[p.baseline],
                (&set_name, &set),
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
            let mut sets: Vec<(String, String, SetRef)> = Vec::new();
            let letter = |k: usize| (b'a' + k as u8) as char;
            for s in &c.sets {
                let k = sets.len();
                let set = match s.name.as_str() {
                    "local" => SetRef::Grid(1),
                    "global" => SetRef::Grid(2),
                    label => match c.body_sets.iter().find(|b| b.0 == label) {
                        Some((_, key)) => SetRef::Body(key.clone()),
                        None => continue,
                    },
                };
                sets.push((
                    format!("({}) {}", letter(k), s.name),
                    format!("{}_fitness", s.name),
                    set,
                ));
            }
            let o = draw::schedules_figure(&labelled, &sets, &out.join(&name))?;
            files.schedules.push(sink.figure(o, name));
        }
        for b in &task.body_sets {
            let name = |n: &str| format!("{t}-{}-{n}", b.label);
            let m =
                draw::body_marginals_figure(task.task, b, groups, &out.join(name("marginals")))?;
            let m = sink.figure(m, name("marginals"));
            let s = draw::body_slice_figure(
                task.task,
                b,
                groups,
                opts.heatmap_stat,
                &out.join(name("slice")),
            )?;
            let s = sink.figure(s, name("slice"));
            files.body_sets.push([m, s]);
        }
        written.tasks.push(files);
    }
    let rt = tidy::runs_table(groups, opts.score, analysis.any_bodies);
    let st = tidy::scores_table(groups, &analysis.labels);
    sink.summary.written.push(rt.write(&out.join("runs.csv"))?);
    sink.summary
        .written
        .push(st.write(&out.join("scores.csv"))?);
    written.runs_rows = rt.len();
    written.scores_rows = st.len();
    if analysis.any_bodies {
        let bt = tidy::body_sets_table(groups, &analysis.labels, opts.score);
        sink.summary
            .written
            .push(bt.write(&out.join("body-sets.csv"))?);
        written.body_set_rows = Some(bt.len());
    }
    Ok(written)
}
