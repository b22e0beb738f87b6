//! Command-line syntax: the command tree and the flags of the commands no library has a type
//! for. Every value parses through its library type (`clap::ValueEnum` or `FromStr`); the
//! flag sets that fill a library type are that library's (`config::flags`,
//! `experiment::flags`), declared once for every front end.
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use config::flags::{BodySetFlags, ConfigFlags};
use experiment::flags::{PlanFlags, RunFlags, SlurmFlags, StatusFlags, StudyRunFlags};
use morph::{Morphology, SetKind};
use registry::{GridPreset, Task};
use tasks::NetworkVariant;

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
    /// Evolve controllers for a learning set into a run directory.
    Evolve(Box<EvolveArgs>),
    /// Score a run's saved controllers on morphology sets (writes RUN/eval/SET.csv).
    Evaluate(EvaluateArgs),
    /// Run one episode, optionally writing a per-step trace.
    Rollout(RolloutArgs),
    /// List the morphologies of a set.
    Grid(GridArgs),
    /// Print the generated model (MJCF) of a body.
    Model(ModelArgs),
    /// Draw a controller on one or several bodies, headless, into a video or frames.
    Render(RenderArgs),
    /// List a task's body spaces: each parameter's unit, default, accepted range, the paper's
    /// span and what it sets in the model.
    Spaces(SpacesArgs),
    /// Build the figures and tables from run directories.
    Report(ReportArgs),
    /// Plan, run and follow a whole study (locally or as a Slurm job array).
    #[command(subcommand)]
    Study(StudyCommand),
}

#[derive(Debug, Args)]
pub struct EvolveArgs {
    #[command(flatten)]
    pub config: ConfigFlags,
    /// Learn on a body set instead of the grid's k×k block (--set-size is then its size; a
    /// lattice walks along its axes as the grid does, other sets on the graph of each body's
    /// --graph-neighbours nearest bodies).
    #[command(flatten)]
    pub body_set: BodySetFlags,
    /// Body space of --bodies, --lattice or --sample [default: paper]
    #[arg(long)]
    pub space: Option<String>,
    /// Output run directory (must not exist or be empty, unless --resume).
    #[arg(long)]
    pub out: PathBuf,
    /// Continue the interrupted run in --out from its checkpoint.
    #[arg(long)]
    pub resume: bool,
    /// A JSON configuration file (fields of the manifest's "config"); flags override it.
    #[arg(long = "config", conflicts_with = "resume")]
    pub config_file: Option<PathBuf>,
    /// Write a checkpoint at least this often (seconds of wall time).
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    pub checkpoint_secs: f64,
    /// Stop after this many generations in this invocation, checkpointed (continue with
    /// --resume)
    #[arg(long)]
    pub stop_after: Option<usize>,
    #[command(flatten)]
    pub run: RunFlags,
}

#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// The run directory.
    pub run_dir: PathBuf,
    /// Sets to score (repeat or comma-separate).
    #[arg(long, value_delimiter = ',', default_values = ["default", "local", "global"])]
    pub set: Vec<SetKind>,
    /// How the ensemble's `nearest` score finds the learning body nearest to a morphology:
    /// physical (parameter distance in the task's units), grid (distance in grid indices) or
    /// span (each parameter divided by its span); body sets: span only [default: the run's
    /// own rule, the `nearest` of its configuration]
    #[arg(long)]
    pub nearest: Option<experiment::score::NearestMetric>,
    /// Score a body set instead of the named sets (into eval/bodies-NAME*.csv).
    #[command(flatten)]
    pub body_set: BodySetFlags,
    /// Body space of --bodies, --lattice or --sample [default: the space the file's columns
    /// name, else the run's learning space, else paper]
    #[arg(long)]
    pub space: Option<String>,
    /// Name of the body set's files [default: the file's stem, else lattice or sample]
    #[arg(long)]
    pub name: Option<String>,
    /// Replace the results of a name that holds another body set (scored before, the run's
    /// own learning or default set, or a study's planned set)
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub run: RunFlags,
}

/// Which controller an episode runs, and how it starts.
#[derive(Debug, Args)]
pub struct EpisodeFlags {
    /// A controller file from a run's controllers/ (the run's task options are used).
    #[arg(long, conflicts_with = "zero")]
    pub controller: Option<PathBuf>,
    /// The all-zero network instead of a controller.
    #[arg(long)]
    pub zero: bool,
    /// Network variant for --zero.
    #[arg(long, default_value = "reference")]
    pub network: NetworkVariant,
    /// Episode start: reference, or seeded:SEED.
    #[arg(long, default_value = "reference")]
    pub reset: tasks::Reset,
}

#[derive(Debug, Args)]
pub struct RolloutArgs {
    /// Task.
    #[arg(long)]
    pub task: Task,
    /// Body parameters in the task's units, comma-separated: P1,P2 for the paper's space
    /// (CartPole: pole mass, half-length), one value per parameter for another --space.
    #[arg(long, allow_hyphen_values = true)]
    pub morph: Morphology,
    /// Body space of --morph (`generalist spaces` lists a task's spaces).
    #[arg(long, default_value = "paper")]
    pub space: String,
    #[command(flatten)]
    pub episode: EpisodeFlags,
    /// Steps at most [default: the task's episode length, nStep + 1]
    #[arg(long)]
    pub max_steps: Option<usize>,
    /// Write a CSV row per step here.
    #[arg(long)]
    pub trace: Option<PathBuf>,
}

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("target").required(true).args(["out", "frames"])))]
pub struct RenderArgs {
    /// Task.
    #[arg(long)]
    pub task: Task,
    /// A body P1,P2 in the task's units (one value per parameter of another --space); repeat
    /// for a montage (one panel per body).
    #[arg(
        long = "morph",
        value_name = "P1,P2",
        allow_hyphen_values = true,
        required = true
    )]
    pub bodies: Vec<Morphology>,
    /// Body space of --morph.
    #[arg(long, default_value = "paper")]
    pub space: String,
    #[command(flatten)]
    pub episode: EpisodeFlags,
    /// Steps at most [default: the task's episode length, nStep + 1]
    #[arg(long)]
    pub steps: Option<usize>,
    /// Frames per second [default: the task's physics rate where it is at most 50 Hz, else every
    /// fifth step]
    #[arg(long)]
    pub fps: Option<f64>,
    /// Width of one panel in pixels [default: 600 for CartPole and Biped, 480 for the MuJoCo
    /// tasks, as Gymnasium]
    #[arg(long)]
    pub width: Option<u32>,
    /// Height of one panel in pixels [default: 400 for CartPole and Biped, 480 for the MuJoCo
    /// tasks]
    #[arg(long)]
    pub height: Option<u32>,
    /// No labels (parameters and running reward) on the panels.
    #[arg(long)]
    pub no_labels: bool,
    /// MuJoCo shadows, reflections and skybox (several times slower).
    #[arg(long)]
    pub effects: bool,
    /// The video: .gif, .png (animated PNG), .mp4 or .webm (the last two through ffmpeg).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Numbered PNG frames into this directory instead of a video.
    #[arg(long)]
    pub frames: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct GridArgs {
    /// Task.
    #[arg(long)]
    pub task: Task,
    /// Set.
    #[arg(long, default_value = "global")]
    pub set: SetKind,
    /// Learning-set size the learning and local sets refer to.
    #[arg(long, default_value_t = 16)]
    pub set_size: usize,
    /// Grid start values.
    #[arg(long, default_value = "reference")]
    pub grid: GridPreset,
    /// List a body set instead of a named set.
    #[command(flatten)]
    pub body_set: BodySetFlags,
    /// Body space of --bodies, --lattice or --sample.
    #[arg(long, default_value = "paper")]
    pub space: String,
}

#[derive(Debug, Args)]
pub struct ModelArgs {
    /// Task.
    #[arg(long)]
    pub task: Task,
    /// Body parameters P1,P2 (one value per parameter of another --space).
    #[arg(long, allow_hyphen_values = true)]
    pub morph: Morphology,
    /// Body space of --morph.
    #[arg(long, default_value = "paper")]
    pub space: String,
}

#[derive(Debug, Args)]
pub struct SpacesArgs {
    /// Task [default: every task]
    #[arg(long)]
    pub task: Option<Task>,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A study directory, or any directory holding run directories (searched recursively).
    #[arg(required_unless_present = "compare")]
    pub dir: Option<PathBuf>,
    /// Compare two run sets (directories) instead: medians, means with intervals, Mann–Whitney
    /// U and Â12 per matching configuration group, and what differs in their configurations.
    #[arg(long, num_args = 2, value_names = ["A", "B"], conflicts_with = "dir")]
    pub compare: Option<Vec<PathBuf>>,
    /// Where to write the report [default: DIR/report; with --compare, A/compare]
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Which ensemble score the figures use.
    #[arg(long, default_value = "nearest")]
    pub score: report::Score,
    /// Reward at which a morphology counts as handled well, whatever the runs were trained
    /// to [default: the task's threshold in the paper]
    #[arg(long, allow_hyphen_values = true)]
    pub handled: Option<f64>,
    /// No gallery (animations of each cluster's controller for the largest learning set).
    #[arg(long)]
    pub no_gallery: bool,
    /// The 2-D slice of a body set drawn as a heatmap: parameter X on x, Y on y (registry
    /// columns), the parameters after @ held at their values, every other one at the set's
    /// most common value; for the body sets whose space has X and Y [default: per set, the two
    /// varying parameters whose slice shows the most bodies apart]
    #[arg(long, value_name = "X,Y[@P=V,...]")]
    pub slice: Option<report::SliceSpec>,
}

#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// Write DIR/study.json: every run of the study of a task, addressed by index.
    Plan(PlanFlags),
    /// Run runs of a plan: finished runs are skipped, interrupted ones resume.
    Run(StudyRunFlags),
    /// Done / running / pending / failed counts and an ETA, from the run directories.
    Status(StatusFlags),
    /// Write DIR/slurm/array.sbatch (a job array over the runs not yet done) and
    /// DIR/slurm/report.sbatch; with --submit, submit them.
    Slurm(SlurmFlags),
}
