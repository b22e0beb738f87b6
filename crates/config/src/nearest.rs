//! The one rule by which an ensemble's `nearest` score picks the learning body nearest to an
//! unseen body ([`NearestMetric`]), recorded in a run's configuration (`nearest`) and named in
//! the scores files of its body sets. The distances themselves are `experiment::score`'s.

use serde::{Deserialize, Serialize};

use crate::Error;

/// How the ensemble measures which learning body is nearest to an unseen one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum NearestMetric {
    /// Euclidean distance between the bodies' parameters in physical units. Two parameters
    /// in the same unit are compared as they are (a Biped cell is 1 px wider or 2 px taller
    /// than its neighbours: the width neighbour is nearer); parameters in different units
    /// (CartPole's kg and m) are each divided by their grid step, so one step counts one on
    /// either axis.
    #[default]
    Physical,
    /// Euclidean distance in grid indices, whatever the steps (the metric before it was a
    /// choice).
    Grid,
    /// Euclidean distance with each parameter divided by the width of its span
    /// (`generalist spaces`): defined for every body space, so the rule of body sets
    /// (`morph::bodies::distance2`).
    Span,
}

impl NearestMetric {
    /// Its name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            NearestMetric::Physical => "physical",
            NearestMetric::Grid => "grid",
            NearestMetric::Span => "span",
        }
    }

    /// The rule that scores a run's sets: `given` (`--nearest`), else physical units on the
    /// paper's grid and span-normalised units where body sets are scored (`body_sets`: a body
    /// set, or any set of a run learned on one). On body sets span is the one reading: their
    /// bodies have no grid indices, and their parameters neither share a unit nor have a grid
    /// step, so another is refused rather than ignored.
    ///
    /// # Errors
    /// [`Error::Config`] for `grid` or `physical` on body sets.
    pub fn for_scoring(given: Option<Self>, body_sets: bool) -> Result<Self, Error> {
        match (given, body_sets) {
            (None, false) => Ok(NearestMetric::Physical),
            (None, true) | (Some(NearestMetric::Span), true) => Ok(NearestMetric::Span),
            (Some(m), false) => Ok(m),
            (Some(m), true) => Err(Error::Config {
                origin: format!("--nearest {}", m.name()),
                message: "reads the paper's grid (its indices, or its steps in physical \
                          units); body sets — and every set of a run learned on one — have no \
                          grid, and their nearest body is measured in span-normalised units: \
                          drop --nearest, or give span"
                    .into(),
            }),
        }
    }
}

impl std::fmt::Display for NearestMetric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for NearestMetric {
    type Err = registry::UnknownName;
    /// `physical`, `grid` or `span`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        registry::parse_name(
            "nearest metric",
            s,
            &[
                ("physical", NearestMetric::Physical),
                ("grid", NearestMetric::Grid),
                ("span", NearestMetric::Span),
            ],
        )
    }
}
