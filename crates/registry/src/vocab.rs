//! The study's shared vocabulary: which algorithm a run uses, which training schedule, and why
//! a cluster ended. The optimiser (`evo`) acts on these, the run files (`runfmt`) record them
//! and the report groups by them; they live here so that reading a run needs no optimiser.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// Which algorithm a run uses.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Algo {
    /// One morphology per generation by the schedule, the population best scored on all of M,
    /// evolutionary branching on outliers with restarts.
    #[default]
    #[cfg_attr(feature = "clap", value(alias = "proposed"))]
    Generalist,
    /// Plain xNES whose fitness is the mean reward over all of M (λ·|M| episodes a generation).
    Baseline,
}

impl Algo {
    /// Both algorithms.
    pub const ALL: [Algo; 2] = [Algo::Generalist, Algo::Baseline];

    /// Name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Algo::Generalist => "generalist",
            Algo::Baseline => "baseline",
        }
    }
}

impl std::fmt::Display for Algo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Algo {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "generalist" | "proposed" => Ok(Algo::Generalist),
            "baseline" => Ok(Algo::Baseline),
            _ => Err(format!(
                "unknown algorithm `{s}`: expected generalist or baseline"
            )),
        }
    }
}

/// The four schedules of the paper.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum ScheduleKind {
    /// Cycle through M in a fixed order (the incremental order: param2-fastest or
    /// param1-fastest).
    #[default]
    Incremental,
    /// A uniformly random cell of M each generation.
    Random,
    /// A random walk with step 1: start at a random cell, then move to a uniformly chosen
    /// cell among the up to 8 cells one step away that belong to M.
    Walk1,
    /// The same walk with step 5 (the walk neighbourhood, compass or up-to, says which
    /// cells count as a step).
    Walk5,
}

impl ScheduleKind {
    /// All schedules.
    pub const ALL: [ScheduleKind; 4] = [
        ScheduleKind::Incremental,
        ScheduleKind::Random,
        ScheduleKind::Walk1,
        ScheduleKind::Walk5,
    ];

    /// Name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            ScheduleKind::Incremental => "incremental",
            ScheduleKind::Random => "random",
            ScheduleKind::Walk1 => "walk1",
            ScheduleKind::Walk5 => "walk5",
        }
    }
}

impl fmt::Display for ScheduleKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ScheduleKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        ScheduleKind::ALL
            .into_iter()
            .find(|k| k.name() == s.to_ascii_lowercase())
            .ok_or_else(|| {
                format!("unknown schedule `{s}`: expected incremental, random, walk1 or walk5")
            })
    }
}

/// Why a cluster ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The generalist's mean reward on M reached the threshold.
    Threshold,
    /// Patience ran out and no morphology was an outlier.
    NoOutliers,
    /// The shared generation or evaluation budget ran out.
    Budget,
}

impl StopReason {
    /// Name in files.
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Threshold => "threshold",
            StopReason::NoOutliers => "no_outliers",
            StopReason::Budget => "budget",
        }
    }
}

/// Which Box2D build the BipedalWalker runs on: a configuration's choice, named here so that
/// configurations read and write it without linking Box2D (whether this build has a backend is
/// the `box2d` crate's `BackendExt`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Box2dBackend {
    /// pybox2d's Box2D 2.3.0 (the `box2d-py` 2.3.8 core, `b2_maxPolygonVertices` 16), compiled
    /// by `box2d-sys` at `-O2 -ffp-contract=off`: the physics of gym, gymnasium and the paper,
    /// and the default. Serialised as `"pybox2d"`.
    #[default]
    #[serde(rename = "pybox2d")]
    Pybox2d23,
    /// Debian's system Box2D 2.4.1 (`libbox2d-dev`). Serialised as `"debian"`.
    #[serde(rename = "debian")]
    Debian241,
}

impl Box2dBackend {
    /// Both backends, the paper's first.
    pub const ALL: [Box2dBackend; 2] = [Box2dBackend::Pybox2d23, Box2dBackend::Debian241];

    /// The configuration name: `pybox2d` or `debian`.
    pub fn name(self) -> &'static str {
        match self {
            Box2dBackend::Pybox2d23 => "pybox2d",
            Box2dBackend::Debian241 => "debian",
        }
    }
}

impl std::fmt::Display for Box2dBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Box2dBackend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "pybox2d" => Ok(Box2dBackend::Pybox2d23),
            "debian" => Ok(Box2dBackend::Debian241),
            _ => Err(format!(
                "unknown Box2D backend `{s}`: expected `pybox2d` (pybox2d's Box2D 2.3, the \
                 paper's) or `debian` (the system Box2D 2.4.1)"
            )),
        }
    }
}
