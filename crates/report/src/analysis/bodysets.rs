//! Layer 3 (analysis): each body set's numbers: the groups scored on it, their tests, the slice.
//!
//! Body sets beyond the paper's grid in the report: every run's scores on its body sets
//! (`eval/bodies-NAME-scores.csv`: a run learned on a body set has its `learning` and
//! `default` sets among them, any run those scored with `generalist evaluate --bodies`), the
//! catalogue of the sets a task's runs were scored on, and each set's numbers: the groups
//! scored on it with their fitness and tests, the marginals per parameter, and the 2-D slice
//! drawn as a heatmap.
//!
//! A body set is its name *and* its bodies: two runs' `bodies-unseen` are the same set only
//! when they hold the same bodies of the same space (in any order); otherwise each is a set of
//! its own, labelled with a hash of its bodies, and never pooled or compared with the other.

use std::collections::BTreeMap;

use registry::{BodySpace, Task};

use crate::analysis::samples::{mean_ci, med_iqr, pairwise, MeanCi, MedIqr, PairTest};
use crate::options::{ReportOptions, SliceSpec};
use crate::runs::bodies::{cmp_body, BodySetMetrics};
use crate::runs::groups::Group;
use crate::tables::bodies::{distinct, handled_values, label_order, set_values, Labels};
use crate::tables::tidy;

/// A 2-D slice of a body set: two parameters on the axes, the others held.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Slice {
    /// The parameters on the x and y axes.
    pub x: usize,
    pub y: usize,
    /// The varying parameters held, at their values.
    pub held: Vec<(usize, f64)>,
    /// The varying parameters neither on an axis nor held (each of their values is one body's):
    /// every body is drawn at its x, y whatever their values.
    pub projected: Vec<usize>,
    /// How many parameters take one value in the set (held by the set itself).
    pub fixed: usize,
    /// The bodies on the slice, as rows of the set's first run's order.
    pub points: Vec<usize>,
    /// Chosen by `--slice` (else by the default rule).
    pub from_flag: bool,
}

/// Where the bodies of one group's runs are, in the set's space: its learning bodies (a
/// body-set run's own, or the paper's grid cells placed in the space), when they can be.
fn learning_in_space(g: &Group, task: Task, space: usize) -> Vec<Vec<f64>> {
    let info = task.info();
    let target = &info.spaces[space];
    let Some(m) = g.runs.first() else {
        return Vec::new();
    };
    match &m.learning {
        Some(l) if l.space == target.name => l.bodies.clone(),
        Some(l) if l.space == info.spaces[0].name => l
            .bodies
            .iter()
            .filter(|b| b.len() == 2)
            .map(|b| target.embed(&info.spaces[0], [b[0], b[1]])[..target.params.len()].to_vec())
            .collect(),
        Some(_) => Vec::new(),
        None => m
            .run
            .manifest
            .grid
            .learning(g.set_size)
            .map(|pts| {
                pts.iter()
                    .map(|p| {
                        target.embed(&info.spaces[0], [p.morph[0], p.morph[1]])
                            [..target.params.len()]
                            .to_vec()
                    })
                    .collect()
            })
            .unwrap_or_default(),
    }
}

/// One body set of a task, with the groups scored on it.
#[derive(Clone, Debug)]
pub(crate) struct BodySetReport {
    pub key: String,
    pub label: String,
    pub space: usize,
    pub source: Option<String>,
    /// The bodies, in the order of the first run scored on the set.
    pub bodies: Vec<Vec<f64>>,
    /// The parameters with two or more values in the set.
    pub varying: Vec<usize>,
    pub rows: Vec<BodySetRow>,
    /// Between the groups (two or more): fitness, then handled well.
    pub tests: Option<[Vec<PairTest>; 2]>,
    /// Whether the runs' handled-well counts differ at all.
    pub handled_varies: bool,
    /// The slice drawn as a heatmap, or why there is none.
    pub slice: Result<Slice, String>,
    /// Why `--slice` did not apply to this set, when it was given.
    pub slice_note: Option<String>,
    /// Non-finite scores left out of the runs' means, and the runs with any.
    pub left_out: usize,
    pub left_out_runs: usize,
}

/// One group on one body set.
#[derive(Clone, Debug)]
pub(crate) struct BodySetRow {
    pub group: usize,
    pub id: String,
    /// Runs of the group scored on the set, of its runs.
    pub runs: usize,
    pub of: usize,
    pub fitness: (MedIqr, MeanCi),
    pub handled: MedIqr,
    pub handled_mean: MeanCi,
    /// The group learned on exactly these bodies.
    pub learned: bool,
    /// Its learning bodies in the set's space (for the outline).
    pub learning: Vec<Vec<f64>>,
}

/// The most common value of parameter `p` (ties: nearest `default`, then the smaller).
fn mode(bodies: &[Vec<f64>], p: usize, default: f64) -> f64 {
    let vals = distinct(bodies, p);
    let count = |v: f64| bodies.iter().filter(|b| b[p] == v).count();
    vals.iter()
        .copied()
        .max_by(|&a, &b| {
            count(a)
                .cmp(&count(b))
                .then_with(|| (b - default).abs().total_cmp(&(a - default).abs()))
                .then_with(|| b.total_cmp(&a))
        })
        .unwrap_or(default)
}

/// The bodies (rows of `bodies`) with every parameter of `held` at its value.
fn on_slice(bodies: &[Vec<f64>], held: &[(usize, f64)]) -> Vec<usize> {
    (0..bodies.len())
        .filter(|&k| held.iter().all(|&(p, v)| bodies[k][p] == v))
        .collect()
}

/// The slice of a set: by `spec` when its parameters are in the space, else the pair of
/// varying parameters whose slice (the others at their modes, or projected when every value of
/// theirs is one body's) shows the most distinct pairs of values (ties: the fewest bodies on
/// top of another, then the most bodies, then the earlier parameters), the later of the two on
/// x.
/// Returns the slice or why there is none, and why `spec` did not apply.
fn choose_slice(
    space: &BodySpace,
    bodies: &[Vec<f64>],
    varying: &[usize],
    modes: &[f64],
    spec: Option<&SliceSpec>,
) -> (Result<Slice, String>, Option<String>) {
    let fixed = space.params.len() - varying.len();
    let name = |p: usize| space.params[p].column;
    if varying.len() < 2 {
        let why = match varying {
            [] => "no parameter varies in the set".to_string(),
            [p] => format!(
                "only one parameter varies in the set ({}): its marginal plot shows it",
                name(*p)
            ),
            _ => unreachable!(),
        };
        return (Err(why), None);
    }
    // A parameter whose every value is the set's only one of it (a sample's) cannot be held:
    // its most common value is one body's. Such a parameter is projected instead: each body
    // is drawn at its x, y whatever its value.
    let once = |p: usize| bodies.iter().filter(|b| b[p] == modes[p]).count() < 2;
    let build = |x: usize, y: usize, given: &[(usize, f64)], from_flag: bool| {
        let others: Vec<usize> = varying
            .iter()
            .copied()
            .filter(|&p| p != x && p != y)
            .collect();
        let held: Vec<(usize, f64)> = others
            .iter()
            .filter_map(|&p| match given.iter().find(|g| g.0 == p) {
                Some(&g) => Some(g),
                None => (!once(p)).then_some((p, modes[p])),
            })
            .collect();
        let projected = others
            .iter()
            .copied()
            .filter(|p| !held.iter().any(|h| h.0 == *p))
            .collect();
        let points = on_slice(bodies, &held);
        Slice {
            x,
            y,
            held,
            projected,
            fixed,
            points,
            from_flag,
        }
    };
    let mut note = None;
    if let Some(s) = spec {
        match (space.param(&s.x), space.param(&s.y)) {
            (Some((x, _)), Some((y, _))) => {
                for &(p, n) in &[(x, &s.x), (y, &s.y)] {
                    if !varying.contains(&p) {
                        return (
                            Err(format!(
                                "--slice puts {n} on an axis, but it takes one value in this set"
                            )),
                            None,
                        );
                    }
                }
                let mut given = Vec::new();
                for (n, v) in &s.held {
                    let Some((p, _)) = space.param(n) else {
                        return (
                            Err(format!(
                                "--slice holds {n}, which is not a parameter of space `{}`",
                                space.name
                            )),
                            None,
                        );
                    };
                    if !varying.contains(&p) && modes[p] != *v {
                        return (
                            Err(format!(
                                "--slice holds {n} = {}, but every body of the set has {} = {}",
                                tidy::num(*v),
                                name(p),
                                tidy::num(modes[p])
                            )),
                            None,
                        );
                    }
                    given.push((p, *v));
                }
                let slice = build(x, y, &given, true);
                if slice.points.is_empty() {
                    return (
                        Err(format!(
                            "no body of the set lies on the --slice {}",
                            describe_held(space, &slice.held)
                        )),
                        None,
                    );
                }
                return (Ok(slice), None);
            }
            _ => {
                let missing: Vec<String> = [&s.x, &s.y]
                    .into_iter()
                    .filter(|n| space.param(n).is_none())
                    .map(|n| format!("`{n}`"))
                    .collect();
                note = Some(format!(
                    "--slice {},{}: {} not a parameter of space `{}` ({}): the default slice is \
                     drawn",
                    s.x,
                    s.y,
                    if missing.len() == 1 {
                        format!("{} is", missing[0])
                    } else {
                        format!("{} are", missing.join(" and "))
                    },
                    space.name,
                    space
                        .params
                        .iter()
                        .map(|p| p.column)
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
        }
    }
    // The pair that shows the most bodies apart: the most distinct (x, y), then the fewest
    // bodies drawn on top of another (a projected parameter's), then the most bodies.
    // (distinct pairs, bodies on top of another reversed, bodies): larger is better.
    type Rank = (usize, std::cmp::Reverse<usize>, usize);
    let mut best: Option<(Rank, Slice)> = None;
    for (k, &a) in varying.iter().enumerate() {
        for &b in &varying[k + 1..] {
            let s = build(b, a, &[], false);
            let mut pairs: Vec<(u64, u64)> = s
                .points
                .iter()
                .map(|&r| (bodies[r][a].to_bits(), bodies[r][b].to_bits()))
                .collect();
            pairs.sort_unstable();
            pairs.dedup();
            let n = s.points.len();
            let score = (pairs.len(), std::cmp::Reverse(n - pairs.len()), n);
            if best.as_ref().is_none_or(|(b, _)| score > *b) {
                best = Some((score, s));
            }
        }
    }
    match best {
        Some((_, s)) => (Ok(s), note),
        None => (Err("no two parameters vary in the set".into()), note),
    }
}

/// `front_right_lower_leg = 0.4 m, …` for the held parameters.
pub(crate) fn describe_held(space: &BodySpace, held: &[(usize, f64)]) -> String {
    held.iter()
        .map(|&(p, v)| {
            let q = &space.params[p];
            format!("{} = {} {}", q.column, tidy::num(v), q.unit)
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Every body set of `task`'s groups (`idx`), reported.
pub(crate) fn reports(
    groups: &[Group],
    idx: &[usize],
    task: Task,
    labels: &Labels,
    opts: &ReportOptions,
) -> Vec<BodySetReport> {
    let mut first_seen: BTreeMap<String, &BodySetMetrics> = BTreeMap::new();
    for &g in idx {
        for r in &groups[g].runs {
            for b in &r.body_sets {
                first_seen.entry(b.key.clone()).or_insert(b);
            }
        }
    }
    let info = task.info();
    let mut out: Vec<BodySetReport> = first_seen
        .into_iter()
        .map(|(key, b)| {
            let space = &info.spaces[b.space];
            let d = space.params.len();
            let varying: Vec<usize> = (0..d)
                .filter(|&p| distinct(&b.bodies, p).len() > 1)
                .collect();
            let modes: Vec<f64> = (0..d)
                .map(|p| mode(&b.bodies, p, space.params[p].default))
                .collect();
            let (slice, slice_note) =
                choose_slice(space, &b.bodies, &varying, &modes, opts.slice.as_ref());
            let mut sorted_set = b.bodies.clone();
            sorted_set.sort_by(|a, b| cmp_body(a, b));
            let rows: Vec<BodySetRow> = idx
                .iter()
                .filter_map(|&gi| {
                    let g = &groups[gi];
                    let fit = set_values(&g.runs, &key);
                    let scored = g
                        .runs
                        .iter()
                        .filter(|r| r.body_sets.iter().any(|s| s.key == key))
                        .count();
                    if scored == 0 {
                        return None;
                    }
                    let h = handled_values(&g.runs, &key);
                    let learned = g.runs[0].learning.as_ref().is_some_and(|l| {
                        let mut own = l.bodies.clone();
                        own.sort_by(|a, b| cmp_body(a, b));
                        l.space == space.name && own == sorted_set
                    });
                    Some(BodySetRow {
                        group: gi,
                        id: g.id.clone(),
                        runs: scored,
                        of: g.runs.len(),
                        fitness: (med_iqr(&fit), mean_ci(&fit)),
                        handled: med_iqr(&h),
                        handled_mean: mean_ci(&h),
                        learned,
                        learning: learning_in_space(g, task, b.space),
                    })
                })
                .collect();
            let tests = (rows.len() >= 2).then(|| {
                let samples = |f: &dyn Fn(&Group) -> Vec<f64>| -> Vec<PairTest> {
                    let s: Vec<(String, Vec<f64>)> = rows
                        .iter()
                        .map(|r| (r.id.clone(), f(&groups[r.group])))
                        .collect();
                    pairwise(&s)
                };
                [
                    samples(&|g| set_values(&g.runs, &key)),
                    samples(&|g| handled_values(&g.runs, &key)),
                ]
            });
            let counts: Vec<f64> = rows
                .iter()
                .flat_map(|r| handled_values(&groups[r.group].runs, &key))
                .collect();
            let handled_varies = counts.windows(2).any(|w| w[0] != w[1]);
            let (mut left_out, mut left_out_runs) = (0, 0);
            for r in &rows {
                for m in &groups[r.group].runs {
                    if let Some(s) = m.body_sets.iter().find(|s| s.key == key) {
                        left_out += s.left_out;
                        left_out_runs += usize::from(s.left_out > 0);
                    }
                }
            }
            BodySetReport {
                label: labels.of(task, &key),
                key,
                space: b.space,
                source: b.source.as_ref().map(|s| s.to_string()),
                bodies: b.bodies.clone(),
                varying,
                rows,
                tests,
                handled_varies,
                slice,
                slice_note,
                left_out,
                left_out_runs,
            }
        })
        .collect();
    out.sort_by_key(|r| label_order(&r.label));
    out
}

/// The runs of learned-on-a-body-set groups of `idx` that have no body-set scores at all.
pub(crate) fn unscored(groups: &[Group], idx: &[usize]) -> Vec<(String, String)> {
    idx.iter()
        .flat_map(|&g| {
            groups[g]
                .runs
                .iter()
                .filter(|r| r.learning.is_some() && r.body_sets.is_empty())
                .map(move |r| (r.id.clone(), groups[g].id.clone()))
        })
        .collect()
}

/// Whether any of `groups` has body-set scores or learned on a body set.
pub(crate) fn any(groups: &[Group]) -> bool {
    groups
        .iter()
        .flat_map(|g| &g.runs)
        .any(|r| r.learning.is_some() || !r.body_sets.is_empty())
}
