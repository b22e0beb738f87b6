//! Slurm job arrays over a study plan: `DIR/slurm/array.sbatch` runs the plan's runs as the
//! tasks of a job array, `DIR/slurm/report.sbatch` builds the report once they have ended.
//!
//! Each array task runs `generalist study run DIR --index K` (or, with several runs per task,
//! `--shard K/T`: runs k with k mod T = K), so a task that is submitted again skips what is
//! finished and resumes what was interrupted. A time limit costs minutes, not the run:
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
//! on all of them.
//!
//! The scripts name the `generalist` binary by the absolute path it had when they were written
//! (the CLI passes its own executable), so every task of a study runs the build that planned it;
//! a cluster whose nodes do not see that path gives a bare name instead, looked up in `PATH` on
//! the node.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use runfmt::StudyPlan;

/// Seconds before the time limit at which Slurm sends USR2 to the batch shell.
pub const SIGNAL_SECS: u64 = 120;

/// Tasks per job array at most: indices 0..=999, under Slurm's default `MaxArraySize` of 1001.
pub const ARRAY_TASKS: usize = 1000;

/// The scripts' directory inside the study directory.
pub const SLURM_DIR: &str = "slurm";

/// The shortest `--time` accepted: the run needs time beyond the warning to do work.
const MIN_TIME_SECS: u64 = 5 * 60;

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
    /// `D-HH:MM`, `D-HH:MM:SS`), at least 5 minutes; the report job gets the same up to an
    /// hour. `None`: the partition's default.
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
        }
    }
}

/// One job array script.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArrayScript {
    /// Its path.
    pub path: PathBuf,
    /// The study task of its array index 0.
    pub offset: usize,
    /// Its array tasks.
    pub tasks: usize,
}

/// What [`write_scripts`] wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Scripts {
    /// The job arrays (one unless the plan needs more than [`ARRAY_TASKS`] tasks).
    pub arrays: Vec<ArrayScript>,
    /// The report job.
    pub report: PathBuf,
    /// Runs in the plan.
    pub runs: usize,
    /// Array tasks in all.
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

/// Job ids of a submission.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Submitted {
    /// One per array, in order.
    pub arrays: Vec<String>,
    /// The report job.
    pub report: String,
}

/// Write `DIR/slurm/array.sbatch` (or `array-N.sbatch`, one per array) and
/// `DIR/slurm/report.sbatch` for the study in `dir`, and create `DIR/slurm/logs/`. Scripts of
/// an earlier call that this one does not write are removed.
///
/// # Errors
/// No plan in `dir`, an option Slurm would not take, a path the scripts cannot carry, a file
/// that cannot be written.
pub fn write_scripts(dir: &Path, opts: &SlurmOptions) -> Result<Scripts, Error> {
    check(opts)?;
    let plan: StudyPlan<runfmt::ConfigDoc> = StudyPlan::read(dir)?;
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
    let tasks = runs.div_ceil(opts.runs_per_task);
    let slurm = study.join(SLURM_DIR);
    let logs = slurm.join("logs");
    std::fs::create_dir_all(&logs).map_err(|e| io(&logs, e))?;
    let n_arrays = tasks.div_ceil(ARRAY_TASKS);
    let ctx = Context {
        logs: format!("{study_text}/{SLURM_DIR}/logs"),
        study: study_text,
        binary: opts.binary.display().to_string(),
        task: plan.task.name(),
        opts,
    };
    let mut arrays = Vec::new();
    for k in 0..n_arrays {
        let stem = if n_arrays == 1 {
            "array".to_string()
        } else {
            format!("array-{k}")
        };
        let offset = k * ARRAY_TASKS;
        let a = ArrayScript {
            path: slurm.join(format!("{stem}.sbatch")),
            offset,
            tasks: ARRAY_TASKS.min(tasks - offset),
        };
        let text = array_script(&ctx, &stem, &a, runs, tasks);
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
        tasks,
    })
}

/// Submit the scripts with `sbatch --parsable`: every array, then the report with
/// `--dependency=afterany:` on all of them.
///
/// # Errors
/// No `sbatch`, or `sbatch` refusing a script (the message says what was submitted already).
pub fn submit(scripts: &Scripts) -> Result<Submitted, Error> {
    let mut arrays = Vec::new();
    for a in &scripts.arrays {
        let id = sbatch(&[a.path.display().to_string()], scripts, &arrays)?;
        arrays.push(id);
    }
    let dependency = format!("--dependency=afterany:{}", arrays.join(":"));
    let report = sbatch(
        &[dependency, scripts.report.display().to_string()],
        scripts,
        &arrays,
    )?;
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
    if let Some(m) = &opts.mem {
        let digits = m.trim_end_matches(['K', 'M', 'G', 'T']);
        if digits.is_empty()
            || !digits.bytes().all(|b| b.is_ascii_digit())
            || m.len() - digits.len() > 1
        {
            return Err(bad(
                "--mem",
                m,
                "expected a size in megabytes or with a unit: 500M, 4G",
            ));
        }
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
    opts: &'a SlurmOptions,
}

/// `'s'` for the shell (the paths were checked to hold no quote).
fn quoted(s: &str) -> String {
    format!("'{s}'")
}

/// The time limit of the report job: the tasks' up to an hour (it reads files and draws).
fn report_time(time: Option<&str>) -> Option<String> {
    const HOUR: u64 = 3600;
    let t = time?;
    Some(match time_secs(t) {
        Some(secs) if secs > HOUR => "1:00:00".to_string(),
        _ => t.to_string(),
    })
}

/// The `#SBATCH` lines both scripts share.
fn resources(s: &mut String, opts: &SlurmOptions, cpus: usize, time: Option<String>) {
    let _ = writeln!(s, "#SBATCH --cpus-per-task={cpus}");
    for (flag, v) in [
        ("time", &time),
        ("partition", &opts.partition),
        ("account", &opts.account),
        ("mem", &opts.mem),
    ] {
        if let Some(v) = v {
            let _ = writeln!(s, "#SBATCH --{flag}={v}");
        }
    }
}

/// The shell lines that find the binary, shared by both scripts.
fn preamble(s: &mut String, ctx: &Context<'_>) {
    let _ = writeln!(s, "set -u");
    let _ = writeln!(s, "study={}", quoted(&ctx.study));
    let _ = writeln!(s, "generalist={}", quoted(&ctx.binary));
    s.push_str(
        r#"if ! command -v "$generalist" >/dev/null 2>&1; then
  echo "error: $generalist is not an executable on $(hostname): write the scripts again with" \
    "\`generalist study slurm $study --binary PATH\` naming a generalist the nodes can run" >&2
  exit 1
fi
"#,
    );
}

fn array_script(
    ctx: &Context<'_>,
    stem: &str,
    a: &ArrayScript,
    runs: usize,
    tasks: usize,
) -> String {
    let opts = ctx.opts;
    let mut s = String::new();
    let what = if opts.runs_per_task == 1 {
        format!("task K runs run K of study.json ({runs} runs)")
    } else {
        format!(
            "task K runs the runs k of study.json ({runs} runs) with\n# \
             k mod {tasks} = K, {} at a time",
            opts.cpus_per_task
        )
    };
    let _ = writeln!(s, "#!/bin/bash");
    let _ = writeln!(
        s,
        "# Written by `generalist study slurm`; write it again rather than edit it."
    );
    let _ = writeln!(s, "# The study in {}: {what}.", ctx.study);
    if tasks > a.tasks {
        let _ = writeln!(
            s,
            "# This array holds tasks {}..{} of {tasks} (Slurm's MaxArraySize).",
            a.offset,
            a.offset + a.tasks - 1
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
    let _ = writeln!(s, "#SBATCH --array=0-{}{throttle}", a.tasks - 1);
    resources(&mut s, opts, opts.cpus_per_task, opts.time.clone());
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
        "# The report of the study in {}, submitted with --dependency=afterany on its arrays:",
        ctx.study
    );
    let _ = writeln!(
        s,
        "# it is built from the finished runs, and says which runs it is missing."
    );
    let _ = writeln!(s, "#SBATCH --job-name=generalist-{}-report", ctx.task);
    resources(&mut s, ctx.opts, 1, report_time(ctx.opts.time.as_deref()));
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
    }
}
