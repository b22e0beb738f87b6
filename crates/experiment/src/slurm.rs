//! Slurm job arrays over a study plan: `DIR/slurm/array.sbatch` runs the plan's runs as the
//! tasks of a job array, `DIR/slurm/report.sbatch` builds the report once they have ended.
//!
//! Array task K runs `generalist study run DIR --index K` (or, with several runs per task,
//! shard K of T counted from 1: `--shard K/T`, the runs k with k mod T = K - 1), so a task that
//! is submitted again skips what is finished and resumes what was interrupted. The array holds
//! only the tasks that have a run not yet done (read from the run directories when the scripts
//! are written): a study submitted again runs what is left. A time limit costs minutes, not the
//! run:
//! - `--signal=B:USR2@120` has Slurm warn the batch shell 2 minutes (up to 3: Slurm may send
//!   it up to a minute early) before the time limit;
//! - the shell runs `generalist` in the background and passes USR2 and TERM on to it as USR2;
//!   the run writes its checkpoint after the generation it is in and exits with
//!   [`EXIT_RESUME`](crate::EXIT_RESUME) (75);
//! - on 75 after the warning, the job still running, the shell puts its own array task back
//!   in the queue (`scontrol requeue ARRAYID_TASK`, allowed by `--requeue`;
//!   `--open-mode=append` keeps the log of every attempt), and the requeued task resumes from
//!   the checkpoint.
//!
//! A TERM means Slurm is ending the job (`scancel`, the time limit itself, a preemption): the
//! run checkpoints the same way, but the task is not requeued — a cancelled job can be
//! requeued too, and would come back. A task preempted with Slurm's `PreemptMode=REQUEUE`
//! comes back by itself and resumes from its checkpoint.
//!
//! Slurm refuses array indices from `MaxArraySize` (default 1001) on, so a plan of more tasks
//! is split into several arrays of [`ARRAY_TASKS`] tasks at most (`array-0.sbatch`,
//! `array-1.sbatch`, …), each adding its offset to `SLURM_ARRAY_TASK_ID`; the report depends
//! on all of them. An array index is its task's number less the offset, so task K's log is
//! `array-K.out` (or `array-N-K.out`) at every submission.
//!
//! `--sbatch-arg` adds `#SBATCH` lines, `--setup FILE` copies shell lines into both scripts,
//! before anything runs (`module load …`); the report job asks for its own, small time and
//! memory ([`DEFAULT_REPORT_TIME`], [`DEFAULT_REPORT_MEM`]).
//!
//! The scripts name the `generalist` binary by the absolute path it had when they were written
//! (the CLI passes its own executable), so every task of a study runs the build that planned it;
//! a cluster whose nodes do not see that path gives a bare name instead, looked up in `PATH` on
//! the node.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use runfmt::StudyPlan;

use crate::study::{run_state, RunState};
use crate::ExperimentConfig;

/// Seconds before the time limit at which Slurm sends USR2 to the batch shell.
pub const SIGNAL_SECS: u64 = 120;

/// Tasks per job array at most: indices 0..=999 (runs) or 1..=1000 (shards, counted from 1),
/// under Slurm's default `MaxArraySize` of 1001.
pub const ARRAY_TASKS: usize = 1000;

/// The report job's default `--time` (it reads the runs' files and draws the figures).
pub const DEFAULT_REPORT_TIME: &str = "0:30:00";

/// The report job's default `--mem`.
pub const DEFAULT_REPORT_MEM: &str = "1G";

/// The scripts' directory inside the study directory.
pub const SLURM_DIR: &str = "slurm";

/// The shortest `--time` accepted: the run needs time beyond the warning to do work.
const MIN_TIME_SECS: u64 = 5 * 60;

/// The shortest `--report-time` accepted.
const MIN_REPORT_TIME_SECS: u64 = 60;

/// What can go wrong writing or submitting the scripts. Every message says what to do.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// No plan or a malformed one in the study directory, or a script that cannot be written.
    #[error(transparent)]
    Files(#[from] runfmt::Error),
    /// A directory could not be read, created or cleaned.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// The `--setup` file cannot be read, or cannot go into a script as it is.
    #[error("--setup {}: {message}", path.display())]
    Setup {
        /// The file.
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// An option Slurm would not take, or that the scripts cannot carry.
    #[error("{flag} {value:?}: {message}")]
    Option {
        /// The flag.
        flag: &'static str,
        /// The value given.
        value: String,
        /// What is wrong and what is accepted.
        message: String,
    },
    /// `sbatch` could not be started.
    #[error("cannot run sbatch ({source}): submit from a machine with the Slurm client commands, or submit the scripts yourself:\n{commands}")]
    NoSbatch {
        /// The submission commands to run by hand.
        commands: String,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// `sbatch` refused a script.
    #[error("{command} failed ({status}): {stderr}{done}")]
    Sbatch {
        /// The command line.
        command: String,
        /// Its exit status.
        status: String,
        /// What it printed on stderr.
        stderr: String,
        /// What was submitted before it, and what is left to submit by hand.
        done: String,
    },
}

/// How the array tasks are submitted.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SlurmOptions {
    /// `--partition` (a name or a comma-separated list); `None`: the cluster's default.
    pub partition: Option<String>,
    /// `--time` of each array task in Slurm's format (`MM`, `MM:SS`, `HH:MM:SS`, `D-HH`,
    /// `D-HH:MM`, `D-HH:MM:SS`), at least 5 minutes. `None`: the partition's default.
    pub time: Option<String>,
    /// `--cpus-per-task`: the threads of a run (or the runs at once of a task of several).
    pub cpus_per_task: usize,
    /// The `%K` throttle: array tasks running at once, per array; `None`: no throttle.
    pub max_parallel: Option<usize>,
    /// `--account`; `None`: the user's default.
    pub account: Option<String>,
    /// `--mem` per task (`4G`, `500M`, …); `None`: the partition's default.
    pub mem: Option<String>,
    /// Runs of the plan per array task (1: one task per run).
    pub runs_per_task: usize,
    /// The `generalist` binary the tasks run: an absolute path, or a bare name looked up in
    /// `PATH` on the node.
    pub binary: PathBuf,
    /// Extra `#SBATCH` lines of the array scripts (`--qos=long`, `--constraint=avx2`, …):
    /// each starts with `--` and is not an option the scripts set themselves.
    pub sbatch_args: Vec<String>,
    /// Extra `#SBATCH` lines of the report job, as [`SlurmOptions::sbatch_args`].
    pub report_sbatch_args: Vec<String>,
    /// A file of shell lines both scripts run first (`module load …`, `source …/activate`);
    /// its content is copied into the scripts.
    pub setup: Option<PathBuf>,
    /// `--time` of the report job, at least a minute.
    pub report_time: String,
    /// `--mem` of the report job.
    pub report_mem: String,
}

impl SlurmOptions {
    /// One single-threaded task per run, no throttle, the cluster's defaults, `binary`.
    pub fn new(binary: impl Into<PathBuf>) -> Self {
        SlurmOptions {
            partition: None,
            time: None,
            cpus_per_task: 1,
            max_parallel: None,
            account: None,
            mem: None,
            runs_per_task: 1,
            binary: binary.into(),
            sbatch_args: Vec::new(),
            report_sbatch_args: Vec::new(),
            setup: None,
            report_time: DEFAULT_REPORT_TIME.to_string(),
            report_mem: DEFAULT_REPORT_MEM.to_string(),
        }
    }
}

/// One job array script.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArrayScript {
    /// Its path.
    pub path: PathBuf,
    /// What its array indices are added to: task `offset + K` (a run index, or a shard
    /// counted from 1) is array task K.
    pub offset: usize,
    /// Its array tasks.
    pub tasks: usize,
    /// Its `--array` index list, without the throttle (`0-4,7`).
    pub indices: String,
}

/// What [`write_scripts`] wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Scripts {
    /// The job arrays over the tasks with a run not yet done (one unless the plan needs
    /// more than [`ARRAY_TASKS`] tasks; none when every run is done).
    pub arrays: Vec<ArrayScript>,
    /// The report job.
    pub report: PathBuf,
    /// Runs in the plan.
    pub runs: usize,
    /// Runs done when the scripts were written: their tasks are left out.
    pub done: usize,
    /// Runs a process held when the scripts were written (a job of an earlier submission):
    /// a new task finds them busy and leaves them to it.
    pub running: usize,
    /// Tasks of the whole plan (runs, or shards with several runs a task).
    pub plan_tasks: usize,
    /// Array tasks in all: the plan's tasks with a run not yet done.
    pub tasks: usize,
}

impl Scripts {
    /// The commands that submit everything by hand, one a line.
    pub fn commands(&self) -> String {
        let mut s = String::new();
        // Quoted for the shell: a pasted line runs sbatch on the script, whatever the path
        // holds (the study path was checked to hold no quote).
        let q = |p: &Path| quoted(&p.display().to_string());
        for (k, a) in self.arrays.iter().enumerate() {
            let _ = writeln!(s, "  a{k}=$(sbatch --parsable {})", q(&a.path));
        }
        if self.arrays.is_empty() {
            let _ = write!(s, "  sbatch {}", q(&self.report));
            return s;
        }
        let deps: Vec<String> = (0..self.arrays.len()).map(|k| format!("$a{k}")).collect();
        let _ = write!(
            s,
            "  sbatch --dependency=afterany:{} {}",
            deps.join(":"),
            q(&self.report)
        );
        s
    }
}

impl Scripts {
    /// What `generalist study slurm DIR` says of the scripts it wrote for the study in `dir`
    /// (logs in `DIR/slurm/logs`), `runs_per_task` runs a task, about to be submitted or not:
    /// what the arrays hold, then a warning when runs are running now.
    pub fn summary(&self, dir: &Path, runs_per_task: usize, submit: bool) -> Vec<String> {
        let logs = dir.join(SLURM_DIR).join("logs");
        let left = self.runs - self.done;
        let mut lines = Vec::new();
        if left == 0 {
            lines.push(format!(
                "{}: all {} runs are already done: no job array, only the report job; logs in {}",
                dir.display(),
                self.runs,
                logs.display()
            ));
        } else {
            let per = if runs_per_task == 1 {
                String::new()
            } else {
                format!(" of up to {runs_per_task} runs")
            };
            let verb = if submit { "submitting" } else { "writing" };
            let done = if self.done == 0 {
                format!("{} runs", self.runs)
            } else {
                format!(
                    "{} of {} runs already done; {verb} {left}",
                    self.done, self.runs
                )
            };
            lines.push(format!(
                "{}: {done} as {} array task(s){per} in {} job array(s), then the report; logs \
                 in {}",
                dir.display(),
                self.tasks,
                self.arrays.len(),
                logs.display()
            ));
        }
        if self.running > 0 {
            lines.push(format!(
                "warning: {} runs are running now (a job of an earlier submission?): their new \
                 tasks will find them busy and end; `squeue -u $USER` shows what is queued",
                self.running
            ));
        }
        lines
    }
}

/// Job ids of a submission.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Submitted {
    /// One per array, in order.
    pub arrays: Vec<String>,
    /// The report job.
    pub report: String,
}

/// Write `DIR/slurm/array.sbatch` (or `array-N.sbatch`, one per array) and
/// `DIR/slurm/report.sbatch` for the study in `dir`, and create `DIR/slurm/logs/`. The arrays
/// hold the tasks that have a run not yet done; when every run is done there is no array,
/// only the report. Scripts of an earlier call that this one does not write are removed.
///
/// # Errors
/// No plan in `dir`, an option Slurm would not take, a `--setup` file that cannot be read or
/// put into a script, a path the scripts cannot carry, a file that cannot be written.
pub fn write_scripts(dir: &Path, opts: &SlurmOptions) -> Result<Scripts, Error> {
    check(opts)?;
    let setup = opts.setup.as_deref().map(read_setup).transpose()?;
    let plan: StudyPlan<ExperimentConfig> = StudyPlan::read(dir)?;
    let study = std::fs::canonicalize(dir).map_err(|e| io(dir, e))?;
    let study_text = safe_path(&study)?;
    let runs = plan.runs.len();
    if runs == 0 {
        return Err(Error::Option {
            flag: "DIR",
            value: study_text,
            message: "plans no runs: plan the study again with `generalist study plan`".into(),
        });
    }
    let states: Vec<RunState> = plan
        .runs
        .iter()
        .map(|r| {
            run_state(
                &dir.join(&r.dir),
                &r.evaluate,
                &r.evaluate_bodies,
                &r.config,
                &plan.bodies,
            )
        })
        .collect();
    let is_done = |k: usize| matches!(states[k], RunState::Done { .. });
    let tasks = runs.div_ceil(opts.runs_per_task);
    // Task t (0-based) is run t, or shard t + 1 of the runs k with k mod T = t: it goes
    // into the array when one of its runs is not done.
    let todo: Vec<usize> = (0..tasks)
        .filter(|&t| (t..runs).step_by(tasks).any(|k| !is_done(k)))
        .collect();
    let first = usize::from(opts.runs_per_task > 1);
    let slurm = study.join(SLURM_DIR);
    let logs = slurm.join("logs");
    std::fs::create_dir_all(&logs).map_err(|e| io(&logs, e))?;
    let n_arrays = tasks.div_ceil(ARRAY_TASKS);
    let ctx = Context {
        logs: format!("{study_text}/{SLURM_DIR}/logs"),
        study: study_text,
        binary: opts.binary.display().to_string(),
        task: plan.task.name(),
        setup: setup
            .as_ref()
            .map(|(path, text)| (path.as_str(), text.as_str())),
        opts,
    };
    let done = (0..runs).filter(|&k| is_done(k)).count();
    let mut arrays = Vec::new();
    for k in 0..n_arrays {
        let offset = k * ARRAY_TASKS;
        // The array indices of this array's tasks still to do: the task's number (a run
        // index, or a shard counted from 1) less the offset.
        let indices: Vec<usize> = todo
            .iter()
            .filter(|&&t| t / ARRAY_TASKS == k)
            .map(|&t| t + first - offset)
            .collect();
        if indices.is_empty() {
            continue;
        }
        let stem = if n_arrays == 1 {
            "array".to_string()
        } else {
            format!("array-{k}")
        };
        let a = ArrayScript {
            path: slurm.join(format!("{stem}.sbatch")),
            offset,
            tasks: indices.len(),
            indices: index_list(&indices),
        };
        let layout = Layout {
            runs,
            tasks,
            done,
            split: n_arrays > 1,
        };
        let text = array_script(&ctx, &stem, &a, &layout);
        runfmt::atomic::write_atomic(&a.path, text.as_bytes())?;
        arrays.push(a);
    }
    remove_stale_arrays(&slurm, &arrays)?;
    let report = slurm.join("report.sbatch");
    runfmt::atomic::write_atomic(&report, report_script(&ctx).as_bytes())?;
    Ok(Scripts {
        arrays,
        report,
        runs,
        done,
        running: states
            .iter()
            .filter(|s| matches!(s, RunState::Running { .. }))
            .count(),
        plan_tasks: tasks,
        tasks: todo.len(),
    })
}

/// A sorted list of array indices as Slurm's `--array` list: `0-2,5,7-9`.
fn index_list(indices: &[usize]) -> String {
    let mut out = Vec::new();
    let mut k = 0;
    while k < indices.len() {
        let start = indices[k];
        let mut end = start;
        while k + 1 < indices.len() && indices[k + 1] == end + 1 {
            k += 1;
            end = indices[k];
        }
        out.push(if end == start {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        k += 1;
    }
    out.join(",")
}

/// The `--setup` file as (its path as written in the scripts, its lines).
fn read_setup(path: &Path) -> Result<(String, String), Error> {
    let bad = |message: String| Error::Setup {
        path: path.to_path_buf(),
        message,
    };
    let bytes = runfmt::atomic::read_at_most(path, "", 1 << 20).map_err(|e| {
        bad(format!(
            "cannot read it ({e}): give a readable file of shell lines (at most 1 MiB), such \
             as `module load gcc`"
        ))
    })?;
    let text = String::from_utf8(bytes)
        .map_err(|_| bad("is not UTF-8 text: give a file of shell lines".into()))?;
    if text.contains('\r') {
        return Err(bad(
            "has Windows line ends (\\r\\n), which bash reads as part of each command: convert \
             it (`dos2unix FILE` or `sed -i 's/\\r$//' FILE`)"
                .into(),
        ));
    }
    if let Some(c) = text
        .chars()
        .find(|&c| c.is_control() && c != '\n' && c != '\t')
    {
        return Err(bad(format!(
            "holds the control character {c:?}: give a file of shell lines"
        )));
    }
    if let Some(line) = text.lines().find(|l| l.trim_start().starts_with("#SBATCH")) {
        return Err(bad(format!(
            "holds `{}`: sbatch reads no #SBATCH line after the first command, so it would be \
             ignored; give it as --sbatch-arg instead",
            line.trim()
        )));
    }
    // A syntax error would fail every task at its start: check now, where bash is at hand
    // (a login node without bash lets the tasks find out).
    if let Ok(out) = Command::new("bash").arg("-n").arg(path).output() {
        if !out.status.success() {
            return Err(bad(format!(
                "bash cannot parse it: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
    }
    let shown = path.display().to_string();
    if shown.chars().any(|c| c.is_control()) {
        return Err(bad("its name holds a control character: rename it".into()));
    }
    Ok((shown, text))
}

/// Submit the scripts with `sbatch --parsable`: every array, then the report with
/// `--dependency=afterany:` on all of them (alone when there is no array).
///
/// # Errors
/// No `sbatch`, or `sbatch` refusing a script (the message says what was submitted already).
pub fn submit(scripts: &Scripts) -> Result<Submitted, Error> {
    let mut arrays = Vec::new();
    for a in &scripts.arrays {
        let id = sbatch(&[a.path.display().to_string()], scripts, &arrays)?;
        arrays.push(id);
    }
    let mut args = Vec::new();
    if !arrays.is_empty() {
        args.push(format!("--dependency=afterany:{}", arrays.join(":")));
    }
    args.push(scripts.report.display().to_string());
    let report = sbatch(&args, scripts, &arrays)?;
    Ok(Submitted { arrays, report })
}

/// `sbatch --parsable ARGS`: the job id. `submitted` are the arrays submitted before, for the
/// error message.
fn sbatch(args: &[String], scripts: &Scripts, submitted: &[String]) -> Result<String, Error> {
    let out = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .map_err(|source| Error::NoSbatch {
            commands: scripts.commands(),
            source,
        })?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    // `--parsable` prints `ID` or `ID;CLUSTER`.
    let id = stdout.trim().split(';').next().unwrap_or("");
    if out.status.success() && !id.is_empty() && id.bytes().all(|b| b.is_ascii_digit()) {
        return Ok(id.to_string());
    }
    let mut stderr = String::from_utf8_lossy(&out.stderr).trim().to_string();
    if !stdout.trim().is_empty() {
        let _ = write!(stderr, " (it printed {:?}, not a job id)", stdout.trim());
    }
    let done = if submitted.is_empty() {
        String::new()
    } else {
        format!(
            "\njob arrays {} were submitted: cancel them with `scancel {}`, or submit the rest \
             by hand:\n{}",
            submitted.join(", "),
            submitted.join(" "),
            scripts.commands()
        )
    };
    Err(Error::Sbatch {
        command: format!("sbatch --parsable {}", args.join(" ")),
        status: out.status.to_string(),
        stderr,
        done,
    })
}

/// Seconds of a Slurm time limit (`MM`, `MM:SS`, `HH:MM:SS`, `D-HH`, `D-HH:MM`, `D-HH:MM:SS`).
pub fn time_secs(t: &str) -> Option<u64> {
    let num = |s: &str| -> Option<u64> {
        (!s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()))
            .then(|| s.parse().ok())
            .flatten()
    };
    let (days, rest) = match t.split_once('-') {
        Some((d, rest)) => (Some(num(d)?), rest),
        None => (None, t),
    };
    let parts: Vec<u64> = rest.split(':').map(num).collect::<Option<_>>()?;
    // Checked arithmetic: a number too large for seconds is no time limit at all.
    let hms = |h: u64, m: u64, s: u64| {
        h.checked_mul(3600)?
            .checked_add(m.checked_mul(60)?)?
            .checked_add(s)
    };
    let secs = match (days, parts.as_slice()) {
        (None, [m]) => hms(0, *m, 0)?,
        (None, [m, s]) => hms(0, *m, *s)?,
        (None, [h, m, s]) | (Some(_), [h, m, s]) => hms(*h, *m, *s)?,
        (Some(_), [h]) => hms(*h, 0, 0)?,
        (Some(_), [h, m]) => hms(*h, *m, 0)?,
        _ => return None,
    };
    days.unwrap_or(0).checked_mul(86_400)?.checked_add(secs)
}

/// The longest `--time` accepted: a year.
pub const MAX_TIME_SECS: u64 = 365 * 86_400;

fn check(opts: &SlurmOptions) -> Result<(), Error> {
    let bad = |flag: &'static str, value: &str, message: &str| Error::Option {
        flag,
        value: value.to_string(),
        message: message.to_string(),
    };
    if let Some(t) = &opts.time {
        match time_secs(t) {
            None => {
                return Err(bad(
                    "--time",
                    t,
                    "expected Slurm's MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS",
                ))
            }
            Some(s) if s > MAX_TIME_SECS => {
                return Err(bad(
                    "--time",
                    t,
                    "is more than a year: give a time limit your partition allows (D-HH:MM:SS)",
                ))
            }
            Some(s) if s < MIN_TIME_SECS => {
                return Err(bad(
                    "--time",
                    t,
                    "leaves no time to work after the 2-minute warning: give 5 minutes or more \
                     (a task that reaches its limit is requeued and resumes)",
                ))
            }
            Some(_) => {}
        }
    }
    let name_ok = |s: &str| {
        !s.is_empty()
            && s.bytes()
                .all(|b| b.is_ascii_alphanumeric() || b"_.,-".contains(&b))
    };
    for (flag, v) in [
        ("--partition", &opts.partition),
        ("--account", &opts.account),
    ] {
        if let Some(v) = v {
            if !name_ok(v) {
                return Err(bad(flag, v, "expected a name of letters, digits and _.,-"));
            }
        }
    }
    match time_secs(&opts.report_time) {
        Some(s) if (MIN_REPORT_TIME_SECS..=MAX_TIME_SECS).contains(&s) => {}
        _ => {
            return Err(bad(
                "--report-time",
                &opts.report_time,
                "expected Slurm's MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS, from a \
                 minute to a year",
            ))
        }
    }
    for (flag, m) in [
        ("--mem", opts.mem.as_deref()),
        ("--report-mem", Some(opts.report_mem.as_str())),
    ] {
        let Some(m) = m else { continue };
        let digits = m.trim_end_matches(['K', 'M', 'G', 'T']);
        if digits.is_empty()
            || !digits.bytes().all(|b| b.is_ascii_digit())
            || m.len() - digits.len() > 1
        {
            return Err(bad(
                flag,
                m,
                "expected a size in megabytes or with a unit: 500M, 4G",
            ));
        }
    }
    for arg in &opts.sbatch_args {
        check_sbatch_arg(arg, Job::Array, opts.mem.is_some())?;
    }
    for arg in &opts.report_sbatch_args {
        check_sbatch_arg(arg, Job::Report, true)?;
    }
    if opts.cpus_per_task == 0 {
        return Err(bad("--cpus-per-task", "0", "must be at least 1"));
    }
    if opts.max_parallel == Some(0) {
        return Err(bad("--max-parallel", "0", "must be at least 1"));
    }
    if opts.runs_per_task == 0 {
        return Err(bad("--runs-per-task", "0", "must be at least 1"));
    }
    let b = opts.binary.to_string_lossy();
    let bare = !b.contains('/');
    if !(bare || opts.binary.is_absolute()) || b.is_empty() {
        return Err(bad(
            "--binary",
            &b,
            "give an absolute path, or a bare name that PATH finds on the nodes (a relative \
             path would depend on the directory a task starts in)",
        ));
    }
    if b.bytes().any(|c| c == b'\'' || c.is_ascii_control()) {
        return Err(bad(
            "--binary",
            &b,
            "cannot hold quotes or control characters",
        ));
    }
    Ok(())
}

/// Which script an `#SBATCH` line is for.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Job {
    Array,
    Report,
}

/// Why the scripts of `job` set the sbatch option `name` themselves, and what to give instead;
/// `None` for an option they leave to the user. `mem`: whether the job gets a `--mem`.
fn own_option(name: &str, job: Job, mem: bool) -> Option<&'static str> {
    let array = job == Job::Array;
    Some(match name {
        "array" if array => {
            "the array holds the tasks with a run not yet done; to submit some tasks only, \
             `sbatch --array=LIST DIR/slurm/array.sbatch`"
        }
        "array" => "the report is one job",
        "requeue" | "no-requeue" if array => {
            "the array script sets --requeue: a task warned of its time limit requeues itself"
        }
        "signal" if array => {
            "the array script sets --signal=B:USR2@120, the warning it checkpoints on"
        }
        "open-mode" => "the scripts append every attempt to the log (--open-mode=append)",
        "output" | "error" => "the scripts write their logs into DIR/slurm/logs/",
        "job-name" => "the scripts name their jobs generalist-TASK and generalist-TASK-report",
        "dependency" if !array => "the report waits for the arrays (--dependency=afterany)",
        "time" if array => "give generalist's --time",
        "time" => "give --report-time",
        "mem" if array => "give generalist's --mem",
        "mem" => "give --report-mem",
        "mem-per-cpu" | "mem-per-gpu" if mem && array => {
            "Slurm takes one of --mem and --mem-per-cpu: leave out --mem, or this"
        }
        "mem-per-cpu" | "mem-per-gpu" if mem => "the report's memory is --report-mem",
        "cpus-per-task" if array => "give generalist's --cpus-per-task",
        "cpus-per-task" => "the report runs on one CPU",
        "partition" => "give generalist's --partition",
        "account" => "give generalist's --account",
        "wrap" => "the script is generalist's",
        _ => return None,
    })
}

/// The sbatch options [`own_option`] knows.
const OWN_OPTIONS: [&str; 17] = [
    "array",
    "requeue",
    "no-requeue",
    "signal",
    "open-mode",
    "output",
    "error",
    "job-name",
    "dependency",
    "time",
    "mem",
    "mem-per-cpu",
    "mem-per-gpu",
    "cpus-per-task",
    "partition",
    "account",
    "wrap",
];

/// An extra `#SBATCH` line of `job`: a long option (`--qos=long`, `--gres gpu:1`) on one
/// line, not one the scripts set themselves nor an abbreviation of one (sbatch takes any
/// unambiguous prefix of a long option).
fn check_sbatch_arg(arg: &str, job: Job, mem: bool) -> Result<(), Error> {
    let flag = match job {
        Job::Array => "--sbatch-arg",
        Job::Report => "--report-sbatch-arg",
    };
    let bad = |message: String| Error::Option {
        flag,
        value: arg.to_string(),
        message,
    };
    if arg.chars().any(|c| c.is_control()) {
        return Err(bad(
            "must be one line without control characters: give one option per flag".into(),
        ));
    }
    let Some(rest) = arg.strip_prefix("--") else {
        return Err(bad(
            "expected a long sbatch option starting with --, such as --qos=long or \
             --gres=gpu:1 (write short ones like -q long in their long form)"
                .into(),
        ));
    };
    let name = rest
        .split(|c: char| c == '=' || c.is_whitespace())
        .next()
        .unwrap_or("");
    if name.is_empty() || !name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-') {
        return Err(bad(
            "expected an sbatch option name after --, such as --qos=long".into(),
        ));
    }
    let name = name.to_ascii_lowercase();
    if let Some(why) = own_option(&name, job, mem) {
        return Err(bad(format!("generalist sets --{name} itself ({why})")));
    }
    // An abbreviation sbatch would read as one of the options set here.
    for own in OWN_OPTIONS {
        if own.starts_with(name.as_str()) {
            if let Some(why) = own_option(own, job, mem) {
                return Err(bad(format!(
                    "sbatch reads --{name} as --{own} (or as no option at all), which \
                     generalist sets itself ({why}): write the option in full"
                )));
            }
        }
    }
    Ok(())
}

fn io(path: &Path, source: std::io::Error) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The text of the study directory `p` for `#SBATCH` lines and the shell, or an error when
/// Slurm could not read it back.
fn safe_path(p: &Path) -> Result<String, Error> {
    let bad = |message: &str| Error::Option {
        flag: "DIR",
        value: p.display().to_string(),
        message: message.to_string(),
    };
    let s = p
        .to_str()
        .ok_or_else(|| bad("the study directory must be a UTF-8 path"))?;
    if s.bytes()
        .any(|b| b.is_ascii_whitespace() || b.is_ascii_control() || b"%'\"\\$`".contains(&b))
    {
        return Err(bad(
            "the study directory holds a character #SBATCH lines cannot carry (a space, %, a \
             quote, \\, $ or `): move the study to a plain path (`mv`; a symbolic link does \
             not help, the path is resolved) and run this again",
        ));
    }
    Ok(s.to_string())
}

/// Array scripts of an earlier call that this call did not write.
fn remove_stale_arrays(slurm: &Path, keep: &[ArrayScript]) -> Result<(), Error> {
    let entries = std::fs::read_dir(slurm).map_err(|e| io(slurm, e))?;
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name();
        let name = name.to_string_lossy();
        let ours = name == "array.sbatch"
            || name
                .strip_prefix("array-")
                .and_then(|r| r.strip_suffix(".sbatch"))
                .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
        if ours && !keep.iter().any(|a| a.path == p) {
            std::fs::remove_file(&p).map_err(|e| io(&p, e))?;
        }
    }
    Ok(())
}

struct Context<'a> {
    study: String,
    logs: String,
    binary: String,
    task: &'a str,
    /// The `--setup` file: its path and its lines.
    setup: Option<(&'a str, &'a str)>,
    opts: &'a SlurmOptions,
}

/// The plan's shape, for an array script's header.
struct Layout {
    /// Runs in the plan.
    runs: usize,
    /// Tasks of the whole plan.
    tasks: usize,
    /// Runs done.
    done: usize,
    /// Whether the plan's tasks are split over several arrays.
    split: bool,
}

/// `'s'` for the shell (the paths were checked to hold no quote).
fn quoted(s: &str) -> String {
    format!("'{s}'")
}

/// The `#SBATCH` lines of a job's resources, then its extra lines.
fn resources(
    s: &mut String,
    opts: &SlurmOptions,
    cpus: usize,
    time: Option<&str>,
    mem: Option<&str>,
    extra: &[String],
) {
    let _ = writeln!(s, "#SBATCH --cpus-per-task={cpus}");
    for (flag, v) in [
        ("time", time),
        ("partition", opts.partition.as_deref()),
        ("account", opts.account.as_deref()),
        ("mem", mem),
    ] {
        if let Some(v) = v {
            let _ = writeln!(s, "#SBATCH --{flag}={v}");
        }
    }
    for arg in extra {
        let _ = writeln!(s, "#SBATCH {arg}");
    }
}

/// The shell lines shared by both scripts: the paths, the `--setup` lines, then the check
/// that finds the binary (which a setup line such as `module load` may put in `PATH`).
fn preamble(s: &mut String, ctx: &Context<'_>) {
    let _ = writeln!(s, "study={}", quoted(&ctx.study));
    let _ = writeln!(s, "generalist={}", quoted(&ctx.binary));
    if let Some((path, text)) = ctx.setup {
        // Before `set -u`: environment scripts (module, venv activate) often read unset
        // variables.
        let _ = writeln!(
            s,
            "# The lines of --setup {path}, as they were when this script was written:"
        );
        s.push_str(text);
        if !text.is_empty() && !text.ends_with('\n') {
            s.push('\n');
        }
        let _ = writeln!(s, "# (end of --setup)");
    }
    let _ = writeln!(s, "set -u");
    s.push_str(
        r#"if ! command -v "$generalist" >/dev/null 2>&1; then
  echo "error: $generalist is not an executable on $(hostname): write the scripts again with" \
    "\`generalist study slurm $study --binary PATH\` naming a generalist the nodes can run" >&2
  exit 1
fi
"#,
    );
}

fn array_script(ctx: &Context<'_>, stem: &str, a: &ArrayScript, layout: &Layout) -> String {
    let opts = ctx.opts;
    let Layout {
        runs,
        tasks,
        done,
        split,
    } = *layout;
    let mut s = String::new();
    let number = if a.offset > 0 {
        format!("{} + K", a.offset)
    } else {
        "K".to_string()
    };
    let what = if opts.runs_per_task == 1 {
        format!("array task K runs run {number} of study.json ({runs} runs)")
    } else {
        format!(
            "array task K runs shard {number} of {tasks} (counted\n# from 1): the runs k of \
             study.json ({runs} runs) with k mod {tasks} = {number} - 1, {} at a time",
            opts.cpus_per_task
        )
    };
    let _ = writeln!(s, "#!/bin/bash");
    let _ = writeln!(
        s,
        "# Written by `generalist study slurm`; write it again rather than edit it."
    );
    let _ = writeln!(s, "# The study in {}: {what}.", ctx.study);
    if split {
        let _ = writeln!(
            s,
            "# Its {tasks} tasks are split over arrays of at most {ARRAY_TASKS} (Slurm's \
             MaxArraySize); this one\n# holds those from {} on.",
            a.offset + usize::from(opts.runs_per_task > 1)
        );
    }
    if done > 0 {
        let _ = writeln!(
            s,
            "# {done} of {runs} runs were done when it was written: the array holds the tasks \
             of the others."
        );
    }
    let _ = writeln!(
        s,
        "# A task stopped by its time limit or a preemption is requeued and resumes from its"
    );
    let _ = writeln!(
        s,
        "# checkpoint; submitting the array again skips the finished runs."
    );
    let _ = writeln!(s, "#SBATCH --job-name=generalist-{}", ctx.task);
    let throttle = opts
        .max_parallel
        .map_or_else(String::new, |k| format!("%{k}"));
    let _ = writeln!(s, "#SBATCH --array={}{throttle}", a.indices);
    resources(
        &mut s,
        opts,
        opts.cpus_per_task,
        opts.time.as_deref(),
        opts.mem.as_deref(),
        &opts.sbatch_args,
    );
    let _ = writeln!(s, "#SBATCH --requeue");
    let _ = writeln!(s, "#SBATCH --open-mode=append");
    let _ = writeln!(s, "#SBATCH --signal=B:USR2@{SIGNAL_SECS}");
    let _ = writeln!(s, "#SBATCH --output={}/{stem}-%a.out", ctx.logs);
    let _ = writeln!(s, "#SBATCH --error={}/{stem}-%a.err", ctx.logs);
    s.push('\n');
    preamble(&mut s, ctx);
    let _ = writeln!(
        s,
        ": \"${{SLURM_ARRAY_TASK_ID:?submit this script with sbatch}}\""
    );
    let _ = writeln!(s, "task=$(({} + SLURM_ARRAY_TASK_ID))", a.offset);
    let _ = writeln!(s, "threads=${{SLURM_CPUS_PER_TASK:-1}}");
    let select = if opts.runs_per_task == 1 {
        "--index \"$task\" --threads \"$threads\"".to_string()
    } else {
        format!("--shard \"$task/{tasks}\" --threads \"$threads\" --parallel \"$threads\"")
    };
    s.push_str(&format!(
        r#"echo "== $(date '+%F %T') study task $task, job ${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}} on $(hostname), restart ${{SLURM_RESTART_COUNT:-0}}"

# With B: the warning reaches this shell only: run generalist in the background and pass
# USR2 and TERM on to it as USR2. It writes its checkpoint and exits with 75 (resume me).
# A TERM means Slurm is ending the job (scancel, the time limit, a preemption).
pid=
stop=0
ending=0
forward() {{
  stop=1
  woke=1
  if [ -n "$pid" ]; then kill -USR2 "$pid" 2>/dev/null || true; fi
}}
trap forward USR2
trap 'ending=1; forward' TERM
"$generalist" study run "$study" {select} &
pid=$!
if [ "$stop" = 1 ]; then kill -USR2 "$pid" 2>/dev/null || true; fi
while :; do
  woke=0
  wait "$pid"
  status=$?
  # A trapped signal ends `wait` early: wait again until generalist itself has ended.
  [ "$woke" = 1 ] || break
done
trap - USR2 TERM

# 75: checkpointed on the signal; killed by a forwarded signal before it could handle it:
# nothing lost either way. After the warning, while the job still runs, put this task back
# in the queue, where it resumes. A job Slurm is ending stays ended: a cancelled job could
# be requeued too, and a preempted one Slurm requeues itself when configured to.
if [ "$status" -eq 75 ] || {{ [ "$stop" = 1 ] && [ "$status" -gt 128 ]; }}; then
  job=" $(scontrol show job -o "$SLURM_JOB_ID" 2>/dev/null) "
  if [ "$ending" = 1 ] || [[ $job != *" JobState=RUNNING "* ]]; then
    echo "== $(date '+%F %T') study task $task checkpointed; the job is ending (cancelled," \
      "time limit or preemption), not requeued: submit the array again to resume it"
    exit "$status"
  fi
  # Said before, not after: a requeue ends this shell at once, often before it could say more.
  echo "== $(date '+%F %T') study task $task checkpointed; requeueing it"
  if scontrol requeue "${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}"; then
    exit 0
  fi
  echo "error: study task $task checkpointed but could not be requeued: submit the array" \
    "again (finished runs are skipped, interrupted ones resume)" >&2
fi
echo "== $(date '+%F %T') study task $task ended with status $status"
exit "$status"
"#
    ));
    s
}

fn report_script(ctx: &Context<'_>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "#!/bin/bash");
    let _ = writeln!(
        s,
        "# Written by `generalist study slurm`; write it again rather than edit it."
    );
    let _ = writeln!(
        s,
        "# The report of the study in {}, submitted with --dependency=afterany on its arrays",
        ctx.study
    );
    let _ = writeln!(
        s,
        "# (alone when every run is done): it is built from the finished runs, and says which"
    );
    let _ = writeln!(s, "# runs it is missing.");
    let _ = writeln!(s, "#SBATCH --job-name=generalist-{}-report", ctx.task);
    resources(
        &mut s,
        ctx.opts,
        1,
        Some(&ctx.opts.report_time),
        Some(&ctx.opts.report_mem),
        &ctx.opts.report_sbatch_args,
    );
    let _ = writeln!(s, "#SBATCH --open-mode=append");
    let _ = writeln!(s, "#SBATCH --output={}/report.out", ctx.logs);
    let _ = writeln!(s, "#SBATCH --error={}/report.err", ctx.logs);
    s.push('\n');
    preamble(&mut s, ctx);
    s.push_str(
        r#"echo "== $(date '+%F %T') report, job ${SLURM_JOB_ID:-?} on $(hostname)"
"$generalist" study status "$study"
exec "$generalist" report "$study"
"#,
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slurm_time_formats() {
        assert_eq!(time_secs("90"), Some(5400));
        assert_eq!(time_secs("10:30"), Some(630));
        assert_eq!(time_secs("1:00:00"), Some(3600));
        assert_eq!(time_secs("2-0"), Some(2 * 86_400));
        assert_eq!(time_secs("1-2:30"), Some(86_400 + 2 * 3600 + 1800));
        assert_eq!(time_secs("1-00:00:10"), Some(86_410));
        for bad in ["", "1h", "1:2:3:4", "-5", "1-", "a:00", "1-1:1:1:1", "1::"] {
            assert_eq!(time_secs(bad), None, "{bad}");
        }
        for huge in [
            "18446744073709551615",
            "1-18446744073709551615",
            "307445734561825861",
        ] {
            assert_eq!(time_secs(huge), None, "{huge}");
        }
    }

    #[test]
    fn options_slurm_would_refuse_are_refused() {
        let ok = SlurmOptions::new("generalist");
        assert!(check(&ok).is_ok());
        let with = |f: &dyn Fn(&mut SlurmOptions)| {
            let mut o = ok.clone();
            f(&mut o);
            check(&o).map_err(|e| e.to_string())
        };
        assert!(with(&|o| o.time = Some("4:00".into()))
            .unwrap_err()
            .contains("5 minutes"));
        assert!(with(&|o| o.time = Some("1 day".into())).is_err());
        assert!(with(&|o| o.mem = Some("4GB".into())).is_err());
        assert!(with(&|o| o.mem = Some("4G".into())).is_ok());
        assert!(with(&|o| o.partition = Some("a b".into())).is_err());
        assert!(with(&|o| o.partition = Some("short,long".into())).is_ok());
        assert!(with(&|o| o.binary = "bin/generalist".into())
            .unwrap_err()
            .contains("absolute"));
        assert!(with(&|o| o.cpus_per_task = 0).is_err());
        assert!(with(&|o| o.max_parallel = Some(0)).is_err());
        assert!(with(&|o| o.runs_per_task = 0).is_err());
        assert!(with(&|o| o.report_time = "0:30".into())
            .unwrap_err()
            .contains("--report-time"));
        assert!(with(&|o| o.report_time = "2".into()).is_ok());
        assert!(with(&|o| o.report_mem = "1 G".into())
            .unwrap_err()
            .contains("--report-mem"));
    }

    #[test]
    fn extra_sbatch_lines_that_clash_or_are_no_option_are_refused() {
        let ok = SlurmOptions::new("generalist");
        let array = |arg: &str, mem: Option<&str>| {
            let mut o = ok.clone();
            o.sbatch_args = vec![arg.to_string()];
            o.mem = mem.map(str::to_string);
            check(&o).map_err(|e| e.to_string())
        };
        let report = |arg: &str| {
            let mut o = ok.clone();
            o.report_sbatch_args = vec![arg.to_string()];
            check(&o).map_err(|e| e.to_string())
        };
        for fine in [
            "--qos=long",
            "--gres=gpu:1",
            "--constraint=avx2&ib",
            "--mail-type=END",
            "--qos long",
            "--mem-per-cpu=2G",
            "--dependency=afterok:12",
            "--exclusive",
        ] {
            assert_eq!(array(fine, None), Ok(()), "{fine}");
        }
        // What the array script sets itself, in full or abbreviated, and the flags of its own.
        for (clash, says) in [
            ("--array=0-3", "--array itself"),
            ("--requeue", "--requeue itself"),
            ("--no-requeue", "--no-requeue itself"),
            ("--output=x.out", "--output itself"),
            ("--error x.err", "--error itself"),
            ("--open-mode=truncate", "--open-mode itself"),
            ("--signal=USR1@60", "--signal itself"),
            ("--job-name=mine", "--job-name itself"),
            ("--time=10:00", "generalist's --time"),
            ("--mem=4G", "generalist's --mem"),
            ("--partition=gpu", "generalist's --partition"),
            ("--cpus-per-task=4", "generalist's --cpus-per-task"),
            ("--arr=1", "reads --arr as --array"),
            ("--out=x", "reads --out as --output"),
            ("--sig=USR1", "reads --sig as --signal"),
        ] {
            let e = array(clash, None).unwrap_err();
            assert!(e.contains(says), "{clash}: {e}");
            assert!(e.starts_with("--sbatch-arg"), "{clash}: {e}");
        }
        let e = array("--mem-per-cpu=2G", Some("4G")).unwrap_err();
        assert!(e.contains("one of --mem and --mem-per-cpu"), "{e}");
        for (not_one, says) in [
            ("-q long", "starting with --"),
            ("qos=long", "starting with --"),
            ("--", "option name"),
            ("--=x", "option name"),
            ("--qos=a\n#SBATCH --array=1", "one line"),
        ] {
            let e = array(not_one, None).unwrap_err();
            assert!(e.contains(says), "{not_one:?}: {e}");
        }
        // The report: its own time and memory, its dependency; a requeue is its own business.
        assert_eq!(report("--qos=long"), Ok(()));
        assert_eq!(report("--requeue"), Ok(()));
        assert_eq!(report("--signal=USR1@60"), Ok(()));
        for (clash, says) in [
            ("--time=1:00:00", "--report-time"),
            ("--mem=8G", "--report-mem"),
            ("--mem-per-cpu=8G", "--report-mem"),
            ("--dependency=afterok:1", "waits for the arrays"),
            ("--array=1", "one job"),
        ] {
            let e = report(clash).unwrap_err();
            assert!(e.contains(says), "{clash}: {e}");
            assert!(e.starts_with("--report-sbatch-arg"), "{clash}: {e}");
        }
    }

    #[test]
    fn array_indices_are_written_as_ranges() {
        assert_eq!(index_list(&[0]), "0");
        assert_eq!(index_list(&[0, 1, 2, 3]), "0-3");
        assert_eq!(index_list(&[0, 1, 2, 5, 7, 8, 9]), "0-2,5,7-9");
        assert_eq!(index_list(&[1, 3, 5]), "1,3,5");
        assert_eq!(index_list(&[4, 5, 999]), "4-5,999");
    }

    #[test]
    fn a_setup_file_that_cannot_go_into_a_script_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let refused = |name: &str, text: &[u8]| {
            let p = tmp.path().join(name);
            std::fs::write(&p, text).unwrap();
            read_setup(&p).unwrap_err().to_string()
        };
        let e = read_setup(&tmp.path().join("missing.sh"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--setup ") && e.contains("cannot read"),
            "{e}"
        );
        assert!(refused("crlf.sh", b"module load gcc\r\n").contains("dos2unix"));
        assert!(refused("bin.sh", b"\xff\xfe").contains("UTF-8"));
        assert!(refused("nul.sh", b"a\0b\n").contains("control character"));
        assert!(refused("sbatch.sh", b"  #SBATCH --qos=long\n").contains("--sbatch-arg"));
        assert!(refused("syntax.sh", b"if true; then\n").contains("bash cannot parse"));
        let good = tmp.path().join("good.sh");
        std::fs::write(&good, "module load gcc\nsource venv/bin/activate\n").unwrap();
        let (path, text) = read_setup(&good).unwrap();
        assert_eq!(path, good.display().to_string());
        assert_eq!(text, "module load gcc\nsource venv/bin/activate\n");
    }
}
