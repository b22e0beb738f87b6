//! A run whose learning set is a body set (`--bodies`, `--lattice`, `--sample`) instead of the
//! paper's grid: the bodies travel inside the configuration, so the run directory alone says
//! what it learned on; its cells are `(k, 0)`, `k` a body's row, and its walks move on the
//! graph of each body's nearest bodies.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use morph::bodies::{distance2, nearest, Source};
use morph::{BodySet, GridPoint, Morphology};
use registry::Task;

use crate::Error;

/// The body space a body set is read in to score `config`'s run (`generalist evaluate RUN
/// --bodies/--lattice/--sample`): the space `given`; else, for a file, the space its header's
/// columns name; else the run's learning space, or the paper's. A `given` space that a file's
/// columns contradict is refused, naming both.
///
/// # Errors
/// [`Error::Config`] for the contradiction; a file that cannot be read.
pub fn scoring_space(
    config: &crate::ExperimentConfig,
    given: Option<&str>,
    selection: &morph::Selection,
) -> Result<String, Error> {
    let named = match selection {
        morph::Selection::File(path) => BodySet::space_of_file(config.task, path)?,
        _ => None,
    };
    match (given, named) {
        (Some(g), Some(n)) if g != n => Err(Error::Config {
            origin: "--space".into(),
            message: format!(
                "is `{g}`, but the file's columns are those of {}'s space `{n}`: drop --space \
                 or give `{n}`",
                config.task
            ),
        }),
        (Some(g), _) => Ok(g.to_string()),
        (None, Some(n)) => Ok(n.to_string()),
        (None, None) => Ok(config
            .bodies
            .as_ref()
            .map_or_else(|| registry::space::PAPER.to_string(), |b| b.space.clone())),
    }
}

/// The learning bodies of a body-set run (the configuration's `bodies`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearningBodies {
    /// The body space, by name (`paper`, `per-leg`, …).
    pub space: String,
    /// Where the bodies came from.
    pub source: Source,
    /// The bodies, one value per parameter of the space, in the set's order (the
    /// incremental schedule's).
    pub bodies: Vec<Vec<f64>>,
}

impl LearningBodies {
    /// The learning bodies of `set`.
    pub fn of(set: &BodySet) -> Self {
        LearningBodies {
            space: set.space_info().name.to_string(),
            source: set.source.clone(),
            bodies: set.bodies.iter().map(|b| b.values().to_vec()).collect(),
        }
    }

    /// The body set again, every body checked against `task`'s registry.
    ///
    /// # Errors
    /// An unknown space, a body that does not fit it, an empty or repeated set.
    pub fn set(&self, task: Task) -> Result<BodySet, Error> {
        let k = morph::bodies::space_index(task, &self.space)?;
        let bodies: Vec<Morphology> = self
            .bodies
            .iter()
            .map(|v| Morphology::checked(task, k, v))
            .collect::<Result<_, _>>()?;
        if bodies.is_empty() {
            return Err(Error::Config {
                origin: "bodies".into(),
                message: "the learning body set is empty".into(),
            });
        }
        for (a, b) in bodies.iter().enumerate() {
            if let Some(c) = bodies[..a].iter().position(|x| x == b) {
                return Err(Error::Config {
                    origin: "bodies".into(),
                    message: format!("body {a} repeats body {c}: {b}"),
                });
            }
        }
        Ok(BodySet {
            task,
            space: k,
            bodies,
            source: self.source.clone(),
        })
    }
}

/// How many nearest bodies each body is joined to in the walks' graph: 2 per parameter (a
/// lattice's axis neighbours when its normalised steps are equal).
pub fn graph_degree(params: usize) -> usize {
    2 * params
}

/// The walks' graph of `set`: each body joined to its [`graph_degree`] nearest bodies in
/// span-normalised units.
pub fn graph(set: &BodySet) -> Arc<evo::BodyGraph> {
    let space = set.space_info();
    let k = graph_degree(space.params.len());
    let adjacency: Vec<Vec<usize>> = (0..set.bodies.len())
        .map(|b| nearest(space, &set.bodies, b, k))
        .collect();
    Arc::new(evo::BodyGraph::new(&adjacency))
}

/// The learning set as grid points: body `k` at cell `(k, 0)`.
pub fn points(set: &BodySet) -> Vec<GridPoint> {
    set.bodies
        .iter()
        .enumerate()
        .map(|(k, &morph)| GridPoint { i: k, j: 0, morph })
        .collect()
}

/// The learning body nearest to `body` (both of `set`'s space) among `owned` rows: its row.
pub fn nearest_row(set: &BodySet, owned: &[usize], body: &Morphology) -> Option<usize> {
    let space = set.space_info();
    owned
        .iter()
        .map(|&k| (distance2(space, &set.bodies[k], body), k))
        .fold(None, |best: Option<(f64, usize)>, (d, k)| match best {
            Some((bd, _)) if bd <= d => best,
            _ => Some((d, k)),
        })
        .map(|(_, k)| k)
}
