//! `clusters.json` (which controller owns which learning cells) and `controllers/cluster-K.json`
//! (the weights).

use std::path::Path;

use registry::StopReason;
use registry::Task;
use serde::{Deserialize, Serialize};

use crate::{json, paths, Cell, Error, FORMAT};

/// A controller's network: layout and variant name as the `tasks` crate spells them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    /// Format version.
    pub format: u32,
    /// The task it controls.
    pub task: Task,
    /// `[inputs, hidden, outputs]`.
    pub layout: [usize; 3],
    /// Network variant (`reference` or `paper`).
    pub variant: String,
    /// Cluster index.
    pub cluster: usize,
    /// `true` while the run is still evolving it (written at checkpoints).
    pub provisional: bool,
    /// The weights (all finite).
    pub params: Vec<f64>,
}

impl ControllerFile {
    /// Read and check a controller file: format, the layout of its task (from the registry),
    /// the number of weights, finite weights.
    ///
    /// # Errors
    /// [`Error::Missing`], [`Error::Version`], [`Error::Malformed`] or [`Error::Invalid`]
    /// naming the file and the problem.
    pub fn read(path: &Path) -> Result<Self, Error> {
        let c: ControllerFile = json::read(path, "")?;
        if c.layout != c.task.info().network {
            return Err(Error::invalid(
                path,
                format!(
                    "layout {:?} does not fit task {} (which uses {:?})",
                    c.layout,
                    c.task,
                    c.task.info().network
                ),
            ));
        }
        let [i, h, o] = c.layout;
        let n = (i + 1) * h + (h + 1) * o;
        if c.params.len() != n {
            return Err(Error::invalid(
                path,
                format!(
                    "{} weights, the {:?} network has {n}",
                    c.params.len(),
                    c.layout
                ),
            ));
        }
        if let Some(k) = c.params.iter().position(|p| !p.is_finite()) {
            return Err(Error::invalid(path, format!("weight {k} is not finite")));
        }
        if !matches!(c.variant.as_str(), "reference" | "paper") {
            return Err(Error::invalid(
                path,
                format!("unknown network variant `{}`", c.variant),
            ));
        }
        Ok(c)
    }

    /// Write it atomically.
    ///
    /// # Errors
    /// [`Error::Io`].
    pub fn write(&self, path: &Path) -> Result<(), Error> {
        json::write(path, self)
    }
}

/// One cluster of `clusters.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClusterEntry {
    /// Index (from 0, in the order the clusters started).
    pub cluster: usize,
    /// Controller file, relative to the run directory.
    pub controller: String,
    /// Grid cells it owns (for the cluster in progress: its current M).
    pub cells: Vec<Cell>,
    /// Generations it ran.
    pub generations: usize,
    /// Episodes it ran.
    pub evaluations: u64,
    /// Mean reward on the cells it owns (−∞ when one of them went unstable).
    #[serde(with = "crate::float")]
    pub generalist_mean: f64,
    /// Why it ended (`None` for the cluster still in progress).
    pub stop: Option<StopReason>,
}

/// `clusters.json`: the ensemble.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClustersFile {
    /// Format version.
    pub format: u32,
    /// `true` while the run is still evolving (the last cluster is in progress).
    pub provisional: bool,
    /// The clusters, in order.
    pub clusters: Vec<ClusterEntry>,
    /// Learning cells no controller owns: left over when the budget ran out, or (while
    /// provisional) outliers waiting for a later cluster.
    pub unassigned: Vec<Cell>,
}

/// An ensemble read with its controllers.
#[derive(Clone, Debug, PartialEq)]
pub struct Ensemble {
    /// `clusters.json`.
    pub clusters: ClustersFile,
    /// The controllers, in cluster order.
    pub controllers: Vec<ControllerFile>,
}

impl ClustersFile {
    /// Write `RUN/clusters.json` atomically.
    ///
    /// # Errors
    /// [`Error::Io`].
    pub fn write(&self, run: &Path) -> Result<(), Error> {
        json::write(&run.join(paths::CLUSTERS), self)
    }

    /// Read `RUN/clusters.json`, checking that the clusters are numbered 0, 1, … and own
    /// each cell at most once (the controllers are not read; see
    /// [`read_ensemble`](Self::read_ensemble)).
    ///
    /// # Errors
    /// Any problem, naming the file.
    pub fn read(run: &Path) -> Result<ClustersFile, Error> {
        let path = run.join(paths::CLUSTERS);
        let clusters: ClustersFile = json::read(
            &path,
            "the run has not written its ensemble yet (it writes one at its first checkpoint)",
        )?;
        if clusters.format != FORMAT {
            json::check_format(&path, clusters.format)?;
        }
        if clusters.clusters.is_empty() {
            return Err(Error::invalid(&path, "lists no cluster"));
        }
        let mut owned = std::collections::HashSet::new();
        let every_cell = clusters
            .clusters
            .iter()
            .flat_map(|c| c.cells.iter())
            .chain(&clusters.unassigned);
        for cell in every_cell {
            if !owned.insert(*cell) {
                return Err(Error::invalid(
                    &path,
                    format!("cell {cell:?} is listed twice"),
                ));
            }
        }
        for (k, c) in clusters.clusters.iter().enumerate() {
            if c.cluster != k {
                return Err(Error::invalid(
                    &path,
                    format!("cluster {k} is numbered {}", c.cluster),
                ));
            }
        }
        Ok(clusters)
    }

    /// Read `RUN/clusters.json` as [`read`](Self::read) does, and every controller it names,
    /// checking that each is inside the run directory, says it is its cluster's, and that all
    /// share one network.
    ///
    /// # Errors
    /// Any problem, naming the file.
    pub fn read_ensemble(run: &Path) -> Result<Ensemble, Error> {
        let clusters = Self::read(run)?;
        let path = run.join(paths::CLUSTERS);
        let mut controllers: Vec<ControllerFile> = Vec::new();
        for c in &clusters.clusters {
            let file = paths::inside(run, &c.controller, &path)?;
            let ctrl = ControllerFile::read(&file)?;
            if ctrl.cluster != c.cluster {
                return Err(Error::invalid(
                    &file,
                    format!(
                        "is cluster {}'s, clusters.json says {}",
                        ctrl.cluster, c.cluster
                    ),
                ));
            }
            if let Some(first) = controllers.first() {
                if (first.task, first.layout, &first.variant)
                    != (ctrl.task, ctrl.layout, &ctrl.variant)
                {
                    return Err(Error::invalid(&file, "another network than cluster 0's"));
                }
            }
            controllers.push(ctrl);
        }
        Ok(Ensemble {
            clusters,
            controllers,
        })
    }
}
