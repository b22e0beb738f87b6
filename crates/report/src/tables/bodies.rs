//! Layer 2 (tables): the body sets as data: labels, shared sets, per-run values, marginals, slices.

use std::collections::BTreeMap;

use registry::Task;

use crate::options::HeatmapStat;
use crate::runs::bodies::BodySetMetrics;
use crate::runs::groups::Group;
use crate::runs::metrics::RunMetrics;
use crate::stats;

/// The hash part of a key.
fn hash_of(key: &str) -> &str {
    key.rsplit_once('#').map_or(key, |(_, h)| h)
}

/// Each run's mean fitness on the body set `key`, over the runs scored on it.
pub(crate) fn set_values(runs: &[RunMetrics], key: &str) -> Vec<f64> {
    runs.iter()
        .filter_map(|r| r.body_sets.iter().find(|b| b.key == key)?.mean)
        .collect()
}

/// Each run's bodies of the set `key` handled well, over the runs scored on it.
pub(crate) fn handled_values(runs: &[RunMetrics], key: &str) -> Vec<f64> {
    runs.iter()
        .filter_map(|r| r.body_sets.iter().find(|b| b.key == key))
        .map(|b| b.handled as f64)
        .collect()
}

/// The keys of the body sets every group of `groups` has runs scored on, in label order.
pub(crate) fn common_keys(groups: &[&Group], labels: &Labels) -> Vec<String> {
    let Some(first) = groups.first() else {
        return Vec::new();
    };
    let mut keys: Vec<String> = keys_of(first)
        .into_iter()
        .filter(|k| groups[1..].iter().all(|g| keys_of(g).contains(k)))
        .collect();
    keys.sort_by_key(|k| label_order(&labels.of(first.task, k)));
    keys
}

/// Whether `key` is a body-set run's `default` set (the task's default body).
pub(crate) fn is_default(key: &str) -> bool {
    key.starts_with("default#")
}

/// The report's order of body sets: the learning sets first, then the default body, then the
/// others by label.
pub(crate) fn label_order(label: &str) -> (usize, String) {
    let rank = match label {
        l if l.starts_with("bodies-learning") => 0,
        l if l.starts_with("bodies-default") => 1,
        _ => 2,
    };
    (rank, label.to_string())
}

/// The body-set keys a group's runs were scored on.
fn keys_of(g: &Group) -> Vec<String> {
    let mut keys: Vec<String> = g
        .runs
        .iter()
        .flat_map(|r| r.body_sets.iter().map(|b| b.key.clone()))
        .collect();
    keys.sort();
    keys.dedup();
    keys
}

/// The label of every body set in the report: `bodies-NAME` (a learning set named in a study
/// that compares learning sets `bodies-learning-SETNAME`), or that with `-hHASH` when a task's
/// runs were scored on two different sets of one label.
#[derive(Clone, Debug, Default)]
pub(crate) struct Labels(BTreeMap<(Task, String), String>);

impl Labels {
    pub fn of_groups(groups: &[Group]) -> Self {
        // Each key's name: the file's, or for a named learning set `learning-SETNAME`.
        let mut keys: BTreeMap<(Task, String), String> = BTreeMap::new();
        for g in groups {
            for k in keys_of(g) {
                let file = k.rsplit_once('#').map_or(k.as_str(), |(n, _)| n);
                let name = match g.set_name() {
                    Some(set) if file == "learning" => format!("learning-{set}"),
                    _ => file.to_string(),
                };
                keys.entry((g.task, k)).or_insert(name);
            }
        }
        let mut names: BTreeMap<(Task, &str), usize> = BTreeMap::new();
        for ((task, _), name) in &keys {
            *names.entry((*task, name.as_str())).or_default() += 1;
        }
        let labels = keys
            .iter()
            .map(|((task, key), name)| {
                let label = if names[&(*task, name.as_str())] > 1 {
                    format!("bodies-{name}-h{}", hash_of(key).get(..7).unwrap_or(""))
                } else {
                    format!("bodies-{name}")
                };
                ((*task, key.clone()), label)
            })
            .collect();
        Labels(labels)
    }

    /// The label of `key` among `task`'s sets.
    pub fn of(&self, task: Task, key: &str) -> String {
        self.0
            .get(&(task, key.to_string()))
            .cloned()
            .unwrap_or_else(|| format!("bodies-{key}"))
    }
}

/// The distinct values of parameter `p` over `bodies`, ascending.
pub(crate) fn distinct(bodies: &[Vec<f64>], p: usize) -> Vec<f64> {
    let mut v: Vec<f64> = bodies.iter().map(|b| b[p]).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// For one group and one parameter of a set: each run's mean fitness over the bodies at each
/// value of the parameter (the others pooled), and the median and quartiles over runs.
pub(crate) struct Marginal {
    /// (value, bodies at it).
    pub values: Vec<(f64, usize)>,
    /// Per run: (run id, seed, its mean per value, `None` where it has no finite score).
    pub runs: Vec<(String, u64, Vec<Option<f64>>)>,
    /// Per value: quartiles over runs.
    pub quartiles: Vec<Option<[f64; 3]>>,
}

pub(crate) fn marginal(g: &Group, key: &str, p: usize) -> Marginal {
    let sets: Vec<(&RunMetrics, &BodySetMetrics)> = g
        .runs
        .iter()
        .filter_map(|r| Some((r, r.body_sets.iter().find(|b| b.key == key)?)))
        .collect();
    let values: Vec<(f64, usize)> = sets
        .first()
        .map(|(_, b)| {
            distinct(&b.bodies, p)
                .into_iter()
                .map(|v| (v, b.bodies.iter().filter(|x| x[p] == v).count()))
                .collect()
        })
        .unwrap_or_default();
    let runs: Vec<(String, u64, Vec<Option<f64>>)> = sets
        .iter()
        .map(|(r, b)| {
            let means = values
                .iter()
                .map(|&(v, _)| {
                    let at: Vec<f64> = b
                        .bodies
                        .iter()
                        .zip(&b.fitness)
                        .filter(|(x, f)| x[p] == v && f.is_finite())
                        .map(|(_, f)| *f)
                        .collect();
                    stats::mean(&at)
                })
                .collect();
            (r.id.clone(), r.run.manifest.seed, means)
        })
        .collect();
    let quartiles = (0..values.len())
        .map(|k| {
            let v: Vec<f64> = runs.iter().filter_map(|r| r.2[k]).collect();
            stats::quartiles(&v)
        })
        .collect();
    Marginal {
        values,
        runs,
        quartiles,
    }
}

/// For one group: per body of the slice (rows of `bodies`), the statistic over the runs of the
/// body's fitness, and the runs with a finite one.
pub(crate) fn slice_cells(
    g: &Group,
    key: &str,
    bodies: &[Vec<f64>],
    points: &[usize],
    stat: HeatmapStat,
) -> Vec<(Option<f64>, usize)> {
    points
        .iter()
        .map(|&k| {
            let body = &bodies[k];
            let v: Vec<f64> = g
                .runs
                .iter()
                .filter_map(|r| r.body_sets.iter().find(|b| b.key == key))
                .filter_map(|b| {
                    let at = b.bodies.iter().position(|x| x == body)?;
                    Some(b.fitness[at]).filter(|f| f.is_finite())
                })
                .collect();
            let s = match stat {
                HeatmapStat::Median => stats::median(&v),
                HeatmapStat::Mean => stats::mean(&v),
            };
            (s, v.len())
        })
        .collect()
}
