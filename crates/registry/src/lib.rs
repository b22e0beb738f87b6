//! `registry`: what each task is — its name, body parameters and units, grid presets, default
//! body, controller layout, episode length, thresholds and study defaults — declared once, in
//! one table ([`TABLE`]) — and the study's shared vocabulary ([`vocab`]: algorithms, schedules,
//! why a cluster ended).
//!
//! Everything else looks tasks up here: `morph` builds grids from the presets, `tasks` pairs
//! each entry with its environment, `experiment` takes the per-task defaults, `report` labels
//! axes and counts morphologies handled well. Nothing here simulates or allocates; the crate
//! depends on serde alone, so every front end and the report can use it.
//!
//! Adding a task is one more entry in [`TABLE`] (see `docs/adding-a-task.md`).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

pub mod vocab;
pub use vocab::{Algo, ScheduleKind, StopReason};

/// One of a task's two body parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Param {
    /// Human name, e.g. `pole mass`.
    pub name: &'static str,
    /// Column name in tidy tables (`runs.csv`, `scores.csv`), e.g. `pole_mass`.
    pub column: &'static str,
    /// Unit, e.g. `kg`, `m`, `px`.
    pub unit: &'static str,
}

impl Param {
    /// `name (unit)`, for axis labels.
    pub fn label(&self) -> String {
        format!("{} ({})", self.name, self.unit)
    }

    /// `column_unit`, for table headers that carry the unit (e.g. `pole_mass_kg`).
    pub fn column_with_unit(&self) -> String {
        format!("{}_{}", self.column, self.unit)
    }
}

/// The start values and steps of a 2-D morphology grid: cell (i, j) is
/// `(start[0] + i·step[0], start[1] + j·step[1])`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridAxes {
    /// Values at cell (0, 0).
    pub start: [f64; 2],
    /// Increments per cell.
    pub step: [f64; 2],
}

/// Which start values a grid uses where the paper's text and the authors' configs disagree
/// (see `docs/fidelity.md`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum GridPreset {
    /// The authors' configs: the first grid cell is the gym default body.
    #[default]
    Reference,
    /// The paper's text as it pairs its numbers: CartPole half-length from 0.1; Biped "leg
    /// length and width, starting from 5 and 22 with increments of 2 and 1, respectively",
    /// i.e. height from 5 px (step 2) and width from 22 px (step 1).
    Paper,
    /// The paper's start values the other way round (Biped width from 5 px, height from 22 px,
    /// the steps staying with their axes): the reading that pairs the numbers with the
    /// parameters in the order the registry lists them. The same as `paper` for the other
    /// tasks, whose two start values are equal or undisputed.
    #[cfg_attr(feature = "clap", value(name = "paper-swapped"))]
    #[serde(rename = "paper_swapped")]
    PaperSwapped,
}

impl GridPreset {
    /// Both presets.
    pub const ALL: [GridPreset; 3] = [
        GridPreset::Reference,
        GridPreset::Paper,
        GridPreset::PaperSwapped,
    ];

    /// Name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            GridPreset::Reference => "reference",
            GridPreset::Paper => "paper",
            GridPreset::PaperSwapped => "paper-swapped",
        }
    }
}

impl fmt::Display for GridPreset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for GridPreset {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        match s.to_ascii_lowercase().as_str() {
            "reference" | "code" => Ok(GridPreset::Reference),
            "paper" => Ok(GridPreset::Paper),
            "paper-swapped" | "paper_swapped" => Ok(GridPreset::PaperSwapped),
            _ => Err(Error::UnknownPreset(s.to_string())),
        }
    }
}

/// What a study of the task runs by default (`generalist study plan`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StudyDefaults {
    /// Runs per configuration under the small budget.
    pub small_runs: usize,
    /// Generation budget under the small budget.
    pub small_generations: usize,
    /// The paper compares the baseline and the four schedules at set size 64 for this task.
    pub compares_schedules: bool,
    /// The comparisons' budgets under the small budget: (baseline generations that set the
    /// shared evaluation budget of the baseline-vs-proposed runs, generations of the
    /// schedule comparison).
    pub compare_small: (usize, usize),
    /// The same under the paper budget: Fig. 5's baseline ran "around 2.9e+5 evaluations
    /// (around 200 generations)" (Biped: 200 · 23 · 64 = 294,400), and the schedule runs of
    /// Fig. 6 are the paper's §4.2 runs (5000 generations) with the schedule changed.
    pub compare_paper: (usize, usize),
    /// The reduced budget (`--budget reduced`): (runs per configuration, generations of the
    /// set-size runs), sized to run in at most an hour on 2 cores; the comparisons are the
    /// paper's scaled by the same factor, generations / 5000.
    pub reduced: (usize, usize),
}

/// Everything the project knows about a task that is not its physics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskInfo {
    /// Name on the command line and in files (`cartpole`).
    pub name: &'static str,
    /// Other accepted spellings.
    pub aliases: &'static [&'static str],
    /// Display name (`CartPole`).
    pub title: &'static str,
    /// The Gymnasium / gym 0.26.2 task it behaves like.
    pub gym_id: &'static str,
    /// What simulates it.
    pub simulator: &'static str,
    /// Body parameter 1 (outer grid axis) and 2 (inner grid axis).
    pub params: [Param; 2],
    /// Grid of the authors' configs ([`GridPreset::Reference`]).
    pub grid_reference: GridAxes,
    /// Grid of the paper's text as it pairs its numbers ([`GridPreset::Paper`]).
    pub grid_paper: GridAxes,
    /// The paper's start values read the other way round ([`GridPreset::PaperSwapped`]);
    /// the same as `grid_paper` where the text is not ambiguous.
    pub grid_paper_swapped: GridAxes,
    /// The gym default body.
    pub default_body: [f64; 2],
    /// Controller layout `[inputs, hidden, outputs]` (paper §4.2).
    pub network: [usize; 3],
    /// The reference code's `nStep`: an episode lasts at most `n_step + 1` steps.
    pub n_step: usize,
    /// Reward at which a cluster stops, and the fixed level at which a morphology counts as
    /// handled well (paper §4.2).
    pub threshold: f64,
    /// xNES initial standard deviation of the reference configs.
    pub stdev_init: f64,
    /// Study defaults.
    pub study: StudyDefaults,
}

impl TaskInfo {
    /// Steps an episode lasts at most: the reference code's `nStep + 1` (its loop runs
    /// `range(nStep + 1)`).
    pub fn max_steps(&self) -> usize {
        self.n_step + 1
    }

    /// The grid axes of `preset`.
    pub fn grid(&self, preset: GridPreset) -> GridAxes {
        match preset {
            GridPreset::Reference => self.grid_reference,
            GridPreset::Paper => self.grid_paper,
            GridPreset::PaperSwapped => self.grid_paper_swapped,
        }
    }
}

/// Every task, in the paper's order. One entry per task; nothing else lists them.
pub const TABLE: &[TaskInfo] = &[
    TaskInfo {
        name: "cartpole",
        aliases: &["cart"],
        title: "CartPole",
        gym_id: "CartPole-v1 (gym 0.26.2)",
        simulator: "Euler integration in Rust",
        params: [
            Param {
                name: "pole mass",
                column: "pole_mass",
                unit: "kg",
            },
            Param {
                name: "pole half-length",
                column: "pole_half_length",
                unit: "m",
            },
        ],
        grid_reference: GridAxes {
            start: [0.1, 0.5],
            step: [0.1, 0.1],
        },
        grid_paper: GridAxes {
            start: [0.1, 0.1],
            step: [0.1, 0.1],
        },
        grid_paper_swapped: GridAxes {
            start: [0.1, 0.1],
            step: [0.1, 0.1],
        },
        default_body: [0.1, 0.5],
        network: [4, 20, 1],
        n_step: 1000,
        threshold: 800.0,
        stdev_init: 0.1,
        study: StudyDefaults {
            small_runs: 10,
            small_generations: 5000,
            compares_schedules: true,
            compare_small: (20, 640),
            compare_paper: (200, 5000),
            reduced: (10, 1000),
        },
    },
    TaskInfo {
        name: "biped",
        aliases: &["bipedalwalker", "bipedal"],
        title: "BipedalWalker",
        gym_id: "BipedalWalker-v3 (gym 0.26.2)",
        simulator: "Box2D",
        params: [
            Param {
                name: "leg width",
                column: "leg_width",
                unit: "px",
            },
            Param {
                name: "leg height",
                column: "leg_height",
                unit: "px",
            },
        ],
        grid_reference: GridAxes {
            start: [8.0, 34.0],
            step: [1.0, 2.0],
        },
        grid_paper: GridAxes {
            start: [22.0, 5.0],
            step: [1.0, 2.0],
        },
        grid_paper_swapped: GridAxes {
            start: [5.0, 22.0],
            step: [1.0, 2.0],
        },
        default_body: [8.0, 34.0],
        network: [24, 20, 4],
        n_step: 1600,
        threshold: 280.0,
        stdev_init: 0.1,
        study: StudyDefaults {
            small_runs: 3,
            small_generations: 100,
            compares_schedules: true,
            compare_small: (1, 64),
            compare_paper: (200, 5000),
            reduced: (5, 15),
        },
    },
    TaskInfo {
        name: "ant",
        aliases: &[],
        title: "Ant",
        gym_id: "Ant-v4 (gym 0.26.2)",
        simulator: "MuJoCo",
        params: [
            Param {
                name: "upper leg",
                column: "upper_leg",
                unit: "m",
            },
            Param {
                name: "lower leg",
                column: "lower_leg",
                unit: "m",
            },
        ],
        grid_reference: GridAxes {
            start: [0.2, 0.4],
            step: [0.1, 0.1],
        },
        grid_paper: GridAxes {
            start: [0.2, 0.4],
            step: [0.1, 0.1],
        },
        grid_paper_swapped: GridAxes {
            start: [0.2, 0.4],
            step: [0.1, 0.1],
        },
        default_body: [0.2, 0.4],
        network: [27, 20, 8],
        n_step: 1000,
        threshold: 1800.0,
        stdev_init: 0.01,
        study: StudyDefaults {
            small_runs: 3,
            small_generations: 40,
            compares_schedules: false,
            compare_small: (0, 0),
            compare_paper: (0, 0),
            reduced: (5, 2),
        },
    },
    TaskInfo {
        name: "walker2d",
        aliases: &["walker"],
        title: "Walker2d",
        gym_id: "Walker2d-v4 (gym 0.26.2)",
        simulator: "MuJoCo",
        params: [
            Param {
                name: "thigh half-length",
                column: "thigh_half_length",
                unit: "m",
            },
            Param {
                name: "leg half-length",
                column: "leg_half_length",
                unit: "m",
            },
        ],
        grid_reference: GridAxes {
            start: [0.225, 0.25],
            step: [0.025, 0.05],
        },
        grid_paper: GridAxes {
            start: [0.225, 0.25],
            step: [0.025, 0.05],
        },
        grid_paper_swapped: GridAxes {
            start: [0.225, 0.25],
            step: [0.025, 0.05],
        },
        default_body: [0.225, 0.25],
        network: [17, 10, 6],
        n_step: 1000,
        threshold: 1800.0,
        stdev_init: 0.1,
        study: StudyDefaults {
            small_runs: 3,
            small_generations: 100,
            compares_schedules: false,
            compare_small: (0, 0),
            compare_paper: (0, 0),
            reduced: (5, 100),
        },
    },
    TaskInfo {
        name: "hopper",
        aliases: &[],
        title: "Hopper",
        gym_id: "Hopper-v4 (gym 0.26.2)",
        simulator: "MuJoCo",
        params: [
            Param {
                name: "thigh length",
                column: "thigh_length",
                unit: "m",
            },
            Param {
                name: "leg length",
                column: "leg_length",
                unit: "m",
            },
        ],
        // No paper numbers exist for Hopper: every preset is the reference grid, gym's body
        // first, both lengths growing by 0.05 m a cell (to 1.3 and 1.35 m: see
        // docs/fidelity.md, "Hopper").
        grid_reference: GridAxes {
            start: [0.45, 0.5],
            step: [0.05, 0.05],
        },
        grid_paper: GridAxes {
            start: [0.45, 0.5],
            step: [0.05, 0.05],
        },
        grid_paper_swapped: GridAxes {
            start: [0.45, 0.5],
            step: [0.05, 0.05],
        },
        default_body: [0.45, 0.5],
        network: [11, 10, 3],
        n_step: 1000,
        threshold: 1000.0,
        stdev_init: 0.1,
        study: StudyDefaults {
            small_runs: 3,
            small_generations: 100,
            compares_schedules: false,
            compare_small: (0, 0),
            compare_paper: (0, 0),
            reduced: (5, 100),
        },
    },
];

/// A task: a handle on its [`TABLE`] entry. Ordered as the table (the paper's order);
/// written and read as its name.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Task(u8);

const fn same(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The task named `name` (a compile-time error in a `const` when there is none).
const fn named(name: &str) -> Task {
    let mut i = 0;
    while i < TABLE.len() {
        if same(TABLE[i].name, name) {
            return Task(i as u8);
        }
        i += 1;
    }
    panic!("no task of that name in registry::TABLE")
}

/// Every task, in table order.
pub const ALL: [Task; TABLE.len()] = {
    let mut all = [Task(0); TABLE.len()];
    let mut i = 0;
    while i < TABLE.len() {
        all[i] = Task(i as u8);
        i += 1;
    }
    all
};

/// CartPole.
pub const CARTPOLE: Task = named("cartpole");
/// BipedalWalker.
pub const BIPED: Task = named("biped");
/// Ant.
pub const ANT: Task = named("ant");
/// Walker2d.
pub const WALKER2D: Task = named("walker2d");
/// Hopper.
pub const HOPPER: Task = named("hopper");

impl Task {
    /// Every task, in table order.
    pub fn all() -> impl Iterator<Item = Task> {
        ALL.into_iter()
    }

    /// Its facts.
    pub fn info(self) -> &'static TaskInfo {
        &TABLE[self.0 as usize]
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        self.info().name
    }

    /// Position in [`TABLE`].
    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// The task whose name or alias is `s` (case-insensitive).
    ///
    /// # Errors
    /// [`Error::UnknownTask`] listing the known names.
    pub fn parse(s: &str) -> Result<Task, Error> {
        let lower = s.to_ascii_lowercase();
        Task::all()
            .find(|t| t.name() == lower || t.info().aliases.contains(&lower.as_str()))
            .ok_or_else(|| Error::UnknownTask(s.to_string()))
    }
}

impl fmt::Debug for Task {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Task({})", self.name())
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
        Task::parse(s)
    }
}

impl Serialize for Task {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Task {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Task::parse(&name).map_err(serde::de::Error::custom)
    }
}

#[cfg(feature = "clap")]
impl clap::ValueEnum for Task {
    fn value_variants<'a>() -> &'a [Self] {
        &ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        let info = self.info();
        Some(
            clap::builder::PossibleValue::new(info.name)
                .aliases(info.aliases.iter().copied())
                .help(info.title),
        )
    }
}

/// What can go wrong looking a task up.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// No task has this name.
    #[error("unknown task `{0}`: expected one of {names}", names = names())]
    UnknownTask(String),
    /// No grid preset has this name.
    #[error("unknown grid preset `{0}`: expected `reference`, `paper` or `paper-swapped`")]
    UnknownPreset(String),
}

fn names() -> String {
    Task::all().map(Task::name).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_parse_back() {
        let mut seen = std::collections::HashSet::new();
        for t in Task::all() {
            let info = t.info();
            for n in std::iter::once(info.name).chain(info.aliases.iter().copied()) {
                assert!(seen.insert(n), "name `{n}` used twice");
                assert_eq!(Task::parse(n).unwrap(), t);
                assert_eq!(Task::parse(&n.to_ascii_uppercase()).unwrap(), t);
            }
            let json = serde_json::to_string(&t).unwrap();
            assert_eq!(json, format!("\"{}\"", info.name));
            assert_eq!(serde_json::from_str::<Task>(&json).unwrap(), t);
        }
        let e = Task::parse("nosuchtask").unwrap_err();
        let listed: Vec<&str> = TABLE.iter().map(|t| t.name).collect();
        assert!(e.to_string().contains(&listed.join(", ")), "{e}");
        assert!(e.to_string().contains("hopper"), "{e}");
        assert!(serde_json::from_str::<Task>("\"nosuchtask\"").is_err());
    }

    #[test]
    fn the_paper_facts() {
        let params = |t: Task| {
            let [i, h, o] = t.info().network;
            (i + 1) * h + (h + 1) * o
        };
        // The paper's four tasks (§4.2), then Hopper (ours: docs/fidelity.md, "Hopper").
        for (task, threshold, n_params) in [
            (CARTPOLE, 800.0, 121),
            (BIPED, 280.0, 584),
            (ANT, 1800.0, 728),
            (WALKER2D, 1800.0, 246),
            (HOPPER, 1000.0, 153),
        ] {
            assert_eq!(task.info().threshold, threshold, "{task}");
            assert_eq!(params(task), n_params, "{task}");
        }
        assert_eq!(ANT.info().stdev_init, 0.01);
        assert_eq!(BIPED.info().n_step, 1600);
        assert!(CARTPOLE < BIPED && BIPED < ANT && ANT < WALKER2D && WALKER2D < HOPPER);
        assert_eq!(Task::all().count(), TABLE.len());
    }

    #[test]
    fn the_default_body_is_the_first_reference_cell() {
        for t in Task::all() {
            let info = t.info();
            assert_eq!(info.default_body, info.grid_reference.start, "{t}");
            for p in info.params {
                assert!(!p.column.contains(' ') && !p.unit.is_empty(), "{t}");
            }
        }
    }
}
