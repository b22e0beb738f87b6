//! The resolved configuration of an experiment, validated once, saved whole as the manifest's
//! `config` (which is always a valid `--config` file).
//!
//! A configuration file is read strictly: every key at every level must be one of the fields
//! below (a typo is an error naming its full key path), fields left out take the task's
//! defaults, and the result is validated. [`Overrides`] are the command-line flags laid over a
//! file or the task defaults.
//!
//! **Identity.** A configuration holds its own task's options only: it is written with
//! `"options": {"TASK": {...}}`, one entry. Reading accepts entries for other tasks (the layout
//! of configurations written before, which carried every task's options): each is checked
//! strictly and then dropped. Together with the defaults filled in for fields left out, this
//! makes the typed configuration its own normal form: an old manifest and a new one of the same
//! run read as equal [`ExperimentConfig`]s, and adding a task or an option with a default
//! changes no earlier configuration. Whoever compares configurations (the resume check, the
//! study's plan check, the report's pooling) compares this form ([`ExperimentConfig::identity`],
//! [`ExperimentConfig::seedless`]), never the text a file happens to hold.

use std::path::Path;

use evo::{
    Algo, IncrementalOrder, Mlp, NetworkVariant, Patience, RunConfig, ScheduleKind, SplitRule,
    WalkNeighbourhood,
};
use morph::GridSpec;
use registry::{GridPreset, Task};
use serde::{Deserialize, Serialize};

use crate::options::{Reset, TaskOptions};
use crate::Error;

/// How episodes start during evolution and evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum ResetPolicy {
    /// Every episode from gym's seed-0 start, as the authors' code.
    #[default]
    Reference,
    /// A start drawn from gym's reset distribution with a seed fixed per grid cell (derived
    /// from the run seed and the cell), so fitness stays deterministic.
    Seeded,
}

impl ResetPolicy {
    /// Name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            ResetPolicy::Reference => "reference",
            ResetPolicy::Seeded => "seeded",
        }
    }

    /// The start of an episode on grid cell `(i, j)` of a run seeded with `seed`.
    pub fn reset_for(self, seed: u64, (i, j): (usize, usize)) -> Reset {
        match self {
            ResetPolicy::Reference => Reset::Reference,
            ResetPolicy::Seeded => {
                Reset::Seeded(evo::split_seed(seed, ((i as u64) << 32) | j as u64))
            }
        }
    }
}

impl std::str::FromStr for ResetPolicy {
    type Err = registry::UnknownName;
    /// `reference` or `seeded`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        registry::parse_name(
            "reset policy",
            s,
            &[
                ("reference", ResetPolicy::Reference),
                ("seeded", ResetPolicy::Seeded),
            ],
        )
    }
}

/// Everything a run needs; saved whole as the manifest's `config`.
///
/// Serialised with its own task's options only and read through
/// [`from_value`](Self::from_value) (the task's defaults filled in, other tasks' options
/// checked and dropped); see the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct ExperimentConfig {
    /// Task.
    pub task: Task,
    /// Learning-set size (k²).
    pub set_size: usize,
    /// Grid start values.
    pub grid: GridPreset,
    /// Network variant.
    pub network: NetworkVariant,
    /// Episode start.
    pub reset: ResetPolicy,
    /// The reference's `nStep`: an episode lasts at most `n_step + 1` steps.
    pub n_step: usize,
    /// Optimiser and branching settings.
    pub run: RunConfig,
    /// Task fidelity switches. Only `task`'s entry is part of the configuration: the others
    /// are always their defaults (reading drops them, [`validate`](Self::validate) refuses
    /// them set).
    pub options: TaskOptions,
    /// A body set as the learning set instead of the grid's k×k block (`--bodies`,
    /// `--lattice`, `--sample`); `set_size` is then its number of bodies. Absent for the
    /// paper's runs, whose configuration is unchanged.
    pub bodies: Option<crate::bodies::LearningBodies>,
    /// The rule by which the ensemble's `nearest` score picks the learning body nearest to a
    /// body ([`crate::NearestMetric`]): [`default_nearest`](Self::default_nearest) (physical
    /// units on the grid, span units on body sets) unless `--nearest` chose another. Written
    /// as `nearest` only when chosen, so every configuration of the default rule (each one
    /// written before the rule was named) keeps its identity and hash; read as the default
    /// when absent.
    pub nearest: crate::NearestMetric,
}

/// The fields of a configuration as they are written: `options` holds the task's own entry.
#[derive(Serialize)]
struct Written<'a> {
    task: Task,
    set_size: usize,
    grid: GridPreset,
    network: NetworkVariant,
    reset: ResetPolicy,
    n_step: usize,
    run: &'a RunConfig,
    options: serde_json::Map<String, serde_json::Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    bodies: &'a Option<crate::bodies::LearningBodies>,
    #[serde(skip_serializing_if = "Option::is_none")]
    nearest: Option<crate::NearestMetric>,
}

/// The fields of a configuration as they are read, strictly, once the task's defaults are laid
/// under the document: `options` is checked on its own ([`own_options`]).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Read {
    task: Task,
    set_size: usize,
    grid: GridPreset,
    network: NetworkVariant,
    reset: ResetPolicy,
    n_step: usize,
    run: RunConfig,
    options: serde_json::Value,
    #[serde(default)]
    bodies: Option<crate::bodies::LearningBodies>,
    #[serde(default)]
    nearest: Option<crate::NearestMetric>,
}

impl Serialize for ExperimentConfig {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let options = own_entry(self.task, &self.options).map_err(serde::ser::Error::custom)?;
        Written {
            task: self.task,
            set_size: self.set_size,
            grid: self.grid,
            network: self.network,
            reset: self.reset,
            n_step: self.n_step,
            run: &self.run,
            options,
            bodies: &self.bodies,
            nearest: (self.nearest != Self::default_nearest(self.bodies.is_some()))
                .then_some(self.nearest),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for ExperimentConfig {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let value = serde_json::Value::deserialize(d)?;
        ExperimentConfig::from_value(value, None, "the configuration").map_err(|e| match e {
            Error::Config { message, .. } => serde::de::Error::custom(message),
            other => serde::de::Error::custom(other),
        })
    }
}

/// `options` as written for a run of `task`: the task's own entry alone (none when the task
/// has no options entry).
fn own_entry(
    task: Task,
    options: &TaskOptions,
) -> Result<serde_json::Map<String, serde_json::Value>, serde_json::Error> {
    let mut out = serde_json::Map::new();
    if let serde_json::Value::Object(mut all) = serde_json::to_value(options)? {
        if let Some(own) = all.remove(task.name()) {
            out.insert(task.name().to_string(), own);
        }
    }
    Ok(out)
}

/// Read the `options` of a configuration of `task`: every entry strictly (an unknown task or
/// key is an error with its path below `options`), the task's own entry kept with its defaults
/// filled in, every other task's entry dropped (its defaults instead).
fn own_options(task: Task, given: serde_json::Value) -> Result<TaskOptions, String> {
    let parsed = TaskOptions::read_json(given)?;
    keep_own(task, &parsed).map_err(|e| format!("at `options`: {e}"))
}

/// `options` with every task's entry but `task`'s at its defaults.
///
/// # Errors
/// When a value has no JSON form (a NaN).
fn keep_own(task: Task, options: &TaskOptions) -> Result<TaskOptions, serde_json::Error> {
    let own = own_entry(task, options)?;
    let mut all = serde_json::to_value(TaskOptions::default())?;
    if let serde_json::Value::Object(m) = &mut all {
        m.extend(own);
    }
    serde_json::from_value(all)
}

impl ExperimentConfig {
    /// The paper's settings for `task` (its registry entry), learning set 16.
    pub fn for_task(task: Task) -> Self {
        let info = task.info();
        ExperimentConfig {
            task,
            set_size: 16,
            grid: GridPreset::Reference,
            network: NetworkVariant::Reference,
            reset: ResetPolicy::Reference,
            n_step: info.n_step,
            run: RunConfig {
                threshold: info.threshold,
                stdev_init: info.stdev_init,
                ..RunConfig::default()
            },
            options: TaskOptions::default(),
            bodies: None,
            nearest: crate::NearestMetric::Physical,
        }
    }

    /// The nearest-body rule of a run that chose none: span units on a body set (the one
    /// reading defined there), physical units on the paper's grid.
    pub fn default_nearest(body_set: bool) -> crate::NearestMetric {
        if body_set {
            crate::NearestMetric::Span
        } else {
            crate::NearestMetric::Physical
        }
    }

    /// The grid.
    pub fn grid_spec(&self) -> GridSpec {
        GridSpec::new(self.task, self.grid)
    }

    /// The learning set's grid cells, in grid order (a body-set run's: `(k, 0)`).
    ///
    /// # Errors
    /// A set size that is not a square of 1..=18; a body set that does not fit the task.
    pub fn learning_cells(&self) -> Result<Vec<(usize, usize)>, Error> {
        Ok(self.learning_points()?.iter().map(|p| (p.i, p.j)).collect())
    }

    /// The learning set's bodies at their cells: the grid's k×k block, or a body-set run's
    /// bodies at `(k, 0)`.
    ///
    /// # Errors
    /// As [`learning_cells`](Self::learning_cells).
    pub fn learning_points(&self) -> Result<Vec<morph::GridPoint>, Error> {
        match &self.bodies {
            None => Ok(self.grid_spec().learning(self.set_size)?),
            Some(b) => Ok(crate::bodies::points(&b.set(self.task)?)),
        }
    }

    /// A body-set run's learning set, checked.
    ///
    /// # Errors
    /// A body set that does not fit the task.
    pub fn learning_bodies(&self) -> Result<Option<morph::BodySet>, Error> {
        self.bodies.as_ref().map(|b| b.set(self.task)).transpose()
    }

    /// The final scores file of the named set `set` of a run of this configuration, relative
    /// to the run directory: `eval/SET-scores.csv`, or for a run learned on a body set (whose
    /// `learning` and `default` sets are body sets) `eval/bodies-SET-scores.csv`.
    pub fn scores_file(&self, set: morph::SetKind) -> String {
        if self.bodies.is_some() {
            runfmt::paths::body_scores(set.name(), false)
        } else {
            runfmt::paths::scores(set, false)
        }
    }

    /// The controller network.
    pub fn mlp(&self) -> Mlp {
        Mlp::new(self.task.info().network, self.network)
    }

    /// Steps per episode at most.
    pub fn max_steps(&self) -> usize {
        self.n_step + 1
    }

    /// Read a configuration file strictly: the task from the file (or `task` when the file
    /// has none; both given and different is an error), every other field from the file or
    /// the task's defaults. Not validated yet: apply [`Overrides`], then [`validate`].
    ///
    /// [`validate`]: Self::validate
    ///
    /// # Errors
    /// [`Error::Config`] naming the file and the key path of the first problem.
    pub fn from_file(path: &Path, task: Option<Task>) -> Result<Self, Error> {
        let shown = path.display().to_string();
        let bytes =
            runfmt::atomic::read_at_most(path, "", runfmt::MAX_JSON_BYTES).map_err(|e| {
                Error::Config {
                    origin: shown.clone(),
                    message: format!("cannot be read: {e}"),
                }
            })?;
        let text = String::from_utf8(bytes).map_err(|_| Error::Config {
            origin: shown.clone(),
            message: "is not UTF-8 text: give a JSON file of configuration fields".into(),
        })?;
        Self::from_json(&text, task, &shown)
    }

    /// [`from_file`](Self::from_file) on JSON text; `source` names it in errors.
    ///
    /// # Errors
    /// [`Error::Config`] naming `source` and the key path of the first problem.
    pub fn from_json(text: &str, task: Option<Task>, source: &str) -> Result<Self, Error> {
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| Error::Config {
            origin: source.to_string(),
            message: format!("is not valid JSON: {e}"),
        })?;
        Self::from_value(value, task, source)
    }

    /// [`from_file`](Self::from_file) on a JSON document (a manifest's or a plan's `config`,
    /// in this build's layout or an earlier one): the task's defaults laid under it, every key
    /// checked, other tasks' options checked and dropped. `source` names it in errors.
    ///
    /// # Errors
    /// [`Error::Config`] naming `source` and the key path of the first problem.
    pub fn from_value(
        value: serde_json::Value,
        task: Option<Task>,
        source: &str,
    ) -> Result<Self, Error> {
        let err = |message: String| Error::Config {
            origin: source.to_string(),
            message,
        };
        if !value.is_object() {
            return Err(err("must be a JSON object of configuration fields".into()));
        }
        let file_task = match value.get("task") {
            Some(t) => Some(
                serde_json::from_value::<Task>(t.clone())
                    .map_err(|e| err(format!("at `task`: {e}")))?,
            ),
            None => None,
        };
        let task = match (file_task, task) {
            (Some(f), Some(t)) if f != t => {
                return Err(err(format!("says \"task\": \"{f}\" but --task is {t}")))
            }
            (Some(t), _) | (None, Some(t)) => t,
            (None, None) => return Err(err("names no \"task\" (and no --task was given)".into())),
        };
        // Whether the document names its rule (the defaults laid under it name physical).
        let named = value.get("nearest").is_some();
        let mut base = serde_json::to_value(Self::for_task(task))
            .map_err(|e| err(format!("internal: {e}")))?;
        merge(&mut base, value);
        let read: Read = serde_path_to_error::deserialize(base).map_err(|e| {
            let at = e.path().to_string();
            err(format!("at `{at}`: {}", e.into_inner()))
        })?;
        Ok(ExperimentConfig {
            task: read.task,
            set_size: read.set_size,
            grid: read.grid,
            network: read.network,
            reset: read.reset,
            n_step: read.n_step,
            run: read.run,
            options: own_options(read.task, read.options).map_err(err)?,
            nearest: match (named, read.nearest) {
                (true, Some(m)) => m,
                _ => Self::default_nearest(read.bodies.is_some()),
            },
            bodies: read.bodies.map(|mut b| {
                b.fill_in();
                b
            }),
        })
    }

    /// The configuration as the JSON document it is written as (canonicalise it with
    /// [`runfmt::canonical_value`]): what two runs are compared by.
    ///
    /// # Errors
    /// [`Error::Config`] when a value has no JSON form (never for a validated configuration).
    pub fn identity(&self) -> Result<serde_json::Value, Error> {
        serde_json::to_value(self).map_err(|e| Error::Config {
            origin: "the configuration".into(),
            message: format!("cannot be written as JSON: {e}"),
        })
    }

    /// [`identity`](Self::identity) without `run.seed`: equal for the runs of one
    /// configuration that differ in their seed only (the report pools them).
    ///
    /// # Errors
    /// As [`identity`](Self::identity).
    pub fn seedless(&self) -> Result<serde_json::Value, Error> {
        let mut v = self.identity()?;
        if let Some(serde_json::Value::Object(run)) = v.get_mut("run") {
            run.remove("seed");
        }
        Ok(v)
    }

    /// Set every other task's options to their defaults: a configuration holds only its own
    /// task's (the others are not written, so they must not be set either).
    pub fn drop_other_tasks_options(&mut self) {
        // A value without a JSON form (a NaN) leaves the options as they are, for
        // [`validate`](Self::validate) to name.
        if let Ok(kept) = keep_own(self.task, &self.options) {
            self.options = kept;
        }
    }

    /// Check everything a run depends on, once, before anything is written: the learning-set
    /// size, the budgets, every number finite, and that the configuration survives its own
    /// JSON (so the manifest's copy is a valid `--config`).
    ///
    /// # Errors
    /// [`Error::Config`] saying which field is wrong and what it accepts.
    pub fn validate(&self) -> Result<(), Error> {
        let err = |message: String| Error::Config {
            origin: "the configuration".into(),
            message,
        };
        match &self.bodies {
            None => {
                GridSpec::side(self.set_size).map_err(|e| err(e.to_string()))?;
            }
            Some(b) => {
                match (b.is_lattice(), b.neighbours) {
                    (true, Some(_)) => {
                        return Err(err(
                            "bodies.neighbours is set for a lattice, which walks on its own \
                             axes: leave it out"
                                .into(),
                        ))
                    }
                    (false, Some(0)) => {
                        return Err(err(
                            "bodies.neighbours is 0: each body needs at least 1 neighbour \
                             for the walks to move"
                                .into(),
                        ))
                    }
                    _ => {}
                }
                let set = b.set(self.task)?;
                if set.bodies.len() != self.set_size {
                    return Err(err(format!(
                        "set_size is {} but the learning body set holds {} bodies",
                        self.set_size,
                        set.bodies.len()
                    )));
                }
            }
        }
        crate::NearestMetric::for_scoring(Some(self.nearest), self.bodies.is_some())?;
        if self.n_step == 0 || self.n_step > 10_000_000 {
            return Err(err(format!(
                "n_step must be in 1..=10000000, not {}",
                self.n_step
            )));
        }
        self.run.validate().map_err(|e| err(e.to_string()))?;
        if let Ok(kept) = keep_own(self.task, &self.options) {
            if kept != self.options {
                let (set, default) = (
                    serde_json::to_value(&self.options).ok(),
                    serde_json::to_value(&kept).ok(),
                );
                let entry = |v: &Option<serde_json::Value>, t: &str| v.as_ref()?.get(t).cloned();
                let names: Vec<String> = Task::all()
                    .map(Task::name)
                    .filter(|t| entry(&set, t) != entry(&default, t))
                    .map(|t| format!("options.{t}"))
                    .collect();
                return Err(err(format!(
                    "{} {} set on a {} run: a configuration holds only its own task's options \
                     (options.{}); leave the others out",
                    names.join(", "),
                    if names.len() == 1 { "is" } else { "are" },
                    self.task,
                    self.task.name()
                )));
            }
        }
        if !self.run.threshold.is_finite() {
            return Err(err(format!(
                "run.threshold must be a finite reward, not {}; to run the whole budget \
                 without stopping at it, use --no-threshold-stop (run.stop_at_threshold = false)",
                self.run.threshold
            )));
        }
        if let Err((name, message)) = self.options.validate() {
            return Err(err(format!("{name} {message}")));
        }
        // Every remaining number: a non-finite value becomes `null` in JSON and cannot be read
        // back, so the round trip names it.
        let text = serde_json::to_string(self).map_err(|e| err(format!("{e}")))?;
        let back: ExperimentConfig =
            serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(&text))
                .map_err(|e| {
                    let at = e.path().to_string();
                    err(format!(
                        "`{at}` is not a finite number ({})",
                        e.into_inner()
                    ))
                })?;
        if back != *self {
            return Err(err(
                "a value does not survive being written to JSON and read back (a NaN?)".into(),
            ));
        }
        Ok(())
    }
}

/// Overlay `patch` onto `base`: objects are merged key by key when every key of the patch is
/// a key of the base (a struct's fields); otherwise the patch replaces the value whole (an
/// enum switching variant, e.g. `{"remaining_budget": 0.06}` → `{"fixed": 5}`; an unknown key
/// then fails the strict parse with its path).
fn merge(base: &mut serde_json::Value, patch: serde_json::Value) {
    match (base, patch) {
        (serde_json::Value::Object(b), serde_json::Value::Object(p))
            if p.keys().all(|k| b.contains_key(k)) =>
        {
            for (k, v) in p {
                if let Some(slot) = b.get_mut(&k) {
                    merge(slot, v);
                }
            }
        }
        (b, p) => *b = p,
    }
}

/// Where the flags of one run come from, as their errors say.
const ORIGIN: &str = "the command line";

/// Command-line flags laid over a configuration: every field `None` leaves it as it is.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// `--task`.
    pub task: Option<Task>,
    /// `--set-size`.
    pub set_size: Option<usize>,
    /// `--schedule`.
    pub schedule: Option<ScheduleKind>,
    /// `--algo`.
    pub algo: Option<Algo>,
    /// `--generations`.
    pub generations: Option<usize>,
    /// `--max-evaluations`.
    pub max_evaluations: Option<u64>,
    /// `--seed`.
    pub seed: Option<u64>,
    /// `--grid`.
    pub grid: Option<GridPreset>,
    /// `--network`.
    pub network: Option<NetworkVariant>,
    /// `--reset`.
    pub reset: Option<ResetPolicy>,
    /// `--threshold`.
    pub threshold: Option<f64>,
    /// `--no-threshold-stop` (`Some(false)`).
    pub stop_at_threshold: Option<bool>,
    /// `--patience H`.
    pub patience: Option<usize>,
    /// `--single-stagnation`.
    pub single_stagnation: Option<evo::SingleStagnation>,
    /// `--split`.
    pub split: Option<SplitRule>,
    /// `--refresh-after-split` (`Some(true)`).
    pub refresh_after_split: Option<bool>,
    /// `--replace`.
    pub replace: Option<evo::ReplaceRule>,
    /// `--branch-gate`.
    pub branch_gate: Option<evo::BranchGate>,
    /// `--popsize`.
    pub popsize: Option<usize>,
    /// `--stdev-init`.
    pub stdev_init: Option<f64>,
    /// `--incremental-order`.
    pub incremental_order: Option<IncrementalOrder>,
    /// `--walk-neighbourhood`.
    pub walk_neighbourhood: Option<WalkNeighbourhood>,
    /// `--graph-neighbours`: the walks' graph of a body set that is not a lattice.
    pub graph_neighbours: Option<usize>,
    /// `--nearest`: the ensemble's nearest-body rule.
    pub nearest: Option<crate::NearestMetric>,
    /// `--bodies`, `--lattice` or `--sample` with `--space`: a body set as the learning set
    /// (its size is then the set's: with `set_size` too it is refused).
    pub bodies: Option<crate::bodies::BodySource>,
    /// `--box2d` (the biped's physics).
    pub box2d: Option<registry::Box2dBackend>,
}

impl Overrides {
    /// The configuration for a new run: `file` (read strictly) or the task's defaults, with
    /// these flags laid over it, validated.
    ///
    /// # Errors
    /// [`Error::Config`] for a missing task, a bad file or an invalid result.
    pub fn resolve(&self, file: Option<&Path>) -> Result<ExperimentConfig, Error> {
        let mut cfg = self.read(file)?;
        self.lay_over(&mut cfg)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// `file` (read strictly) or the task's defaults, no flag laid over it yet.
    fn read(&self, file: Option<&Path>) -> Result<ExperimentConfig, Error> {
        Ok(match file {
            Some(path) => ExperimentConfig::from_file(path, self.task)?,
            None => match self.task {
                Some(t) => ExperimentConfig::for_task(t),
                None => {
                    return Err(Error::Config {
                        origin: "the command line".into(),
                        message: format!(
                            "names no task: give --task {} (or --config FILE)",
                            Task::all().map(Task::name).collect::<Vec<_>>().join("|")
                        ),
                    })
                }
            },
        })
    }

    /// The configuration a study plan lays its groups over: as [`resolve`](Self::resolve),
    /// but without the rule that a flag means something for the run's algorithm and schedule,
    /// which the groups set afterwards (the plan checks it over all its runs,
    /// [`check_used_by`](Self::check_used_by): a flag one planned run uses is accepted).
    ///
    /// # Errors
    /// As [`resolve`](Self::resolve).
    pub fn resolve_base(&self, file: Option<&Path>) -> Result<ExperimentConfig, Error> {
        let mut cfg = self.read(file)?;
        self.lay_over_base(&mut cfg)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The rules about which of these flags combine on a run of `task`, in one place for every
    /// front end (the command line, the Python package, study plans): a set size and a body
    /// set both name the learning set; `--box2d` means nothing outside the BipedalWalker.
    ///
    /// # Errors
    /// [`Error::Config`] naming the flags and what to do.
    pub fn check(&self, task: Task) -> Result<(), Error> {
        let refuse = |message: String| {
            Err(Error::Config {
                origin: "the command line".into(),
                message,
            })
        };
        if self.bodies.is_some() && self.set_size.is_some() {
            return refuse(
                "--set-size and a body set (--bodies, --lattice, --sample) both say what the \
                 learning set is: give one"
                    .into(),
            );
        }
        if let Some(b) = self.box2d {
            if task != registry::BIPED {
                return refuse(format!(
                    "--box2d {b} chooses the BipedalWalker's Box2D build, but a {task} run has \
                     no Box2D: drop it"
                ));
            }
        }
        Ok(())
    }

    /// Lay the flags over `cfg` (not validated yet), once [`check`](Self::check) has found
    /// that they combine on a run of the task they name (or `cfg`'s): nothing is overwritten
    /// silently, so a set size and a body set are refused together rather than one replacing
    /// the other.
    ///
    /// A flag that means nothing for the result's learning set, algorithm or schedule is
    /// refused ([`check_used_by`](Self::check_used_by)), `cfg` left as it was.
    ///
    /// # Errors
    /// As [`check`](Self::check); a body set that cannot be read or made for the task; a flag
    /// that means nothing for the run.
    pub fn lay_over(&self, cfg: &mut ExperimentConfig) -> Result<(), Error> {
        let mut out = cfg.clone();
        self.lay_over_base(&mut out)?;
        self.check_used_by(ORIGIN, [&out])?;
        *cfg = out;
        Ok(())
    }

    /// [`lay_over`](Self::lay_over) without the algorithm and schedule rule (a plan's base).
    fn lay_over_base(&self, cfg: &mut ExperimentConfig) -> Result<(), Error> {
        self.check(self.task.unwrap_or(cfg.task))?;
        let mut out = cfg.clone();
        self.apply(&mut out);
        self.make_bodies(&mut out)?;
        self.check_meaning(&out)?;
        *cfg = out;
        Ok(())
    }

    /// The body set as `cfg`'s learning set, its size the set's.
    fn make_bodies(&self, cfg: &mut ExperimentConfig) -> Result<(), Error> {
        if let Some(b) = &self.bodies {
            let set = morph::BodySet::select(cfg.task, &b.space, &b.selection)?;
            cfg.set_size = set.bodies.len();
            cfg.bodies = Some(crate::bodies::LearningBodies::of(&set));
            if self.nearest.is_none() {
                cfg.nearest = ExperimentConfig::default_nearest(true);
            }
        }
        if let (Some(k), Some(b)) = (self.graph_neighbours, cfg.bodies.as_mut()) {
            if !b.is_lattice() {
                b.neighbours = Some(k);
            }
        }
        Ok(())
    }

    /// The rule that no flag is accepted and ignored, on the configuration `cfg` these flags
    /// made: a flag that means nothing for the run's learning set is refused, saying why. On
    /// the paper's grid and on a lattice every schedule flag means what it says (a lattice
    /// walks and is visited as the grid is); a body set from a file, a sample or a list has no
    /// axes (`--incremental-order` means nothing) and walks on a graph of neighbours
    /// (`--graph-neighbours`, which means nothing on the grid or a lattice); a body set uses
    /// no grid (`--grid`). (`--set-size` with a body set and `--box2d` off the Biped are
    /// [`check`](Self::check)'s.)
    ///
    /// # Errors
    /// [`Error::Config`] naming the flag, why it means nothing, and to drop it.
    fn check_meaning(&self, cfg: &ExperimentConfig) -> Result<(), Error> {
        let refuse = |message: String| {
            Err(Error::Config {
                origin: "the command line".into(),
                message,
            })
        };
        let learning = cfg.bodies.as_ref();
        if let Some(k) = self.graph_neighbours {
            match learning {
                None => {
                    return refuse(format!(
                        "--graph-neighbours {k} sets the walks' graph of a body set from a file \
                         or a sample (--bodies, --sample); a run on the paper's grid walks on \
                         the grid: drop it"
                    ))
                }
                Some(b) if b.is_lattice() => {
                    return refuse(format!(
                        "--graph-neighbours {k} sets the walks' graph of a body set from a file \
                         or a sample; a lattice walks along its own axes, as the grid does: \
                         drop it"
                    ))
                }
                _ => {}
            }
        }
        if let (Some(_), Some(b)) = (self.incremental_order, learning) {
            let set = match b.source {
                morph::bodies::Source::File { .. } => "a file's bodies",
                morph::bodies::Source::Sample { .. } => "a sample's bodies",
                _ => "a list's bodies",
            };
            if !b.is_lattice() {
                return refuse(format!(
                    "--incremental-order says which axis of the grid or of a lattice varies \
                     fastest; {set} have no axes, and the incremental schedule visits them in \
                     the set's order: drop it (or give the bodies as a --lattice)"
                ));
            }
        }
        if let (Some(g), Some(_)) = (self.grid, learning) {
            return refuse(format!(
                "--grid {g} chooses the start values of the paper's grid; a run learned on a \
                 body set uses no grid (its learning bodies are the set's, and it has no local \
                 or global grid set): drop it"
            ));
        }
        Ok(())
    }

    /// Lay the flags over `cfg`, every field given replacing the configuration's (the body
    /// set aside: [`lay_over`](Self::lay_over) makes it, after the checks).
    fn apply(&self, cfg: &mut ExperimentConfig) {
        if let Some(t) = self.task {
            if t != cfg.task {
                *cfg = ExperimentConfig {
                    set_size: cfg.set_size,
                    ..ExperimentConfig::for_task(t)
                };
            }
        }
        let r = &mut cfg.run;
        set(&mut cfg.set_size, self.set_size);
        set(&mut r.schedule, self.schedule);
        set(&mut r.algo, self.algo);
        set(&mut r.generations, self.generations);
        if self.max_evaluations.is_some() {
            r.max_evaluations = self.max_evaluations;
        }
        set(&mut r.seed, self.seed);
        set(&mut cfg.grid, self.grid);
        set(&mut cfg.network, self.network);
        set(&mut cfg.reset, self.reset);
        set(&mut r.threshold, self.threshold);
        set(&mut r.stop_at_threshold, self.stop_at_threshold);
        if let Some(h) = self.patience {
            r.patience = Patience::Fixed(h);
        }
        set(&mut r.single_stagnation, self.single_stagnation);
        set(&mut r.split, self.split);
        set(&mut r.refresh_after_split, self.refresh_after_split);
        set(&mut r.replace, self.replace);
        set(&mut r.branch_gate, self.branch_gate);
        if self.popsize.is_some() {
            r.popsize = self.popsize;
        }
        set(&mut r.stdev_init, self.stdev_init);
        set(&mut r.incremental_order, self.incremental_order);
        set(&mut r.walk_neighbourhood, self.walk_neighbourhood);
        set(&mut cfg.nearest, self.nearest);
        if cfg.task == registry::BIPED {
            set(&mut cfg.options.biped.box2d, self.box2d);
        }
        cfg.drop_other_tasks_options();
    }

    /// The flags that would change `stored` (for `--resume`, which refuses them), as
    /// `(flag, stored value, given value)`.
    ///
    /// # Errors
    /// Flags that do not combine on a run of `stored`'s task, as [`check`](Self::check) says
    /// for a new run (the same rules, whichever way a run is started).
    pub fn contradictions(
        &self,
        stored: &ExperimentConfig,
    ) -> Result<Vec<(String, String, String)>, Error> {
        self.check(self.task.unwrap_or(stored.task))?;
        let mut changed = stored.clone();
        self.apply(&mut changed);
        let made = self.make_bodies(&mut changed);
        if made.is_ok() {
            self.check_meaning(&changed)?;
            self.check_used_by(ORIGIN, [&changed])?;
        }
        if made.is_err() {
            return Ok(vec![(
                "--bodies/--lattice/--sample".into(),
                "the run's learning set".into(),
                "a body set that cannot be made".into(),
            )]);
        }
        Ok(match (stored.identity(), changed.identity()) {
            (Ok(a), Ok(b)) => runfmt::ConfigDoc(a).diff(&runfmt::ConfigDoc(b)),
            (Err(e), _) | (_, Err(e)) => {
                vec![("config".into(), "(no JSON form)".into(), e.to_string())]
            }
        })
    }

    /// No flag is set.
    pub fn is_empty(&self) -> bool {
        *self == Overrides::default()
    }
}

fn set<T>(slot: &mut T, value: Option<T>) {
    if let Some(v) = value {
        *slot = v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ExperimentConfig, String> {
        ExperimentConfig::from_json(text, None, "test.json").map_err(|e| e.to_string())
    }

    #[test]
    fn a_manifest_config_is_a_valid_config_file() {
        for task in Task::all() {
            let mut cfg = ExperimentConfig::for_task(task);
            cfg.run.patience = Patience::Fixed(5);
            cfg.run.popsize = Some(9);
            cfg.set_size = 25;
            let text = serde_json::to_string_pretty(&cfg).unwrap();
            let back = parse(&text).unwrap();
            assert_eq!(back, cfg, "{task}");
            back.validate().unwrap();
        }
    }

    #[test]
    fn a_configuration_is_written_with_its_own_tasks_options_only() {
        for task in Task::all() {
            let v = serde_json::to_value(ExperimentConfig::for_task(task)).unwrap();
            let keys: Vec<&String> = v["options"].as_object().unwrap().keys().collect();
            assert_eq!(keys, [task.name()], "{task}");
        }
        // The generic selection needs every task's options under the task's name.
        let all = serde_json::to_value(TaskOptions::default()).unwrap();
        for task in Task::all() {
            assert!(
                all.get(task.name()).is_some(),
                "TaskOptions has no `{task}` entry"
            );
        }
    }

    #[test]
    fn other_tasks_options_are_checked_then_dropped() {
        // The layout written before: every task's options, some of them not the defaults.
        let mut old = serde_json::to_value(ExperimentConfig::for_task(registry::WALKER2D)).unwrap();
        let mut all = serde_json::to_value(TaskOptions::default()).unwrap();
        all["ant"]["healthy_reward"] = serde_json::json!(7.0);
        all["walker2d"]["healthy_reward"] = serde_json::json!(2.5);
        old["options"] = all;
        let cfg = parse(&old.to_string()).unwrap();
        assert_eq!(cfg.options.ant, TaskOptions::default().ant);
        assert_eq!(cfg.options.walker2d.healthy_reward, 2.5);
        cfg.validate().unwrap();
        let mut fresh = ExperimentConfig::for_task(registry::WALKER2D);
        fresh.options.walker2d.healthy_reward = 2.5;
        assert_eq!(cfg, fresh);
        assert_eq!(cfg.seedless().unwrap(), fresh.seedless().unwrap());
        // Checked before they are dropped: a typo in another task's entry is still an error.
        old["options"]["ant"]["healthy_rewrd"] = serde_json::json!(1.0);
        let e = parse(&old.to_string()).unwrap_err();
        assert!(
            e.contains("options.ant") && e.contains("healthy_rewrd"),
            "{e}"
        );
        let e = parse(r#"{"task":"ant","options":{"swimmer":{}}}"#).unwrap_err();
        assert!(e.contains("options") && e.contains("swimmer"), "{e}");
    }

    #[test]
    fn fields_left_out_read_as_their_defaults_so_an_added_option_changes_no_identity() {
        let full = ExperimentConfig::for_task(registry::ANT);
        let mut doc = serde_json::to_value(&full).unwrap();
        // As if `single_stagnation` and `healthy_reward` had been added after this was written.
        doc["run"]
            .as_object_mut()
            .unwrap()
            .remove("single_stagnation");
        doc["options"]["ant"]
            .as_object_mut()
            .unwrap()
            .remove("healthy_reward");
        let back = ExperimentConfig::from_value(doc, None, "old").unwrap();
        assert_eq!(back, full);
        assert_eq!(back.identity().unwrap(), full.identity().unwrap());
    }

    #[test]
    fn the_seed_alone_is_left_out_of_the_seedless_form() {
        let a = ExperimentConfig::for_task(registry::CARTPOLE);
        let mut b = a.clone();
        b.run.seed = 9;
        assert_ne!(a.identity().unwrap(), b.identity().unwrap());
        assert_eq!(a.seedless().unwrap(), b.seedless().unwrap());
        assert!(a.seedless().unwrap()["run"].get("seed").is_none());
        b.run.popsize = Some(7);
        assert_ne!(a.seedless().unwrap(), b.seedless().unwrap());
    }

    #[test]
    fn another_tasks_options_set_in_code_or_by_a_flag_are_not_kept() {
        let mut cfg = ExperimentConfig::for_task(registry::CARTPOLE);
        cfg.options.ant.healthy_reward = 3.0;
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("options.ant") && e.contains("own task"), "{e}");
        cfg.drop_other_tasks_options();
        cfg.validate().unwrap();
        let flags = Overrides {
            box2d: Some(registry::Box2dBackend::Debian241),
            ..Overrides::default()
        };
        let mut cartpole = ExperimentConfig::for_task(registry::CARTPOLE);
        flags.apply(&mut cartpole);
        assert_eq!(cartpole, ExperimentConfig::for_task(registry::CARTPOLE));
        let mut biped = ExperimentConfig::for_task(registry::BIPED);
        flags.apply(&mut biped);
        assert_eq!(biped.options.biped.box2d, registry::Box2dBackend::Debian241);
    }

    #[test]
    fn flags_that_mean_nothing_together_or_here_are_refused_for_every_front_end() {
        let box2d = Overrides {
            task: Some(registry::ANT),
            box2d: Some(registry::Box2dBackend::Debian241),
            ..Overrides::default()
        };
        let e = box2d.resolve(None).unwrap_err().to_string();
        assert!(e.contains("a ant run has no Box2D"), "{e}");
        let on_resume = box2d
            .contradictions(&ExperimentConfig::for_task(registry::ANT))
            .unwrap_err()
            .to_string();
        assert!(on_resume.contains("a ant run has no Box2D"), "{on_resume}");
        let biped = Overrides {
            task: Some(registry::BIPED),
            ..box2d.clone()
        };
        assert_eq!(
            biped.resolve(None).unwrap().options.biped.box2d,
            registry::Box2dBackend::Debian241
        );
        let both = Overrides {
            task: Some(registry::CARTPOLE),
            set_size: Some(4),
            bodies: Some(crate::bodies::BodySource {
                space: "paper".into(),
                selection: morph::Selection::List(vec![vec![0.1, 0.5], vec![0.2, 0.5]]),
            }),
            ..Overrides::default()
        };
        let e = both.resolve(None).unwrap_err().to_string();
        assert!(e.contains("both say what the learning set is"), "{e}");
        // Nor is one silently laid over the other on a resumed run, or by hand.
        let stored = ExperimentConfig::for_task(registry::CARTPOLE);
        let e = both.contradictions(&stored).unwrap_err().to_string();
        assert!(e.contains("both say what the learning set is"), "{e}");
        let mut cfg = stored.clone();
        let e = both.lay_over(&mut cfg).unwrap_err().to_string();
        assert!(e.contains("both say what the learning set is"), "{e}");
        assert_eq!(cfg, stored, "a refused overlay changes nothing");
        let one = Overrides {
            set_size: None,
            ..both
        };
        assert_eq!(one.resolve(None).unwrap().set_size, 2);
    }

    #[test]
    fn a_body_sets_graph_is_stated_and_flags_it_ignores_are_refused_on_resume_too() {
        let list = |rows: Vec<Vec<f64>>| crate::bodies::BodySource {
            space: "paper".into(),
            selection: morph::Selection::List(rows),
        };
        let four = vec![
            vec![0.1, 0.5],
            vec![0.2, 0.5],
            vec![0.1, 0.6],
            vec![0.2, 0.6],
        ];
        // A walk's graph (the incremental schedule walks on none).
        let flags = Overrides {
            task: Some(registry::CARTPOLE),
            bodies: Some(list(four.clone())),
            schedule: Some(ScheduleKind::Walk1),
            ..Overrides::default()
        };
        // Stated in the configuration: 2 per parameter unless given.
        let cfg = flags.resolve(None).unwrap();
        assert_eq!(cfg.bodies.as_ref().unwrap().neighbours, Some(4));
        let three = Overrides {
            graph_neighbours: Some(3),
            ..flags.clone()
        };
        let cfg3 = three.resolve(None).unwrap();
        assert_eq!(cfg3.bodies.as_ref().unwrap().neighbours, Some(3));
        // A configuration written before it was stated reads as the degree it walked on.
        let mut old = cfg.identity().unwrap();
        old["bodies"].as_object_mut().unwrap().remove("neighbours");
        let back = ExperimentConfig::from_value(old, None, "old").unwrap();
        assert_eq!(back, cfg);
        // On a resumed run the stored body set decides what a flag means.
        let grid = ExperimentConfig::for_task(registry::CARTPOLE);
        let k = Overrides {
            graph_neighbours: Some(3),
            ..Overrides::default()
        };
        let e = k.contradictions(&grid).unwrap_err().to_string();
        assert!(e.contains("walks on the grid"), "{e}");
        assert_eq!(
            k.contradictions(&cfg).unwrap(),
            [(
                "bodies.neighbours".to_string(),
                "4".to_string(),
                "3".to_string()
            )]
        );
        let order = Overrides {
            incremental_order: Some(IncrementalOrder::Param1Fastest),
            ..Overrides::default()
        };
        let e = order.contradictions(&cfg).unwrap_err().to_string();
        assert!(e.contains("a list's bodies have no axes"), "{e}");
        let mut refused = cfg.clone();
        assert!(order.lay_over(&mut refused).is_err());
        assert_eq!(refused, cfg, "a refused overlay changes nothing");
        // The nearest-body rule: span on a body set, named in its configuration, and read as
        // span from one written before it was named; physical on the grid; another reading on
        // a body set is refused, here as from a file.
        assert_eq!(cfg.nearest, crate::NearestMetric::Span);
        assert!(cfg.identity().unwrap().get("nearest").is_none());
        let mut chosen = grid.clone();
        chosen.nearest = crate::NearestMetric::Span;
        assert_eq!(chosen.identity().unwrap()["nearest"], "span");
        let back = ExperimentConfig::from_value(chosen.identity().unwrap(), None, "x").unwrap();
        assert_eq!(back, chosen);
        let mut old = cfg.identity().unwrap();
        old.as_object_mut().unwrap().remove("nearest");
        assert_eq!(ExperimentConfig::from_value(old, None, "old").unwrap(), cfg);
        let mut old = grid.identity().unwrap();
        old.as_object_mut().unwrap().remove("nearest");
        let back = ExperimentConfig::from_value(old, None, "old").unwrap();
        assert_eq!(back.nearest, crate::NearestMetric::Physical);
        let physical = Overrides {
            nearest: Some(crate::NearestMetric::Physical),
            ..flags.clone()
        };
        let e = physical.resolve(None).unwrap_err().to_string();
        assert!(
            e.contains("--nearest physical") && e.contains("give span"),
            "{e}"
        );
        // A configuration that gives a lattice neighbours is refused.
        let mut lattice = Overrides {
            task: Some(registry::CARTPOLE),
            bodies: Some(crate::bodies::BodySource {
                space: "paper".into(),
                selection: "lattice:0.1:0.1:2,0.5:0.1:2".parse().unwrap(),
            }),
            ..Overrides::default()
        }
        .resolve(None)
        .unwrap();
        assert_eq!(lattice.bodies.as_ref().unwrap().neighbours, None);
        lattice.bodies.as_mut().unwrap().neighbours = Some(2);
        let e = lattice.validate().unwrap_err().to_string();
        assert!(e.contains("walks on its own axes"), "{e}");
    }

    #[test]
    fn unknown_keys_are_refused_at_every_level_with_their_path() {
        for (text, path) in [
            (r#"{"task":"cartpole","run":{"generation":7}}"#, "run"),
            (
                r#"{"task":"ant","options":{"ant":{"spec":{"torso_zz":1}}}}"#,
                "options.ant.spec",
            ),
            (r#"{"task":"cartpole","sett_size":16}"#, "sett_size"),
            (
                r#"{"task":"biped","options":{"biped":{"hip":"gym"}}}"#,
                "options.biped",
            ),
        ] {
            let e = parse(text).unwrap_err();
            assert!(e.contains(path) && e.contains("test.json"), "{text}: {e}");
        }
    }

    #[test]
    fn fields_left_out_take_the_tasks_defaults_and_enums_switch_variant() {
        let cfg = parse(r#"{"task":"ant","run":{"patience":{"fixed":5},"seed":3}}"#).unwrap();
        assert_eq!(cfg.run.patience, Patience::Fixed(5));
        assert_eq!(cfg.run.seed, 3);
        assert_eq!(cfg.run.threshold, 1800.0);
        assert_eq!(cfg.run.stdev_init, 0.01);
        let e = parse(r#"{"task":"ant","run":{"patience":{"fixd":5}}}"#).unwrap_err();
        assert!(e.contains("run.patience"), "{e}");
    }

    #[test]
    fn the_task_of_the_file_and_of_the_flag_must_agree() {
        let e = ExperimentConfig::from_json(r#"{"task":"ant"}"#, Some(registry::BIPED), "f")
            .unwrap_err();
        assert!(e.to_string().contains("--task is biped"), "{e}");
        assert!(ExperimentConfig::from_json("{}", Some(registry::ANT), "f").is_ok());
        assert!(ExperimentConfig::from_json("{}", None, "f").is_err());
        assert!(ExperimentConfig::from_json("[1]", None, "f").is_err());
    }

    #[test]
    fn non_finite_numbers_are_refused_before_anything_runs() {
        let base = ExperimentConfig::for_task(registry::CARTPOLE);
        let bad = [
            Overrides {
                threshold: Some(f64::INFINITY),
                ..Overrides::default()
            },
            Overrides {
                stdev_init: Some(1e308),
                ..Overrides::default()
            },
            Overrides {
                stdev_init: Some(f64::NAN),
                ..Overrides::default()
            },
            Overrides {
                set_size: Some(15),
                ..Overrides::default()
            },
            Overrides {
                generations: Some(0),
                ..Overrides::default()
            },
        ];
        for o in bad {
            let mut cfg = base.clone();
            o.apply(&mut cfg);
            assert!(cfg.validate().is_err(), "{o:?}");
        }
        let mut cfg = ExperimentConfig::for_task(registry::ANT);
        cfg.options.ant.healthy_reward = f64::NAN;
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("healthy_reward"), "{e}");
        let mut cfg = ExperimentConfig::for_task(registry::WALKER2D);
        cfg.options.walker2d.healthy_z_range = [2.0, 1.0];
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("healthy_z_range"), "{e}");
        let mut cfg = ExperimentConfig::for_task(registry::HOPPER);
        cfg.options.hopper.healthy_angle_range = [0.2, -0.2];
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("options.hopper.healthy_angle_range"), "{e}");
        let mut cfg = ExperimentConfig::for_task(registry::HOPPER);
        cfg.options.hopper.healthy_z_range = [0.7, f64::INFINITY];
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("options.hopper.healthy_z_range"), "{e}");
        // The Hopper defaults (gym's unbounded z as f64::MAX) validate and round-trip.
        let cfg = ExperimentConfig::for_task(registry::HOPPER);
        cfg.validate().unwrap();
        let back: ExperimentConfig =
            serde_json::from_str(&serde_json::to_string(&cfg).unwrap()).unwrap();
        assert_eq!(back.options.hopper, cfg.options.hopper);
    }

    #[test]
    fn resume_contradictions_name_the_changed_fields() {
        let stored = ExperimentConfig::for_task(registry::WALKER2D);
        let same = Overrides {
            task: Some(registry::WALKER2D),
            seed: Some(stored.run.seed),
            ..Overrides::default()
        };
        assert!(same.contradictions(&stored).unwrap().is_empty());
        let other = Overrides {
            generations: Some(99),
            seed: Some(8),
            ..Overrides::default()
        };
        let diff = other.contradictions(&stored).unwrap();
        let keys: Vec<&str> = diff.iter().map(|d| d.0.as_str()).collect();
        assert_eq!(keys, ["run.generations", "run.seed"]);
        let task = Overrides {
            task: Some(registry::ANT),
            ..Overrides::default()
        };
        assert!(task
            .contradictions(&stored)
            .unwrap()
            .iter()
            .any(|d| d.0 == "task"));
    }
}
