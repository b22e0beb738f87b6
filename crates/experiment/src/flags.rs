//! The command-line form of this crate's inputs (feature `clap`): the flags of every
//! long-running command, and of `generalist study plan|run|status|slurm`, each set declared
//! once with its help, next to the type it fills ([`PlanSpec`], [`SlurmOptions`]).
//!
//! The flags of a run's configuration are the `config` crate's ([`config::flags`]). What the
//! flags mean together is the library's rule ([`Overrides::check`], [`plan`](crate::study::plan),
//! [`Select::of_flags`]), the same for every front end.

use std::path::PathBuf;

use clap::Args;
use config::flags::BodySetFlags;
use config::NamedBodies;
use evo::{Algo, ScheduleKind};
use registry::Task;

use crate::config::Overrides;
use crate::slurm::SlurmOptions;
use crate::study::{PlanSpec, Select};
use crate::Error;

/// Flags of every long-running command.
#[derive(Debug, Args, Clone)]
pub struct RunFlags {
    /// Worker threads, at most 4 per core; results do not depend on it [default: one per
    /// core]
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress display.
    #[arg(long, short)]
    pub quiet: bool,
    /// Outside a terminal, print a progress line this often, in seconds (0: at every
    /// generation, or every scoring update).
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    pub log_every: f64,
}

/// `generalist study plan`: what to plan ([`PlanSpec`]) and where.
#[derive(Debug, Args)]
pub struct PlanFlags {
    /// Task.
    pub task: Task,
    /// Budget: small (a smoke test), reduced (at most an hour on 2 cores, ≥ 5 runs per size),
    /// medium (the set-size claims sized to decide: |M| = 1 vs 16, 10 runs each, runs that
    /// learn, a fixed patience ≥ 30)
    /// or paper (30 runs × 5000 generations).
    #[arg(long, default_value = "small")]
    pub budget: crate::study::Budget,
    /// Runs per configuration, 1 to 10,000 [default: the --budget's; paper 30]
    #[arg(long)]
    pub runs: Option<usize>,
    /// Generation budget of the set-size runs only; the comparisons keep their own budgets
    /// [default: the --budget's; paper 5000]
    #[arg(long)]
    pub generations: Option<usize>,
    /// Episode budget of the baseline-vs-proposed comparison, both sides [default: the
    /// --budget's; paper 200 baseline generations, λ · 64 · 200 episodes]
    #[arg(long, value_name = "E")]
    pub compare_evaluations: Option<u64>,
    /// Generation budget of the schedule comparison [default: the --budget's; paper 5000]
    #[arg(long, value_name = "G")]
    pub schedule_generations: Option<usize>,
    /// Run the schedule comparison without the threshold stop (every schedule runs all its
    /// generations: a fixed budget instead of the paper's threshold stop).
    #[arg(long)]
    pub schedule_fixed_budget: bool,
    /// Run the baseline-vs-proposed comparison with the threshold stop: each method to its own
    /// stop within the shared episode budget (the paper's Algorithm 1 loop, "while f̂ > max
    /// fitness and evals < max evaluations"), instead of both spending the whole budget.
    #[arg(long)]
    pub compare_threshold_stop: bool,
    /// Plan only these experiments, comma-separated: sizes, evaluations, schedules [default:
    /// all three]
    #[arg(long, value_delimiter = ',')]
    pub only: Option<Vec<crate::study::Comparison>>,
    /// Print the plan's groups and budgets and write nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Learning-set sizes, comma-separated squares, e.g. 1,16,25 [default: the paper's
    /// 1,16,25,49,64]
    #[arg(long, value_delimiter = ',')]
    pub sizes: Option<Vec<usize>>,
    /// Algorithm of the set-size runs [default: generalist, the paper's]
    #[arg(long)]
    pub algo: Option<Algo>,
    /// Training schedule of the set-size runs [default: incremental, the paper's]
    #[arg(long)]
    pub schedule: Option<ScheduleKind>,
    /// Put the runs in DIR/run-R instead of DIR/GROUP/run-R (a plan of one group only).
    #[arg(long)]
    pub flat: bool,
    /// The study directory [default: results/TASK-study, with -reduced or -medium for those
    /// budgets, -VARIANT, and the extra flags' words]
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// A JSON configuration file every run starts from.
    #[arg(long = "config")]
    pub config_file: Option<PathBuf>,
    /// The sets every run is scored on (comma-separated), or `none` [default:
    /// default,local,global; for a plan learned on a body set learning,default]
    #[arg(long, value_delimiter = ',')]
    pub evaluate: Option<Vec<String>>,
    /// Learn every run on a body set instead of the grid's k×k blocks (the set-size series is
    /// then one group of that set, the comparisons on it too).
    #[command(flatten)]
    pub body_set: BodySetFlags,
    /// Body space of --bodies, --lattice or --sample, and of --learn and --eval-bodies sets
    /// that name none.
    #[arg(long, default_value = "paper")]
    pub space: String,
    /// A body set every run is also scored on (repeatable), into eval/bodies-NAME*.csv:
    /// NAME=FILE (a CSV of bodies), NAME=lattice:AXES or NAME=sample:SPEC (as --lattice and
    /// --sample); NAME@SPACE=… for a body space other than --space. The bodies are kept in
    /// study.json.
    #[arg(long, value_name = "NAME=BODIES", allow_hyphen_values = true)]
    pub eval_bodies: Vec<NamedBodies>,
    /// A learning set to compare (repeatable, two or more): each is a group of the study,
    /// its runs learned on it and scored on the same sets (--evaluate, --eval-bodies).
    /// NAME=FILE, NAME=lattice:AXES or NAME=sample:SPEC as --eval-bodies; NAME@SPACE=… for a
    /// body space other than --space. Instead of --bodies, --lattice, --sample and --sizes.
    #[arg(long, value_name = "NAME=BODIES", allow_hyphen_values = true)]
    pub learn: Vec<NamedBodies>,
    /// A named variant: fixed flags for every run (paper-numbers: CartPole's threshold 1000
    /// and the paper's network; see docs/fidelity.md).
    #[arg(long)]
    pub variant: Option<crate::study::Variant>,
    /// Extra evolve flags for every run (a study variant), after `--`.
    #[arg(last = true)]
    pub extra: Vec<String>,
}

/// `generalist study run`: which runs of a plan, how many at once.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("select").required(true).args(["index", "shard", "all"])))]
pub struct StudyRunFlags {
    /// The study directory.
    pub dir: PathBuf,
    /// Run this index of the plan.
    #[arg(long)]
    pub index: Option<usize>,
    /// Run shard I of N, counted from 1 as in cargo-nextest and Jest (1/2 and 2/2 are the two
    /// halves): the runs k with k mod N = I - 1.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<crate::study::Select>,
    /// Run every run, several at once.
    #[arg(long)]
    pub all: bool,
    /// With --all: runs at once, all on one pool of --threads workers [default: 4 per thread]
    #[arg(long)]
    pub parallel: Option<usize>,
    /// Write a checkpoint at least this often (seconds of wall time).
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    pub checkpoint_secs: f64,
    /// Threads and the progress display.
    #[command(flatten)]
    pub run: RunFlags,
}

/// `generalist study status`.
#[derive(Debug, Args)]
pub struct StatusFlags {
    /// The study directory.
    pub dir: PathBuf,
    /// Runs at once the ETA assumes [default: one per core]
    #[arg(long)]
    pub parallel: Option<usize>,
    /// Also a table per group: every run's clusters, generations, episodes and mean rewards
    /// (on its learning set and on each scored set), then their medians.
    #[arg(long)]
    pub runs: bool,
}

/// `generalist study slurm`: how the job arrays are submitted ([`SlurmOptions`]).
#[derive(Debug, Args)]
pub struct SlurmFlags {
    /// The study directory (holding study.json).
    pub dir: PathBuf,
    /// Partition (or comma-separated partitions) of every job [default: the cluster's]
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit of each array task (MM, HH:MM:SS, D-HH:MM:SS, ...); at the limit a task is
    /// requeued and resumes [default: the partition's]
    #[arg(long)]
    pub time: Option<String>,
    /// Time limit of the report job.
    #[arg(long, default_value = crate::slurm::DEFAULT_REPORT_TIME)]
    pub report_time: String,
    /// Memory of the report job.
    #[arg(long, default_value = crate::slurm::DEFAULT_REPORT_MEM)]
    pub report_mem: String,
    /// CPUs of each array task: the threads of its run.
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: usize,
    /// Array tasks running at once, the array's %K throttle [default: no limit]
    #[arg(long)]
    pub max_parallel: Option<usize>,
    /// Account to charge [default: yours]
    #[arg(long)]
    pub account: Option<String>,
    /// Memory of each task (500M, 4G, ...) [default: the partition's]
    #[arg(long)]
    pub mem: Option<String>,
    /// Runs per array task, for studies of short runs (a task runs them --cpus-per-task at a
    /// time).
    #[arg(long, default_value_t = 1)]
    pub runs_per_task: usize,
    /// The generalist the tasks run: an absolute path, or a name PATH finds on the nodes
    /// [default: this executable's absolute path]
    #[arg(long)]
    pub binary: Option<PathBuf>,
    /// An extra `#SBATCH ARG` line of the array (repeatable): --sbatch-arg=--qos=long,
    /// --sbatch-arg=--constraint=avx2. Options the scripts set themselves are refused.
    #[arg(long, value_name = "ARG", allow_hyphen_values = true)]
    pub sbatch_arg: Vec<String>,
    /// An extra `#SBATCH ARG` line of the report job (repeatable), as --sbatch-arg.
    #[arg(long, value_name = "ARG", allow_hyphen_values = true)]
    pub report_sbatch_arg: Vec<String>,
    /// A file of shell lines both scripts run first (module load ..., source .../activate);
    /// its content is copied into the scripts.
    #[arg(long, value_name = "FILE")]
    pub setup: Option<PathBuf>,
    /// Submit the arrays and the report job (`sbatch --parsable`) and print their job ids.
    #[arg(long)]
    pub submit: bool,
}

impl PlanFlags {
    /// The plan these flags ask for, with `extra` (the evolve flags after `--`) for every run,
    /// and the study directory: `--out`, or [`default_dir`](crate::study::default_dir).
    ///
    /// # Errors
    /// Extra flags a plan sets itself ([`extra_flags`](crate::study::extra_flags)); a body set
    /// that does not parse; unknown sets to score.
    pub fn spec(&self, extra: Overrides) -> Result<(PathBuf, PlanSpec), Error> {
        let (mut overrides, seed) = crate::study::extra_flags(self.task, extra)?;
        overrides.bodies = self.body_set.source(&self.space)?;
        let evaluate = self
            .evaluate
            .as_deref()
            .map(crate::study::sets_to_score)
            .transpose()?;
        let named = |sets: &[NamedBodies]| -> Vec<(String, String, morph::Selection)> {
            sets.iter()
                .map(|b| {
                    let space = b.space.clone().unwrap_or_else(|| self.space.clone());
                    (b.name.clone(), space, b.selection.clone())
                })
                .collect()
        };
        let eval_bodies = named(&self.eval_bodies);
        let learn = named(&self.learn);
        let dir = self.out.clone().unwrap_or_else(|| {
            let variant = self.variant.map(|v| v.name());
            crate::study::default_dir(self.task, self.budget, variant, &self.extra)
        });
        let spec = PlanSpec {
            evaluate,
            eval_bodies,
            learn,
            budget: self.budget,
            runs: self.runs,
            generations: self.generations,
            sizes: self.sizes.clone(),
            algo: self.algo,
            schedule: self.schedule,
            flat: self.flat,
            compare_evaluations: self.compare_evaluations,
            schedule_generations: self.schedule_generations,
            schedule_fixed_budget: self.schedule_fixed_budget,
            compare_threshold_stop: self.compare_threshold_stop,
            only: self.only.clone(),
            overrides,
            variant: self.variant,
            config_file: self.config_file.clone(),
            // `-- --seed S` is the seed of each group's first run (the others S + 1, S + 2, …).
            first_seed: seed.unwrap_or(crate::study::FIRST_SEED),
        };
        Ok((dir, spec))
    }
}

impl StudyRunFlags {
    /// The runs to run.
    ///
    /// # Errors
    /// As [`Select::of_flags`].
    pub fn select(&self) -> Result<Select, Error> {
        Select::of_flags(self.index, self.shard, self.all)
    }
}

impl SlurmFlags {
    /// The options these flags give; the binary, unless `--binary` names one, this
    /// executable's absolute path.
    ///
    /// # Errors
    /// This executable's path cannot be found.
    pub fn options(&self) -> Result<SlurmOptions, Error> {
        let binary = match &self.binary {
            Some(b) => b.clone(),
            None => std::env::current_exe()
                .and_then(std::fs::canonicalize)
                .map_err(|e| Error::io("cannot find this executable's path: give --binary", e))?,
        };
        Ok(SlurmOptions {
            partition: self.partition.clone(),
            time: self.time.clone(),
            cpus_per_task: self.cpus_per_task,
            max_parallel: self.max_parallel,
            account: self.account.clone(),
            mem: self.mem.clone(),
            runs_per_task: self.runs_per_task,
            binary,
            sbatch_args: self.sbatch_arg.clone(),
            report_sbatch_args: self.report_sbatch_arg.clone(),
            setup: self.setup.clone(),
            report_time: self.report_time.clone(),
            report_mem: self.report_mem.clone(),
        })
    }
}
