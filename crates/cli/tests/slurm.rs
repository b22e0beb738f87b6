//! Studies on a real Slurm cluster: `generalist study slurm --submit` as a job array, and a
//! run stopped by Slurm's signal, requeued and resumed, each against the same plan run
//! locally.
//!
//! `cargo xtask test` runs these after the rest of the suite, on a single-node cluster it
//! starts for them and stops afterwards; they fail (they do not skip) when no cluster answers.
//! By hand:
//!
//! ```sh
//! cargo xtask slurm up
//! SLURM_CONF=target/slurm-cluster/slurm.conf \
//!     cargo test --workspace --test slurm -- --ignored --test-threads=1
//! cargo xtask slurm down
//! ```
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

#[path = "../../../tests/common/mod.rs"]
mod common;

use common::read;

const GENERALIST: &str = env!("CARGO_BIN_EXE_generalist");

/// How long a test waits for its jobs (a loaded 2-core machine takes a few minutes).
const PATIENCE: Duration = Duration::from_secs(15 * 60);

/// Fail unless a Slurm cluster answers (`SLURM_CONF` names it).
fn require_cluster() {
    let conf = std::env::var_os("SLURM_CONF").unwrap_or_else(|| {
        panic!(
            "SLURM_CONF is not set: these tests need a Slurm cluster; run them with `cargo \
             xtask test`, or after `cargo xtask slurm up` with \
             SLURM_CONF=target/slurm-cluster/slurm.conf"
        )
    });
    let out = Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .expect("sinfo must run: install slurm-client (`cargo xtask slurm up` does)");
    assert!(
        out.status.success(),
        "no Slurm cluster answers for SLURM_CONF={}: {}",
        Path::new(&conf).display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Run a command to its end; its stdout, or a panic with its stderr.
fn output(cmd: &mut Command) -> String {
    let shown = format!("{cmd:?}");
    let out = cmd.output().unwrap_or_else(|e| panic!("{shown}: {e}"));
    assert!(
        out.status.success(),
        "{shown} failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn generalist(args: &[&str]) -> String {
    output(Command::new(GENERALIST).args(args))
}

/// `generalist study run DIR ARGS...` in the background, as the local reference.
fn run_locally(dir: &Path, args: &[&str]) -> Child {
    Command::new(GENERALIST)
        .args(["study", "run"])
        .arg(dir)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn finish(child: Child) {
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "the local study run failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Write the scripts and submit them; the job ids (the arrays', then the report's).
fn submit(dir: &Path, extra: &[&str]) -> Vec<String> {
    let mut args = vec!["study", "slurm", s(dir), "--submit"];
    args.extend_from_slice(extra);
    let ids: Vec<String> = generalist(&args)
        .lines()
        .filter_map(|l| l.split('\t').next())
        .map(str::to_string)
        .collect();
    assert!(
        ids.len() >= 2,
        "expected array and report job ids, got {ids:?}"
    );
    ids
}

/// Job states after which nothing more happens (a PREEMPTED or REQUEUED job may come back).
const ENDED: [&str; 8] = [
    "COMPLETED",
    "CANCELLED",
    "FAILED",
    "TIMEOUT",
    "OUT_OF_MEMORY",
    "NODE_FAIL",
    "BOOT_FAIL",
    "DEADLINE",
];

/// The cluster's jobs of `ids` that have not ended: (job id, task id, state, reason). All
/// states are listed (`-t all`), so that one between requeue and pending is not missed.
fn queued(ids: &[String]) -> Vec<(String, String, String, String)> {
    output(Command::new("squeue").args(["-h", "-t", "all", "-o", "%A|%i|%T|%r"]))
        .lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.split('|').collect();
            match f.as_slice() {
                [job, task, state, reason]
                    if ids.iter().any(|i| i == job) && !ENDED.contains(state) =>
                {
                    Some((
                        job.to_string(),
                        task.to_string(),
                        state.to_string(),
                        reason.to_string(),
                    ))
                }
                _ => None,
            }
        })
        .collect()
}

/// `scontrol show job -o JOB`: the job's `KEY=value` fields on one line.
fn job(job: &str) -> String {
    output(Command::new("scontrol").args(["show", "job", "-o", job]))
}

/// The value of `KEY=` in a line of [`job`].
fn field(job: &str, key: &str) -> Option<String> {
    job.split_whitespace()
        .find_map(|f| f.strip_prefix(key)?.strip_prefix('='))
        .map(str::to_string)
}

/// Everything under `DIR/slurm/logs`, for a failure message.
fn logs(dir: &Path) -> String {
    let mut out = String::new();
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir.join("slurm/logs"))
        .map(|r| r.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    files.sort();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        out.push_str(&format!("--- {}\n{text}\n", f.display()));
    }
    out
}

/// Wait until every job of `ids` has ended. A requeued task waits ~120 s before it may start
/// again; release it sooner (`StartTime=now`), but not within the second of its requeue:
/// slurmd refuses a job credential made no later (in whole seconds) than the revocation of the
/// previous one ("Job credential revoked", and the task fails with status 1).
fn wait_for_jobs(ids: &[String], dir: &Path) {
    const HOLD: Duration = Duration::from_secs(3);
    let t0 = Instant::now();
    let mut held: std::collections::HashMap<String, Instant> = Default::default();
    loop {
        let q = queued(ids);
        if q.is_empty() {
            return;
        }
        for (_, task, state, reason) in &q {
            if state == "PENDING" && reason == "BeginTime" {
                let since = *held.entry(task.clone()).or_insert_with(Instant::now);
                if since.elapsed() >= HOLD {
                    let _ = Command::new("scontrol")
                        .args(["update", &format!("JobId={task}"), "StartTime=now"])
                        .status();
                }
            } else {
                held.remove(task);
            }
        }
        assert!(
            t0.elapsed() < PATIENCE,
            "jobs {ids:?} still queued after {} s: {q:?}\n{}",
            PATIENCE.as_secs(),
            logs(dir)
        );
        std::thread::sleep(Duration::from_millis(500));
    }
}

/// Wait until `run` (of the study in `dir`) has logged `n` generations.
fn wait_for_generation(run: &Path, n: usize, dir: &Path) {
    let rows = || {
        std::fs::read_to_string(run.join("generations.csv"))
            .map_or(0, |t| t.lines().count().saturating_sub(1))
    };
    let ended = || {
        std::fs::read_to_string(run.join("manifest.json"))
            .is_ok_and(|m| m.contains("\"status\": \"done\""))
    };
    let t0 = Instant::now();
    while rows() < n {
        assert!(
            !ended() || rows() >= n,
            "{} ended after {} generations, before generation {n}: the test's plan must run \
             longer\n{}",
            run.display(),
            rows(),
            logs(dir)
        );
        assert!(
            t0.elapsed() < PATIENCE,
            "{} did not reach generation {n}:\n{}",
            run.display(),
            logs(dir)
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The run directories of the plan in `dir`.
fn run_dirs(dir: &Path) -> Vec<String> {
    let plan: runfmt::StudyPlan<runfmt::ConfigDoc> = runfmt::StudyPlan::read(dir).unwrap();
    plan.runs.iter().map(|r| r.dir.clone()).collect()
}

/// Every file under `dir`, relative.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// Run `rel` of two studies: the same controllers, clusters, scores and log.
fn assert_same_run(a: &Path, b: &Path, rel: &str) {
    let (ra, rb) = (a.join(rel), b.join(rel));
    for sub in ["controllers", "eval"] {
        let (fa, fb) = (files(&ra.join(sub)), files(&rb.join(sub)));
        assert!(!fa.is_empty(), "{}: no {sub}", ra.display());
        assert_eq!(fa, fb, "{rel}: the files of {sub}/ differ");
        for f in &fa {
            let (pa, pb) = (ra.join(sub).join(f), rb.join(sub).join(f));
            assert!(
                std::fs::read(&pa).unwrap() == std::fs::read(&pb).unwrap(),
                "{} and {} differ",
                pa.display(),
                pb.display()
            );
        }
    }
    assert!(
        std::fs::read(ra.join("clusters.json")).unwrap()
            == std::fs::read(rb.join("clusters.json")).unwrap(),
        "{rel}: clusters.json differs"
    );
    assert!(
        common::generations_without_wall(&ra) == common::generations_without_wall(&rb),
        "{rel}: generations.csv differs"
    );
}

/// The Walker2d plan of the requeue and cancel tests: one run of 45 generations on 4 bodies,
/// all of them run (the default patience, 6, ends this run by stagnation at generation 26:
/// before the signal is sent). The signals go at generations 20 and 30: a generation takes
/// ~0.8 s here, so the run is still going when they arrive, and the rest of it (the test's
/// wall time) stays short.
const WALKER2D: [&str; 10] = [
    "walker2d",
    "--runs",
    "1",
    "--sizes",
    "4",
    "--generations",
    "45",
    "--",
    "--patience",
    "45",
];

/// `generalist study plan ARGS` into each of `dirs` (under a new temporary directory).
fn plan<const N: usize>(args: &[&str], dirs: [&str; N]) -> (tempfile::TempDir, [PathBuf; N]) {
    let tmp = tempfile::tempdir().unwrap();
    let dirs = dirs.map(|d| tmp.path().join(d));
    for dir in &dirs {
        let mut full = vec!["study", "plan", "--out", s(dir)];
        full.extend_from_slice(args);
        generalist(&full);
    }
    (tmp, dirs)
}

#[test]
#[ignore = "needs a Slurm cluster: cargo xtask test starts one"]
fn a_study_as_a_job_array_equals_the_study_run_locally() {
    require_cluster();
    let args = [
        "cartpole",
        "--runs",
        "2",
        "--sizes",
        "1,4",
        "--generations",
        "30",
    ];
    let (_tmp, [local, cluster]) = plan(&args, ["local", "cluster"]);
    let reference = run_locally(&local, &["--all", "--quiet"]);
    // Three runs a task: the tasks run `--shard K/6`, K from 1 to 6; two at a time.
    let ids = submit(
        &cluster,
        &[
            "--runs-per-task",
            "3",
            "--max-parallel",
            "2",
            "--time",
            "30:00",
        ],
    );
    wait_for_jobs(&ids, &cluster);
    finish(reference);
    generalist(&["report", s(&local)]);

    let status = generalist(&["study", "status", s(&cluster)]);
    assert!(
        status.contains("16 runs of cartpole: 16 done"),
        "{status}\n{}",
        logs(&cluster)
    );
    for rel in run_dirs(&cluster) {
        assert_same_run(&local, &cluster, &rel);
    }
    let report = |d: &Path| read(d.join("report/report.md"));
    assert!(
        report(&local) == report(&cluster),
        "the reports differ:\n{}",
        logs(&cluster)
    );
    for k in 1..=6 {
        let out = cluster.join(format!("slurm/logs/array-{k}.out"));
        assert!(out.is_file(), "no {}", out.display());
        let log = read(&out);
        assert!(log.contains(&format!("study task {k},")), "{log}");
    }
    assert!(!cluster.join("slurm/logs/array-0.out").exists());
    let report_log = read(cluster.join("slurm/logs/report.err"));
    assert!(report_log.contains("16 finished runs"), "{report_log}");
}

/// `generalist study slurm DIR --submit ARGS`: (the job ids it printed, its stderr).
fn submit_noting(dir: &Path, extra: &[&str]) -> (Vec<String>, String) {
    let out = Command::new(GENERALIST)
        .args(["study", "slurm", s(dir), "--submit"])
        .args(extra)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "study slurm failed: {stderr}");
    let ids = String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split('\t').next())
        .map(str::to_string)
        .collect();
    (ids, stderr)
}

#[test]
#[ignore = "needs a Slurm cluster: cargo xtask test starts one"]
fn a_study_submitted_again_runs_only_what_is_not_done() {
    require_cluster();
    let args = [
        "cartpole",
        "--runs",
        "2",
        "--sizes",
        "1,4",
        "--generations",
        "30",
        "--only",
        "sizes",
    ];
    let (tmp, [dir]) = plan(&args, ["study"]);
    let rel = run_dirs(&dir);
    assert_eq!(rel.len(), 4);
    generalist(&["study", "run", s(&dir), "--index", "2", "--quiet"]);
    let run2 = |f: &str| std::fs::read(dir.join(&rel[2]).join(f)).unwrap();
    let before = (run2("manifest.json"), run2("generations.csv"));
    let setup = tmp.path().join("setup.sh");
    std::fs::write(
        &setup,
        "echo \"setup ran in $study\"\nexport FROM_SETUP=yes\n",
    )
    .unwrap();
    let (ids, note) = submit_noting(
        &dir,
        &[
            "--time",
            "30:00",
            "--sbatch-arg=--comment=from-sbatch-arg",
            "--setup",
            s(&setup),
            "--report-time",
            "7",
            "--report-mem",
            "300M",
        ],
    );
    assert!(
        note.contains("1 of 4 runs already done; submitting 3 as 3 array task(s)"),
        "{note}"
    );
    assert_eq!(ids.len(), 2, "{ids:?}");
    let array = read(dir.join("slurm/array.sbatch"));
    assert!(array.contains("#SBATCH --array=0-1,3\n"), "{array}");
    wait_for_jobs(&ids, &dir);
    let log = logs(&dir);
    let status = generalist(&["study", "status", s(&dir)]);
    assert!(
        status.contains("4 runs of cartpole: 4 done"),
        "{status}\n{log}"
    );
    // The run done before was not run again; the others ran as array tasks 0, 1 and 3.
    assert!(
        (run2("manifest.json"), run2("generations.csv")) == before,
        "run 2 ran again\n{log}"
    );
    for k in [0, 1, 3] {
        let out = std::fs::read_to_string(dir.join(format!("slurm/logs/array-{k}.out")))
            .unwrap_or_default();
        assert!(
            out.contains(&format!("study task {k},")),
            "task {k}:\n{log}"
        );
        assert!(out.contains("setup ran in /"), "task {k}:\n{log}");
    }
    assert!(!dir.join("slurm/logs/array-2.out").exists(), "{log}");
    assert_eq!(
        field(&job(&format!("{}_0", ids[0])), "Comment").as_deref(),
        Some("from-sbatch-arg")
    );
    let report = job(&ids[1]);
    assert_eq!(
        field(&report, "TimeLimit").as_deref(),
        Some("00:07:00"),
        "{report}"
    );
    assert_eq!(
        field(&report, "MinMemoryNode").as_deref(),
        Some("300M"),
        "{report}"
    );
    assert_eq!(
        field(&report, "JobState").as_deref(),
        Some("COMPLETED"),
        "{report}\n{log}"
    );

    // Everything done: no array, the report job alone.
    let (ids, note) = submit_noting(&dir, &[]);
    assert!(note.contains("all 4 runs are already done"), "{note}");
    assert_eq!(ids.len(), 1, "{ids:?}");
    assert!(!dir.join("slurm/array.sbatch").exists());
    wait_for_jobs(&ids, &dir);
    assert_eq!(
        field(&job(&ids[0]), "JobState").as_deref(),
        Some("COMPLETED"),
        "{}",
        logs(&dir)
    );
}

#[test]
#[ignore = "needs a Slurm cluster: cargo xtask test starts one"]
fn a_run_signalled_by_slurm_is_requeued_and_ends_as_an_uninterrupted_run() {
    require_cluster();
    let (_tmp, [local, cluster]) = plan(&WALKER2D, ["local", "cluster"]);
    let reference = run_locally(&local, &["--index", "0", "--threads", "1"]);
    let ids = submit(&cluster, &[]);
    let task = format!("{}_0", ids[0]);
    let rel = &run_dirs(&cluster)[0];
    wait_for_generation(&cluster.join(rel), 30, &cluster);
    // What Slurm sends before a time limit (`--signal=B:USR2@120`): USR2 to the batch shell.
    output(Command::new("scancel").args(["--signal=USR2", "--batch", &task]));
    wait_for_jobs(&ids, &cluster);
    finish(reference);

    let log = logs(&cluster);
    let info = job(&task);
    assert_eq!(
        field(&info, "Restarts").as_deref(),
        Some("1"),
        "the task was not requeued once: {info}\n{log}"
    );
    assert_eq!(
        field(&info, "JobState").as_deref(),
        Some("COMPLETED"),
        "{info}\n{log}"
    );
    assert!(log.contains("checkpointed; requeueing it"), "{log}");
    assert!(log.contains("[0] Interrupted"), "{log}");
    assert!(log.contains("restart 1"), "{log}");
    let manifest = read(cluster.join(rel).join("manifest.json"));
    assert!(manifest.contains("\"status\": \"done\""), "{manifest}");
    assert_same_run(&local, &cluster, rel);
}

#[test]
#[ignore = "needs a Slurm cluster: cargo xtask test starts one"]
fn a_cancelled_task_checkpoints_and_stays_cancelled() {
    require_cluster();
    let (_tmp, [cluster]) = plan(&WALKER2D, ["cluster"]);
    let ids = submit(&cluster, &[]);
    let task = format!("{}_0", ids[0]);
    let run = cluster.join(&run_dirs(&cluster)[0]);
    wait_for_generation(&run, 20, &cluster);
    // scancel sends TERM to every process of the task: the run checkpoints and exits 75, and
    // the batch shell must not requeue a task its user cancelled.
    output(Command::new("scancel").arg(&task));
    output(Command::new("scancel").arg(&ids[1]));
    wait_for_jobs(&ids, &cluster);
    let log = logs(&cluster);
    let info = job(&task);
    assert_eq!(
        field(&info, "JobState").as_deref(),
        Some("CANCELLED"),
        "{info}\n{log}"
    );
    assert_eq!(
        field(&info, "Restarts").as_deref(),
        Some("0"),
        "{info}\n{log}"
    );
    assert!(log.contains("not requeued"), "{log}");
    assert!(
        run.join("checkpoint.bin").is_file(),
        "no checkpoint:\n{log}"
    );
    let status = generalist(&["study", "status", s(&cluster)]);
    assert!(status.contains("1 pending"), "{status}");
}
