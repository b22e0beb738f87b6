//! Layer 1 (runs): runs pooled into groups by configuration; the paper's comparisons among them.
//!
//! Runs grouped by their whole configuration (seed aside), and the paper's three comparisons
//! found among the groups from their configurations alone.
//!
//! A group is every run whose resolved configuration is the same once `run.seed` is removed:
//! the manifest's `config` is read into its typed normal form
//! ([`config::ExperimentConfig::seedless`]: the task's defaults filled in, other tasks'
//! options dropped, the seed removed) and that document's canonical JSON is hashed, so two runs
//! are pooled only when nothing but their seed differs, whichever layout their manifests were
//! written in (a task or an option with a default added since changes no group). A run whose
//! configuration cannot be read that way is left out of every group with the reason
//! (`load_runs`). Among a task's groups:
//! - a **set-size series** is the generalist groups with the incremental schedule and the
//!   threshold stop that differ only in `set_size` (Table 1, panels (a)–(f));
//! - a **learning-set series** is the same for groups learned on body sets that differ only in
//!   `bodies` and `set_size` (a study of `--learn` sets), compared from the fewest to the most
//!   learning bodies on the body sets every group was scored on;
//! - an **equal-evaluation pair** is a generalist and a baseline group with the same
//!   `run.max_evaluations`, the same threshold-stop setting (without it both spend the budget;
//!   with it each runs to its own stop within it, the paper's Algorithm 1 loop) and the same
//!   set size, differing in nothing but the algorithm, the schedule settings, the generation
//!   cap and the branching settings (gate, patience, split, single stagnation; the baseline
//!   never uses them) (§5.3);
//! - a **schedule comparison** is two or more generalist groups without an evaluation budget,
//!   with the same set size, generation budget and threshold-stop setting, differing only in
//!   `run.schedule` and the schedule switches (§5.4); the report says "fixed budget" only when
//!   every run ran all its generations.
//!
//! A group that fits none of them is listed with the reason and compared with nothing.

use std::collections::BTreeMap;

use evo::{Algo, ScheduleKind};
use registry::Task;
use serde_json::Value;

use crate::runs::metrics::RunMetrics;

/// Configuration keys the schedule switches live under.
pub(crate) const SCHEDULE_KEYS: [&str; 3] = [
    "run.schedule",
    "run.incremental_order",
    "run.walk_neighbourhood",
];

/// The runs of one configuration.
#[derive(Clone, Debug)]
pub(crate) struct Group {
    /// Its label, from its own configuration alone ([`label_of`]): `inc-16-g400`, `base-16-e23040`,
    /// `walk5-64-g640-nostop`; the same in every report that holds the group.
    pub id: String,
    pub task: Task,
    pub algo: Algo,
    pub schedule: ScheduleKind,
    pub set_size: usize,
    pub generations: usize,
    pub max_evaluations: Option<u64>,
    pub stop_at_threshold: bool,
    /// The configuration without `run.seed`.
    pub config: Value,
    /// SHA-256 of its canonical JSON.
    pub hash: String,
    /// Runs, by seed.
    pub runs: Vec<RunMetrics>,
}

impl Group {
    /// `size 16 · generalist · incremental` (the baseline has no schedule).
    pub fn label(&self) -> String {
        let size = if self.on_bodies() {
            let n = match self.set_size {
                1 => "1 body".to_string(),
                n => format!("{n} bodies"),
            };
            match self.set_name() {
                Some(name) => format!("{name}: {n}"),
                None => n,
            }
        } else {
            format!("size {}", self.set_size)
        };
        match self.algo {
            Algo::Baseline => format!("{size} · baseline"),
            Algo::Generalist => format!("{size} · generalist · {}", self.schedule.name()),
        }
    }

    /// A short form of the hash.
    pub fn short_hash(&self) -> &str {
        self.hash.get(..10).unwrap_or(&self.hash)
    }

    /// The value at a dotted path of the configuration, as text (strings unquoted; the
    /// learning body set as `8 bodies of cart-mass (lattice …)`, the grid's as `grid`).
    pub fn value(&self, path: &str) -> String {
        show_at(&self.config, path)
    }

    /// The name of its learning body set in a study that compares learning sets
    /// (`bodies.name`), if it has one.
    pub fn set_name(&self) -> Option<&str> {
        get(&self.config, "bodies.name").and_then(Value::as_str)
    }

    /// Whether the group learned on a body set instead of the paper's grid.
    pub fn on_bodies(&self) -> bool {
        self.runs.first().is_some_and(|r| r.learning.is_some())
    }

    /// The branching patience of the group's first cluster, in generations (`None` when the
    /// configuration does not say).
    pub fn patience(&self) -> Option<usize> {
        let p: evo::Patience =
            serde_json::from_value(get(&self.config, "run.patience")?.clone()).ok()?;
        Some(p.generations(self.generations))
    }

    /// How the group's runs ended.
    pub fn ends(&self) -> Ends {
        let mut e = Ends::default();
        for m in &self.runs {
            match m.run.manifest.summary.as_ref().and_then(|s| s.stop) {
                Some(s) => match s.reason {
                    runfmt::EndReason::GenerationBudget | runfmt::EndReason::EpisodeBudget => {
                        e.budget += 1
                    }
                    runfmt::EndReason::Threshold => e.threshold += 1,
                    runfmt::EndReason::NoOutliers => e.stagnation += 1,
                },
                None => e.unknown += 1,
            }
        }
        e
    }

    /// xNES population size: `run.popsize`, else the default for the task's network.
    pub fn popsize(&self) -> usize {
        get(&self.config, "run.popsize")
            .and_then(Value::as_u64)
            .map_or_else(
                || {
                    let [i, h, o] = self.task.info().network;
                    evo::xnes::default_popsize((i + 1) * h + (h + 1) * o)
                },
                |p| p as usize,
            )
    }
}

/// How a group's runs ended (`manifest.json`'s `summary.stop`): by the budget (generations or
/// episodes), at the threshold, by stagnation (a cluster's patience ran out with no outlier
/// left), or not recorded (runs written before the reason was).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Ends {
    pub budget: usize,
    pub threshold: usize,
    pub stagnation: usize,
    pub unknown: usize,
}

impl Ends {
    /// Every run ended by the budget (and there is at least one).
    pub fn all_budget(&self) -> bool {
        self.budget > 0 && self.threshold + self.stagnation + self.unknown == 0
    }

    /// `budget 7, stagnation 3` (the reasons with a run, in that order).
    pub fn describe(&self) -> String {
        let parts: Vec<String> = [
            ("budget", self.budget),
            ("threshold", self.threshold),
            ("stagnation", self.stagnation),
            ("not recorded", self.unknown),
        ]
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(w, n)| format!("{w} {n}"))
        .collect();
        if parts.is_empty() {
            "no runs".into()
        } else {
            parts.join(", ")
        }
    }
}

/// The value at a dotted path.
pub(crate) fn get<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(v, |v, k| v.get(k))
}

/// A value as text: strings without quotes, absent as `–`.
pub(crate) fn show(v: Option<&Value>) -> String {
    match v {
        None => "–".into(),
        Some(Value::String(s)) => s.clone(),
        Some(Value::Null) => "none".into(),
        Some(v) => v.to_string(),
    }
}

/// The value at `path` of `v` as text, as [`Group::value`] shows it.
pub(crate) fn show_at(v: &Value, path: &str) -> String {
    if path == "bodies" {
        return describe_bodies(get(v, "bodies"));
    }
    show(get(v, path))
}

/// A learning body set (`bodies` of a configuration) in a few words.
pub(crate) fn describe_bodies(b: Option<&Value>) -> String {
    let Some(b) = b.filter(|b| !b.is_null()) else {
        return "grid".into();
    };
    let n = b
        .get("bodies")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    let space = b.get("space").and_then(Value::as_str).unwrap_or("?");
    let source = b
        .get("source")
        .and_then(|s| serde_json::from_value::<morph::bodies::Source>(s.clone()).ok())
        .map_or_else(String::new, |s| format!(" ({s})"));
    let name = b
        .get("name")
        .and_then(Value::as_str)
        .map_or_else(String::new, |n| format!("`{n}`: "));
    let count = if n == 1 {
        "1 body".to_string()
    } else {
        format!("{n} bodies")
    };
    format!("{name}{count} of {space}{source}")
}

/// `v` without the leaves at `paths`.
pub(crate) fn without(v: &Value, paths: &[&str]) -> Value {
    let mut v = v.clone();
    for p in paths {
        let (parent, last) = match p.rsplit_once('.') {
            Some((a, b)) => (Some(a), b),
            None => (None, *p),
        };
        let slot = match parent {
            Some(a) => a.split('.').try_fold(&mut v, |v, k| v.get_mut(k)),
            None => Some(&mut v),
        };
        if let Some(Value::Object(m)) = slot {
            m.remove(last);
        }
    }
    v
}

/// The dotted paths where `a` and `b` differ; the learning body set counts as one key,
/// `bodies`, however many of its leaves differ.
pub(crate) fn diff_keys(a: &Value, b: &Value) -> Vec<String> {
    let mut keys: Vec<String> = runfmt::ConfigDoc(a.clone())
        .diff(&runfmt::ConfigDoc(b.clone()))
        .into_iter()
        .map(|d| {
            if d.0.starts_with("bodies.") {
                "bodies".to_string()
            } else {
                d.0
            }
        })
        .collect();
    keys.dedup();
    keys
}

/// Where `a` and `b` differ: `(path, a's value, b's value)` with strings unquoted.
pub(crate) fn diff_shown(a: &Value, b: &Value) -> Vec<(String, String, String)> {
    diff_keys(a, b)
        .into_iter()
        .map(|k| {
            let (x, y) = (show_at(a, &k), show_at(b, &k));
            (k, x, y)
        })
        .collect()
}

/// Group `runs` by (task, seedless configuration hash), in report order: task, algorithm,
/// schedule (the paper's order), set size, then the rest of the configuration.
pub(crate) fn group(runs: Vec<RunMetrics>) -> Vec<Group> {
    let mut by: BTreeMap<(Task, String), Vec<RunMetrics>> = BTreeMap::new();
    for r in runs {
        let key = (r.run.manifest.task, runfmt::config_hash_value(&r.seedless));
        by.entry(key).or_default().push(r);
    }
    let mut groups: Vec<Group> = by
        .into_iter()
        .map(|((task, hash), mut runs)| {
            runs.sort_by(|a, b| {
                a.run
                    .manifest
                    .seed
                    .cmp(&b.run.manifest.seed)
                    .then_with(|| a.id.cmp(&b.id))
            });
            let m = &runs[0].run.manifest;
            let config = runs[0].seedless.clone();
            Group {
                id: String::new(),
                task,
                algo: m.algo,
                schedule: m.schedule,
                set_size: m.set_size,
                generations: m.generations,
                max_evaluations: get(&config, "run.max_evaluations").and_then(Value::as_u64),
                stop_at_threshold: get(&config, "run.stop_at_threshold")
                    .and_then(Value::as_bool)
                    .unwrap_or(true),
                config,
                hash,
                runs,
            }
        })
        .collect();
    groups.sort_by(|a, b| {
        (a.task, a.algo, schedule_rank(a.schedule), a.set_size)
            .cmp(&(b.task, b.algo, schedule_rank(b.schedule), b.set_size))
            .then_with(|| b.stop_at_threshold.cmp(&a.stop_at_threshold))
            .then_with(|| a.max_evaluations.cmp(&b.max_evaluations))
            .then_with(|| a.generations.cmp(&b.generations))
            .then_with(|| a.hash.cmp(&b.hash))
    });
    let mut taken: BTreeMap<(Task, String), usize> = BTreeMap::new();
    for g in &groups {
        *taken.entry((g.task, label_of(g))).or_default() += 1;
    }
    for g in &mut groups {
        let base = label_of(g);
        g.id = if taken[&(g.task, base.clone())] > 1 {
            format!("{base}-h{}", g.hash.get(..7).unwrap_or(&g.hash))
        } else {
            base
        };
    }
    groups
}

/// A group's label from the settings that give it its role, never from its place in a report:
/// the method (`inc`, `random`, `walk1`, `walk5` for the generalist's schedules, `base` for
/// the baseline), the set size, and the budget: `e` and `run.max_evaluations` when the group
/// has an evaluation budget, else `g` and `run.generations`; `-stop` marks an evaluation
/// budget run with the threshold stop, `-nostop` a generation budget run without it (each the
/// less usual of the two). So `inc-16-g400`, `base-16-e23040`, `walk5-64-g640-nostop`; a
/// group learned on a body set of 8 bodies `inc-8bodies-g400`. Groups
/// of a task that share this label (they differ in some other setting) each get `-h` and the
/// first 7 characters of their configuration hash appended, the hash the groups table shows.
pub(crate) fn label_of(g: &Group) -> String {
    let method = match (g.algo, g.schedule) {
        (Algo::Baseline, _) => "base",
        (Algo::Generalist, ScheduleKind::Incremental) => "inc",
        (Algo::Generalist, s) => s.name(),
    };
    // A learning body set of n bodies is `nbodies` where a grid block has its size.
    let size = if g.on_bodies() {
        match g.set_name() {
            Some(name) => format!("{name}-{}bodies", g.set_size),
            None => format!("{}bodies", g.set_size),
        }
    } else {
        g.set_size.to_string()
    };
    let budget = match (g.max_evaluations, g.stop_at_threshold) {
        (Some(e), false) => format!("e{e}"),
        (Some(e), true) => format!("e{e}-stop"),
        (None, true) => format!("g{}", g.generations),
        (None, false) => format!("g{}-nostop", g.generations),
    };
    // The Fig. 5 readings, named where they are not the defaults.
    let mut reading = String::new();
    if get(&g.config, "run.replace").and_then(Value::as_str) == Some("better_or_equal") {
        reading.push_str("-ties");
    }
    if g.algo == Algo::Generalist
        && get(&g.config, "run.branch_gate").and_then(Value::as_str) == Some("always")
    {
        reading.push_str("-gate");
    }
    format!("{method}-{size}-{budget}{reading}")
}

/// The paper's order of the schedules.
pub(crate) fn schedule_rank(s: ScheduleKind) -> usize {
    ScheduleKind::ALL.iter().position(|x| *x == s).unwrap_or(4)
}

/// A set-size series: group indices by ascending set size.
#[derive(Clone, Debug)]
pub(crate) struct Series {
    pub groups: Vec<usize>,
}

/// Generalist and baseline at the same evaluation budget.
#[derive(Clone, Debug)]
pub(crate) struct Pair {
    pub proposed: usize,
    pub baseline: usize,
    pub budget: u64,
}

/// Schedules at one fixed generation budget.
#[derive(Clone, Debug)]
pub(crate) struct Schedules {
    /// Group indices, in the paper's schedule order.
    pub groups: Vec<usize>,
    pub set_size: usize,
    pub generations: usize,
    /// The schedule switches that differ between the groups (shown beside the schedule).
    pub varying: Vec<String>,
}

/// What one task's groups feed.
#[derive(Clone, Debug)]
pub(crate) struct TaskPlan {
    pub task: Task,
    /// Indices of the task's groups.
    pub groups: Vec<usize>,
    /// Configuration keys that differ between the task's groups.
    pub varying: Vec<String>,
    pub series: Vec<Series>,
    /// Learning-set series: generalist groups learned on body sets that differ only in their
    /// learning set (`study plan --learn`), by ascending number of bodies.
    pub body_series: Vec<Series>,
    pub pairs: Vec<Pair>,
    pub schedules: Vec<Schedules>,
    /// Groups in no comparison, with the reason.
    pub unused: Vec<(usize, String)>,
}

impl TaskPlan {
    /// Where group `g` is used, for the groups table.
    pub fn uses(&self, g: usize) -> Vec<String> {
        let mut out = Vec::new();
        for (k, s) in self.series.iter().enumerate() {
            if s.groups.contains(&g) {
                out.push(format!("set-size series{}", nth(k, self.series.len())));
            }
        }
        for (k, s) in self.body_series.iter().enumerate() {
            if s.groups.contains(&g) {
                out.push(format!(
                    "learning-set series{}",
                    nth(k, self.body_series.len())
                ));
            }
        }
        for (k, p) in self.pairs.iter().enumerate() {
            if p.proposed == g || p.baseline == g {
                out.push(format!("baseline vs proposed{}", nth(k, self.pairs.len())));
            }
        }
        for (k, s) in self.schedules.iter().enumerate() {
            if s.groups.contains(&g) {
                out.push(format!("schedules{}", nth(k, self.schedules.len())));
            }
        }
        out
    }
}

/// The number of the k-th of `n` comparisons of a kind in a heading (` 2`), or nothing when it
/// is the only one.
pub(crate) fn nth(k: usize, n: usize) -> String {
    if n > 1 {
        format!(" {}", k + 1)
    } else {
        String::new()
    }
}

/// Find each task's comparisons among `groups`.
pub(crate) fn plan(groups: &[Group]) -> Vec<TaskPlan> {
    let mut tasks: Vec<Task> = groups.iter().map(|g| g.task).collect();
    tasks.dedup();
    tasks.into_iter().map(|t| plan_task(groups, t)).collect()
}

fn canonical(v: &Value) -> String {
    runfmt::canonical_value(v)
}

fn plan_task(groups: &[Group], task: Task) -> TaskPlan {
    let mine: Vec<usize> = (0..groups.len())
        .filter(|&k| groups[k].task == task)
        .collect();
    let mut varying: Vec<String> = Vec::new();
    if let Some(&first) = mine.first() {
        for &k in &mine[1..] {
            varying.extend(diff_keys(&groups[first].config, &groups[k].config));
        }
    }
    varying.sort();
    varying.dedup();

    // Set-size series: keyed by the configuration without the set size; learning-set series
    // (groups learned on body sets) by the configuration without the set size and the bodies.
    let mut series_by: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut body_series_by: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for &k in &mine {
        let g = &groups[k];
        if g.algo == Algo::Generalist
            && g.schedule == ScheduleKind::Incremental
            && g.stop_at_threshold
            && g.max_evaluations.is_none()
        {
            if g.on_bodies() {
                body_series_by
                    .entry(canonical(&without(&g.config, &["set_size", "bodies"])))
                    .or_default()
                    .push(k);
            } else {
                series_by
                    .entry(canonical(&without(&g.config, &["set_size"])))
                    .or_default()
                    .push(k);
            }
        }
    }
    let mut body_series: Vec<Series> = body_series_by
        .into_values()
        .filter(|v| v.len() >= 2)
        .map(|mut v| {
            v.sort_by(|&a, &b| {
                (groups[a].set_size, &groups[a].id).cmp(&(groups[b].set_size, &groups[b].id))
            });
            Series { groups: v }
        })
        .collect();
    body_series.sort_by(|a, b| a.groups.cmp(&b.groups));
    let mut series: Vec<Series> = series_by
        .into_values()
        .map(|mut v| {
            v.sort_by_key(|&k| groups[k].set_size);
            Series { groups: v }
        })
        .collect();
    let runs_of = |v: &[usize]| v.iter().map(|&k| groups[k].runs.len()).sum::<usize>();
    series.sort_by(|a, b| {
        runs_of(&b.groups)
            .cmp(&runs_of(&a.groups))
            .then_with(|| a.groups.cmp(&b.groups))
    });

    // Equal-evaluation pairs.
    // What may differ between the two sides: the baseline has no schedule, no generation
    // cap that binds, and never branches (so the proposed side's branching settings are its
    // own; the baseline refuses them as flags: `config::meaning`).
    let pair_free = [
        "run.algo",
        "run.schedule",
        "run.incremental_order",
        "run.walk_neighbourhood",
        "run.generations",
        "run.branch_gate",
        "run.patience",
        "run.single_stagnation",
        "run.split",
        "run.refresh_after_split",
    ];
    let mut pairs = Vec::new();
    for &b in &mine {
        let base = &groups[b];
        let (Algo::Baseline, Some(budget)) = (base.algo, base.max_evaluations) else {
            continue;
        };
        for &p in &mine {
            let prop = &groups[p];
            if prop.algo == Algo::Generalist
                && prop.stop_at_threshold == base.stop_at_threshold
                && prop.max_evaluations == Some(budget)
                && diff_keys(&prop.config, &base.config).iter().all(|k| {
                    // A setting's leaves too (`run.patience.fixed`).
                    pair_free
                        .iter()
                        .any(|f| k == f || k.strip_prefix(f).is_some_and(|r| r.starts_with('.')))
                })
            {
                pairs.push(Pair {
                    proposed: p,
                    baseline: b,
                    budget,
                });
            }
        }
    }

    // Schedule comparisons.
    let mut sched_by: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for &k in &mine {
        let g = &groups[k];
        if g.algo == Algo::Generalist && g.max_evaluations.is_none() {
            sched_by
                .entry(canonical(&without(&g.config, &SCHEDULE_KEYS)))
                .or_default()
                .push(k);
        }
    }
    let mut schedules: Vec<Schedules> = sched_by
        .into_values()
        .filter(|v| v.len() >= 2)
        .map(|v| {
            let mut keys: Vec<String> = v[1..]
                .iter()
                .flat_map(|&k| diff_keys(&groups[v[0]].config, &groups[k].config))
                .filter(|k| k != "run.schedule")
                .collect();
            keys.sort();
            keys.dedup();
            let g0 = &groups[v[0]];
            Schedules {
                set_size: g0.set_size,
                generations: g0.generations,
                groups: v,
                varying: keys,
            }
        })
        .collect();
    schedules.sort_by(|a, b| {
        b.set_size
            .cmp(&a.set_size)
            .then_with(|| a.groups.cmp(&b.groups))
    });

    // A lone incremental group that is there for a schedule comparison is not a series.
    series.retain(|s| {
        s.groups.len() > 1 || !schedules.iter().any(|c| c.groups.contains(&s.groups[0]))
    });

    let mut plan = TaskPlan {
        task,
        groups: mine.clone(),
        varying,
        series,
        body_series,
        pairs,
        schedules,
        unused: Vec::new(),
    };
    for &k in &mine {
        if plan.uses(k).is_empty() {
            plan.unused.push((k, why_unused(&groups[k])));
        }
    }
    plan
}

fn why_unused(g: &Group) -> String {
    match (g.algo, g.stop_at_threshold, g.max_evaluations) {
        (Algo::Generalist, true, None)
            if g.on_bodies() && g.schedule == ScheduleKind::Incremental =>
        {
            format!(
                "learned on a body set ({}) that no other group of the same configuration \
                 learned instead (`study plan --learn` plans such groups): nothing to compare \
                 its learning set with; its body sets are reported below",
                g.value("bodies")
            )
        }
        (Algo::Baseline, _, None) => "a baseline without an evaluation budget \
             (run.max_evaluations): nothing to compare it with under one episode budget"
            .into(),
        (Algo::Baseline, stop, Some(b)) => format!(
            "no generalist group with the same evaluation budget ({b}), the same threshold-stop \
             setting ({}) and otherwise the same configuration",
            if stop { "on" } else { "off" }
        ),
        (Algo::Generalist, stop, Some(b)) => format!(
            "no baseline group with the same evaluation budget ({b}), the same threshold-stop \
             setting ({}) and otherwise the same configuration",
            if stop { "on" } else { "off" }
        ),
        (Algo::Generalist, true, _) => format!(
            "schedule {} with the threshold stop: the set-size series uses the incremental \
             schedule, and no other schedule has the same configuration to compare it with",
            g.schedule.name()
        ),
        (Algo::Generalist, false, None) => "the only schedule at its budget and configuration: \
             nothing to compare it with"
            .into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn paths_are_removed_and_compared_by_leaf() {
        let v = json!({"set_size": 4, "run": {"seed": 3, "algo": "baseline"}});
        assert_eq!(
            without(&v, &["run.seed", "set_size", "run.none", "x.y"]),
            json!({"run": {"algo": "baseline"}})
        );
        let w = json!({"set_size": 9, "run": {"seed": 3, "algo": "generalist"}});
        assert_eq!(diff_keys(&v, &w), ["run.algo", "set_size"]);
        assert_eq!(show(get(&v, "run.algo")), "baseline");
        assert_eq!(show(get(&v, "run.x")), "–");
    }
}
