//! The resolved configuration of an experiment, as saved in the manifest.
use anyhow::{bail, Context, Result};
use evo::{Algo, Patience, RunConfig, ScheduleKind, SplitRule};
use morph::{GridPreset, GridSpec, Task};
use serde::{Deserialize, Serialize};
use tasks::{Mlp, NetworkVariant, TaskOptions};

use crate::args::EvolveArgs;

/// How episodes start during evolution.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ResetMode {
    /// Every episode from gym's seed-0 start, as the authors' code.
    #[default]
    Reference,
    /// A start drawn from gym's reset distribution with a seed fixed per morphology
    /// (derived from the run seed and the grid cell), so fitness stays deterministic.
    Seeded,
}

/// Everything a run needs; saved whole as the manifest's `config`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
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
    pub reset: ResetMode,
    /// The reference's `nStep`: an episode lasts at most `n_step + 1` steps.
    pub n_step: usize,
    /// Optimiser and branching settings.
    pub run: RunConfig,
    /// Task fidelity switches.
    pub options: TaskOptions,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        Self::for_task(Task::CartPole)
    }
}

impl ExperimentConfig {
    /// The paper's settings for `task`, learning set 16.
    pub fn for_task(task: Task) -> Self {
        ExperimentConfig {
            task,
            set_size: 16,
            grid: GridPreset::Reference,
            network: NetworkVariant::Reference,
            reset: ResetMode::Reference,
            n_step: task.n_step(),
            run: RunConfig {
                threshold: task.threshold(),
                stdev_init: task.stdev_init(),
                ..RunConfig::default()
            },
            options: TaskOptions::default(),
        }
    }

    /// The grid.
    pub fn grid_spec(&self) -> GridSpec {
        GridSpec::new(self.task, self.grid)
    }

    /// The controller network.
    pub fn mlp(&self) -> Mlp {
        Mlp::new(self.task.network(), self.network)
    }

    /// Steps per episode at most.
    pub fn max_steps(&self) -> usize {
        self.n_step + 1
    }

    /// Build from `evolve` flags (and the `--config` file they name).
    ///
    /// # Errors
    /// Unknown names, a missing task, or a malformed config file.
    pub fn from_args(a: &EvolveArgs) -> Result<Self> {
        let mut cfg = match &a.config {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("cannot read config file {}", path.display()))?;
                let value: serde_json::Value = serde_json::from_str(&text)
                    .with_context(|| format!("config file {} is not valid JSON", path.display()))?;
                // Start from the task's paper settings, then apply the file.
                let flag: Option<Task> = a.task.as_deref().map(str::parse).transpose()?;
                let task: Task = match (value.get("task"), flag) {
                    (Some(t), flag) => {
                        let t: Task = serde_json::from_value(t.clone())
                            .with_context(|| format!("{}: bad \"task\"", path.display()))?;
                        if let Some(f) = flag.filter(|&f| f != t) {
                            bail!(
                                "--task {f} contradicts \"task\": \"{t}\" in {}",
                                path.display()
                            );
                        }
                        t
                    }
                    (None, Some(f)) => f,
                    (None, None) => {
                        bail!("{}: no \"task\" given (and no --task)", path.display())
                    }
                };
                let mut base = serde_json::to_value(Self::for_task(task))?;
                merge(&mut base, value);
                serde_json::from_value(base)
                    .with_context(|| format!("config file {} does not fit", path.display()))?
            }
            None => {
                let Some(task) = &a.task else {
                    bail!(
                        "no task given: use --task cartpole|biped|ant|walker2d (or --config FILE)"
                    )
                };
                Self::for_task(task.parse()?)
            }
        };
        if let Some(n) = a.set_size {
            cfg.set_size = n;
        }
        if let Some(s) = &a.schedule {
            cfg.run.schedule = s.parse::<ScheduleKind>().map_err(anyhow::Error::msg)?;
        }
        if let Some(s) = &a.algo {
            cfg.run.algo = s.parse::<Algo>().map_err(anyhow::Error::msg)?;
        }
        if let Some(g) = a.generations {
            cfg.run.generations = g;
        }
        if let Some(s) = a.seed {
            cfg.run.seed = s;
        }
        if let Some(g) = &a.grid {
            cfg.grid = g.parse()?;
        }
        if let Some(n) = &a.network {
            cfg.network = n.parse().map_err(anyhow::Error::msg)?;
        }
        if let Some(r) = &a.reset {
            cfg.reset = match r.as_str() {
                "reference" => ResetMode::Reference,
                "seeded" => ResetMode::Seeded,
                _ => bail!("unknown reset `{r}`: expected reference or seeded"),
            };
        }
        if let Some(t) = a.threshold {
            cfg.run.threshold = t;
        }
        if let Some(h) = a.patience {
            cfg.run.patience = Patience::Fixed(h);
        }
        if let Some(s) = &a.split {
            cfg.run.split = match s.as_str() {
                "strict" => SplitRule::Strict,
                "nonstrict" | "non-strict" => SplitRule::NonStrict,
                _ => bail!("unknown split rule `{s}`: expected strict or nonstrict"),
            };
        }
        if a.refresh_after_split {
            cfg.run.refresh_after_split = true;
        }
        if let Some(p) = a.popsize {
            cfg.run.popsize = Some(p);
        }
        if let Some(s) = a.stdev_init {
            cfg.run.stdev_init = s;
        }
        cfg.validate()?;
        Ok(cfg)
    }

    /// Check what the optimiser cannot check itself.
    ///
    /// # Errors
    /// A set size that is not a square, a zero budget, a non-positive σ.
    pub fn validate(&self) -> Result<()> {
        GridSpec::side(self.set_size)?;
        if self.run.generations == 0 {
            bail!("the generation budget is 0: give --generations 1 or more");
        }
        if !(self.run.stdev_init.is_finite() && self.run.stdev_init > 0.0) {
            bail!(
                "stdev_init must be a positive number, not {}",
                self.run.stdev_init
            );
        }
        if self.run.threshold.is_nan() {
            bail!("the threshold is not a number");
        }
        if self.n_step == 0 {
            bail!("n_step must be at least 1");
        }
        Ok(())
    }
}

/// Overlay `patch` onto `base` (objects merged key by key, everything else replaced).
fn merge(base: &mut serde_json::Value, patch: serde_json::Value) {
    match (base, patch) {
        (serde_json::Value::Object(b), serde_json::Value::Object(p)) => {
            for (k, v) in p {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, p) => *b = p,
    }
}
