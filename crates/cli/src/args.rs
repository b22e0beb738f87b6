//! Command-line syntax.
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// Evolve generalist controllers that keep working when a robot's body changes
/// (Triebold & Yaman, GECCO '24).
#[derive(Debug, Parser)]
#[command(name = "generalist", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Evolve controllers for a learning set and save the run directory.
    Evolve(Box<EvolveArgs>),
    /// Score a run's saved controllers on a morphology set (writes RUN/eval/SET.csv).
    Evaluate(EvaluateArgs),
    /// Run one episode and write a per-step trace.
    Rollout(RolloutArgs),
    /// List the morphologies of a set.
    Grid(GridArgs),
    /// Print the generated MJCF of an Ant or Walker2d body.
    Model(ModelArgs),
    /// Build the figures and tables from run directories.
    Report(ReportArgs),
}

#[derive(Debug, Args)]
pub struct EvolveArgs {
    /// Task: cartpole, biped, ant or walker2d.
    #[arg(long)]
    pub task: Option<String>,
    /// Learning-set size (a square: 1, 16, 25, 49, 64, ...).
    #[arg(long)]
    pub set_size: Option<usize>,
    /// Training schedule: incremental, random, walk1, walk5.
    #[arg(long)]
    pub schedule: Option<String>,
    /// Algorithm: generalist or baseline.
    #[arg(long)]
    pub algo: Option<String>,
    /// Generation budget shared by all clusters (paper: 5000).
    #[arg(long)]
    pub generations: Option<usize>,
    /// Master seed of the run.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output run directory (must not exist or be empty, unless --resume).
    #[arg(long)]
    pub out: PathBuf,
    /// Continue the interrupted run in --out from its checkpoint.
    #[arg(long)]
    pub resume: bool,
    /// A JSON configuration file (fields of the manifest's "config"); flags override it.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Grid start values: reference (authors' configs) or paper (paper text).
    #[arg(long)]
    pub grid: Option<String>,
    /// Network variant: reference (linear hidden layer) or paper (tanh everywhere).
    #[arg(long)]
    pub network: Option<String>,
    /// Episode start: reference (seed-0 state every episode) or seeded.
    #[arg(long)]
    pub reset: Option<String>,
    /// Reward at which a cluster stops (default: the paper's threshold of the task).
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Branching patience in generations (default: ⌈6% of the remaining budget⌉).
    #[arg(long)]
    pub patience: Option<usize>,
    /// Outlier rule: strict (reference code) or nonstrict (paper).
    #[arg(long)]
    pub split: Option<String>,
    /// Recompute the generalist's mean and std after a split (the reference does not).
    #[arg(long)]
    pub refresh_after_split: bool,
    /// xNES population size (default 4 + ⌊3 ln d⌋).
    #[arg(long)]
    pub popsize: Option<usize>,
    /// xNES initial standard deviation (default 0.1; Ant 0.01).
    #[arg(long)]
    pub stdev_init: Option<f64>,
    /// Write a checkpoint at least this often (seconds of wall time).
    #[arg(long, default_value_t = 30.0)]
    pub checkpoint_secs: f64,
    /// Stop after this many generations in this invocation (the run stays resumable).
    #[arg(long, hide = true)]
    pub stop_after: Option<usize>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// The run directory.
    pub run_dir: PathBuf,
    /// Sets to score: default, local, global, learning (repeat or comma-separate).
    #[arg(long, value_delimiter = ',', default_values_t = ["default".to_string(), "local".to_string(), "global".to_string()])]
    pub set: Vec<String>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct RolloutArgs {
    /// Task.
    #[arg(long)]
    pub task: String,
    /// Body parameters P1,P2 in the task's units (CartPole: pole mass, half-length).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub morph: Vec<f64>,
    /// A controller file from a run's controllers/.
    #[arg(long, conflicts_with = "zero")]
    pub controller: Option<PathBuf>,
    /// The all-zero network instead of a controller.
    #[arg(long)]
    pub zero: bool,
    /// Network variant for --zero.
    #[arg(long, default_value = "reference")]
    pub network: String,
    /// Episode start: reference, or seeded:SEED.
    #[arg(long, default_value = "reference")]
    pub reset: String,
    /// Steps at most (default: the task's nStep + 1).
    #[arg(long)]
    pub max_steps: Option<usize>,
    /// Write a CSV row per step here.
    #[arg(long)]
    pub trace: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct GridArgs {
    /// Task.
    #[arg(long)]
    pub task: String,
    /// Set: default, learning, local, global.
    #[arg(long, default_value = "global")]
    pub set: String,
    /// Learning-set size the learning and local sets refer to.
    #[arg(long, default_value_t = 16)]
    pub set_size: usize,
    /// Grid start values: reference or paper.
    #[arg(long, default_value = "reference")]
    pub grid: String,
}

#[derive(Debug, Args)]
pub struct ModelArgs {
    /// Task: ant or walker2d.
    #[arg(long)]
    pub task: String,
    /// Body parameters P1,P2.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub morph: Vec<f64>,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Directory holding run directories (searched recursively).
    pub dir: PathBuf,
    /// Where to write the report (default DIR/report).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Which ensemble score the figures use: first, nearest or best.
    #[arg(long, default_value = "nearest")]
    pub score: String,
    /// Reward at which a morphology counts as handled well (default: each run's threshold).
    #[arg(long)]
    pub threshold: Option<f64>,
}
