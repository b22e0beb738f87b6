//! The command-line form of [`Overrides`] and of a body set (feature `clap`): the flags every
//! front end that reads a command line takes the same way — `generalist evolve` and `study
//! plan` (its `-- FLAGS` for every run), `cargo xtask experiment|study -- FLAGS` — declared
//! once, with their help, next to the defaults they state.
//!
//! What the flags mean together is not decided here: [`Overrides::check`],
//! [`Overrides::check_used_by`] (no flag that means nothing for the run's algorithm or
//! schedule) and [`BodyFlags::selection`] hold those rules for every front end, the Python
//! package included.

use std::path::PathBuf;

use clap::Args;
use evo::{Algo, IncrementalOrder, NetworkVariant, ScheduleKind, SplitRule, WalkNeighbourhood};
use registry::{GridPreset, Task};

use crate::bodies::{BodyFlags, BodySource};
use crate::{Error, Overrides, ResetPolicy};

/// Flags that set configuration fields (`generalist evolve`, every run of a study plan after
/// `--`, `cargo xtask experiment -- FLAGS`).
#[derive(Debug, Args, Default, Clone)]
pub struct ConfigFlags {
    /// Task (required unless --config names one).
    #[arg(long)]
    pub task: Option<Task>,
    /// Learning-set size, a square: 1, 16, 25, 49, 64, ... [default: 16]
    #[arg(long)]
    pub set_size: Option<usize>,
    /// Training schedule of the generalist (the baseline has none) [default: incremental]
    #[arg(long)]
    pub schedule: Option<ScheduleKind>,
    /// Algorithm [default: generalist]
    #[arg(long)]
    pub algo: Option<Algo>,
    /// Generation budget shared by all clusters, at most 10,000,000 [default: 5000, the
    /// paper's]
    #[arg(long)]
    pub generations: Option<usize>,
    /// Episode budget shared by all clusters: the run stops after the generation reaching it
    /// [default: none]
    #[arg(long)]
    pub max_evaluations: Option<u64>,
    /// Master seed of the run [default: 0]
    #[arg(long)]
    pub seed: Option<u64>,
    /// Grid start values: reference (authors' configs) or paper (paper text) [default:
    /// reference]
    #[arg(long)]
    pub grid: Option<GridPreset>,
    /// Network: reference (linear hidden layer) or paper (tanh everywhere) [default:
    /// reference]
    #[arg(long)]
    pub network: Option<NetworkVariant>,
    /// Episode start: reference (seed-0 state every episode) or seeded [default: reference]
    #[arg(long)]
    pub reset: Option<ResetPolicy>,
    /// Reward at which a cluster stops, and below which the generalist may branch (refused
    /// where neither reads it) [default: the task's threshold in the paper]
    #[arg(long, allow_hyphen_values = true)]
    pub threshold: Option<f64>,
    /// Run the whole budget: do not stop a cluster at the threshold.
    #[arg(long)]
    pub no_threshold_stop: bool,
    /// Branching patience in generations (the generalist's; the baseline never branches)
    /// [default: ⌈6 % of the budget left when a cluster
    /// starts⌉]
    #[arg(long)]
    pub patience: Option<usize>,
    /// A cluster of one morphology on stagnation: stop (paper: σ = 0, no outlier, it ends) or
    /// continue (reference code: no test, it runs to the threshold or the budget) [default:
    /// stop]
    #[arg(long)]
    pub single_stagnation: Option<evo::SingleStagnation>,
    /// Outlier rule of the generalist's branching: strict (reference code) or nonstrict
    /// (paper) [default: strict]
    #[arg(long)]
    pub split: Option<SplitRule>,
    /// Recompute the generalist's mean and std after a split (the reference does not; the
    /// baseline never splits).
    #[arg(long)]
    pub refresh_after_split: bool,
    /// When a candidate replaces the kept generalist (and the baseline's kept best): better
    /// (a strictly greater mean on M; the reference code) or better-or-equal (also on a tie;
    /// the authors' older code) [default: better]
    #[arg(long)]
    pub replace: Option<evo::ReplaceRule>,
    /// When a stagnating cluster of the generalist may branch: below-threshold (only while the kept
    /// generalist's mean is below the threshold) or always (the reference code's stagnation
    /// test) [default: below-threshold]
    #[arg(long)]
    pub branch_gate: Option<evo::BranchGate>,
    /// xNES population size, 2 to 10,000 [default: 4 + ⌊3 ln d⌋, d the controller's
    /// parameters]
    #[arg(long)]
    pub popsize: Option<usize>,
    /// xNES initial standard deviation [default: 0.1; Ant 0.01]
    #[arg(long)]
    pub stdev_init: Option<f64>,
    /// Incremental schedule's order: param2-fastest (reference code; the paper read with
    /// Fig. 1's axes, x = the Biped's leg length) or param1-fastest (the other reading);
    /// refused under another schedule [default: param2-fastest]
    #[arg(long)]
    pub incremental_order: Option<IncrementalOrder>,
    /// Random walks' moves: compass (exactly s cells) or up-to (up to s in each coordinate);
    /// walk5's only (for walk1 both are the same moves) [default: compass]
    #[arg(long)]
    pub walk_neighbourhood: Option<WalkNeighbourhood>,
    /// The walks' graph of a --bodies file or a --sample: each body joined to its K nearest
    /// (span-normalised units), both ways, for walk1 and walk5; refused on the grid and on a
    /// lattice, which walk on their axes [default: 2 per parameter of the space]
    #[arg(long, value_name = "K")]
    pub graph_neighbours: Option<usize>,
    /// The ensemble's `nearest` score, recorded for the run's scoring: the learning body
    /// nearest in physical units, grid indices or span units (each parameter divided by its
    /// span; body sets: span only) [default: physical on the grid, span on body sets]
    #[arg(long)]
    pub nearest: Option<crate::NearestMetric>,
    /// The biped's Box2D: pybox2d (2.3, the paper's physics) or debian (the system's 2.4.1)
    /// [default: pybox2d]
    #[arg(long)]
    pub box2d: Option<registry::Box2dBackend>,
}

impl ConfigFlags {
    /// The overrides these flags give (no body set: [`BodySetFlags`] names it).
    pub fn overrides(&self) -> Overrides {
        Overrides {
            task: self.task,
            set_size: self.set_size,
            schedule: self.schedule,
            algo: self.algo,
            generations: self.generations,
            max_evaluations: self.max_evaluations,
            seed: self.seed,
            grid: self.grid,
            network: self.network,
            reset: self.reset,
            threshold: self.threshold,
            stop_at_threshold: self.no_threshold_stop.then_some(false),
            patience: self.patience,
            single_stagnation: self.single_stagnation,
            split: self.split,
            refresh_after_split: self.refresh_after_split.then_some(true),
            replace: self.replace,
            branch_gate: self.branch_gate,
            popsize: self.popsize,
            stdev_init: self.stdev_init,
            incremental_order: self.incremental_order,
            walk_neighbourhood: self.walk_neighbourhood,
            graph_neighbours: self.graph_neighbours,
            nearest: self.nearest,
            box2d: self.box2d,
            bodies: None,
        }
    }
}

/// The evolve flags after a plan's `--` (`generalist study plan TASK -- FLAGS`, `cargo xtask
/// study|experiment ... -- FLAGS`), read as `generalist evolve` reads them.
///
/// # Errors
/// clap's error for flags that do not parse (`render` it for the reader).
pub fn parse_extra<S: AsRef<str>>(args: &[S]) -> Result<Overrides, clap::Error> {
    use clap::Parser;
    #[derive(Parser)]
    #[command(name = "--", no_binary_name = true)]
    struct Extra {
        #[command(flatten)]
        flags: ConfigFlags,
    }
    Extra::try_parse_from(args.iter().map(AsRef::as_ref)).map(|e| e.flags.overrides())
}

/// A body set beyond the paper's grid, in one of the task's body spaces (`generalist spaces`).
///
/// At most one of them names the set, and `--lattice-order` needs `--lattice`: the rule is
/// [`BodyFlags::selection`]'s, the same for every front end.
#[derive(Debug, Args, Default, Clone)]
pub struct BodySetFlags {
    /// A CSV file of bodies: a header of the space's column names (`generalist spaces`), one
    /// body per line.
    #[arg(long, value_name = "FILE")]
    pub bodies: Option<PathBuf>,
    /// A lattice, one START:STEP:COUNT per parameter of the space in the space's order,
    /// comma-separated (e.g. 0.2:0.1:4,0.4:0.1:4); the first axis outermost unless
    /// --lattice-order says otherwise.
    #[arg(long, value_name = "AXES", allow_hyphen_values = true)]
    pub lattice: Option<morph::LatticeSpec>,
    /// The order --lattice's axes vary in, by parameter column, comma-separated: the first
    /// outermost, the last fastest (the order the incremental schedule visits the bodies in);
    /// every parameter once (e.g. pole_half_length,pole_mass). Recorded in the configuration
    /// [default: the space's own order, its last parameter fastest]
    #[arg(long, value_name = "NAMES")]
    pub lattice_order: Option<morph::LatticeOrder>,
    /// A seeded sample inside the parameters' spans: N:SEED (uniform) or lhs:N:SEED (Latin
    /// hypercube).
    #[arg(long, value_name = "SPEC")]
    pub sample: Option<morph::SampleSpec>,
}

impl BodySetFlags {
    /// The body set asked for, if any.
    ///
    /// # Errors
    /// As [`BodyFlags::selection`].
    pub fn selection(&self) -> Result<Option<morph::Selection>, Error> {
        self.flags().selection()
    }

    /// The body set asked for in the body space `space`, if any.
    ///
    /// # Errors
    /// As [`BodyFlags::selection`].
    pub fn source(&self, space: &str) -> Result<Option<BodySource>, Error> {
        self.flags().source(space)
    }

    fn flags(&self) -> BodyFlags {
        BodyFlags {
            bodies: self.bodies.clone().map(morph::Selection::File),
            lattice: self.lattice.clone(),
            lattice_order: self.lattice_order.clone(),
            sample: self.sample,
        }
    }
}
