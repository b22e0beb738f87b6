//! `study.json`: every run of a study, addressed by index, each with its whole configuration,
//! so a cluster node needs only the `generalist` binary and this file to run any of them.

use std::path::{Path, PathBuf};

use morph::SetKind;
use registry::Task;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::{json, paths, Error, FORMAT};

/// One run of a study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannedRun<C> {
    /// Its index in the plan (a job array's task id).
    pub index: usize,
    /// Its run directory, relative to the study directory.
    pub dir: String,
    /// The configuration group it belongs to, e.g. `size 16 · generalist · incremental`.
    pub group: String,
    /// The sets it is scored on once evolved.
    pub evaluate: Vec<SetKind>,
    /// The body sets (by name, of the plan's [`StudyPlan::bodies`]) it is scored on once
    /// evolved, into `eval/bodies-NAME-scores.csv`; absent in plans without any.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub evaluate_bodies: Vec<String>,
    /// Its whole configuration (seed included).
    pub config: C,
}

/// A body set a study scores its runs on (`study plan --eval-bodies NAME=…`), with its
/// bodies, so that a node needs no file but `study.json` to score it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannedBodies {
    /// Its name: the runs' files are `eval/bodies-NAME*`.
    pub name: String,
    /// The body space, by name.
    pub space: String,
    /// Where the bodies came from.
    pub source: morph::bodies::Source,
    /// The bodies, one value per parameter of the space.
    pub bodies: Vec<Vec<f64>>,
}

impl PlannedBodies {
    /// The body set of `set`, named `name`.
    pub fn of(name: &str, set: &morph::BodySet) -> Self {
        PlannedBodies {
            name: name.to_string(),
            space: set.space_info().name.to_string(),
            source: set.source.clone(),
            bodies: set.bodies.iter().map(|b| b.values().to_vec()).collect(),
        }
    }

    /// The body set again, every body checked against `task`'s registry.
    ///
    /// # Errors
    /// An unknown space, a body that does not fit it, an empty set.
    pub fn set(&self, task: Task) -> Result<morph::BodySet, morph::Error> {
        let space = morph::bodies::space_index(task, &self.space)?;
        let bodies = self
            .bodies
            .iter()
            .map(|v| morph::Morphology::checked(task, space, v))
            .collect::<Result<Vec<_>, _>>()?;
        if bodies.is_empty() {
            return Err(morph::Error::BadBodies(format!(
                "the body set `{}` is empty",
                self.name
            )));
        }
        Ok(morph::BodySet {
            task,
            space,
            bodies,
            source: self.source.clone(),
        })
    }
}

/// One configuration group of a study as planned: its experiment and its budget, so that
/// `study status`, `study plan --dry-run` and the report can say what each comparison was
/// given without re-deriving it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannedGroup {
    /// Its label (the `group` of its runs).
    pub group: String,
    /// The experiment it belongs to: `sizes`, `evaluations` or `schedules`.
    pub comparison: String,
    /// Runs in it.
    pub runs: usize,
    /// Learning-set size.
    pub set_size: usize,
    /// Algorithm name.
    pub algo: String,
    /// Schedule name.
    pub schedule: String,
    /// Generation budget of each run.
    pub generations: usize,
    /// Episode budget of each run, if any.
    pub max_evaluations: Option<u64>,
    /// Whether its runs stop at the threshold.
    pub stop_at_threshold: bool,
    /// Branching patience of the first cluster, in generations.
    pub patience: usize,
    /// The group of another experiment whose runs this group is (same configuration), when
    /// the two designs coincide; its runs are planned once.
    #[serde(default)]
    pub same_runs_as: Option<String>,
}

impl PlannedGroup {
    /// One line: `generations ≤ G, episodes ≤ E, threshold stop, patience h`.
    pub fn budget_line(&self) -> String {
        let mut parts = vec![format!("≤ {} generations", self.generations)];
        if let Some(e) = self.max_evaluations {
            parts.push(format!("≤ {e} episodes"));
        }
        parts.push(if self.stop_at_threshold {
            "threshold stop".into()
        } else {
            "no threshold stop".into()
        });
        parts.push(format!("patience {}", self.patience));
        parts.join(", ")
    }
}

/// `study.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyPlan<C> {
    /// Format version.
    pub format: u32,
    /// The task.
    pub task: Task,
    /// The budget it was planned with (`small`, `paper`, or `custom`).
    pub budget: String,
    /// The generalist version that wrote it.
    pub generalist: String,
    /// The runs, `runs[k].index == k`.
    pub runs: Vec<PlannedRun<C>>,
    /// Each group's experiment and budget (empty in plans written before they were kept).
    #[serde(default)]
    pub groups: Vec<PlannedGroup>,
    /// The budget as a fraction of the paper's (1 for `paper`, generations / 5000 for
    /// `reduced`; `None` for the small and custom budgets).
    #[serde(default)]
    pub budget_fraction: Option<f64>,
    /// The body sets its runs are scored on besides the named sets (`--eval-bodies`);
    /// absent in plans without any.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bodies: Vec<PlannedBodies>,
}

impl<C: Serialize + DeserializeOwned> StudyPlan<C> {
    /// Read `DIR/study.json` and check that the indices are 0, 1, … and the run directories
    /// distinct and inside the study directory.
    ///
    /// # Errors
    /// [`Error::Missing`] when `dir` holds no plan, or any problem naming the file.
    pub fn read(dir: &Path) -> Result<Self, Error> {
        let path = dir.join(paths::STUDY);
        let plan: StudyPlan<C> = json::read(
            &path,
            "not a study directory (make one with `generalist study plan`)",
        )?;
        for (k, b) in plan.bodies.iter().enumerate() {
            if !paths::is_body_set_name(&b.name) {
                return Err(Error::invalid(
                    &path,
                    format!(
                        "the body set name `{}` is not 1 to 64 letters, digits, `-` or `_`",
                        b.name
                    ),
                ));
            }
            if plan.bodies[..k].iter().any(|c| c.name == b.name) {
                return Err(Error::invalid(
                    &path,
                    format!("the body set `{}` twice", b.name),
                ));
            }
        }
        let mut seen = std::collections::HashSet::new();
        for (k, r) in plan.runs.iter().enumerate() {
            if r.index != k {
                return Err(Error::invalid(
                    &path,
                    format!("run {k} has index {}", r.index),
                ));
            }
            paths::inside(dir, &r.dir, &path)?;
            let task = serde_json::to_value(&r.config)
                .ok()
                .and_then(|v| v.get("task").cloned());
            let planned = serde_json::to_value(plan.task).ok();
            if task.is_some() && task != planned {
                return Err(Error::invalid(
                    &path,
                    format!(
                        "run {k} is a run of {} but the plan's task is {}: the file was edited",
                        task.map_or_else(String::new, |t| t.to_string()),
                        plan.task
                    ),
                ));
            }
            if let Some(name) = r
                .evaluate_bodies
                .iter()
                .find(|n| !plan.bodies.iter().any(|b| &b.name == *n))
            {
                return Err(Error::invalid(
                    &path,
                    format!(
                        "run {k} is scored on the body set `{name}`, which the plan does not hold"
                    ),
                ));
            }
            if !seen.insert(r.dir.as_str()) {
                return Err(Error::invalid(
                    &path,
                    format!("run directory `{}` twice", r.dir),
                ));
            }
        }
        Ok(plan)
    }

    /// The plan's groups in order with their numbers of runs (runs of a group are planned
    /// side by side).
    pub fn group_sizes(&self) -> Vec<(&str, usize)> {
        let mut groups: Vec<(&str, usize)> = Vec::new();
        for r in &self.runs {
            match groups.last_mut() {
                Some((g, n)) if *g == r.group => *n += 1,
                _ => groups.push((&r.group, 1)),
            }
        }
        groups
    }

    /// Write `DIR/study.json` atomically (creating `dir`).
    ///
    /// # Errors
    /// [`Error::Io`].
    pub fn write(&self, dir: &Path) -> Result<(), Error> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        json::write(&dir.join(paths::STUDY), self)
    }

    /// A plan of this build's format.
    pub fn new(task: Task, budget: &str, runs: Vec<PlannedRun<C>>) -> Self {
        StudyPlan {
            format: FORMAT,
            task,
            budget: budget.to_string(),
            generalist: env!("CARGO_PKG_VERSION").to_string(),
            runs,
            groups: Vec::new(),
            budget_fraction: None,
            bodies: Vec::new(),
        }
    }

    /// The body set `name` of the plan.
    pub fn body_set(&self, name: &str) -> Option<&PlannedBodies> {
        self.bodies.iter().find(|b| b.name == name)
    }

    /// The run directory of run `k`.
    pub fn run_dir(&self, dir: &Path, k: usize) -> Option<PathBuf> {
        self.runs.get(k).map(|r| dir.join(&r.dir))
    }
}
