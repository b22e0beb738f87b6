//! A study's status, read from its run directories alone: every run's state and an ETA.

use std::path::Path;
use std::time::Duration;

use evo::Algo;
use morph::SetKind;
use registry::Task;
use runfmt::{Manifest, PlannedGroup, Status, StudyPlan};

use crate::config::ExperimentConfig;
use crate::lock::RunLock;
use crate::score;
use crate::Error;

/// Where one run of a study stands, read from its directory alone.
#[derive(Clone, Debug, PartialEq)]
pub enum RunState {
    /// Not started.
    Pending,
    /// A process holds it; generations logged so far.
    Running {
        /// Generations done.
        generation: usize,
    },
    /// Stopped with a checkpoint, nobody holds it: the next `study run` resumes it.
    Interrupted {
        /// Generations done.
        generation: usize,
    },
    /// Evolved but not yet scored on every set.
    Evolved,
    /// Evolved and scored.
    Done {
        /// Its evolution's wall time.
        wall_s: f64,
    },
    /// Failed; its last error.
    Failed {
        /// The error.
        message: String,
    },
    /// Evolved, but a body set the plan scores it on holds the scores of other bodies (a
    /// forced `evaluate --name NAME` replaced the planned set): not done, and `study run`
    /// refuses it until that is settled ([`score::holds_planned_bodies`]).
    NotPlanned {
        /// Which set, what it holds and how to score the planned set there.
        message: String,
    },
}

/// Read the state of `run`, the directory of a planned run of configuration `planned` to be
/// scored on `sets` and the body sets named `bodies` (of `plan_bodies`, the plan's): a run of
/// another configuration in the slot (a directory copied in from elsewhere) is
/// [`RunState::Failed`], never done; a run whose scores under a planned body set's name are
/// of other bodies is [`RunState::NotPlanned`].
pub fn run_state(
    run: &Path,
    sets: &[SetKind],
    bodies: &[String],
    planned: &ExperimentConfig,
    plan_bodies: &[runfmt::PlannedBodies],
) -> RunState {
    if !run.join(runfmt::paths::MANIFEST).is_file() {
        return RunState::Pending;
    }
    // Read typed: the stored configuration in its normal form (an older layout reads as the
    // same configuration), compared with the plan's.
    // The one strict reader: an edited manifest (its configuration out of bounds) is a
    // failed run, with the reason.
    let m: Manifest<ExperimentConfig> = match config::run_files::read_manifest(run) {
        Ok(m) => m,
        Err(e) => {
            return RunState::Failed {
                message: e.to_string(),
            }
        }
    };
    if m.config != *planned {
        return RunState::Failed {
            message: format!(
                "{} holds a run of another configuration than the plan's (set size {}, seed \
                 {}): move it away and run the study again",
                run.display(),
                m.set_size,
                m.seed
            ),
        };
    }
    let logged = || {
        std::fs::read(run.join(runfmt::paths::GENERATIONS))
            .map(|b| b.iter().filter(|&&c| c == b'\n').count().saturating_sub(1))
            .unwrap_or(0)
    };
    if m.status == Status::Done {
        if let Err(e) = score::check_planned_bodies(run, planned.task, bodies, plan_bodies) {
            return RunState::NotPlanned {
                message: e.to_string(),
            };
        }
    }
    match m.status {
        Status::Done if score::is_evaluated(run, planned, sets, bodies) => RunState::Done {
            wall_s: m.summary.map_or(0.0, |s| s.wall_s),
        },
        Status::Done => RunState::Evolved,
        _ if RunLock::is_held(run) => RunState::Running {
            generation: logged(),
        },
        Status::Failed => RunState::Failed {
            message: m.failure.map_or_else(String::new, |f| f.message),
        },
        Status::Running if run.join(runfmt::paths::CHECKPOINT).is_file() => RunState::Interrupted {
            generation: logged(),
        },
        Status::Running => RunState::Pending,
    }
}

/// A study's status.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyStatus {
    /// The task.
    pub task: Task,
    /// Every run's state, in plan order, with its group.
    pub runs: Vec<(String, RunState)>,
    /// Estimated wall time left with `parallel` runs at a time ([`status`]); `None` before
    /// any run finished.
    pub eta: Option<Duration>,
    /// The groups and their budgets as planned (empty for plans that did not record them).
    pub groups: Vec<PlannedGroup>,
    /// The nearest-body rules the planned runs' `nearest` scores are computed by (their
    /// configurations' `nearest`), each once, in plan order.
    pub nearest: Vec<config::NearestMetric>,
}

impl StudyStatus {
    /// How many runs are in each state: (done, running, pending incl. interrupted and
    /// evolved, failed incl. not scored on a planned body set: `study run` refuses those).
    pub fn counts(&self) -> (usize, usize, usize, usize) {
        let mut c = (0, 0, 0, 0);
        for (_, s) in &self.runs {
            match s {
                RunState::Done { .. } => c.0 += 1,
                RunState::Running { .. } => c.1 += 1,
                RunState::Failed { .. } | RunState::NotPlanned { .. } => c.3 += 1,
                _ => c.2 += 1,
            }
        }
        c
    }
}

/// What a finished run cost, measured from its files: evolution wall time, env steps of its
/// evolution and of its scoring episodes.
#[derive(Clone, Copy, Debug, Default)]
struct RunCost {
    wall_s: f64,
    evolve_steps: u64,
    evolve_episodes: u64,
    score_steps: u64,
}

fn run_cost(run: &Path, planned: &runfmt::PlannedRun<ExperimentConfig>) -> Option<RunCost> {
    let m: Manifest<runfmt::ConfigDoc> = Manifest::read(run).ok()?;
    let s = m.summary?;
    let task = planned.config.task;
    let mut score_steps = 0u64;
    let body_run = planned.config.bodies.is_some();
    for &set in &planned.evaluate {
        if body_run {
            score_steps += body_steps(&run.join(runfmt::paths::body_eval(set.name(), false)))?;
        } else {
            let rows: Vec<runfmt::EvalRow> =
                runfmt::read_set_csv(&run.join(runfmt::paths::eval(set, false)), task).ok()?;
            score_steps += rows.iter().map(|r| r.steps as u64).sum::<u64>();
        }
    }
    for name in &planned.evaluate_bodies {
        score_steps += body_steps(&run.join(runfmt::paths::body_eval(name, false)))?;
    }
    Some(RunCost {
        wall_s: s.wall_s,
        evolve_steps: s.env_steps,
        evolve_episodes: s.evaluations,
        score_steps,
    })
}

/// The env steps of a body set's episodes: the `steps` column of `eval/bodies-NAME.csv`.
fn body_steps(path: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut lines = text.lines();
    // Every field of the table is a number or a flag: no quoting to undo.
    let k = lines.next()?.split(',').position(|h| h == "steps")?;
    lines
        .map(|l| l.split(',').nth(k)?.parse::<u64>().ok())
        .sum::<Option<u64>>()
}

/// Episodes a run of `config` spends per generation (generalist: λ + |M|; baseline λ·|M|).
fn episodes_per_generation(config: &ExperimentConfig) -> f64 {
    let lambda = config
        .run
        .popsize
        .unwrap_or_else(|| evo::xnes::default_popsize(config.mlp().n_params()))
        as f64;
    let m = config.set_size as f64;
    match config.run.algo {
        Algo::Generalist if config.set_size > 1 => lambda + m,
        Algo::Generalist => lambda,
        Algo::Baseline => lambda * m,
    }
}

/// The status of the study in `dir`, assuming `parallel` runs at a time for the ETA.
///
/// The ETA prices every run not yet done in env steps and converts them with the seconds
/// per env step measured on the study's finished runs (their evolution wall time over their
/// evolution steps). A run's steps: the mean of its group's finished runs (evolution and
/// scoring), or, for a group with none finished, its episode budget (`max_evaluations`)
/// or else the finished runs' mean generations × its own episodes per generation, times the
/// study's mean steps per episode, plus the study's mean scoring steps. A run under way
/// counts what its logged generations leave. The total is divided by `parallel` and is never
/// below the longest single run left.
///
/// # Errors
/// A missing or malformed plan.
pub fn status(dir: &Path, parallel: usize) -> Result<StudyStatus, Error> {
    let plan: StudyPlan<ExperimentConfig> = StudyPlan::read(dir)?;
    let runs: Vec<(String, RunState)> = plan
        .runs
        .iter()
        .map(|r| {
            (
                r.group.clone(),
                run_state(
                    &dir.join(&r.dir),
                    &r.evaluate,
                    &r.evaluate_bodies,
                    &r.config,
                    &plan.bodies,
                ),
            )
        })
        .collect();
    let costs: Vec<Option<RunCost>> = plan
        .runs
        .iter()
        .zip(&runs)
        .map(|(r, (_, s))| match s {
            RunState::Done { .. } => run_cost(&dir.join(&r.dir), r),
            _ => None,
        })
        .collect();
    let done: Vec<(usize, RunCost)> = costs
        .iter()
        .enumerate()
        .filter_map(|(k, c)| c.map(|c| (k, c)))
        .collect();
    let eta = (!done.is_empty()).then(|| {
        let sum = |f: &dyn Fn(&RunCost) -> f64| done.iter().map(|(_, c)| f(c)).sum::<f64>();
        let n = done.len() as f64;
        let s_per_step = sum(&|c| c.wall_s) / sum(&|c| c.evolve_steps as f64).max(1.0);
        let steps_per_episode =
            sum(&|c| c.evolve_steps as f64) / sum(&|c| c.evolve_episodes as f64).max(1.0);
        let score_steps = sum(&|c| c.score_steps as f64) / n;
        let gens_per_run = done
            .iter()
            .map(|(k, c)| c.evolve_episodes as f64 / episodes_per_generation(&plan.runs[*k].config))
            .sum::<f64>()
            / n;
        let mut left = Vec::new();
        for (k, planned) in plan.runs.iter().enumerate() {
            let state = &runs[k].1;
            if matches!(
                state,
                RunState::Done { .. } | RunState::Failed { .. } | RunState::NotPlanned { .. }
            ) {
                continue;
            }
            let same: Vec<&RunCost> = done
                .iter()
                .filter(|(d, _)| plan.runs[*d].group == planned.group)
                .map(|(_, c)| c)
                .collect();
            let cfg = &planned.config;
            let per_gen = episodes_per_generation(cfg);
            let (evolve, scoring) = if same.is_empty() {
                let episodes = cfg.run.max_evaluations.map_or_else(
                    || gens_per_run.min(cfg.run.generations as f64) * per_gen,
                    |e| e as f64,
                );
                (episodes * steps_per_episode, score_steps)
            } else {
                let m = same.len() as f64;
                (
                    same.iter().map(|c| c.evolve_steps as f64).sum::<f64>() / m,
                    same.iter().map(|c| c.score_steps as f64).sum::<f64>() / m,
                )
            };
            let progressed = match state {
                RunState::Running { generation } | RunState::Interrupted { generation } => {
                    let expected = (evolve / steps_per_episode.max(1.0) / per_gen).max(1.0);
                    (*generation as f64 / expected).min(1.0)
                }
                RunState::Evolved => 1.0,
                _ => 0.0,
            };
            left.push((evolve * (1.0 - progressed) + scoring) * s_per_step);
        }
        let total: f64 = left.iter().sum();
        let longest = left.iter().copied().fold(0.0, f64::max);
        Duration::from_secs_f64((total / parallel.max(1) as f64).max(longest))
    });
    let mut nearest = Vec::new();
    for r in &plan.runs {
        if !nearest.contains(&r.config.nearest) {
            nearest.push(r.config.nearest);
        }
    }
    Ok(StudyStatus {
        task: plan.task,
        runs,
        eta,
        groups: plan.groups.clone(),
        nearest,
    })
}

/// One run's numbers, read from its files ([`run_summaries`]).
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// Its index in the plan.
    pub index: usize,
    /// Its group.
    pub group: String,
    /// Its seed.
    pub seed: u64,
    /// Clusters of its ensemble (`None` until it finished).
    pub clusters: Option<usize>,
    /// Generations it ran (`None` until it finished).
    pub generations: Option<usize>,
    /// Episodes it spent evolving (`None` until it finished).
    pub episodes: Option<u64>,
    /// Mean reward of its ensemble on its learning set: every learning cell scored by the
    /// controller that owns it, cells the budget left unassigned excluded.
    pub on_learning_set: Option<f64>,
    /// Mean `nearest` reward on each set the plan scores it on, in the plan's order (`None`
    /// for a set not scored yet).
    pub sets: Vec<(SetKind, Option<f64>)>,
    /// Mean `nearest` reward on each body set the plan scores it on (`--eval-bodies`), by
    /// name, in the plan's order (`None` for a set not scored yet, or scored on other bodies
    /// than the plan's).
    pub bodies: Vec<(String, Option<f64>)>,
    /// The body sets of `bodies` whose scores are of other bodies than the plan's (a forced
    /// `evaluate --name NAME` replaced them; their means are left out), by name.
    pub not_planned: Vec<String>,
}

impl RunSummary {
    /// The mean reward on `set`, when it was scored.
    pub fn set_mean(&self, set: SetKind) -> Option<f64> {
        self.sets.iter().find(|s| s.0 == set).and_then(|s| s.1)
    }
}

/// The numbers of every run of the study in `dir` that has a manifest, in plan order.
///
/// # Errors
/// A missing or malformed plan.
pub fn run_summaries(dir: &Path) -> Result<Vec<RunSummary>, Error> {
    let plan: StudyPlan<ExperimentConfig> = StudyPlan::read(dir)?;
    Ok(plan
        .runs
        .iter()
        .filter_map(|planned| {
            let run = dir.join(&planned.dir);
            let m: Manifest<runfmt::ConfigDoc> = Manifest::read(&run).ok()?;
            let s = m.summary.as_ref();
            Some(RunSummary {
                index: planned.index,
                group: planned.group.clone(),
                seed: m.seed,
                clusters: s.map(|s| s.clusters),
                generations: s.map(|s| s.generations),
                episodes: s.map(|s| s.evaluations),
                on_learning_set: ensemble_mean(&run),
                sets: planned
                    .evaluate
                    .iter()
                    .map(|&set| {
                        let mean = if planned.config.bodies.is_some() {
                            body_set_mean(&run, m.task, set.name())
                        } else {
                            set_mean(&run, m.task, set)
                        };
                        (set, mean)
                    })
                    .collect(),
                bodies: planned
                    .evaluate_bodies
                    .iter()
                    .map(|name| {
                        let mean = body_set_mean(&run, m.task, name)
                            .filter(|_| !is_not_planned(&run, m.task, name, &plan.bodies));
                        (name.clone(), mean)
                    })
                    .collect(),
                not_planned: planned
                    .evaluate_bodies
                    .iter()
                    .filter(|name| is_not_planned(&run, m.task, name, &plan.bodies))
                    .cloned()
                    .collect(),
            })
        })
        .collect())
}

/// Whether `run`'s scores under the planned body set `name` (of `plan_bodies`) are not of
/// its planned bodies ([`score::check_planned_bodies`]; unreadable ones included).
fn is_not_planned(
    run: &Path,
    task: Task,
    name: &str,
    plan_bodies: &[runfmt::PlannedBodies],
) -> bool {
    score::check_planned_bodies(run, task, &[name.to_string()], plan_bodies).is_err()
}

/// Mean reward of the ensemble in `run` on its learning set, each cell by its controller.
fn ensemble_mean(run: &Path) -> Option<f64> {
    let c = runfmt::ClustersFile::read(run).ok()?;
    let (mut sum, mut n) = (0.0, 0usize);
    for e in &c.clusters {
        sum += e.generalist_mean * e.cells.len() as f64;
        n += e.cells.len();
    }
    (n > 0).then(|| sum / n as f64)
}

/// Mean of the `nearest` column of `run`'s scores on `set`.
fn set_mean(run: &Path, task: Task, set: SetKind) -> Option<f64> {
    let rows: Vec<runfmt::ScoreRow> =
        runfmt::read_set_csv(&run.join(runfmt::paths::scores(set, false)), task).ok()?;
    (!rows.is_empty()).then(|| rows.iter().map(|r| r.nearest).sum::<f64>() / rows.len() as f64)
}

/// Mean of the `nearest` column of `run`'s scores on the body set `name`.
fn body_set_mean(run: &Path, task: Task, name: &str) -> Option<f64> {
    let s = runfmt::read_body_scores(run, name, task).ok()?;
    let n = s.rows.len();
    (n > 0).then(|| s.rows.iter().map(|r| r.nearest).sum::<f64>() / n as f64)
}

/// The median of the finite values of `values` (`None` when there is none).
pub fn median(values: &[f64]) -> Option<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// `1h02m03s`, `4m05s`, `6s`.
pub fn hms(d: Duration) -> String {
    let s = d.as_secs();
    match (s / 3600, s / 60 % 60, s % 60) {
        (0, 0, s) => format!("{s}s"),
        (0, m, s) => format!("{m}m{s:02}s"),
        (h, m, s) => format!("{h}h{m:02}m{s:02}s"),
    }
}

impl StudyStatus {
    /// The status as `generalist study status DIR` prints it: the counts, a line per group
    /// (its finished runs and budget), the failed runs, and the ETA with `parallel` runs at a
    /// time; one line each, no trailing newline.
    pub fn describe(&self, dir: &Path, parallel: usize) -> String {
        let (done, running, pending, failed) = self.counts();
        let mut lines = vec![format!(
            "{}: {} runs of {}: {done} done, {running} running, {pending} pending, {failed} failed",
            dir.display(),
            self.runs.len(),
            self.task
        )];
        for g in &self.groups {
            // A group whose runs are another group's counts that group's runs.
            let label = g.same_runs_as.as_deref().unwrap_or(&g.group);
            let done = self
                .runs
                .iter()
                .filter(|(n, st)| n == label && matches!(st, RunState::Done { .. }))
                .count();
            lines.push(format!(
                "  {done:>3}/{:<3} {} [{}]: {}",
                g.runs,
                g.group,
                g.comparison,
                g.budget_line()
            ));
        }
        if !self.nearest.is_empty() {
            let rules: Vec<&str> = self.nearest.iter().map(|m| m.name()).collect();
            lines.push(format!(
                "  nearest body (the ensemble's `nearest` score): {} units",
                rules.join(", ")
            ));
        }
        for (k, (group, state)) in self.runs.iter().enumerate() {
            match state {
                RunState::Failed { message } => {
                    lines.push(format!("  run {k} ({group}) failed: {message}"));
                }
                RunState::NotPlanned { message } => lines.push(format!(
                    "  run {k} ({group}) is not scored on its planned body set: {message}"
                )),
                _ => {}
            }
        }
        lines.push(match self.eta {
            Some(eta) => format!("ETA ≈ {} with {parallel} runs at a time", hms(eta)),
            None => "ETA: unknown until a run has finished".to_string(),
        });
        lines.join("\n")
    }
}

/// `study status --runs`: one table per group, a row per run (its clusters, generations,
/// episodes and mean rewards on its learning set and each scored set), then the medians;
/// starting with an empty line, no trailing newline.
pub fn run_tables(runs: &[RunSummary]) -> String {
    let Some(first) = runs.first() else {
        return "\nno run has a manifest yet".to_string();
    };
    let sets: Vec<SetKind> = first.sets.iter().map(|s| s.0).collect();
    let bodies: Vec<&str> = first.bodies.iter().map(|b| b.0.as_str()).collect();
    let mut names: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    names.extend(bodies.iter().map(|b| format!("bodies-{b}")));
    let mut out = vec![format!(
        "\nmean rewards (the paper plots fitness = −reward); on M: each learning cell by the \
         controller owning it; {}: the `nearest` score",
        names.join("/")
    )];
    let mut groups: Vec<&str> = runs.iter().map(|r| r.group.as_str()).collect();
    groups.dedup();
    for group in groups {
        out.push(format!("\n{group}"));
        let mut head = format!(
            "{:>5} {:>6} {:>9} {:>9} {:>11} {:>10}",
            "run", "seed", "clusters", "gens", "episodes", "on M"
        );
        for s in &names {
            head.push_str(&format!(" {s:>10}"));
        }
        out.push(head);
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 4 + names.len()];
        for r in runs.iter().filter(|r| r.group == group) {
            let mut vals = vec![
                r.clusters.map_or(f64::NAN, |v| v as f64),
                r.generations.map_or(f64::NAN, |v| v as f64),
                r.episodes.map_or(f64::NAN, |v| v as f64),
                r.on_learning_set.unwrap_or(f64::NAN),
            ];
            vals.extend(sets.iter().map(|s| r.set_mean(*s).unwrap_or(f64::NAN)));
            vals.extend(bodies.iter().map(|b| {
                r.bodies
                    .iter()
                    .find(|x| x.0 == *b)
                    .and_then(|x| x.1)
                    .unwrap_or(f64::NAN)
            }));
            out.push(table_row(&r.index.to_string(), &r.seed.to_string(), &vals));
            for (c, v) in cols.iter_mut().zip(vals) {
                c.push(v);
            }
        }
        let med: Vec<f64> = cols.iter().map(|c| median(c).unwrap_or(f64::NAN)).collect();
        out.push(table_row("med", "", &med));
        for r in runs.iter().filter(|r| r.group == group) {
            for name in &r.not_planned {
                out.push(format!(
                    "  run {}: bodies-{name} holds the scores of other bodies than the planned \
                     set `{name}`, left out (NaN); `generalist study status` says how to score \
                     the planned set",
                    r.index
                ));
            }
        }
    }
    out.join("\n")
}

fn table_row(run: &str, seed: &str, v: &[f64]) -> String {
    let mut line = format!("{run:>5} {seed:>6} {:>9} {:>9} {:>11}", v[0], v[1], v[2]);
    for x in &v[3..] {
        line.push_str(&format!(" {x:>10.2}"));
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Overrides;
    use crate::study::{run_study, write_plan, PlanSpec, Select, StudyRunOptions};

    #[test]
    fn the_median_leaves_out_non_finite_values() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, f64::NAN, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(&[f64::NEG_INFINITY, 5.0]), Some(5.0));
        assert_eq!(median(&[f64::NAN]), None);
        assert_eq!(median(&[]), None);
    }

    #[test]
    fn run_summaries_read_every_run_of_a_flat_study() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let spec = PlanSpec {
            runs: Some(2),
            generations: Some(3),
            sizes: Some(vec![4]),
            only: Some(vec![crate::study::Comparison::Sizes]),
            flat: true,
            first_seed: 7,
            overrides: Overrides {
                task: Some(registry::CARTPOLE),
                ..Overrides::default()
            },
            ..PlanSpec::default()
        };
        write_plan(dir, &spec).unwrap();
        assert!(run_summaries(dir).unwrap().is_empty(), "nothing run yet");
        let opts = StudyRunOptions {
            threads: Some(1),
            ..StudyRunOptions::default()
        };
        run_study(dir, Select::All, &opts, &|_| {}).unwrap();
        let rows = run_summaries(dir).unwrap();
        assert_eq!(rows.len(), 2);
        for (k, r) in rows.iter().enumerate() {
            let run = dir.join(format!("run-{k}"));
            assert_eq!((r.index, r.seed), (k, 7 + k as u64));
            let m: Manifest<runfmt::ConfigDoc> = Manifest::read(&run).unwrap();
            let s = m.summary.unwrap();
            assert_eq!(r.clusters, Some(s.clusters));
            assert_eq!(r.generations, Some(s.generations));
            assert_eq!(r.episodes, Some(s.evaluations));
            // On M: the owning controller's mean per cell, weighted by its cells.
            let c = runfmt::ClustersFile::read(&run).unwrap();
            let cells: usize = c.clusters.iter().map(|e| e.cells.len()).sum();
            assert_eq!(cells, 4);
            let on_m = c
                .clusters
                .iter()
                .map(|e| e.generalist_mean * e.cells.len() as f64)
                .sum::<f64>()
                / 4.0;
            assert!((r.on_learning_set.unwrap() - on_m).abs() < 1e-9);
            let sets: Vec<SetKind> = r.sets.iter().map(|s| s.0).collect();
            assert_eq!(sets, SetKind::TEST_SETS.to_vec());
            for set in SetKind::TEST_SETS {
                let rows: Vec<runfmt::ScoreRow> = runfmt::read_set_csv(
                    &run.join(runfmt::paths::scores(set, false)),
                    registry::CARTPOLE,
                )
                .unwrap();
                let mean = rows.iter().map(|r| r.nearest).sum::<f64>() / rows.len() as f64;
                assert_eq!(r.set_mean(set), Some(mean), "{set}");
            }
        }
        // The set means are of the `nearest` column, not another score: give it values of its
        // own (a one-cluster ensemble scores every column alike).
        let path = dir
            .join("run-0")
            .join(runfmt::paths::scores(SetKind::Local, false));
        let mut rows: Vec<runfmt::ScoreRow> =
            runfmt::read_set_csv(&path, registry::CARTPOLE).unwrap();
        for (k, r) in rows.iter_mut().enumerate() {
            r.nearest = k as f64;
        }
        runfmt::write_set_csv(&path, registry::CARTPOLE, &rows).unwrap();
        let n = rows.len() as f64;
        let again = run_summaries(dir).unwrap();
        assert_eq!(again[0].set_mean(SetKind::Local), Some((n - 1.0) / 2.0));
    }
}
