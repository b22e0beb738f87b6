//! A run whose learning set is a body set (`--bodies`, `--lattice`, `--sample`) instead of the
//! paper's grid: the bodies travel inside the configuration, so the run directory alone says
//! what it learned on; its cells are `(k, 0)`, `k` a body's row, and its walks move on a
//! lattice's axes as the grid's do, or on the graph of each body's nearest bodies.

use std::str::FromStr;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use morph::bodies::{distance2, Source};
use morph::{BodySet, GridPoint, LatticeOrder, LatticeSpec, Morphology, SampleSpec, Selection};
use registry::Task;

use crate::Error;

/// A body set as a front end names one (`--bodies`/`--lattice`/`--sample` with `--space`, or
/// the Python package's `bodies=`, `lattice=`, `sample=` with `space=`): the body space and
/// where its bodies come from.
#[derive(Clone, Debug, PartialEq)]
pub struct BodySource {
    /// The body space, by name (`paper`, `per-leg`, …).
    pub space: String,
    /// Where the bodies come from.
    pub selection: Selection,
}

/// The body-set options of a front end as given, before the rule that at most one of them
/// names the set: `bodies` (a file, or a program's list of bodies), `lattice` (its axes in
/// `lattice_order` or the space's order) or `sample`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BodyFlags {
    /// `--bodies FILE`, or the Python package's `bodies=[...]`.
    pub bodies: Option<Selection>,
    /// `--lattice AXES`.
    pub lattice: Option<LatticeSpec>,
    /// `--lattice-order NAMES`: only with a lattice.
    pub lattice_order: Option<LatticeOrder>,
    /// `--sample SPEC`.
    pub sample: Option<SampleSpec>,
}

impl BodyFlags {
    /// The one body set these options name, or none.
    ///
    /// # Errors
    /// [`Error::Config`] when two of them name a body set, or an order is given without a
    /// lattice.
    pub fn selection(self) -> Result<Option<Selection>, Error> {
        let refuse = |message: &str| Error::Config {
            origin: "the body set:".into(),
            message: message.into(),
        };
        let given = [
            self.bodies.is_some(),
            self.lattice.is_some(),
            self.sample.is_some(),
        ];
        if given.iter().filter(|g| **g).count() > 1 {
            return Err(refuse(
                "--bodies, --lattice and --sample (Python: bodies, lattice, sample) each name \
                 the body set: give one of them",
            ));
        }
        if self.lattice_order.is_some() && self.lattice.is_none() {
            return Err(refuse(
                "--lattice-order (Python: lattice_order) orders the axes of a lattice, and no \
                 --lattice (lattice) was given: give the lattice, or drop the order",
            ));
        }
        Ok(match (self.bodies, self.lattice, self.sample) {
            (Some(b), _, _) => Some(b),
            (_, Some(l), _) => Some(Selection::Lattice(l, self.lattice_order)),
            (_, _, Some(s)) => Some(Selection::Sample(s)),
            _ => None,
        })
    }

    /// [`selection`](Self::selection) in the body space `space`.
    ///
    /// # Errors
    /// As [`selection`](Self::selection).
    pub fn source(self, space: &str) -> Result<Option<BodySource>, Error> {
        Ok(self.selection()?.map(|selection| BodySource {
            space: space.to_string(),
            selection,
        }))
    }
}

/// Check that `name` may name a body set's files (`eval/bodies-NAME*`): 1 to 64 letters,
/// digits, `-` or `_`.
///
/// # Errors
/// [`Error::Syntax`] saying what a name may hold.
pub fn check_name(name: &str) -> Result<(), Error> {
    if runfmt::paths::is_body_set_name(name) {
        Ok(())
    } else {
        Err(Error::Syntax(format!(
            "the body set name `{name}` is not 1 to 64 letters, digits, `-` or `_`: name it \
             with those"
        )))
    }
}

/// `NAME[@SPACE]=FILE|lattice:AXES|sample:SPEC`: a named body set, as `study plan
/// --eval-bodies` takes it.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedBodies {
    /// The set's name (its files are `eval/bodies-NAME*`).
    pub name: String,
    /// Its body space, when it names one.
    pub space: Option<String>,
    /// Where its bodies come from.
    pub selection: Selection,
}

impl FromStr for NamedBodies {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        let Some((head, spec)) = s.split_once('=') else {
            return Err(Error::Syntax(format!(
                "`{s}`: expected NAME=FILE, NAME=lattice:AXES or NAME=sample:SPEC (NAME@SPACE=… \
                 for another body space)"
            )));
        };
        if spec.trim().is_empty() {
            return Err(Error::Syntax(format!("`{s}`: no bodies after `=`")));
        }
        let selection = spec
            .parse::<Selection>()
            .map_err(|e| Error::Syntax(e.to_string()))?;
        NamedBodies::named(head, selection)
    }
}

impl NamedBodies {
    /// The set `selection` under `head`, `NAME` or `NAME@SPACE` (the part before `=`), its
    /// name checked ([`check_name`]).
    ///
    /// # Errors
    /// [`Error::Syntax`] for a bad name.
    pub fn named(head: &str, selection: Selection) -> Result<Self, Error> {
        let (name, space) = match head.split_once('@') {
            Some((n, sp)) => (n.trim(), Some(sp.trim().to_string())),
            None => (head.trim(), None),
        };
        check_name(name)?;
        Ok(NamedBodies {
            name: name.to_string(),
            space,
            selection,
        })
    }
}

/// `--space` (Python: `space=`) says which space a body set is read in: given without a body
/// set it means nothing, and is refused rather than ignored.
///
/// # Errors
/// [`Error::Config`] saying to drop it or give the body set.
pub fn check_space(space: Option<&str>, selection: Option<&Selection>) -> Result<(), Error> {
    match (space, selection) {
        (Some(_), None) => Err(Error::Config {
            origin: "--space".into(),
            message: "says which space a body set (--bodies, --lattice, --sample) is read in; \
                      without one it means nothing: drop it, or give the body set"
                .into(),
        }),
        _ => Ok(()),
    }
}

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
    /// The walks' graph of a set that is not a lattice (a file, a sample, a list): each body
    /// joined to its `neighbours` nearest, both ways (`--graph-neighbours`; written for every
    /// such set, [`graph_degree`] when not given; read as that when absent, as every such set
    /// walked before it was a choice). Absent for a lattice, which walks on its own axes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub neighbours: Option<usize>,
    /// The set's name in a study that compares learning sets (`study plan --learn
    /// NAME=BODIES`): the report labels the runs' group by it. Absent for a run given its
    /// bodies directly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
}

impl LearningBodies {
    /// The learning bodies of `set`.
    pub fn of(set: &BodySet) -> Self {
        let mut learning = LearningBodies {
            space: set.space_info().name.to_string(),
            source: set.source.clone(),
            bodies: set.bodies.iter().map(|b| b.values().to_vec()).collect(),
            neighbours: None,
            name: None,
        };
        learning.fill_in();
        learning
    }

    /// Whether the set is a lattice (it walks on its axes, not on a graph of neighbours).
    pub fn is_lattice(&self) -> bool {
        matches!(self.source, Source::Lattice { .. })
    }

    /// The normal form: a set that is not a lattice states its graph's `neighbours`
    /// ([`graph_degree`] of its space when absent, as before it was a choice).
    pub(crate) fn fill_in(&mut self) {
        if !self.is_lattice() && self.neighbours.is_none() {
            let params = self.bodies.first().map_or(0, Vec::len);
            self.neighbours = Some(graph_degree(params));
        }
    }

    /// The body set again, every body checked against `task`'s registry.
    ///
    /// # Errors
    /// An unknown space, a body that does not fit it, an empty or repeated set.
    pub fn set(&self, task: Task) -> Result<BodySet, Error> {
        if let Some(name) = &self.name {
            check_name(name)?;
        }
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
        if let Some((a, c)) = morph::bodies::first_repeat(&bodies) {
            return Err(Error::Config {
                origin: "bodies".into(),
                message: format!("body {a} repeats body {c}: {}", bodies[a]),
            });
        }
        Ok(BodySet {
            task,
            space: k,
            bodies,
            source: self.source.clone(),
        })
    }
}

/// How many nearest bodies each body of a set that is not a lattice is joined to in the
/// walks' graph unless `--graph-neighbours` says: 2 per parameter (as many as a body inside a
/// lattice has axis neighbours).
pub fn graph_degree(params: usize) -> usize {
    2 * params
}

/// The walks' graph of `learning` (its bodies `set`): a lattice's own axes (its walks and
/// incremental orders are the grid's, [`evo::BodyGraph::lattice`]); any other set's bodies each
/// joined to its `neighbours` nearest in span-normalised units, both ways.
///
/// # Errors
/// A lattice whose bodies are not its axes' (an edited configuration).
pub fn graph(learning: &LearningBodies, set: &BodySet) -> Result<Arc<evo::BodyGraph>, Error> {
    if let Some((coords, listing)) = set.lattice_indices()? {
        return Ok(Arc::new(evo::BodyGraph::lattice(coords, listing)));
    }
    let space = set.space_info();
    let k = learning
        .neighbours
        .unwrap_or_else(|| graph_degree(space.params.len()));
    let adjacency = morph::bodies::nearest_each(space, &set.bodies, k);
    Ok(Arc::new(evo::BodyGraph::new(&adjacency)))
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

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice() -> LatticeSpec {
        "0.1:0.1:2,0.5:0.1:2".parse().unwrap()
    }

    #[test]
    fn one_body_set_at_a_time_and_an_order_only_with_its_lattice() {
        let file = || Some(Selection::File("b.csv".into()));
        let sample = || Some("3:1".parse().unwrap());
        for two in [
            BodyFlags {
                bodies: file(),
                lattice: Some(lattice()),
                ..BodyFlags::default()
            },
            BodyFlags {
                bodies: file(),
                sample: sample(),
                ..BodyFlags::default()
            },
            BodyFlags {
                lattice: Some(lattice()),
                sample: sample(),
                ..BodyFlags::default()
            },
        ] {
            let e = two.selection().unwrap_err().to_string();
            assert!(e.contains("give one of them"), "{e}");
        }
        let order = Some(LatticeOrder(vec!["a".into(), "b".into()]));
        let e = BodyFlags {
            lattice_order: order.clone(),
            sample: sample(),
            ..BodyFlags::default()
        }
        .selection()
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("lattice_order") && e.contains("--lattice-order"),
            "{e}"
        );
        let one = BodyFlags {
            lattice: Some(lattice()),
            lattice_order: order.clone(),
            ..BodyFlags::default()
        };
        assert_eq!(
            one.source("cart-mass").unwrap(),
            Some(BodySource {
                space: "cart-mass".into(),
                selection: Selection::Lattice(lattice(), order),
            })
        );
        assert_eq!(BodyFlags::default().selection().unwrap(), None);
    }

    #[test]
    fn a_named_body_set_reads_its_name_space_and_bodies() {
        let b: NamedBodies = "far@cart-mass=lattice:0.1:0.1:2,0.5:0.1:2".parse().unwrap();
        assert_eq!(
            (b.name.as_str(), b.space.as_deref()),
            ("far", Some("cart-mass"))
        );
        assert_eq!(b.selection, Selection::Lattice(lattice(), None));
        let b: NamedBodies = "mine=bodies/mine.csv".parse().unwrap();
        assert_eq!(
            (b.space, b.selection),
            (None, Selection::File("bodies/mine.csv".into()))
        );
        for (bad, says) in [
            ("mine", "expected NAME=FILE"),
            ("../x=b.csv", "the body set name `../x`"),
            ("mine=", "no bodies after `=`"),
            ("mine=sample:0:1", "the sample size"),
        ] {
            let e = bad.parse::<NamedBodies>().unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }

    #[test]
    fn a_space_without_a_body_set_is_refused() {
        let e = check_space(Some("cart-mass"), None)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--space says") && e.contains("drop it"),
            "{e}"
        );
        let file = Selection::File("b.csv".into());
        assert!(check_space(Some("cart-mass"), Some(&file)).is_ok());
        assert!(check_space(None, None).is_ok());
    }
}
