//! The resolved configuration of an experiment, validated once, saved whole as the manifest's
//! `config` (which is always a valid `--config` file).
//!
//! A configuration file is read strictly: every key at every level must be one of the fields
//! below (a typo is an error naming its full key path), fields left out take the task's
//! defaults, and the result is validated. [`Overrides`] are the command-line flags laid over a
//! file or the task defaults.

use std::path::Path;

use evo::{
    Algo, IncrementalOrder, Patience, RunConfig, ScheduleKind, SplitRule, WalkNeighbourhood,
};
use morph::GridSpec;
use registry::{GridPreset, Task};
use serde::{Deserialize, Serialize};
use tasks::{Mlp, NetworkVariant, TaskOptions};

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
    pub fn reset_for(self, seed: u64, (i, j): (usize, usize)) -> tasks::Reset {
        match self {
            ResetPolicy::Reference => tasks::Reset::Reference,
            ResetPolicy::Seeded => {
                tasks::Reset::Seeded(evo::split_seed(seed, ((i as u64) << 32) | j as u64))
            }
        }
    }
}

/// Everything a run needs; saved whole as the manifest's `config`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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
    /// Task fidelity switches.
    pub options: TaskOptions,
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
        }
    }

    /// The grid.
    pub fn grid_spec(&self) -> GridSpec {
        GridSpec::new(self.task, self.grid)
    }

    /// The learning set's grid cells, in grid order.
    ///
    /// # Errors
    /// A set size that is not a square of 1..=18.
    pub fn learning_cells(&self) -> Result<Vec<(usize, usize)>, morph::Error> {
        Ok(self
            .grid_spec()
            .learning(self.set_size)?
            .iter()
            .map(|p| (p.i, p.j))
            .collect())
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
        let text = std::fs::read_to_string(path).map_err(|e| Error::Config {
            origin: shown.clone(),
            message: format!("cannot be read: {e}"),
        })?;
        Self::from_json(&text, task, &shown)
    }

    /// [`from_file`](Self::from_file) on JSON text; `source` names it in errors.
    ///
    /// # Errors
    /// [`Error::Config`] naming `source` and the key path of the first problem.
    pub fn from_json(text: &str, task: Option<Task>, source: &str) -> Result<Self, Error> {
        let err = |message: String| Error::Config {
            origin: source.to_string(),
            message,
        };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| err(format!("is not valid JSON: {e}")))?;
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
        let mut base = serde_json::to_value(Self::for_task(task))
            .map_err(|e| err(format!("internal: {e}")))?;
        merge(&mut base, value);
        serde_path_to_error::deserialize(base).map_err(|e| {
            let at = e.path().to_string();
            err(format!("at `{at}`: {}", e.into_inner()))
        })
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
        GridSpec::side(self.set_size).map_err(|e| err(e.to_string()))?;
        let b = self.options.biped.box2d;
        if self.task == registry::BIPED && !b.is_available() {
            return Err(err(format!(
                "options.biped.box2d is `{}`, which this build does not have (its sources were \
                 missing when it was built: run `cargo xtask deps` and rebuild), or choose `{}`",
                b.name(),
                box2d::Backend::available()[0].name()
            )));
        }
        if self.n_step == 0 || self.n_step > 10_000_000 {
            return Err(err(format!(
                "n_step must be in 1..=10000000, not {}",
                self.n_step
            )));
        }
        self.run.validate().map_err(|e| err(e.to_string()))?;
        if !self.run.threshold.is_finite() {
            return Err(err(format!(
                "run.threshold must be a finite reward, not {}; to run the whole budget \
                 without stopping at it, use --no-threshold-stop (run.stop_at_threshold = false)",
                self.run.threshold
            )));
        }
        let o = &self.options;
        let ranges = [
            ("options.ant.healthy_z_range", o.ant.healthy_z_range),
            (
                "options.walker2d.healthy_z_range",
                o.walker2d.healthy_z_range,
            ),
            (
                "options.walker2d.healthy_angle_range",
                o.walker2d.healthy_angle_range,
            ),
            ("options.hopper.healthy_z_range", o.hopper.healthy_z_range),
            (
                "options.hopper.healthy_angle_range",
                o.hopper.healthy_angle_range,
            ),
            (
                "options.hopper.healthy_state_range",
                o.hopper.healthy_state_range,
            ),
        ];
        for (name, [lo, hi]) in ranges {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(err(format!(
                    "{name} must be two finite numbers [lo, hi] with lo < hi, not [{lo}, {hi}]"
                )));
            }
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
    /// `--popsize`.
    pub popsize: Option<usize>,
    /// `--stdev-init`.
    pub stdev_init: Option<f64>,
    /// `--incremental-order`.
    pub incremental_order: Option<IncrementalOrder>,
    /// `--walk-neighbourhood`.
    pub walk_neighbourhood: Option<WalkNeighbourhood>,
    /// `--box2d` (the biped's physics).
    pub box2d: Option<box2d::Backend>,
}

impl Overrides {
    /// The configuration for a new run: `file` (read strictly) or the task's defaults, with
    /// these flags laid over it, validated.
    ///
    /// # Errors
    /// [`Error::Config`] for a missing task, a bad file or an invalid result.
    pub fn resolve(&self, file: Option<&Path>) -> Result<ExperimentConfig, Error> {
        let mut cfg = match file {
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
        };
        self.apply(&mut cfg);
        cfg.validate()?;
        Ok(cfg)
    }

    /// Lay the flags over `cfg`.
    pub fn apply(&self, cfg: &mut ExperimentConfig) {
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
        if self.popsize.is_some() {
            r.popsize = self.popsize;
        }
        set(&mut r.stdev_init, self.stdev_init);
        set(&mut r.incremental_order, self.incremental_order);
        set(&mut r.walk_neighbourhood, self.walk_neighbourhood);
        set(&mut cfg.options.biped.box2d, self.box2d);
    }

    /// The flags that would change `stored` (for `--resume`, which refuses them), as
    /// `(flag, stored value, given value)`.
    pub fn contradictions(&self, stored: &ExperimentConfig) -> Vec<(String, String, String)> {
        let mut changed = stored.clone();
        self.apply(&mut changed);
        let a = runfmt::ConfigDoc(serde_json::to_value(stored).unwrap_or_default());
        let b = runfmt::ConfigDoc(serde_json::to_value(&changed).unwrap_or_default());
        a.diff(&b)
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
        let mut cfg = base.clone();
        cfg.options.ant.healthy_reward = f64::NAN;
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("healthy_reward"), "{e}");
        let mut cfg = base.clone();
        cfg.options.walker2d.healthy_z_range = [2.0, 1.0];
        assert!(cfg.validate().is_err());
        let mut cfg = base.clone();
        cfg.options.hopper.healthy_angle_range = [0.2, -0.2];
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("options.hopper.healthy_angle_range"), "{e}");
        let mut cfg = base;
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
        assert!(same.contradictions(&stored).is_empty());
        let other = Overrides {
            generations: Some(99),
            seed: Some(8),
            ..Overrides::default()
        };
        let diff = other.contradictions(&stored);
        let keys: Vec<&str> = diff.iter().map(|d| d.0.as_str()).collect();
        assert_eq!(keys, ["run.generations", "run.seed"]);
        let task = Overrides {
            task: Some(registry::ANT),
            ..Overrides::default()
        };
        assert!(task.contradictions(&stored).iter().any(|d| d.0 == "task"));
    }
}
