//! `manifest.json`: what a run is (its whole resolved configuration), what produced it, and
//! where it stands.

use std::path::Path;

use morph::GridSpec;
use registry::Task;
use registry::{Algo, ScheduleKind};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::{json, paths, Error};

/// Where a run stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Evolving (or interrupted: the checkpoint says how far it got).
    Running,
    /// Finished: the ensemble in `clusters.json` is final.
    Done,
    /// Stopped on an error it cannot get past by itself (see [`Manifest::failure`]).
    Failed,
}

impl Status {
    /// Name in files.
    pub fn name(self) -> &'static str {
        match self {
            Status::Running => "running",
            Status::Done => "done",
            Status::Failed => "failed",
        }
    }
}

/// Versions of everything that produced a run.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Versions {
    /// The generalist package.
    pub generalist: String,
    /// `git describe` of the build.
    pub git: String,
    /// The compiler.
    pub rustc: String,
    /// Cargo profile.
    pub profile: String,
    /// Linked MuJoCo.
    pub mujoco: String,
    /// Box2D builds available.
    pub box2d: String,
}

/// The run's totals, present when it is done.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// Clusters (controllers) in the ensemble.
    pub clusters: usize,
    /// Generations run.
    pub generations: usize,
    /// Episodes run.
    pub evaluations: u64,
    /// Wall time of the evolution (all invocations).
    pub wall_s: f64,
    /// Mean reward of the first cluster's controller on the cells it owns.
    #[serde(with = "crate::float")]
    pub generalist_mean: f64,
    /// Episodes cut short by an unstable simulation (each scored −∞).
    pub unstable_episodes: u64,
    /// Environment steps run (all episodes).
    pub env_steps: u64,
    /// Why the run ended and the budget it left (absent in manifests written before it was
    /// recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop: Option<RunStop>,
}

/// Why a finished run ended: its last cluster's reason (clusters run one after another, so
/// the last one ends the run).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// The last cluster's generalist reached the threshold.
    Threshold,
    /// The last cluster's patience ran out and no morphology was an outlier.
    NoOutliers,
    /// The generation budget ran out.
    GenerationBudget,
    /// The episode budget ran out.
    EpisodeBudget,
}

impl EndReason {
    /// Name in files.
    pub fn name(self) -> &'static str {
        match self {
            EndReason::Threshold => "threshold",
            EndReason::NoOutliers => "no_outliers",
            EndReason::GenerationBudget => "generation_budget",
            EndReason::EpisodeBudget => "episode_budget",
        }
    }
}

/// [`Summary::stop`]: why the run ended, on which cluster, and what budget it left unused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunStop {
    /// Why.
    pub reason: EndReason,
    /// The cluster that ended the run (0-based).
    pub cluster: usize,
    /// That cluster's branching patience in generations.
    pub patience: usize,
    /// The generation budget.
    pub generation_budget: usize,
    /// Generations of it left unused.
    pub generations_left: usize,
    /// The episode budget (absent without one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub episode_budget: Option<u64>,
    /// Episodes of it left unused (absent without an episode budget).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub episodes_left: Option<u64>,
}

impl RunStop {
    /// One line for people: why, on which cluster, and the budget left unused.
    pub fn describe(&self) -> String {
        let c = self.cluster;
        let why = match self.reason {
            EndReason::Threshold => format!("cluster {c} reached the threshold"),
            EndReason::NoOutliers => format!(
                "cluster {c} stagnated for its patience ({} generation{}) with no outlier left \
                 to branch",
                self.patience,
                if self.patience == 1 { "" } else { "s" }
            ),
            EndReason::GenerationBudget => "the generation budget ran out".to_string(),
            EndReason::EpisodeBudget => "the episode budget ran out".to_string(),
        };
        let mut left = format!(
            "{} of {} generations unused",
            self.generations_left, self.generation_budget
        );
        if let (Some(e), Some(m)) = (self.episodes_left, self.episode_budget) {
            left.push_str(&format!(", {e} of {m} episodes unused"));
        }
        format!("{why}; {left}")
    }
}

/// [`Manifest::interrupted`]: a run stopped by a signal, checkpointed and resumable.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Interruption {
    /// The signal's name (`SIGTERM`, `SIGINT`, `SIGHUP`, `SIGUSR2`), or `request` when the
    /// stop was asked for without one (a library caller, `--stop-after`).
    pub signal: String,
    /// Generations done when it stopped.
    pub generation: usize,
}

/// Why a run failed.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Failure {
    /// The error, as the user saw it.
    pub message: String,
    /// Generations completed when it happened.
    pub generation: usize,
}

/// `manifest.json`, generic over the configuration type: the `experiment` crate writes and
/// reads its typed configuration; readers that only compare configurations (the report)
/// read it as a [`ConfigDoc`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest<C> {
    /// Format version ([`crate::FORMAT`]).
    pub format: u32,
    /// Where the run stands.
    pub status: Status,
    /// The task.
    pub task: Task,
    /// The algorithm.
    pub algo: Algo,
    /// The schedule (meaningful for the generalist algorithm only).
    pub schedule: ScheduleKind,
    /// Learning-set size.
    pub set_size: usize,
    /// Master seed.
    pub seed: u64,
    /// Generation budget.
    pub generations: usize,
    /// Reward at which a cluster stops.
    pub threshold: f64,
    /// The grid the cells index.
    pub grid: GridSpec,
    /// The rule by which the ensemble's `nearest` score picks a body's nearest learning body
    /// (`physical`, `grid` or `span`: the configuration's `nearest`, or its learning set's
    /// default when the configuration leaves it out). Written by every run since the rule was
    /// named; absent in older manifests.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nearest: Option<String>,
    /// The whole resolved configuration: a valid `--config` file.
    pub config: C,
    /// SHA-256 of the configuration's canonical JSON ([`crate::config_hash`]).
    pub config_hash: String,
    /// What produced the run.
    pub versions: Versions,
    /// Present when done.
    #[serde(default)]
    pub summary: Option<Summary>,
    /// Present when failed.
    #[serde(default)]
    pub failure: Option<Failure>,
    /// Present while a run stopped by a signal waits to be resumed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interrupted: Option<Interruption>,
}

/// A configuration read as a JSON document: enough to hash, compare and list differences,
/// for readers that do not run it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ConfigDoc(pub serde_json::Value);

impl ConfigDoc {
    /// [`crate::config_hash`] of the document as it stands (not normalised: two layouts of
    /// one configuration hash differently; compare configurations through their typed form).
    pub fn hash(&self) -> String {
        crate::config_hash_value(&self.0)
    }

    /// The leaves where `self` and `other` differ, as `(key.path, self's value, other's)`,
    /// sorted by path.
    pub fn diff(&self, other: &ConfigDoc) -> Vec<(String, String, String)> {
        fn walk(
            at: &str,
            a: Option<&serde_json::Value>,
            b: Option<&serde_json::Value>,
            out: &mut Vec<(String, String, String)>,
        ) {
            use serde_json::Value::Object;
            match (a, b) {
                (Some(Object(x)), Some(Object(y))) => {
                    let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                    keys.sort();
                    keys.dedup();
                    for k in keys {
                        let path = if at.is_empty() {
                            k.clone()
                        } else {
                            format!("{at}.{k}")
                        };
                        walk(&path, x.get(k), y.get(k), out);
                    }
                }
                (x, y) if x != y => {
                    let show = |v: Option<&serde_json::Value>| {
                        v.map_or_else(|| "(absent)".to_string(), |v| v.to_string())
                    };
                    out.push((at.to_string(), show(x), show(y)));
                }
                _ => {}
            }
        }
        let mut out = Vec::new();
        walk("", Some(&self.0), Some(&other.0), &mut out);
        out
    }
}

impl<C: Serialize + DeserializeOwned> Manifest<C> {
    /// Read `RUN/manifest.json`.
    ///
    /// The stored `config_hash` is checked against the configuration as it is written in the
    /// file, before it is read as a `C`: a configuration written in an older layout (every
    /// task's options, a field since given a default) still matches its hash, and `C` decides
    /// how to read it.
    ///
    /// # Errors
    /// [`Error::Missing`] when `run` is not a run directory, [`Error::Version`] for another
    /// format, [`Error::Malformed`] naming the key, [`Error::Invalid`] when the stored hash
    /// does not match the configuration or the run directory holds a symbolic link
    /// ([`paths::refuse_links`]).
    pub fn read(run: &Path) -> Result<Self, Error> {
        let path = run.join(paths::MANIFEST);
        let m: Manifest<ConfigDoc> = json::read(&path, "not a run directory")?;
        // No file of the run is read through a symbolic link (every reader of a run reads its
        // manifest first).
        paths::refuse_links(run)?;
        if m.config.hash() != m.config_hash {
            return Err(Error::invalid(
                &path,
                "config_hash does not match the stored configuration (the file was edited)",
            ));
        }
        m.check_summary_fields(&path)?;
        m.map_config(|doc| {
            serde_path_to_error::deserialize(doc.0).map_err(|e| {
                let at = e.path().to_string();
                let inner = e.into_inner();
                if at.is_empty() || at == "." {
                    Error::malformed(&path, format!("at `config`: {inner}"))
                } else {
                    Error::malformed(&path, format!("at `config.{at}`: {inner}"))
                }
            })
        })
    }

    /// The same manifest with its configuration turned into another type by `f`.
    ///
    /// # Errors
    /// `f`'s.
    pub fn map_config<D, E>(self, f: impl FnOnce(C) -> Result<D, E>) -> Result<Manifest<D>, E> {
        Ok(Manifest {
            format: self.format,
            status: self.status,
            task: self.task,
            algo: self.algo,
            schedule: self.schedule,
            set_size: self.set_size,
            seed: self.seed,
            generations: self.generations,
            threshold: self.threshold,
            grid: self.grid,
            nearest: self.nearest,
            config: f(self.config)?,
            config_hash: self.config_hash,
            versions: self.versions,
            summary: self.summary,
            failure: self.failure,
            interrupted: self.interrupted,
        })
    }

    /// The manifest's top-level fields repeat parts of its configuration: each must agree
    /// with it (an edited `"task"` would otherwise make a CartPole run read as an Ant run).
    fn check_summary_fields(&self, path: &Path) -> Result<(), Error> {
        let doc = serde_json::to_value(&self.config)
            .map_err(|e| Error::invalid(path, format!("config: {e}")))?;
        let at = |p: &str| p.split('.').try_fold(&doc, |v, k| v.get(k));
        let text = |v: &serde_json::Value| match v {
            serde_json::Value::String(s) => s.clone(),
            v => v.to_string(),
        };
        let mut wrong = Vec::new();
        let mut same = |field: &str, key: &str, top: serde_json::Value| {
            if let Some(inner) = at(key) {
                let equal = match (inner.as_f64(), top.as_f64()) {
                    (Some(a), Some(b)) => a == b || (a.is_nan() && b.is_nan()),
                    _ => *inner == top,
                };
                if !equal {
                    wrong.push(format!(
                        "`{field}` is {} but `config.{key}` is {}",
                        text(&top),
                        text(inner)
                    ));
                }
            }
        };
        let j = |v: serde_json::Result<serde_json::Value>| v.unwrap_or(serde_json::Value::Null);
        same("task", "task", j(serde_json::to_value(self.task)));
        same("algo", "run.algo", j(serde_json::to_value(self.algo)));
        same(
            "set_size",
            "set_size",
            serde_json::Value::from(self.set_size),
        );
        same("seed", "run.seed", serde_json::Value::from(self.seed));
        if let Some(n) = &self.nearest {
            same("nearest", "nearest", serde_json::Value::from(n.as_str()));
        }
        same(
            "generations",
            "run.generations",
            serde_json::Value::from(self.generations),
        );
        if self.algo == Algo::Generalist {
            same(
                "schedule",
                "run.schedule",
                j(serde_json::to_value(self.schedule)),
            );
        }
        if self.grid.task != self.task {
            wrong.push(format!(
                "`grid.task` is {} but `task` is {}",
                self.grid.task, self.task
            ));
        }
        if wrong.is_empty() {
            Ok(())
        } else {
            Err(Error::invalid(
                path,
                format!(
                    "disagrees with its own configuration ({}): the file was edited",
                    wrong.join("; ")
                ),
            ))
        }
    }

    /// Write `RUN/manifest.json` atomically.
    ///
    /// # Errors
    /// [`Error::Io`] when the write fails.
    pub fn write(&self, run: &Path) -> Result<(), Error> {
        json::write(&run.join(paths::MANIFEST), self)
    }

    /// Set [`Manifest::config_hash`] from [`Manifest::config`].
    ///
    /// # Errors
    /// [`Error::Invalid`] when the configuration cannot be represented in JSON.
    pub fn rehash(&mut self) -> Result<(), Error> {
        self.config_hash = crate::config_hash(&self.config)
            .map_err(|e| Error::invalid(paths::MANIFEST, format!("config: {e}")))?;
        Ok(())
    }
}
