//! `registry`: what each task is — its name, body spaces (each parameter's unit, default,
//! range, span and what it sets), grid presets, default body, controller layout, episode length, thresholds and study defaults — declared once, in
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

pub mod names;
pub mod space;
pub mod vocab;
pub use names::{parse_name, UnknownName};
use space::limb;
pub use space::{BodySpace, MAX_PARAMS, PAPER};
pub use vocab::{Algo, Box2dBackend, ScheduleKind, StopReason};

/// One body parameter of a task: what it is called, its unit, the values it accepts, the
/// paper's range of variation for it, and what it sets in the model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Param {
    /// Human name, e.g. `pole mass`.
    pub name: &'static str,
    /// Column name in tidy tables (`runs.csv`, `scores.csv`) and body files, e.g. `pole_mass`.
    pub column: &'static str,
    /// Unit, e.g. `kg`, `m`, `px`.
    pub unit: &'static str,
    /// The gym default body's value.
    pub default: f64,
    /// The values a body may take, inclusive: a body file or a sample outside them is refused
    /// before any model is built (the builders refuse impossible combinations on their own).
    pub range: [f64; 2],
    /// The paper's range of variation, inclusive: the extent of the union of the grid presets'
    /// global grids for the parameter this one varies (its own choice for a parameter the
    /// paper does not vary). Samples are drawn from it and distances are normalised by its width.
    pub span: [f64; 2],
    /// What the value sets in the model, in words.
    pub maps: &'static str,
    /// The quantity it is: the column of the paper parameter it is a copy of (a per-limb
    /// parameter keeps its paper parameter's), or its own column for a quantity the paper
    /// does not vary. A paper body embeds into any space through it.
    pub quantity: &'static str,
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
    /// The medium budget (`--budget medium`): sized so that the set-size claims can be
    /// decided (`None` where the paper's budget is already cheap: CartPole).
    pub medium: Option<MediumBudget>,
}

/// A study sized to decide the paper's set-size claims (`--budget medium`): the smallest
/// against the largest learning set that fit, enough runs for a test, a generation budget at
/// which the |M| = 1 runs learn the task (measured on the default body), and a fixed patience
/// long enough that generations and clusters measure the method rather than the preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MediumBudget {
    /// Runs per set size.
    pub runs: usize,
    /// The learning-set sizes.
    pub sizes: &'static [usize],
    /// Generations of every run.
    pub generations: usize,
    /// The fixed branching patience in generations.
    pub patience: usize,
    /// The median default-body reward the |M| = 1 runs are sized to reach (the floor that
    /// says they learned the task).
    pub floor: u32,
}

/// How Gymnasium presents a task (the Python package's `gymnasium.Env` copies it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GymFacts {
    /// The `max_episode_steps` Gymnasium registers it with (its `TimeLimit`).
    pub max_episode_steps: usize,
    /// The observation space.
    pub obs: ObsSpace,
    /// The action space.
    pub action: GymAction,
}

/// A task's observation space in Gymnasium: a `Box`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObsSpace {
    /// `float32` (Box2D and classic-control tasks) rather than `float64` (MuJoCo).
    pub float32: bool,
    /// The upper bound of each value (`None`: unbounded).
    pub high: Option<&'static [f64]>,
    /// The lower bound of each value where it is not `-high` (the Biped's foot contacts are
    /// `[0, 5]`); `None`: `-high`.
    pub low: Option<&'static [f64]>,
}

/// A task's action space in Gymnasium.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GymAction {
    /// `Discrete(n)`: action `k` is the controller output `values[k]`.
    Discrete(&'static [f64]),
    /// A `float32` `Box` with the same bounds for every action.
    Box {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// A `float32` `Box` of the MuJoCo model's actuator control ranges.
    CtrlRange,
}

/// Gymnasium's BipedalWalker observation bounds: hull angle, angular and linear velocities,
/// then per leg hip angle and speed, knee angle and speed, contact; then 10 lidar fractions.
const BIPED_OBS_HIGH: [f64; 24] = {
    let pi = std::f64::consts::PI;
    let mut h = [1.0; 24];
    let head = [
        pi, 5.0, 5.0, 5.0, pi, 5.0, pi, 5.0, 5.0, pi, 5.0, pi, 5.0, 5.0,
    ];
    let mut k = 0;
    while k < head.len() {
        h[k] = head[k];
        k += 1;
    }
    h
};

/// The lower bounds of [`BIPED_OBS_HIGH`]'s values: `-high`, but each leg's ground contact
/// (values 8 and 13), which Gymnasium bounds below by 0.
const BIPED_OBS_LOW: [f64; 24] = {
    let mut l = [0.0; 24];
    let mut k = 0;
    while k < 24 {
        l[k] = if k == 8 || k == 13 {
            0.0
        } else {
            -BIPED_OBS_HIGH[k]
        };
        k += 1;
    }
    l
};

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
    /// What the task is, in one line (the `--task` help: [`TaskInfo::help`]).
    pub about: &'static str,
    /// How Gymnasium presents that task: its step limit and spaces (the Python package's envs).
    pub gym: GymFacts,
    /// What simulates it.
    pub simulator: &'static str,
    /// Every body space of the task, the paper's ([`PAPER`]) first. Append new spaces at the
    /// end: a body's space is stored as its position here.
    pub spaces: &'static [BodySpace],
    /// Grid of the authors' configs ([`GridPreset::Reference`]).
    pub grid_reference: GridAxes,
    /// Grid of the paper's text as it pairs its numbers ([`GridPreset::Paper`]).
    pub grid_paper: GridAxes,
    /// The paper's start values read the other way round ([`GridPreset::PaperSwapped`]);
    /// the same as `grid_paper` where the text is not ambiguous.
    pub grid_paper_swapped: GridAxes,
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

    /// Body parameter 1 (outer grid axis) and 2 (inner grid axis): those of the paper's
    /// space, the first of `spaces`.
    pub fn params(&self) -> [Param; 2] {
        let p = self.spaces[0].params;
        [p[0], p[1]]
    }

    /// The gym default body in the paper's space: its parameters' defaults.
    pub fn default_body(&self) -> [f64; 2] {
        self.params().map(|p| p.default)
    }

    /// The body space named `name` (case-insensitive), with its position in `spaces`.
    ///
    /// # Errors
    /// [`Error::UnknownSpace`] listing the task's spaces.
    pub fn space(&self, name: &str) -> Result<(usize, &'static BodySpace), Error> {
        let lower = name.to_ascii_lowercase().replace('_', "-");
        self.spaces
            .iter()
            .enumerate()
            .find(|(_, s)| s.name == lower)
            .ok_or_else(|| Error::UnknownSpace {
                task: self.name,
                name: name.to_string(),
                known: self
                    .spaces
                    .iter()
                    .map(|s| s.name)
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// The `--task` help line: title, gym task and what it is, e.g. `Hopper: Hopper-v4 (gym
    /// 0.26.2), hop forward on one leg in the plane (not in the paper)`.
    pub fn help(&self) -> String {
        format!("{}: {}, {}", self.title, self.gym_id, self.about)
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

// The tasks' body parameters, each declared once; per-limb spaces copy them under their own
// names (`limb`), so a symmetric point of a per-limb space has the paper's values.
const POLE_MASS: Param = Param {
    name: "pole mass",
    column: "pole_mass",
    unit: "kg",
    default: 0.1,
    range: [0.001, 1000.0],
    span: [0.1, 1.8],
    maps: "the pole's mass (gym `masspole`)",
    quantity: "pole_mass",
};
const POLE_HALF_LENGTH: Param = Param {
    name: "pole half-length",
    column: "pole_half_length",
    unit: "m",
    default: 0.5,
    range: [0.001, 1000.0],
    span: [0.1, 2.2],
    maps: "half the pole's length (gym `length`)",
    quantity: "pole_half_length",
};
const CART_MASS: Param = Param {
    name: "cart mass",
    column: "cart_mass",
    unit: "kg",
    default: 1.0,
    range: [0.001, 1000.0],
    span: [0.5, 2.0],
    maps: "the cart's mass (gym `masscart`; the paper keeps gym's 1.0; the span is ours)",
    quantity: "cart_mass",
};
const LEG_WIDTH: Param = Param {
    name: "leg width",
    column: "leg_width",
    unit: "px",
    default: 8.0,
    range: [1.0, 200.0],
    span: [5.0, 39.0],
    maps: "gym's LEG_W of both legs' upper segments (the lower ones are 0.8 of it), px at SCALE 30",
    quantity: "leg_width",
};
const LEG_HEIGHT: Param = Param {
    name: "leg height",
    column: "leg_height",
    unit: "px",
    default: 34.0,
    range: [1.0, 200.0],
    span: [5.0, 68.0],
    maps: "gym's LEG_H of both legs' upper and lower segments, px at SCALE 30",
    quantity: "leg_height",
};
const UPPER_LEG: Param = Param {
    name: "upper leg",
    column: "upper_leg",
    unit: "m",
    default: 0.2,
    range: [0.01, 10.0],
    span: [0.2, 1.9],
    maps: "the x/y extent of each leg's upper segment (`*_leg_geom` fromto; its length is √2 times it)",
    quantity: "upper_leg",
};
const LOWER_LEG: Param = Param {
    name: "lower leg",
    column: "lower_leg",
    unit: "m",
    default: 0.4,
    range: [0.01, 10.0],
    span: [0.4, 2.1],
    maps: "the x/y extent of each leg's lower segment (`*_ankle_geom` fromto)",
    quantity: "lower_leg",
};
const THIGH_HALF_LENGTH: Param = Param {
    name: "thigh half-length",
    column: "thigh_half_length",
    unit: "m",
    default: 0.225,
    range: [0.01, 10.0],
    span: [0.225, 0.65],
    maps: "half the thigh capsule's length (`thigh_geom`), both legs",
    quantity: "thigh_half_length",
};
const LEG_HALF_LENGTH: Param = Param {
    name: "leg half-length",
    column: "leg_half_length",
    unit: "m",
    default: 0.25,
    range: [0.01, 10.0],
    span: [0.25, 1.1],
    maps: "half the shin capsule's length (`leg_geom`), both legs",
    quantity: "leg_half_length",
};
const FOOT_HALF_LENGTH: Param = Param {
    name: "foot half-length",
    column: "foot_half_length",
    unit: "m",
    default: 0.1,
    range: [0.01, 10.0],
    span: [0.05, 0.2],
    maps: "half the foot capsule's length (`foot_geom`; gym's 0.1 in the paper; the span is ours)",
    quantity: "foot_half_length",
};

const CARTPOLE_SPACES: &[BodySpace] = &[
    BodySpace {
        name: PAPER,
        about: "pole mass × pole half-length (the paper's grid)",
        params: &[POLE_MASS, POLE_HALF_LENGTH],
    },
    BodySpace {
        name: "cart-mass",
        about: "the paper's two parameters and the cart's mass",
        params: &[POLE_MASS, POLE_HALF_LENGTH, CART_MASS],
    },
];
const BIPED_SPACES: &[BodySpace] = &[
    BodySpace {
        name: PAPER,
        about: "leg width × leg height, both legs alike (the paper's grid)",
        params: &[LEG_WIDTH, LEG_HEIGHT],
    },
    BodySpace {
        name: "left-right",
        about: "each leg's own width and height",
        params: &[
            limb(LEG_WIDTH, "left leg width", "left_leg_width"),
            limb(LEG_HEIGHT, "left leg height", "left_leg_height"),
            limb(LEG_WIDTH, "right leg width", "right_leg_width"),
            limb(LEG_HEIGHT, "right leg height", "right_leg_height"),
        ],
    },
];
const ANT_SPACES: &[BodySpace] = &[
    BodySpace {
        name: PAPER,
        about: "upper × lower leg, all four legs alike (the paper's grid)",
        params: &[UPPER_LEG, LOWER_LEG],
    },
    BodySpace {
        name: "per-leg",
        about: "each leg's own upper and lower segment, in ant.xml's order: front left, front right, back left, back right",
        params: &[
            limb(UPPER_LEG, "front-left upper leg", "front_left_upper_leg"),
            limb(LOWER_LEG, "front-left lower leg", "front_left_lower_leg"),
            limb(UPPER_LEG, "front-right upper leg", "front_right_upper_leg"),
            limb(LOWER_LEG, "front-right lower leg", "front_right_lower_leg"),
            limb(UPPER_LEG, "back-left upper leg", "back_left_upper_leg"),
            limb(LOWER_LEG, "back-left lower leg", "back_left_lower_leg"),
            limb(UPPER_LEG, "back-right upper leg", "back_right_upper_leg"),
            limb(LOWER_LEG, "back-right lower leg", "back_right_lower_leg"),
        ],
    },
];
const WALKER2D_SPACES: &[BodySpace] = &[
    BodySpace {
        name: PAPER,
        about: "thigh × leg half-length, both legs alike (the paper's grid)",
        params: &[THIGH_HALF_LENGTH, LEG_HALF_LENGTH],
    },
    BodySpace {
        name: "left-right",
        about: "each leg's own thigh, leg and foot, right (walker2d.xml's first) then left",
        params: &[
            limb(
                THIGH_HALF_LENGTH,
                "right thigh half-length",
                "right_thigh_half_length",
            ),
            limb(
                LEG_HALF_LENGTH,
                "right leg half-length",
                "right_leg_half_length",
            ),
            limb(
                FOOT_HALF_LENGTH,
                "right foot half-length",
                "right_foot_half_length",
            ),
            limb(
                THIGH_HALF_LENGTH,
                "left thigh half-length",
                "left_thigh_half_length",
            ),
            limb(
                LEG_HALF_LENGTH,
                "left leg half-length",
                "left_leg_half_length",
            ),
            limb(
                FOOT_HALF_LENGTH,
                "left foot half-length",
                "left_foot_half_length",
            ),
        ],
    },
];
const THIGH_LENGTH: Param = Param {
    name: "thigh length",
    column: "thigh_length",
    unit: "m",
    default: 0.45,
    range: [0.01, 10.0],
    span: [0.45, 1.3],
    maps: "the thigh capsule's length end to end (`thigh_geom`)",
    quantity: "thigh_length",
};
const LEG_LENGTH: Param = Param {
    name: "leg length",
    column: "leg_length",
    unit: "m",
    default: 0.5,
    range: [0.01, 10.0],
    span: [0.5, 1.35],
    maps: "the shin capsule's length end to end (`leg_geom`)",
    quantity: "leg_length",
};
const FOOT_LENGTH: Param = Param {
    name: "foot length",
    column: "foot_length",
    unit: "m",
    default: 0.39,
    range: [0.01, 10.0],
    span: [0.2, 0.8],
    maps: "the foot capsule's length end to end (`foot_geom`; gym's 0.39 in the two-parameter space; the span is ours)",
    quantity: "foot_length",
};
const HOPPER_SPACES: &[BodySpace] = &[
    BodySpace {
        name: PAPER,
        about: "thigh × leg length, gym's foot (the paper-style grid; the paper has no Hopper)",
        params: &[THIGH_LENGTH, LEG_LENGTH],
    },
    BodySpace {
        name: "thigh-leg-foot",
        about: "thigh, leg and foot length",
        params: &[THIGH_LENGTH, LEG_LENGTH, FOOT_LENGTH],
    },
];

const THIGH_SCALE: Param = Param {
    name: "thigh scale",
    column: "thigh_scale",
    unit: "x",
    default: 1.0,
    range: [0.01, 10.0],
    span: [1.0, 2.7],
    maps: "both thighs' capsule length, times gym's (`bthigh` 0.29 m, `fthigh` 0.266 m; the shin hangs from its end)",
    quantity: "thigh_scale",
};
const SHIN_SCALE: Param = Param {
    name: "shin scale",
    column: "shin_scale",
    unit: "x",
    default: 1.0,
    range: [0.01, 10.0],
    span: [1.0, 2.7],
    maps: "both shins' capsule length, times gym's (`bshin` 0.3 m, `fshin` 0.212 m; the foot hangs from its end)",
    quantity: "shin_scale",
};
const FOOT_SCALE: Param = Param {
    name: "foot scale",
    column: "foot_scale",
    unit: "x",
    default: 1.0,
    range: [0.01, 10.0],
    span: [0.5, 2.0],
    maps: "the foot capsule's length, times gym's (`bfoot` 0.188 m, `ffoot` 0.14 m; gym's in the two-parameter space; the span is ours)",
    quantity: "foot_scale",
};
/// A per-segment copy of a HalfCheetah factor: `limb` with what this one segment's factor
/// sets (the paper parameter's `maps` speaks of both legs).
const fn segment(p: Param, name: &'static str, column: &'static str, maps: &'static str) -> Param {
    Param {
        maps,
        ..limb(p, name, column)
    }
}
const HALFCHEETAH_SPACES: &[BodySpace] = &[
    BodySpace {
        name: PAPER,
        about: "thigh × shin scale, both legs alike, gym's feet (the paper-style grid; the paper has no HalfCheetah)",
        params: &[THIGH_SCALE, SHIN_SCALE],
    },
    BodySpace {
        name: "per-segment",
        about: "each segment's own scale, in half_cheetah.xml's order: back thigh, shin, foot, then the front leg's",
        params: &[
            segment(THIGH_SCALE, "back thigh scale", "bthigh_scale", "the back thigh's capsule length, times gym's (`bthigh`, 0.29 m)"),
            segment(SHIN_SCALE, "back shin scale", "bshin_scale", "the back shin's capsule length, times gym's (`bshin`, 0.3 m)"),
            segment(FOOT_SCALE, "back foot scale", "bfoot_scale", "the back foot's capsule length, times gym's (`bfoot`, 0.188 m)"),
            segment(THIGH_SCALE, "front thigh scale", "fthigh_scale", "the front thigh's capsule length, times gym's (`fthigh`, 0.266 m)"),
            segment(SHIN_SCALE, "front shin scale", "fshin_scale", "the front shin's capsule length, times gym's (`fshin`, 0.212 m)"),
            segment(FOOT_SCALE, "front foot scale", "ffoot_scale", "the front foot's capsule length, times gym's (`ffoot`, 0.14 m)"),
        ],
    },
];

/// Every task, in the paper's order. One entry per task; nothing else lists them.
pub const TABLE: &[TaskInfo] = &[
    TaskInfo {
        name: "cartpole",
        aliases: &["cart"],
        title: "CartPole",
        gym_id: "CartPole-v1 (gym 0.26.2)",
        about: "balance a pole on a cart",
        gym: GymFacts {
            max_episode_steps: 500,
            obs: ObsSpace {
                float32: true,
                high: Some(&[
                    4.8,
                    f64::INFINITY,
                    12.0 * 2.0 * std::f64::consts::PI / 360.0 * 2.0,
                    f64::INFINITY,
                ]),
                low: None,
            },
            action: GymAction::Discrete(&[-1.0, 1.0]),
        },
        simulator: "Euler integration in Rust",
        spaces: CARTPOLE_SPACES,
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
            medium: None,
        },
    },
    TaskInfo {
        name: "biped",
        aliases: &["bipedalwalker", "bipedal"],
        title: "BipedalWalker",
        gym_id: "BipedalWalker-v3 (gym 0.26.2)",
        about: "walk over rough ground on two legs",
        gym: GymFacts {
            max_episode_steps: 1600,
            obs: ObsSpace {
                float32: true,
                high: Some(&BIPED_OBS_HIGH),
                low: Some(&BIPED_OBS_LOW),
            },
            action: GymAction::Box {
                low: -1.0,
                high: 1.0,
            },
        },
        simulator: "Box2D",
        spaces: BIPED_SPACES,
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
            medium: BIPED_MEDIUM,
        },
    },
    TaskInfo {
        name: "ant",
        aliases: &[],
        title: "Ant",
        gym_id: "Ant-v4 (gym 0.26.2)",
        about: "walk forward on four legs",
        gym: GymFacts {
            max_episode_steps: 1000,
            obs: ObsSpace {
                float32: false,
                high: None,
                low: None,
            },
            action: GymAction::CtrlRange,
        },
        simulator: "MuJoCo",
        spaces: ANT_SPACES,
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
            medium: ANT_MEDIUM,
        },
    },
    TaskInfo {
        name: "walker2d",
        aliases: &["walker"],
        title: "Walker2d",
        gym_id: "Walker2d-v4 (gym 0.26.2)",
        about: "walk forward on two legs in the plane",
        gym: GymFacts {
            max_episode_steps: 1000,
            obs: ObsSpace {
                float32: false,
                high: None,
                low: None,
            },
            action: GymAction::CtrlRange,
        },
        simulator: "MuJoCo",
        spaces: WALKER2D_SPACES,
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
            medium: WALKER2D_MEDIUM,
        },
    },
    TaskInfo {
        name: "hopper",
        aliases: &[],
        title: "Hopper",
        gym_id: "Hopper-v4 (gym 0.26.2)",
        about: "hop forward on one leg in the plane (not in the paper)",
        gym: GymFacts {
            max_episode_steps: 1000,
            obs: ObsSpace {
                float32: false,
                high: None,
                low: None,
            },
            action: GymAction::CtrlRange,
        },
        simulator: "MuJoCo",
        spaces: HOPPER_SPACES,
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
            medium: HOPPER_MEDIUM,
        },
    },
    TaskInfo {
        name: "halfcheetah",
        aliases: &["cheetah"],
        title: "HalfCheetah",
        gym_id: "HalfCheetah-v4 (gym 0.26.2)",
        about: "run forward on two legs in the plane (not in the paper)",
        gym: GymFacts {
            max_episode_steps: 1000,
            obs: ObsSpace {
                float32: false,
                high: None,
                low: None,
            },
            action: GymAction::CtrlRange,
        },
        simulator: "MuJoCo",
        spaces: HALFCHEETAH_SPACES,
        // No paper numbers exist for HalfCheetah: every preset is the reference grid, gym's
        // body first, both factors growing by 0.1 a cell (to 2.7 times gym's segments: see
        // docs/fidelity.md, "HalfCheetah").
        grid_reference: GridAxes {
            start: [1.0, 1.0],
            step: [0.1, 0.1],
        },
        grid_paper: GridAxes {
            start: [1.0, 1.0],
            step: [0.1, 0.1],
        },
        grid_paper_swapped: GridAxes {
            start: [1.0, 1.0],
            step: [0.1, 0.1],
        },
        network: [17, 10, 6],
        n_step: 1000,
        threshold: 1500.0,
        stdev_init: 0.1,
        study: StudyDefaults {
            small_runs: 3,
            small_generations: 40,
            compares_schedules: false,
            compare_small: (0, 0),
            compare_paper: (0, 0),
            reduced: (5, 50),
            medium: HALFCHEETAH_MEDIUM,
        },
    },
];

/// The Biped's medium budget (`docs/fidelity.md`, "Locomotion studies that decide"): seed 1
/// passes 100 at generation 170 after a 110-generation stall; planned for a cluster (≈ 20
/// core-hours, it does not fit 2 cores).
const BIPED_MEDIUM: Option<MediumBudget> = Some(MediumBudget {
    runs: 10,
    sizes: &[1, 16],
    generations: 500,
    patience: 150,
    floor: 100,
});

/// Ant's medium budget (`docs/fidelity.md`, "Locomotion studies that decide"): planned for a cluster;
/// at ≈ 16 core-hours (every Ant episode runs all 1000 steps) it does not fit 2 cores.
const ANT_MEDIUM: Option<MediumBudget> = Some(MediumBudget {
    runs: 10,
    sizes: &[1, 16],
    generations: 300,
    patience: 60,
    floor: 500,
});

/// Walker2d's medium budget (`docs/fidelity.md`, "Locomotion studies that decide").
const WALKER2D_MEDIUM: Option<MediumBudget> = Some(MediumBudget {
    runs: 10,
    sizes: &[1, 16],
    generations: 300,
    patience: 100,
    floor: 1000,
});

/// Hopper's medium budget (`docs/fidelity.md`, "Locomotion studies that decide").
const HOPPER_MEDIUM: Option<MediumBudget> = Some(MediumBudget {
    runs: 10,
    sizes: &[1, 16],
    generations: 600,
    patience: 200,
    floor: 1000,
});

/// HalfCheetah's medium budget (`docs/fidelity.md`, "Locomotion studies that decide"): seeds
/// 1–3 pass 1000 by generation 12 and the threshold at generations 6, 31 and 192, seed 3 after
/// a stall of 156 generations at 1468 (hence h = 200).
const HALFCHEETAH_MEDIUM: Option<MediumBudget> = Some(MediumBudget {
    runs: 10,
    sizes: &[1, 16],
    generations: 400,
    patience: 200,
    floor: 1000,
});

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
/// HalfCheetah.
pub const HALFCHEETAH: Task = named("halfcheetah");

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

    /// The task's body spaces as `generalist spaces` lists them: a line per space (its name,
    /// what it varies, how many parameters), then an indented line per parameter (its column,
    /// unit, default, accepted range, the paper's span and what it sets in the model).
    pub fn spaces_listing(self) -> String {
        let mut out = String::new();
        for s in self.info().spaces {
            out.push_str(&format!(
                "{self} {}: {} ({} parameters)\n",
                s.name,
                s.about,
                s.params.len()
            ));
            for p in s.params {
                out.push_str(&format!(
                    "    {:<30} {} default {}, range [{}, {}], span [{}, {}]: {}\n",
                    p.column,
                    p.unit,
                    p.default,
                    p.range[0],
                    p.range[1],
                    p.span[0],
                    p.span[1],
                    p.maps
                ));
            }
        }
        out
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
                .help(info.help()),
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
    /// The task has no body space of this name.
    #[error("{task} has no body space `{name}`: expected one of {known}")]
    UnknownSpace {
        /// The task.
        task: &'static str,
        /// The name asked for.
        name: String,
        /// The task's spaces.
        known: String,
    },
    /// No grid preset has this name.
    #[error("unknown grid preset `{0}`: expected `reference`, `paper` or `paper-swapped`")]
    UnknownPreset(String),
}

fn names() -> String {
    Task::all().map(Task::name).collect::<Vec<_>>().join(", ")
}

/// The parameters of a controller of `layout` `[inputs, hidden, outputs]`, a bias weight into
/// every neuron: `(in+1)·hid + (hid+1)·out`. The one place the count is written; the network
/// (`evo::Mlp`) and the benches ask here.
pub const fn n_params(layout: [usize; 3]) -> usize {
    let [i, h, o] = layout;
    (i + 1) * h + (h + 1) * o
}

impl TaskInfo {
    /// The parameters of this task's controller ([`n_params`] of [`TaskInfo::network`]).
    pub const fn n_params(&self) -> usize {
        n_params(self.network)
    }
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
        let params = |t: Task| t.info().n_params();
        // The paper's four tasks (§4.2), then Hopper and HalfCheetah (ours: docs/fidelity.md,
        // "Hopper", "HalfCheetah").
        for (task, threshold, n_params) in [
            (CARTPOLE, 800.0, 121),
            (BIPED, 280.0, 584),
            (ANT, 1800.0, 728),
            (WALKER2D, 1800.0, 246),
            (HOPPER, 1000.0, 153),
            (HALFCHEETAH, 1500.0, 246),
        ] {
            assert_eq!(task.info().threshold, threshold, "{task}");
            assert_eq!(params(task), n_params, "{task}");
        }
        assert_eq!(ANT.info().stdev_init, 0.01);
        assert_eq!(BIPED.info().n_step, 1600);
        assert!(CARTPOLE < BIPED && BIPED < ANT && ANT < WALKER2D && WALKER2D < HOPPER);
        assert!(HOPPER < HALFCHEETAH);
        assert_eq!(Task::all().count(), TABLE.len());
    }

    #[test]
    fn every_space_is_well_formed_and_the_first_is_the_papers() {
        for t in Task::all() {
            let info = t.info();
            assert_eq!(info.spaces[0].name, PAPER, "{t}");
            assert_eq!(
                info.spaces[0].params.len(),
                2,
                "{t}: the paper's space is 2-D"
            );
            let mut names = std::collections::HashSet::new();
            for space in info.spaces {
                assert!(names.insert(space.name), "{t}: space {} twice", space.name);
                assert!(!space.params.is_empty() && space.params.len() <= MAX_PARAMS);
                assert_eq!(info.space(space.name).unwrap().1, space);
                let mut columns = std::collections::HashSet::new();
                for p in space.params {
                    assert!(
                        columns.insert(p.column),
                        "{t}/{}: {} twice",
                        space.name,
                        p.column
                    );
                    let [lo, hi] = p.range;
                    let [a, b] = p.span;
                    assert!(lo > 0.0 && lo <= a && a < b && b <= hi, "{t}: {}", p.name);
                    assert!(a <= p.default && p.default <= b, "{t}: {}", p.name);
                    // A per-limb parameter is a paper quantity under another name: a symmetric
                    // point of its space is a body of the paper's space.
                    if let Some(q) = info.params().iter().find(|q| q.quantity == p.quantity) {
                        assert_eq!(
                            (q.unit, q.default, q.range, q.span),
                            (p.unit, p.default, p.range, p.span),
                            "{t}: {} copies {}",
                            p.name,
                            q.name
                        );
                    } else {
                        // A quantity the paper does not vary: its column names it.
                        assert!(p.column.ends_with(p.quantity), "{t}: {}", p.name);
                    }
                }
            }
            assert!(info.space("no-such-space").is_err());
        }
        let e = ANT.info().space("per_arm").unwrap_err().to_string();
        assert!(
            e.contains("ant has no body space `per_arm`") && e.contains("paper, per-leg"),
            "{e}"
        );
        assert_eq!(ANT.info().space("PER_LEG").unwrap().0, 1);
        let ant = ANT.info();
        let legs = ant.spaces[1].embed(&ant.spaces[0], [0.3, 0.6]);
        assert_eq!(legs, [0.3, 0.6, 0.3, 0.6, 0.3, 0.6, 0.3, 0.6]);
        let cart = CARTPOLE.info();
        let three = cart.spaces[1].embed(&cart.spaces[0], [0.7, 1.1]);
        assert_eq!(three[..3], [0.7, 1.1, 1.0]);
    }

    #[test]
    fn the_paper_spans_are_the_union_of_the_presets_global_grids() {
        // 18 cells per axis (morph::GLOBAL_SIDE): the last is 17 steps from the start.
        for t in Task::all() {
            let info = t.info();
            for (k, p) in info.params().iter().enumerate() {
                let ends = GridPreset::ALL.map(|g| {
                    let axes = info.grid(g);
                    [axes.start[k], axes.start[k] + 17.0 * axes.step[k]]
                });
                let lo = ends.iter().map(|e| e[0]).fold(f64::INFINITY, f64::min);
                let hi = ends.iter().map(|e| e[1]).fold(f64::NEG_INFINITY, f64::max);
                assert!(
                    (p.span[0] - lo).abs() < 1e-9 && (p.span[1] - hi).abs() < 1e-9,
                    "{t}: {} {:?} vs [{lo}, {hi}]",
                    p.name,
                    p.span
                );
            }
        }
    }

    #[test]
    fn the_default_body_is_the_first_reference_cell() {
        for t in Task::all() {
            let info = t.info();
            assert_eq!(info.default_body(), info.grid_reference.start, "{t}");
            for p in info.params() {
                assert!(!p.column.contains(' ') && !p.unit.is_empty(), "{t}");
            }
        }
    }
}
