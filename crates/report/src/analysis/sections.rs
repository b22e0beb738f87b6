//! Layer 3 (analysis): the report's numbers per task: groups, series, pairs, schedules, claims.
//!
//! For each task the groups table, and for each of the paper's comparisons its medians, means
//! with their intervals, tests, and the claims the report makes (equal evaluations, a fixed
//! budget, the paper's schedule ranking) checked against the runs.
//! Nothing here writes a file or a line of text: [`crate::document::files`] writes the figures
//! and tables from these values, [`crate::document::render`] the Markdown.

use evo::Algo;
use registry::Task;

use crate::analysis::bodysets::{self, BodySetReport};
use crate::analysis::samples::{
    holm_fill, mean_ci, med_iqr, pairwise, test, MeanCi, MedIqr, PairTest,
};
use crate::analysis::verdict;
use crate::options::ReportOptions;
use crate::runs::groups::{self, Ends, Group, Pair, Schedules, Series, TaskPlan};
use crate::runs::metrics::{self, RunMetrics};
use crate::stats;
use crate::tables::bodies::{self, Labels};
use crate::tables::tidy;

/// The three test sets, in the order of [`RunMetrics::fitness`].
pub(crate) const SET_NAMES: [&str; 3] = ["default", "local", "global"];

/// Mean and sample standard deviation, when both exist.
fn mean_std(v: &[f64]) -> Option<(f64, f64)> {
    stats::mean(v).zip(stats::std_sample(v))
}

/// `centre`, the minimum and the maximum of `v`, when `v` is not empty.
fn centre_range(centre: Option<f64>, v: &[f64]) -> Option<(f64, f64, f64)> {
    match (
        centre,
        v.iter().copied().reduce(f64::min),
        v.iter().copied().reduce(f64::max),
    ) {
        (Some(m), Some(lo), Some(hi)) => Some((m, lo, hi)),
        _ => None,
    }
}

/// Morphology scores left out of the runs' set means because an episode went unstable (scored
/// −∞): per set, and the number of runs with any.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Unstable {
    pub per_set: [usize; 3],
    pub runs: usize,
}

impl Unstable {
    pub fn total(&self) -> usize {
        self.per_set.iter().sum()
    }
}

fn unstable<'a>(runs: impl IntoIterator<Item = &'a RunMetrics>) -> Unstable {
    let mut u = Unstable::default();
    for r in runs {
        u.runs += usize::from(r.left_out.iter().any(|&k| k > 0));
        for (p, k) in u.per_set.iter_mut().zip(r.left_out) {
            *p += k;
        }
    }
    u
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

/// The level at which a morphology of `task` counts as handled well.
pub(crate) fn level(task: Task, opts: &ReportOptions) -> f64 {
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

/// Whether a group's runs all spent the shared `budget`: each used at least the budget and
/// stopped within the generation that reached it (`per_gen` episodes, plus the re-scoring of
/// a split).
pub(crate) fn spent_budget(v: &[f64], budget: u64, per_gen: u64) -> bool {
    !v.is_empty()
        && v.iter()
            .all(|&e| e >= budget as f64 && e <= (budget + per_gen) as f64)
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

/// One of the paper's claims, decided from the runs ([`verdict::decide`]).
#[derive(Clone, Debug)]
pub(crate) struct ClaimRow {
    /// The claim, as the paper makes it.
    pub claim: String,
    /// The two sides' labels (A, then B: the claim says how B differs from A).
    pub sides: [String; 2],
    pub decision: verdict::Decision,
}

/// The claims of one comparison, with how each side's runs ended.
#[derive(Clone, Debug)]
pub(crate) struct Claims {
    pub rows: Vec<ClaimRow>,
    /// Each group's label and how its runs ended, in the comparison's order.
    pub ends: Vec<(String, Ends)>,
    /// Whether the |M| = 1 side learned the task, for a set-size series that has one and a
    /// task with a medium budget's floor.
    pub floor: Option<FloorCheck>,
}

/// The |M| = 1 runs' median default-body reward against the task's learning floor
/// (`registry::MediumBudget::floor`): below it the claims compare controllers that have not
/// learned the task.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FloorCheck {
    /// The size-1 group's label.
    pub group: String,
    /// Its runs' median default-body reward.
    pub median: f64,
    /// The floor.
    pub floor: u32,
}

impl FloorCheck {
    /// The floor check of `g` (a size-1 group), when its task has a floor and its runs were
    /// scored on the default body.
    fn of(g: &Group, default_fitness: &[f64]) -> Option<Self> {
        if g.set_size != 1 {
            return None;
        }
        let floor = g.task.info().study.medium?.floor;
        // Fitness is −reward.
        let median = -stats::median(default_fitness)?;
        Some(FloorCheck {
            group: g.id.clone(),
            median,
            floor,
        })
    }

    /// Whether the median reaches the floor.
    pub fn met(&self) -> bool {
        self.median >= f64::from(self.floor)
    }
}

impl Claims {
    /// Whether the groups' runs ended in different ways: another share of them by the
    /// budget, the threshold or stagnation.
    pub fn ended_differently(&self) -> bool {
        let shares = |e: &Ends| {
            let n = (e.budget + e.threshold + e.stagnation + e.unknown).max(1) as f64;
            [e.budget, e.threshold, e.stagnation, e.unknown].map(|k| k as f64 / n)
        };
        self.ends
            .windows(2)
            .any(|w| shares(&w[0].1) != shares(&w[1].1))
    }
}

/// One value per run of a group's runs.
type PerRun = fn(&[RunMetrics]) -> Vec<f64>;

/// The claims on how the runs went that every series makes, from `small` to `large`: more
/// generations, more clusters.
fn course_claims(small: &Group, large: &Group, names: [&str; 2]) -> Vec<ClaimRow> {
    use verdict::{Expect, Measure};
    let course: [(&str, Measure, PerRun); 2] = [
        (
            "more bodies → more generations",
            Measure::Generations,
            generations,
        ),
        ("more bodies → more clusters", Measure::Clusters, clusters),
    ];
    course
        .into_iter()
        .map(|(text, m, f)| {
            let (xa, xb) = (f(&small.runs), f(&large.runs));
            claim(text, Expect::Larger, m, (small, &xa), (large, &xb), names)
        })
        .collect()
}

/// Decide `claim`: `measure` moves from `a`'s values to `b`'s as `expect` says.
fn claim(
    claim: &str,
    expect: verdict::Expect,
    measure: verdict::Measure,
    (a, xa): (&Group, &[f64]),
    (b, xb): (&Group, &[f64]),
    names: [&str; 2],
) -> ClaimRow {
    let design = verdict::Design {
        capped: [a.ends().all_budget(), b.ends().all_budget()],
        patience: [
            (a.algo == Algo::Generalist).then(|| a.patience()).flatten(),
            (b.algo == Algo::Generalist).then(|| b.patience()).flatten(),
        ],
        names: [names[0].to_string(), names[1].to_string()],
    };
    ClaimRow {
        claim: claim.to_string(),
        sides: [names[0].to_string(), names[1].to_string()],
        decision: verdict::decide(expect, measure, xa, xb, &design),
    }
}

/// Everything the report says, computed.
#[derive(Clone, Debug)]
pub(crate) struct Analysis {
    /// Each task's handled-well level, in task order.
    pub levels: Vec<(Task, f64)>,
    pub table_1: Option<Table1>,
    pub tasks: Vec<TaskReport>,
    /// The label of every body set.
    pub labels: Labels,
    /// Whether any run learned on a body set or was scored on one.
    pub any_bodies: bool,
}

/// Table 1: clusters (mean, std over runs) per set size, one row per set-size series.
#[derive(Clone, Debug)]
pub(crate) struct Table1 {
    /// Every set size of every series, ascending.
    pub sizes: Vec<usize>,
    pub rows: Vec<Table1Row>,
}

#[derive(Clone, Debug)]
pub(crate) struct Table1Row {
    pub task: Task,
    /// The series' number when its task has more than one.
    pub series: Option<usize>,
    /// Per size of [`Table1::sizes`]: mean and std of the clusters of the series' group of
    /// that size (`None`: no such group, or too few runs).
    pub cells: Vec<Option<(f64, f64)>>,
}

/// One task's section.
#[derive(Clone, Debug)]
pub(crate) struct TaskReport {
    pub task: Task,
    /// The labels of the two body parameters.
    pub params: [String; 2],
    pub level: f64,
    /// Size of the global set.
    pub n_global: usize,
    pub groups: GroupsTable,
    pub series: Vec<SeriesReport>,
    pub body_series: Vec<BodySeriesReport>,
    pub pairs: Vec<PairReport>,
    pub schedules: Vec<ScheduleReport>,
    /// Whether any of the task's runs was scored on a grid set.
    pub has_grid: bool,
    /// The body sets its runs were scored on.
    pub body_sets: Vec<BodySetReport>,
    /// Runs learned on a body set with no body-set scores: (run, group).
    pub unscored: Vec<(String, String)>,
}

/// The task's groups: what differs between them, what they share, where each is used.
#[derive(Clone, Debug)]
pub(crate) struct GroupsTable {
    /// Configuration keys that differ between the task's groups.
    pub varying: Vec<String>,
    /// Those of them shown as columns (set size, algorithm and schedule have their own).
    pub columns: Vec<String>,
    pub rows: Vec<GroupRow>,
    /// `(key, value)` of the settings every group shares.
    pub common: Vec<(String, String)>,
    /// Groups in no comparison: label, description, why.
    pub unused: Vec<(String, String, String)>,
}

#[derive(Clone, Debug)]
pub(crate) struct GroupRow {
    pub id: String,
    pub runs: usize,
    pub set_size: usize,
    pub algo: evo::Algo,
    pub schedule: String,
    /// The values of [`GroupsTable::columns`].
    pub values: Vec<String>,
    pub short_hash: String,
    pub uses: Vec<String>,
}

/// A set-size series.
#[derive(Clone, Debug)]
pub(crate) struct SeriesReport {
    /// Its place among the task's series (0 first).
    pub k: usize,
    /// Its number in the heading (empty when it is the task's only series).
    pub nth: String,
    /// Its groups, by ascending set size.
    pub groups: Vec<usize>,
    pub ids: String,
    /// From the second series on: `(key, first series' value, this one's)` where they differ.
    pub differs: Option<Vec<(String, String, String)>>,
    /// `run.threshold`, as text.
    pub threshold: String,
    pub rows: Vec<SeriesRow>,
    /// From the smallest to the largest set size, when they differ.
    pub change: Option<SizeChange>,
    pub fitness: Vec<FitnessRow>,
    pub unstable: Unstable,
    /// Pairwise tests between set sizes (two or more groups): default, local, global fitness
    /// and handled well.
    pub tests: Option<[Vec<PairTest>; 4]>,
    pub sizes: Vec<usize>,
    /// The paper's claims from the smallest to the largest set size.
    pub claims: Option<Claims>,
    /// Set sizes of the smallest and the largest group.
    pub small: usize,
    pub large: usize,
    /// The largest group's label and how many of its runs the trends figure shows.
    pub large_id: String,
    pub trend_runs: usize,
}

/// A learning-set series: groups learned on different body sets, otherwise alike (`study plan
/// --learn`), by ascending number of learning bodies; compared on the body sets every one of
/// them was scored on.
#[derive(Clone, Debug)]
pub(crate) struct BodySeriesReport {
    /// Its number in the heading (empty when it is the task's only one).
    pub nth: String,
    pub ids: String,
    pub rows: Vec<BodySeriesRow>,
    /// The body sets (key, label) that runs of every group of the series were scored on: the
    /// sets the groups are compared on.
    pub shared: Vec<(String, String)>,
    /// Each shared set's pairwise fitness tests between the groups (two or more groups).
    pub tests: Vec<Vec<PairTest>>,
    /// The claims from the fewest to the most learning bodies, when their numbers differ.
    pub claims: Option<Claims>,
    pub small: String,
    pub large: String,
}

/// One group of a learning-set series.
#[derive(Clone, Debug)]
pub(crate) struct BodySeriesRow {
    pub id: String,
    /// The learning set: its name in the study, its space and where its bodies came from.
    pub set: String,
    pub bodies: usize,
    pub runs: usize,
    pub clusters: Option<(f64, f64)>,
    pub generations_median: MedIqr,
    pub generations_mean: MeanCi,
    pub evaluations_mean: MeanCi,
    /// Fitness on each shared set, in [`BodySeriesReport::shared`]'s order.
    pub fitness: Vec<(MedIqr, MeanCi)>,
}

#[derive(Clone, Debug)]
pub(crate) struct SeriesRow {
    pub set_size: usize,
    pub id: String,
    pub runs: usize,
    pub clusters: Option<(f64, f64)>,
    pub generations_median: MedIqr,
    pub generations_mean: MeanCi,
    pub evaluations_mean: MeanCi,
}

/// The smallest against the largest set size of a series.
#[derive(Clone, Debug)]
pub(crate) struct SizeChange {
    pub from: usize,
    pub to: usize,
    /// Relative increase of the mean (%) with its bootstrap 95 % interval.
    pub generations: Option<(f64, [f64; 2])>,
    pub evaluations: Option<(f64, [f64; 2])>,
    /// Handled well, smallest then largest: median count over runs, the median-global run's
    /// count, the mean share of the global set (%).
    pub count: [Option<f64>; 2],
    pub median_run: [Option<usize>; 2],
    pub share: [Option<f64>; 2],
}

#[derive(Clone, Debug)]
pub(crate) struct FitnessRow {
    pub set_size: usize,
    pub runs: usize,
    /// Default, local, global fitness.
    pub sets: [(MedIqr, MeanCi); 3],
    pub handled: MedIqr,
    pub handled_run: Option<usize>,
    pub handled_mean: MeanCi,
}

/// Why runs of one side of a pair ended before the budget.
#[derive(Clone, Debug)]
pub(crate) struct Short {
    pub name: &'static str,
    /// Runs that ended before the budget, of how many.
    pub ended: usize,
    pub of: usize,
    /// Of them, those at the generation cap.
    pub capped: usize,
    pub generations: usize,
}

/// One side of a pair: its runs' use of the budget.
#[derive(Clone, Debug)]
pub(crate) struct MethodRow {
    pub name: &'static str,
    pub id: String,
    pub runs: usize,
    /// Mean, min, max.
    pub evaluations: Option<(f64, f64, f64)>,
    pub generations: Option<(f64, f64, f64)>,
}

/// One measure of a pair: the test and each side's sample summaries.
#[derive(Clone, Debug)]
pub(crate) struct MeasureRow {
    pub test: PairTest,
    pub proposed: (MedIqr, MeanCi),
    pub baseline: (MedIqr, MeanCi),
}

/// The baseline against the proposed method under one evaluation budget.
#[derive(Clone, Debug)]
pub(crate) struct PairReport {
    pub k: usize,
    pub nth: String,
    /// Whether every run of both sides spent the budget.
    pub equal: bool,
    pub proposed: usize,
    pub baseline: usize,
    pub proposed_id: String,
    pub baseline_id: String,
    pub budget: u64,
    /// The baseline's λ and its episodes a generation, λ·|M|.
    pub lambda: usize,
    pub per_gen: u64,
    /// The budget in baseline generations, when it is a whole number of them.
    pub budget_generations: Option<u64>,
    pub baseline_set_size: usize,
    pub set_size: usize,
    pub proposed_generations: usize,
    pub baseline_generations: usize,
    /// The proposed method's episodes a generation, λ + |M|.
    pub proposed_per_gen: usize,
    /// Mean evaluations used, proposed and baseline.
    pub mean_evaluations: [f64; 2],
    /// When not equal: why each side fell short.
    pub short: Vec<Short>,
    pub methods: [MethodRow; 2],
    /// Default, local, global fitness, handled well.
    pub measures: Vec<MeasureRow>,
    pub unstable: Unstable,
    /// Global fitness: Â12 and the unadjusted p.
    pub global: Option<(f64, f64)>,
    /// Whether the pair is on the paper's grid (its measures hold the grid sets).
    pub grid: bool,
    /// The paper's claim (the proposed method better than the baseline), per measure.
    pub claims: Claims,
    /// The body sets both sides were scored on, by label (their measures follow the grid's).
    pub body_sets: Vec<(String, String)>,
}

/// What the paper's schedule ranking (incremental best, walk5 worst) comes to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Verdict {
    Reproduced,
    IncrementalBestOnly,
    Walk5WorstOnly,
    Neither,
    /// Incremental or walk5 missing.
    Unchecked,
}

/// The schedules ranked by median fitness on one set.
#[derive(Clone, Debug)]
pub(crate) struct Ranking {
    /// Schedule labels, best first.
    pub order: Vec<String>,
    pub verdict: Verdict,
    /// Incremental against walk5: the unadjusted p.
    pub apart: Option<f64>,
}

/// One set of a schedule comparison.
#[derive(Clone, Debug)]
pub(crate) struct ScheduleSet {
    pub name: String,
    /// Label, group, runs, median [IQR], mean [CI].
    pub rows: Vec<(String, String, usize, MedIqr, MeanCi)>,
    pub tests: Vec<PairTest>,
    pub ranking: Option<Ranking>,
}

#[derive(Clone, Debug)]
pub(crate) struct ScheduleRow {
    pub id: String,
    pub schedule: &'static str,
    pub runs: usize,
    /// Median, min, max.
    pub generations: Option<(f64, f64, f64)>,
    pub evaluations: Option<(f64, f64, f64)>,
}

/// Training schedules at one configuration.
#[derive(Clone, Debug)]
pub(crate) struct ScheduleReport {
    pub k: usize,
    pub nth: String,
    /// Whether every run ran all its generations (the data show a fixed budget).
    pub fixed: bool,
    pub stop: bool,
    pub ids: String,
    pub set_size: usize,
    pub generations: usize,
    /// Generations the runs ran: median, min, max (0 when there are none).
    pub ran: (Option<f64>, f64, f64),
    /// `run.threshold`, as text.
    pub threshold: String,
    /// The schedule switches that differ between the groups.
    pub varying: Vec<String>,
    /// `(key, value)` of the switches they share.
    pub switches: Vec<(String, String)>,
    pub rows: Vec<ScheduleRow>,
    /// Group and its schedule label, in the comparison's order.
    pub labelled: Vec<(usize, String)>,
    pub unstable: Unstable,
    /// Local and global (for groups on the grid), then the body sets every group was scored
    /// on.
    pub sets: Vec<ScheduleSet>,
    /// The body sets of `sets`: (label, key).
    pub body_sets: Vec<(String, String)>,
    /// The paper's ranking as pairwise claims (incremental better than each other
    /// schedule, walk5 worse than each other), on local and global.
    pub claims: Claims,
}

/// Compute the whole report from `groups`.
pub(crate) fn analyse(groups: &[Group], opts: &ReportOptions) -> Analysis {
    let plans = groups::plan(groups);
    let labels = Labels::of_groups(groups);
    Analysis {
        levels: plans
            .iter()
            .map(|p| (p.task, level(p.task, opts)))
            .collect(),
        table_1: table_1(groups, &plans),
        tasks: plans
            .iter()
            .map(|p| task(groups, p, opts, &labels))
            .collect(),
        any_bodies: bodysets::any(groups),
        labels,
    }
}

fn table_1(groups: &[Group], plans: &[TaskPlan]) -> Option<Table1> {
    let rows: Vec<(Task, Option<usize>, &Series)> = plans
        .iter()
        .flat_map(|p| {
            p.series.iter().enumerate().map(move |(k, s)| {
                let n = (p.series.len() > 1).then_some(k + 1);
                (p.task, n, s)
            })
        })
        .collect();
    if rows.is_empty() {
        return None;
    }
    let mut sizes: Vec<usize> = rows
        .iter()
        .flat_map(|(_, _, s)| s.groups.iter().map(|&k| groups[k].set_size))
        .collect();
    sizes.sort_unstable();
    sizes.dedup();
    let rows = rows
        .into_iter()
        .map(|(task, series, s)| Table1Row {
            task,
            series,
            cells: sizes
                .iter()
                .map(|size| {
                    s.groups
                        .iter()
                        .find(|&&k| groups[k].set_size == *size)
                        .and_then(|&k| mean_std(&clusters(&groups[k].runs)))
                })
                .collect(),
        })
        .collect();
    Some(Table1 { sizes, rows })
}

fn task(groups: &[Group], plan: &TaskPlan, opts: &ReportOptions, labels: &Labels) -> TaskReport {
    let info = plan.task.info();
    let n_global = global_cells(plan.groups.iter().map(|&k| &groups[k]));
    let level = level(plan.task, opts);
    let has_grid = plan
        .groups
        .iter()
        .flat_map(|&k| &groups[k].runs)
        .any(|m| m.run.scores.iter().any(Option::is_some));
    TaskReport {
        task: plan.task,
        params: [info.params()[0].label(), info.params()[1].label()],
        level,
        n_global,
        groups: groups_table(groups, plan),
        series: plan
            .series
            .iter()
            .enumerate()
            .map(|(k, s)| series(groups, plan, k, s, opts, n_global))
            .collect(),
        pairs: plan
            .pairs
            .iter()
            .enumerate()
            .map(|(k, p)| pair(groups, plan, k, p, level, labels))
            .collect(),
        schedules: plan
            .schedules
            .iter()
            .enumerate()
            .map(|(k, s)| schedules(groups, plan, k, s, labels))
            .collect(),
        body_series: plan
            .body_series
            .iter()
            .enumerate()
            .map(|(k, s)| body_series(groups, plan, k, s, labels))
            .collect(),
        has_grid,
        body_sets: bodysets::reports(groups, &plan.groups, plan.task, labels, opts),
        unscored: bodysets::unscored(groups, &plan.groups),
    }
}

fn groups_table(groups: &[Group], plan: &TaskPlan) -> GroupsTable {
    let columns: Vec<String> = plan
        .varying
        .iter()
        .filter(|k| !matches!(k.as_str(), "set_size" | "run.algo" | "run.schedule"))
        .cloned()
        .collect();
    let rows = plan
        .groups
        .iter()
        .map(|&k| {
            let g = &groups[k];
            GroupRow {
                id: g.id.clone(),
                runs: g.runs.len(),
                set_size: g.set_size,
                algo: g.algo,
                schedule: tidy::schedule_name(g),
                values: columns.iter().map(|key| g.value(key)).collect(),
                short_hash: g.short_hash().to_string(),
                uses: plan.uses(k),
            }
        })
        .collect();
    let mut common = Vec::new();
    if let Some(&first) = plan.groups.first() {
        let g = &groups[first];
        let keys = [
            "bodies",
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
            "run.replace",
            "run.branch_gate",
            "run.refresh_after_split",
            "run.popsize",
            "run.stdev_init",
            "nearest",
        ];
        for key in keys {
            if !plan
                .varying
                .iter()
                .any(|v| v == key || v.starts_with(&format!("{key}.")))
            {
                let v = groups::get(&g.config, key);
                if key == "nearest" {
                    // Written only when chosen: the default rule of the group's learning set.
                    let rule = match v {
                        Some(v) => groups::show(Some(v)),
                        None => config::ExperimentConfig::default_nearest(
                            groups::get(&g.config, "bodies").is_some(),
                        )
                        .name()
                        .to_string(),
                    };
                    common.push((key.to_string(), rule));
                } else if v.is_some() {
                    let text = match v {
                        _ if key == "bodies" => g.value(key),
                        Some(serde_json::Value::Object(_)) => {
                            serde_json::to_string(&v).unwrap_or_default()
                        }
                        _ => groups::show(v),
                    };
                    common.push((key.to_string(), text));
                }
            }
        }
    }
    let unused = plan
        .unused
        .iter()
        .map(|(k, why)| {
            let g = &groups[*k];
            (g.id.clone(), g.label(), why.clone())
        })
        .collect();
    GroupsTable {
        varying: plan.varying.clone(),
        columns,
        rows,
        common,
        unused,
    }
}

fn series(
    groups: &[Group],
    plan: &TaskPlan,
    k: usize,
    series: &Series,
    opts: &ReportOptions,
    n_global: usize,
) -> SeriesReport {
    let gs: Vec<&Group> = series.groups.iter().map(|&i| &groups[i]).collect();
    let differs = (k > 0).then(|| {
        let first = &groups[plan.series[0].groups[0]];
        groups::diff_shown(
            &groups::without(&first.config, &["set_size"]),
            &groups::without(&gs[0].config, &["set_size"]),
        )
    });
    let rows = gs
        .iter()
        .map(|g| SeriesRow {
            set_size: g.set_size,
            id: g.id.clone(),
            runs: g.runs.len(),
            clusters: mean_std(&clusters(&g.runs)),
            generations_median: med_iqr(&generations(&g.runs)),
            generations_mean: mean_ci(&generations(&g.runs)),
            evaluations_mean: mean_ci(&evaluations(&g.runs)),
        })
        .collect();
    let change = match (gs.first(), gs.last()) {
        (Some(a), Some(b)) if a.set_size != b.set_size => {
            let ha = metrics::handled_values(&a.runs);
            let hb = metrics::handled_values(&b.runs);
            let share = |v: &[f64]| stats::mean(v).map(|m| 100.0 * m / n_global as f64);
            Some(SizeChange {
                from: a.set_size,
                to: b.set_size,
                generations: stats::bootstrap_relative_increase(
                    &generations(&a.runs),
                    &generations(&b.runs),
                ),
                evaluations: stats::bootstrap_relative_increase(
                    &evaluations(&a.runs),
                    &evaluations(&b.runs),
                ),
                count: [stats::median(&ha), stats::median(&hb)],
                median_run: [median_run_handled(&a.runs), median_run_handled(&b.runs)],
                share: [share(&ha), share(&hb)],
            })
        }
        _ => None,
    };
    let fitness = gs
        .iter()
        .map(|g| {
            let set = |s: usize| {
                let v = metrics::set_values(&g.runs, s);
                (med_iqr(&v), mean_ci(&v))
            };
            let h = metrics::handled_values(&g.runs);
            FitnessRow {
                set_size: g.set_size,
                runs: g.runs.len(),
                sets: [set(0), set(1), set(2)],
                handled: med_iqr(&h),
                handled_run: median_run_handled(&g.runs),
                handled_mean: mean_ci(&h),
            }
        })
        .collect();
    let tests = (gs.len() >= 2).then(|| {
        let by_size = |values: &dyn Fn(&Group) -> Vec<f64>| {
            let samples: Vec<(String, Vec<f64>)> = gs
                .iter()
                .map(|g| (g.set_size.to_string(), values(g)))
                .collect();
            pairwise(&samples)
        };
        [
            by_size(&|g| metrics::set_values(&g.runs, 0)),
            by_size(&|g| metrics::set_values(&g.runs, 1)),
            by_size(&|g| metrics::set_values(&g.runs, 2)),
            by_size(&|g| metrics::handled_values(&g.runs)),
        ]
    });
    let (small, large) = (gs[0], gs[gs.len() - 1]);
    let claims = (small.set_size != large.set_size).then(|| {
        use verdict::{Expect, Measure};
        let names_owned = [
            format!("size {}", small.set_size),
            format!("size {}", large.set_size),
        ];
        let names = [names_owned[0].as_str(), names_owned[1].as_str()];
        let mut rows = course_claims(small, large, names);
        let mut add = |text: &str, e, m, f: &dyn Fn(&Group) -> Vec<f64>| {
            let (xa, xb) = (f(small), f(large));
            rows.push(claim(text, e, m, (small, &xa), (large, &xb), names));
        };
        add(
            "more bodies → better global fitness",
            Expect::Smaller,
            Measure::Fitness,
            &|g| metrics::set_values(&g.runs, 2),
        );
        add(
            "more bodies → better local fitness",
            Expect::Smaller,
            Measure::Fitness,
            &|g| metrics::set_values(&g.runs, 1),
        );
        add(
            "fewer bodies → better default-body fitness (specialists)",
            Expect::Larger,
            Measure::Fitness,
            &|g| metrics::set_values(&g.runs, 0),
        );
        add(
            "more bodies → more morphologies handled well",
            Expect::Larger,
            Measure::Handled,
            &|g| metrics::handled_values(&g.runs),
        );
        Claims {
            rows,
            ends: gs.iter().map(|g| (g.id.clone(), g.ends())).collect(),
            floor: FloorCheck::of(small, &metrics::set_values(&small.runs, 0)),
        }
    });
    SeriesReport {
        claims,
        k,
        nth: groups::nth(k, plan.series.len()),
        groups: series.groups.clone(),
        ids: ids(groups, &series.groups),
        differs,
        threshold: gs[0].value("run.threshold"),
        rows,
        change,
        fitness,
        unstable: unstable(gs.iter().flat_map(|g| &g.runs)),
        tests,
        sizes: gs.iter().map(|g| g.set_size).collect(),
        small: small.set_size,
        large: large.set_size,
        large_id: large.id.clone(),
        trend_runs: opts.trend_runs.min(large.runs.len()),
    }
}

fn body_series(
    groups: &[Group],
    plan: &TaskPlan,
    k: usize,
    series: &Series,
    labels: &Labels,
) -> BodySeriesReport {
    let gs: Vec<&Group> = series.groups.iter().map(|&i| &groups[i]).collect();
    // The sets every group has runs scored on, in the report's order of body sets.
    let shared: Vec<(String, String)> = bodies::common_keys(&gs, labels)
        .into_iter()
        .map(|key| {
            let label = labels.of(plan.task, &key);
            (key, label)
        })
        .collect();
    let rows = gs
        .iter()
        .map(|g| BodySeriesRow {
            id: g.id.clone(),
            set: groups::describe_bodies(groups::get(&g.config, "bodies")),
            bodies: g.set_size,
            runs: g.runs.len(),
            clusters: mean_std(&clusters(&g.runs)),
            generations_median: med_iqr(&generations(&g.runs)),
            generations_mean: mean_ci(&generations(&g.runs)),
            evaluations_mean: mean_ci(&evaluations(&g.runs)),
            fitness: shared
                .iter()
                .map(|(key, _)| {
                    let v = bodies::set_values(&g.runs, key);
                    (med_iqr(&v), mean_ci(&v))
                })
                .collect(),
        })
        .collect();
    let tests = if gs.len() >= 2 {
        shared
            .iter()
            .map(|(key, _)| {
                let samples: Vec<(String, Vec<f64>)> = gs
                    .iter()
                    .map(|g| (g.id.clone(), bodies::set_values(&g.runs, key)))
                    .collect();
                pairwise(&samples)
            })
            .collect()
    } else {
        Vec::new()
    };
    let (small, large) = (gs[0], gs[gs.len() - 1]);
    let claims = (small.set_size != large.set_size).then(|| {
        use verdict::{Expect, Measure};
        let names = [small.id.as_str(), large.id.as_str()];
        let mut rows = course_claims(small, large, names);
        let mut add = |text: &str, e, m, f: &dyn Fn(&Group) -> Vec<f64>| {
            let (xa, xb) = (f(small), f(large));
            rows.push(claim(text, e, m, (small, &xa), (large, &xb), names));
        };
        let mut default_fitness = Vec::new();
        for (key, label) in &shared {
            let fit = |g: &Group| bodies::set_values(&g.runs, key);
            if bodies::is_default(key) {
                default_fitness = fit(small);
                add(
                    "fewer bodies → better default-body fitness (specialists)",
                    Expect::Larger,
                    Measure::Fitness,
                    &fit,
                );
                continue;
            }
            add(
                &format!("more bodies → better fitness on `{label}`"),
                Expect::Smaller,
                Measure::Fitness,
                &fit,
            );
            add(
                &format!("more bodies → more of `{label}` handled well"),
                Expect::Larger,
                Measure::Handled,
                &|g| bodies::handled_values(&g.runs, key),
            );
        }
        Claims {
            rows,
            ends: gs.iter().map(|g| (g.id.clone(), g.ends())).collect(),
            floor: FloorCheck::of(small, &default_fitness),
        }
    });
    BodySeriesReport {
        nth: groups::nth(k, plan.body_series.len()),
        ids: ids(groups, &series.groups),
        rows,
        shared,
        tests,
        claims,
        small: small.id.clone(),
        large: large.id.clone(),
    }
}

fn pair(
    groups: &[Group],
    plan: &TaskPlan,
    k: usize,
    pair: &Pair,
    level: f64,
    labels: &Labels,
) -> PairReport {
    let (p, b) = (&groups[pair.proposed], &groups[pair.baseline]);
    let (pe, be) = (evaluations(&p.runs), evaluations(&b.runs));
    let (gen_p, gen_b) = (
        (p.popsize() + 2 * p.set_size) as u64,
        (b.popsize() * b.set_size) as u64,
    );
    let equal = spent_budget(&pe, pair.budget, gen_p) && spent_budget(&be, pair.budget, gen_b);
    let lambda = b.popsize();
    let per_gen = (lambda * b.set_size) as u64;
    let budget_generations =
        (per_gen > 0 && pair.budget.is_multiple_of(per_gen)).then(|| pair.budget / per_gen);
    let mean_evaluations = [
        stats::mean(&pe).unwrap_or(0.0),
        stats::mean(&be).unwrap_or(0.0),
    ];
    let short = |name: &'static str, g: &Group, v: &[f64]| -> Option<Short> {
        let ended = v.iter().filter(|&&e| e < pair.budget as f64).count();
        (ended > 0).then(|| Short {
            name,
            ended,
            of: v.len(),
            capped: g
                .runs
                .iter()
                .filter(|m| {
                    m.run.total_generations() == Some(g.generations as u64)
                        && m.run.total_evaluations().unwrap_or(0) < pair.budget
                })
                .count(),
            generations: g.generations,
        })
    };
    let short = if equal {
        Vec::new()
    } else {
        [short("proposed", p, &pe), short("baseline", b, &be)]
            .into_iter()
            .flatten()
            .collect()
    };
    let method = |name: &'static str, g: &Group| MethodRow {
        name,
        id: g.id.clone(),
        runs: g.runs.len(),
        evaluations: {
            let v = evaluations(&g.runs);
            centre_range(stats::mean(&v), &v)
        },
        generations: {
            let v = generations(&g.runs);
            centre_range(stats::mean(&v), &v)
        },
    };
    let mut tests = Vec::new();
    let mut samples = Vec::new();
    // A pair learned on body sets has no grid sets: its measures are its body sets'.
    let grid = !(p.on_bodies() && b.on_bodies());
    if grid {
        for (s, set) in SET_NAMES.iter().enumerate() {
            let (xa, yb) = (
                metrics::set_values(&p.runs, s),
                metrics::set_values(&b.runs, s),
            );
            tests.push(test(&format!("{set} fitness"), &xa, "", &yb));
            samples.push((xa, yb));
        }
        let (ha, hb) = (
            metrics::handled_values(&p.runs),
            metrics::handled_values(&b.runs),
        );
        tests.push(test(
            &format!("handled well (≥ {})", tidy::num(level)),
            &ha,
            "",
            &hb,
        ));
        samples.push((ha, hb));
    }
    // Only the body sets both sides were scored on.
    let body_sets: Vec<(String, String)> = bodies::common_keys(&[p, b], labels)
        .into_iter()
        .map(|key| (labels.of(p.task, &key), key))
        .collect();
    for (label, key) in &body_sets {
        let (xa, yb) = (
            bodies::set_values(&p.runs, key),
            bodies::set_values(&b.runs, key),
        );
        tests.push(test(&format!("{label} fitness"), &xa, "", &yb));
        samples.push((xa, yb));
    }
    let claims = {
        use verdict::{Expect, Measure};
        // One claim per measure tested above: the proposed method better than the baseline.
        let handled_first = tests.iter().position(|t| t.a.starts_with("handled well"));
        let rows = tests
            .iter()
            .zip(&samples)
            .enumerate()
            .map(|(k, (t, (xp, xb)))| {
                let (text, expect, measure) = if Some(k) == handled_first {
                    (
                        "proposed → more morphologies handled well".to_string(),
                        Expect::Larger,
                        Measure::Handled,
                    )
                } else {
                    (
                        format!("proposed → better {}", t.a),
                        Expect::Smaller,
                        Measure::Fitness,
                    )
                };
                claim(
                    &text,
                    expect,
                    measure,
                    (b, xb),
                    (p, xp),
                    ["baseline", "proposed"],
                )
            })
            .collect();
        Claims {
            rows,
            ends: vec![(p.id.clone(), p.ends()), (b.id.clone(), b.ends())],
            floor: None,
        }
    };
    holm_fill(&mut tests);
    let global = if grid {
        tests[2].mwu.zip(tests[2].a12).map(|(m, a)| (a, m.p))
    } else {
        None
    };
    let measures = tests
        .into_iter()
        .zip(&samples)
        .map(|(test, (xa, yb))| MeasureRow {
            test,
            proposed: (med_iqr(xa), mean_ci(xa)),
            baseline: (med_iqr(yb), mean_ci(yb)),
        })
        .collect();
    PairReport {
        k,
        nth: groups::nth(k, plan.pairs.len()),
        equal,
        proposed: pair.proposed,
        baseline: pair.baseline,
        proposed_id: p.id.clone(),
        baseline_id: b.id.clone(),
        budget: pair.budget,
        lambda,
        per_gen,
        budget_generations,
        baseline_set_size: b.set_size,
        set_size: p.set_size,
        proposed_generations: p.generations,
        baseline_generations: b.generations,
        proposed_per_gen: p.popsize() + p.set_size,
        mean_evaluations,
        short,
        methods: [method("proposed", p), method("baseline", b)],
        measures,
        unstable: unstable(p.runs.iter().chain(&b.runs)),
        global,
        grid,
        body_sets,
        claims,
    }
}

fn schedules(
    groups: &[Group],
    plan: &TaskPlan,
    k: usize,
    cmp: &Schedules,
    labels: &Labels,
) -> ScheduleReport {
    let members: Vec<&Group> = cmp.groups.iter().map(|&i| &groups[i]).collect();
    let all_runs = || members.iter().flat_map(|g| &g.runs);
    // A fixed budget only when the data show it: every run ran every generation it was given.
    let fixed = all_runs().count() > 0
        && all_runs().all(|m| m.run.total_generations() == Some(cmp.generations as u64));
    let first = members[0];
    let switches = ["run.incremental_order", "run.walk_neighbourhood"]
        .iter()
        .filter(|key| !cmp.varying.iter().any(|v| v == *key))
        .map(|key| (key.to_string(), first.value(key)))
        .collect();
    let gens: Vec<f64> = all_runs()
        .filter_map(|m| m.run.total_generations().map(|g| g as f64))
        .collect();
    let ran = (
        stats::median(&gens),
        gens.iter().copied().reduce(f64::min).unwrap_or(0.0),
        gens.iter().copied().reduce(f64::max).unwrap_or(0.0),
    );
    let rows = members
        .iter()
        .map(|g| {
            let (gv, ev) = (generations(&g.runs), evaluations(&g.runs));
            ScheduleRow {
                id: g.id.clone(),
                schedule: g.schedule.name(),
                runs: g.runs.len(),
                generations: centre_range(stats::median(&gv), &gv),
                evaluations: centre_range(stats::median(&ev), &ev),
            }
        })
        .collect();
    let labelled: Vec<(usize, String)> = cmp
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
            (i, label)
        })
        .collect();
    // Local and global for groups on the grid, then the body sets every group was scored on.
    let grid = !members.iter().all(|g| g.on_bodies());
    let body_sets: Vec<(String, String)> = bodies::common_keys(&members, labels)
        .into_iter()
        .map(|key| (labels.of(first.task, &key), key))
        .collect();
    type Values = Box<dyn Fn(&Group) -> Vec<f64>>;
    let mut wanted: Vec<(String, Values)> = Vec::new();
    if grid {
        for (s, name) in [(1usize, "local"), (2, "global")] {
            wanted.push((
                name.to_string(),
                Box::new(move |g| metrics::set_values(&g.runs, s)),
            ));
        }
    }
    for (label, key) in &body_sets {
        let key = key.clone();
        wanted.push((
            label.clone(),
            Box::new(move |g| bodies::set_values(&g.runs, &key)),
        ));
    }
    let claims = {
        use evo::ScheduleKind::{Incremental, Walk5};
        use verdict::{Expect, Measure};
        let mut rows = Vec::new();
        let find = |k: evo::ScheduleKind| labelled.iter().find(|(g, _)| groups[*g].schedule == k);
        for (set, values) in &wanted {
            for (target, better) in [(Incremental, true), (Walk5, false)] {
                let Some((t, tl)) = find(target) else {
                    continue;
                };
                for (o, ol) in labelled
                    .iter()
                    .filter(|(g, _)| groups[*g].schedule != target)
                {
                    if !better && groups[*o].schedule == Incremental {
                        // Already a claim of the incremental side.
                        continue;
                    }
                    let (tg, og) = (&groups[*t], &groups[*o]);
                    rows.push(claim(
                        &format!(
                            "{tl} {} than {ol} on {set}",
                            if better { "better" } else { "worse" }
                        ),
                        if better {
                            Expect::Smaller
                        } else {
                            Expect::Larger
                        },
                        Measure::Fitness,
                        (og, &values(og)),
                        (tg, &values(tg)),
                        [ol.as_str(), tl.as_str()],
                    ));
                }
            }
        }
        Claims {
            rows,
            ends: labelled
                .iter()
                .map(|(g, _)| (groups[*g].id.clone(), groups[*g].ends()))
                .collect(),
            floor: None,
        }
    };
    let sets = wanted
        .into_iter()
        .map(|(name, values)| {
            let samples: Vec<(String, Vec<f64>)> = labelled
                .iter()
                .map(|(g, l)| (l.clone(), values(&groups[*g])))
                .collect();
            let rows = labelled
                .iter()
                .zip(&samples)
                .map(|((g, _), (l, v))| {
                    (
                        l.clone(),
                        groups[*g].id.clone(),
                        v.len(),
                        med_iqr(v),
                        mean_ci(v),
                    )
                })
                .collect();
            ScheduleSet {
                name,
                rows,
                tests: pairwise(&samples),
                ranking: ranking(groups, &labelled, &*values),
            }
        })
        .collect();
    ScheduleReport {
        k,
        nth: groups::nth(k, plan.schedules.len()),
        fixed,
        stop: first.stop_at_threshold,
        ids: ids(groups, &cmp.groups),
        set_size: cmp.set_size,
        generations: cmp.generations,
        ran,
        threshold: first.value("run.threshold"),
        varying: cmp.varying.clone(),
        switches,
        rows,
        labelled,
        unstable: unstable(all_runs()),
        sets,
        body_sets,
        claims,
    }
}

/// The schedules ranked by median fitness on one set (`values`: a group's runs' fitness on
/// it), against the paper's ranking.
fn ranking(
    groups: &[Group],
    labelled: &[(usize, String)],
    values: &dyn Fn(&Group) -> Vec<f64>,
) -> Option<Ranking> {
    use evo::ScheduleKind::{Incremental, Walk5};
    let mut ranked: Vec<(f64, &str, evo::ScheduleKind)> = labelled
        .iter()
        .filter_map(|(g, l)| {
            let g = &groups[*g];
            stats::median(&values(g)).map(|m| (m, l.as_str(), g.schedule))
        })
        .collect();
    if ranked.len() < 2 {
        return None;
    }
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0));
    let best = ranked[0].2;
    let worst = ranked[ranked.len() - 1].2;
    let has = |k: evo::ScheduleKind| ranked.iter().any(|r| r.2 == k);
    let verdict = if has(Incremental) && has(Walk5) {
        match (best == Incremental, worst == Walk5) {
            (true, true) => Verdict::Reproduced,
            (true, false) => Verdict::IncrementalBestOnly,
            (false, true) => Verdict::Walk5WorstOnly,
            (false, false) => Verdict::Neither,
        }
    } else {
        Verdict::Unchecked
    };
    let of = |k: evo::ScheduleKind| {
        labelled
            .iter()
            .map(|(g, _)| &groups[*g])
            .find(|g| g.schedule == k)
            .map(values)
            .unwrap_or_default()
    };
    let apart = stats::mann_whitney_u(&of(Incremental), &of(Walk5)).map(|m| m.p);
    Some(Ranking {
        order: ranked.iter().map(|r| r.1.to_string()).collect(),
        verdict,
        apart,
    })
}
