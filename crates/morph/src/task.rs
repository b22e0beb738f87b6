use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::Error;

/// The four control tasks of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Task {
    /// CartPole (gym 0.26.2 CartPole-v1 dynamics): pole mass × pole half-length.
    CartPole,
    /// BipedalWalker-v3 (Box2D): leg width × leg height, in pixels (÷ SCALE = 30).
    Biped,
    /// Ant-v4 (MuJoCo): upper-leg × lower-leg extents.
    Ant,
    /// Walker2d-v4 (MuJoCo): thigh × leg half-lengths.
    Walker2d,
}

impl Task {
    /// Every task, in the paper's order.
    pub const ALL: [Task; 4] = [Task::CartPole, Task::Biped, Task::Ant, Task::Walker2d];

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Task::CartPole => "cartpole",
            Task::Biped => "biped",
            Task::Ant => "ant",
            Task::Walker2d => "walker2d",
        }
    }

    /// Names of the two body parameters, in grid order (parameter 1 is the outer axis).
    pub fn parameter_names(self) -> [&'static str; 2] {
        match self {
            Task::CartPole => ["pole mass", "pole half-length"],
            Task::Biped => ["leg width (px)", "leg height (px)"],
            Task::Ant => ["upper leg", "lower leg"],
            Task::Walker2d => ["thigh half-length", "leg half-length"],
        }
    }

    /// The reward at which a cluster stops and a morphology counts as handled well
    /// (paper §4.2: CartPole 800, Biped 280, Ant 1800, Walker2d 1800).
    pub fn threshold(self) -> f64 {
        match self {
            Task::CartPole => 800.0,
            Task::Biped => 280.0,
            Task::Ant => 1800.0,
            Task::Walker2d => 1800.0,
        }
    }

    /// The reference code's `nStep`; an episode lasts at most `n_step + 1` steps.
    pub fn n_step(self) -> usize {
        match self {
            Task::Biped => 1600,
            _ => 1000,
        }
    }

    /// xNES initial standard deviation of the reference configs (Ant 0.01, others 0.1).
    pub fn stdev_init(self) -> f64 {
        match self {
            Task::Ant => 0.01,
            _ => 0.1,
        }
    }

    /// The controller layout `[inputs, hidden, outputs]` of the paper (§4.2).
    pub fn network(self) -> [usize; 3] {
        match self {
            Task::CartPole => [4, 20, 1],
            Task::Biped => [24, 20, 4],
            Task::Ant => [27, 20, 8],
            Task::Walker2d => [17, 10, 6],
        }
    }
}

impl fmt::Display for Task {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Task {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        match s.to_ascii_lowercase().as_str() {
            "cartpole" | "cart" => Ok(Task::CartPole),
            "biped" | "bipedalwalker" | "bipedal" => Ok(Task::Biped),
            "ant" => Ok(Task::Ant),
            "walker2d" | "walker" => Ok(Task::Walker2d),
            _ => Err(Error::UnknownTask(s.to_string())),
        }
    }
}

/// Which start values the grid uses where the paper's text and the authors' configs disagree
/// (see `docs/fidelity.md`). Ant and Walker2d are the same under both.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GridPreset {
    /// The authors' configs: CartPole half-length from 0.5, Biped from (8, 34) px, so the
    /// first grid cell is the gym default body.
    #[default]
    Reference,
    /// The paper's text: CartPole half-length from 0.1, Biped from (5, 22) px.
    Paper,
}

impl FromStr for GridPreset {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        match s.to_ascii_lowercase().as_str() {
            "reference" | "code" => Ok(GridPreset::Reference),
            "paper" => Ok(GridPreset::Paper),
            _ => Err(Error::UnknownPreset(s.to_string())),
        }
    }
}

impl fmt::Display for GridPreset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            GridPreset::Reference => "reference",
            GridPreset::Paper => "paper",
        })
    }
}
