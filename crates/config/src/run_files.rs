//! The one strict reader of a run directory's configuration and ensemble, used by every
//! command that reads a run (`evaluate`, `rollout --controller RUN`, `report`, `study
//! status`, Python's `read_run`): on top of what `runfmt` checks of each file (its format, its
//! hash, no symbolic link anywhere in the run directory, rows with line and column), the
//! stored configuration passes the same bounds as `--config` and `--resume`
//! ([`ExperimentConfig::validate`]), and every cell of `clusters.json` is one of the learning
//! set's (a body-set run's `(k, 0)` with `k` below its size, a grid run's cell of its block).

use std::collections::HashSet;
use std::path::Path;

use runfmt::{paths, ClustersFile, ConfigDoc, Ensemble, Manifest};

use crate::{Error, ExperimentConfig};

/// `RUN/manifest.json` with its configuration typed and within bounds.
///
/// # Errors
/// As [`Manifest::read`]; [`Error::Config`] naming the manifest and the value out of bounds
/// (the file was edited: restore it, or run the configuration again).
pub fn read_manifest(run: &Path) -> Result<Manifest<ExperimentConfig>, Error> {
    let m: Manifest<ExperimentConfig> = Manifest::read(run).map_err(files)?;
    check_config(run, &m.config)?;
    Ok(m)
}

/// `RUN/manifest.json` with its configuration kept as it was written (the report groups and
/// compares runs by it); a configuration this build reads in its typed normal form
/// ([`typed`]) has its bounds checked as [`read_manifest`] does (one it cannot read is the
/// caller's to report: the report leaves it out of every group, saying why).
///
/// # Errors
/// As [`read_manifest`].
pub fn read_manifest_doc(run: &Path) -> Result<Manifest<ConfigDoc>, Error> {
    let m: Manifest<ConfigDoc> = Manifest::read(run).map_err(files)?;
    if let Ok(config) = typed(run, &m) {
        check_config(run, &config)?;
    }
    Ok(m)
}

/// The configuration of the manifest `m` of `run`, as written, in its typed normal form
/// ([`ExperimentConfig::from_value`]).
///
/// # Errors
/// [`Error::Config`] naming the manifest and the key this build cannot read.
pub fn typed(run: &Path, m: &Manifest<ConfigDoc>) -> Result<ExperimentConfig, Error> {
    let shown = run.join(paths::MANIFEST).display().to_string();
    ExperimentConfig::from_value(m.config.0.clone(), Some(m.task), &shown)
}

/// `config` (read from `run`'s manifest) within bounds.
fn check_config(run: &Path, config: &ExperimentConfig) -> Result<(), Error> {
    config.validate().map_err(|e| Error::Config {
        origin: run.join(paths::MANIFEST).display().to_string(),
        message: format!(
            "holds a configuration that no run can have ({}): the file was edited; restore \
             it, or start the run again",
            match e {
                Error::Config { origin, message } => format!("{origin} {message}"),
                other => other.to_string(),
            }
        ),
    })
}

/// `RUN/clusters.json` ([`ClustersFile::read`]) with every cell checked against the learning
/// set of `config`, the run's configuration.
///
/// # Errors
/// As [`ClustersFile::read`]; [`Error::Config`] naming the file and the first cell that is
/// not one of the learning set's.
pub fn read_clusters(run: &Path, config: &ExperimentConfig) -> Result<ClustersFile, Error> {
    let c = ClustersFile::read(run).map_err(files)?;
    check_cells(run, config, &c)?;
    Ok(c)
}

/// `RUN/clusters.json` and its controllers ([`ClustersFile::read_ensemble`]), every cell
/// checked as [`read_clusters`] does.
///
/// # Errors
/// As [`ClustersFile::read_ensemble`] and [`read_clusters`].
pub fn read_ensemble(run: &Path, config: &ExperimentConfig) -> Result<Ensemble, Error> {
    let e = ClustersFile::read_ensemble(run).map_err(files)?;
    check_cells(run, config, &e.clusters)?;
    Ok(e)
}

/// Every cell of `clusters` (owned or unassigned) is a learning cell of `config`.
fn check_cells(
    run: &Path,
    config: &ExperimentConfig,
    clusters: &ClustersFile,
) -> Result<(), Error> {
    let learning: HashSet<(usize, usize)> = config.learning_cells()?.into_iter().collect();
    let owned = clusters
        .clusters
        .iter()
        .flat_map(|c| c.cells.iter().map(move |m| (Some(c.cluster), m)));
    let unassigned = clusters.unassigned.iter().map(|m| (None, m));
    for (cluster, &(i, j)) in owned.chain(unassigned) {
        if learning.contains(&(i, j)) {
            continue;
        }
        let whose = match cluster {
            Some(k) => format!("cluster {k} owns"),
            None => "lists as unassigned".to_string(),
        };
        let set = match &config.bodies {
            Some(_) => format!(
                "the learning body set's {} bodies are the cells [0, 0] to [{}, 0]",
                learning.len(),
                learning.len().saturating_sub(1)
            ),
            None => format!(
                "it is not one of the {} cells of the learning set (set size {} of the {} grid)",
                learning.len(),
                config.set_size,
                config.grid.name()
            ),
        };
        return Err(Error::Config {
            origin: run.join(paths::CLUSTERS).display().to_string(),
            message: format!(
                "{whose} the cell [{i}, {j}], but {set}: the file was damaged or edited; \
                 restore it, or evolve the run again"
            ),
        });
    }
    Ok(())
}

/// A run file's error as the configuration's.
fn files(e: runfmt::Error) -> Error {
    Error::Files(e)
}
