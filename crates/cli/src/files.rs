//! The run directory's files (see `docs/run-format.md`), written atomically.
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use morph::{GridSpec, Task};
use serde::{Deserialize, Serialize};
use tasks::{Mlp, NetworkVariant};

use crate::config::ExperimentConfig;

/// Version of the run-directory format.
pub const FORMAT: u32 = 1;

/// Write `bytes` to `path` through a temporary file in the same directory and a rename, so a
/// reader never sees a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    {
        let mut f =
            fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        f.write_all(bytes)
            .with_context(|| format!("cannot write {}", tmp.display()))?;
        f.sync_all().ok();
    }
    fs::rename(&tmp, path).with_context(|| format!("cannot move {} into place", path.display()))
}

/// Write `value` as pretty JSON, atomically.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// Read and parse a JSON file, naming the file in errors.
pub fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let text =
        fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{} is malformed", path.display()))
}

/// Versions of everything that produced a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Versions {
    /// This package.
    pub generalist: String,
    /// `git describe` of the build.
    pub git: String,
    /// The compiler.
    pub rustc: String,
    /// Cargo profile.
    pub profile: String,
    /// Linked MuJoCo.
    pub mujoco: String,
    /// Linked Box2D.
    pub box2d: String,
}

impl Versions {
    /// This build's versions.
    pub fn current() -> Self {
        use generalist::build_info as b;
        let sims = tasks::simulator_versions();
        Versions {
            generalist: b::VERSION.into(),
            git: b::GIT.into(),
            rustc: b::RUSTC.into(),
            profile: b::PROFILE.into(),
            mujoco: sims.mujoco,
            box2d: sims.box2d,
        }
    }
}

/// The run's summary, filled in when it is done.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Clusters (controllers) in the ensemble.
    pub clusters: usize,
    /// Generations run.
    pub generations: usize,
    /// Episodes run.
    pub evaluations: u64,
    /// Wall time of the evolution.
    pub wall_s: f64,
    /// Mean reward of the first cluster's controller on the morphologies it owns.
    pub generalist_mean: f64,
    /// Episodes cut short by an unstable simulation.
    pub unstable_episodes: u64,
    /// Environment steps run (all episodes).
    #[serde(default)]
    pub env_steps: u64,
}

/// `manifest.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Format version.
    pub format: u32,
    /// `running` or `done`.
    pub status: String,
    /// Task.
    pub task: Task,
    /// Algorithm name.
    pub algo: String,
    /// Schedule name.
    pub schedule: String,
    /// Learning-set size.
    pub set_size: usize,
    /// Master seed.
    pub seed: u64,
    /// Stop / handled-well reward.
    pub threshold: f64,
    /// The grid.
    pub grid: GridSpec,
    /// The whole configuration.
    pub config: ExperimentConfig,
    /// Versions.
    pub versions: Versions,
    /// Present when done.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub summary: Option<Summary>,
}

impl Manifest {
    /// A manifest for a starting run.
    pub fn new(config: &ExperimentConfig) -> Self {
        Manifest {
            format: FORMAT,
            status: "running".into(),
            task: config.task,
            algo: config.run.algo.name().into(),
            schedule: config.run.schedule.name().into(),
            set_size: config.set_size,
            seed: config.run.seed,
            threshold: config.run.threshold,
            grid: config.grid_spec(),
            config: config.clone(),
            versions: Versions::current(),
            summary: None,
        }
    }

    /// Read `RUN/manifest.json`.
    pub fn load(run: &Path) -> Result<Self> {
        let path = run.join("manifest.json");
        if !path.exists() {
            bail!(
                "{} is not a run directory (no manifest.json)",
                run.display()
            );
        }
        let m: Manifest = read_json(&path)?;
        if m.format != FORMAT {
            bail!(
                "{}: format {} is not supported (expected {FORMAT})",
                path.display(),
                m.format
            );
        }
        Ok(m)
    }
}

/// `controllers/cluster-K.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    /// Format version.
    pub format: u32,
    /// Task it controls.
    pub task: Task,
    /// `[inputs, hidden, outputs]`.
    pub layout: [usize; 3],
    /// Network variant.
    pub variant: NetworkVariant,
    /// Cluster index.
    pub cluster: usize,
    /// Parameters.
    pub params: Vec<f64>,
}

impl ControllerFile {
    /// Read and check a controller file.
    pub fn load(path: &Path) -> Result<Self> {
        let c: ControllerFile = read_json(path)?;
        if c.format != FORMAT {
            bail!(
                "{}: controller format {} is not supported",
                path.display(),
                c.format
            );
        }
        if c.layout != c.task.network() {
            bail!(
                "{}: layout {:?} does not fit task {} (which uses {:?})",
                path.display(),
                c.layout,
                c.task,
                c.task.network()
            );
        }
        let mlp = c.mlp();
        mlp.check(&c.params)
            .with_context(|| format!("{} is corrupt", path.display()))?;
        if let Some(i) = c.params.iter().position(|p| !p.is_finite()) {
            bail!("{}: parameter {i} is not a finite number", path.display());
        }
        Ok(c)
    }

    /// The network.
    pub fn mlp(&self) -> Mlp {
        Mlp::new(self.layout, self.variant)
    }
}

/// One cluster in `clusters.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClusterEntry {
    /// Index.
    pub cluster: usize,
    /// Controller file, relative to the run directory.
    pub controller: String,
    /// Grid cells owned.
    pub morphologies: Vec<(usize, usize)>,
    /// Generations it ran.
    pub generations: usize,
    /// Episodes it ran.
    pub evaluations: u64,
    /// Mean reward on the cells it owns.
    pub generalist_mean: f64,
    /// Why it ended.
    pub stop: evo::StopReason,
}

/// `clusters.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClustersFile {
    /// The ensemble.
    pub clusters: Vec<ClusterEntry>,
    /// Learning cells no controller owns.
    #[serde(default)]
    pub unassigned: Vec<(usize, usize)>,
}

impl ClustersFile {
    /// Read `RUN/clusters.json` and every controller it names.
    pub fn load_with_controllers(run: &Path) -> Result<(Self, Vec<ControllerFile>)> {
        let path = run.join("clusters.json");
        if !path.exists() {
            bail!("{} has no clusters.json: the run has not finished (resume it with `generalist evolve --resume --out {}`)", run.display(), run.display());
        }
        let file: ClustersFile = read_json(&path)?;
        let mut ctrls = Vec::new();
        for c in &file.clusters {
            let ctrl = ControllerFile::load(&run.join(&c.controller))?;
            if ctrl.cluster != c.cluster {
                bail!(
                    "{}: names cluster {} but clusters.json says {}",
                    c.controller,
                    ctrl.cluster,
                    c.cluster
                );
            }
            ctrls.push(ctrl);
        }
        Ok((file, ctrls))
    }
}

/// Check that `out` can take a new run: absent, or an empty directory.
pub fn check_fresh_dir(out: &Path) -> Result<()> {
    if out.exists() {
        if !out.is_dir() {
            bail!("{} exists and is not a directory", out.display());
        }
        if fs::read_dir(out)?.next().is_some() {
            if out.join("checkpoint.json").exists() {
                bail!("{} holds an unfinished run: continue it with --resume, or choose another --out", out.display());
            }
            bail!(
                "{} is not empty: choose a new --out directory (nothing was changed)",
                out.display()
            );
        }
    }
    Ok(())
}

/// `RUN/controllers/cluster-K.json`.
pub fn controller_path(k: usize) -> PathBuf {
    PathBuf::from(format!("controllers/cluster-{k}.json"))
}
