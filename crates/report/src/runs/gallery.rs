//! Layer 1 (runs): which runs, controllers and bodies the gallery shows, chosen from the run directories alone.
//!
//! Which run: among the finished generalist runs that stop at the threshold with no episode
//! budget (the paper's set-size series, or a learning-set series of runs learned on body
//! sets), those on the paper's grid before those on body sets, then those of the largest set
//! size; of those the lowest seed; one per task, in task order. Which bodies: up to
//! [`GalleryOptions::own_bodies`] of each cluster's own learning cells (its first, middle and
//! last in grid order, for three; a body-set run's cells are its learning bodies, in any body
//! space, per-limb ones included) and the global grid's far corner (17, 17), which no learning
//! set reaches (for a body-set run placed in its space: the corner's two values on every
//! segment they size, the other parameters at their defaults).

use std::cmp::Reverse;
use std::path::{Path, PathBuf};

use config::{ExperimentConfig, TaskOptions};
use morph::Morphology;
use registry::Task;
use runfmt::{ControllerFile, Manifest, Status};

use crate::error::Error;
use crate::options::GalleryOptions;
use crate::run;

/// One clip the gallery shows: a cluster's controller on some of its own bodies and an unseen
/// one.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Shot {
    /// The task.
    pub task: Task,
    /// The run, relative to the gallery's input directory.
    pub run: PathBuf,
    /// The run's fidelity switches.
    pub options: TaskOptions,
    /// The run's learning-set size.
    pub set_size: usize,
    /// A body-set run's learning set in a few words (`None` on the paper's grid).
    pub learning: Option<String>,
    /// The cluster whose controller it shows.
    pub cluster: usize,
    /// That controller, as the run wrote it.
    pub controller: ControllerFile,
    /// The bodies, in panel order, with whether the cluster owns them (was trained on them).
    pub bodies: Vec<(Morphology, bool)>,
}

/// The run each task's gallery shows (see the module docs), with its manifest, in task order.
///
/// # Errors
/// [`Error::Io`] when a directory cannot be listed. A manifest that cannot be read is not a
/// run of a series: it is passed over (the report says why it left it out).
fn chosen_runs(input: &Path) -> Result<Vec<(PathBuf, Manifest<ExperimentConfig>)>, Error> {
    let mut best: Vec<(PathBuf, Manifest<ExperimentConfig>)> = Vec::new();
    for d in run::find_run_dirs(input)? {
        let Ok(m) = config::run_files::read_manifest(&d) else {
            continue;
        };
        let r = &m.config.run;
        // A series run: the generalist, the threshold stop, no episode cap.
        let series = m.status == Status::Done
            && r.algo == evo::Algo::Generalist
            && r.stop_at_threshold
            && r.max_evaluations.is_none();
        if !series {
            continue;
        }
        match best.iter_mut().find(|(_, b)| b.task == m.task) {
            Some(slot) => {
                let rank = |m: &Manifest<ExperimentConfig>| {
                    (m.config.bodies.is_none(), m.set_size, Reverse(m.seed))
                };
                if rank(&m) > rank(&slot.1) {
                    *slot = (d, m);
                }
            }
            None => best.push((d, m)),
        }
    }
    best.sort_by_key(|(_, m)| m.task);
    Ok(best)
}

/// Which of `n` owned cells (in grid order) a clip shows: all of them when there are at most
/// `own`, else `own` spread evenly from the first to the last.
pub(crate) fn picks(n: usize, own: usize) -> Vec<usize> {
    let mut picks: Vec<usize> = match n {
        0 => vec![],
        n if n <= own => (0..n).collect(),
        n => (0..own).map(|k| k * (n - 1) / (own - 1).max(1)).collect(),
    };
    picks.dedup();
    picks
}

/// Every clip the gallery of the runs under `input` shows: per chosen run, one per cluster in
/// cluster order.
///
/// # Errors
/// A directory that cannot be listed, a chosen run whose `clusters.json` or controllers
/// cannot be read.
pub(crate) fn shots(input: &Path, opts: &GalleryOptions) -> Result<Vec<Shot>, Error> {
    let mut out = Vec::new();
    for (run, m) in chosen_runs(input)? {
        let ensemble = config::run_files::read_ensemble(&run, &m.config)?;
        let grid = m.config.grid_spec();
        let corner = grid
            .point(morph::GLOBAL_SIDE - 1, morph::GLOBAL_SIDE - 1)
            .morph;
        let learning = m.config.learning_bodies()?;
        // A cell's body: the grid's, or a body-set run's body of that row.
        let body = |(i, j): (usize, usize)| match &learning {
            Some(set) => set.bodies[i],
            None => grid.point(i, j).morph,
        };
        let unseen = match &learning {
            Some(set) => {
                let info = m.task.info();
                let space = set.space_info();
                let values = space.embed(&info.spaces[0], [corner.values()[0], corner.values()[1]]);
                Morphology::checked(m.task, set.space, &values[..space.params.len()])
                    .map_err(config::Error::from)?
            }
            None => corner,
        };
        let shown = run.strip_prefix(input).unwrap_or(&run).to_path_buf();
        for (entry, ctrl) in ensemble.clusters.clusters.iter().zip(ensemble.controllers) {
            let cells = &entry.cells;
            let mut bodies: Vec<(Morphology, bool)> = picks(cells.len(), opts.own_bodies)
                .into_iter()
                .map(|k| (body(cells[k]), true))
                .collect();
            bodies.push((unseen, false));
            out.push(Shot {
                task: m.task,
                run: shown.clone(),
                options: m.config.options.clone(),
                set_size: m.set_size,
                learning: learning.as_ref().map(|_| {
                    let v = serde_json::to_value(&m.config.bodies).unwrap_or_default();
                    crate::runs::groups::describe_bodies(Some(&v))
                }),
                cluster: entry.cluster,
                controller: ctrl,
                bodies,
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::picks;

    #[test]
    fn picks_spread_from_first_to_last() {
        assert_eq!(picks(0, 3), Vec::<usize>::new());
        assert_eq!(picks(2, 3), vec![0, 1]);
        assert_eq!(picks(3, 3), vec![0, 1, 2]);
        assert_eq!(picks(8, 3), vec![0, 3, 7]);
        assert_eq!(picks(16, 3), vec![0, 7, 15]);
        assert_eq!(picks(16, 1), vec![0]);
        assert_eq!(picks(16, 0), Vec::<usize>::new());
    }
}
