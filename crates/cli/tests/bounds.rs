//! Unbounded flags and silently dropped options (issue 19, rows 3, 4, 5 and 17): each is
//! refused by name before any thread starts or anything is allocated, or applied and recorded.
use std::time::{Duration, Instant};

use generalist_cli::run;

mod common;

use common::read;

/// `CMD --task cartpole --morph 0.1,0.5 --zero EXTRA…`.
fn zero_cartpole<'a>(cmd: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![cmd, "--task", "cartpole", "--morph", "0.1,0.5", "--zero"];
    v.extend_from_slice(extra);
    v
}

fn err(args: &[&str]) -> String {
    let mut full = vec!["generalist"];
    full.extend_from_slice(args);
    let t = Instant::now();
    let e = format!("{:#}", run(full).expect_err("must be refused"));
    assert!(
        t.elapsed() < Duration::from_secs(5),
        "{args:?} took {:?}",
        t.elapsed()
    );
    e
}

#[test]
fn huge_numbers_are_refused_before_any_work() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let o = out.to_str().unwrap();
    let base = [
        "evolve",
        "--task",
        "cartpole",
        "--generations",
        "2",
        "--out",
        o,
    ];
    for threads in ["100000", "4294967297"] {
        let mut a = base.to_vec();
        a.extend(["--threads", threads]);
        let e = err(&a);
        assert!(e.contains("--threads") && e.contains("per core"), "{e}");
        assert!(!out.join("manifest.json").exists(), "{e}");
    }
    let mut a = base.to_vec();
    a.extend(["--popsize", "100000000"]);
    let e = err(&a);
    assert!(e.contains("popsize") && e.contains("10000"), "{e}");
    let e = err(&[
        "evolve",
        "--task",
        "cartpole",
        "--generations",
        "18446744073709551615",
        "--out",
        o,
    ]);
    assert!(e.contains("generations") && e.contains("at most"), "{e}");
    let plan = tmp.path().join("plan");
    let e = err(&[
        "study",
        "plan",
        "cartpole",
        "--runs",
        "100000000",
        "--out",
        plan.to_str().unwrap(),
    ]);
    assert!(e.contains("--runs") && e.contains("1 to 10000"), "{e}");
    assert!(!plan.exists());
    let trace = tmp.path().join("t.csv");
    let e = err(&zero_cartpole(
        "rollout",
        &[
            "--max-steps",
            "100000000",
            "--trace",
            trace.to_str().unwrap(),
        ],
    ));
    assert!(
        e.contains("--max-steps") && e.contains("1 to 10000000"),
        "{e}"
    );
    assert!(
        !trace.exists() && fs_empty(tmp.path(), "t.csv"),
        "a trace was left"
    );
}

/// No file whose name contains `part` in `dir`.
fn fs_empty(dir: &std::path::Path, part: &str) -> bool {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .all(|e| !e.file_name().to_string_lossy().contains(part))
}

#[test]
fn flags_after_the_double_dash_apply_or_are_refused_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    let d = dir.to_str().unwrap();
    for (flag, value) in [
        ("--generations", "7"),
        ("--set-size", "16"),
        ("--max-evaluations", "100"),
        ("--algo", "baseline"),
        ("--schedule", "walk1"),
    ] {
        let e = err(&["study", "plan", "cartpole", "--out", d, "--", flag, value]);
        assert!(
            e.contains(&format!("{flag} after `--` cannot apply")),
            "{e}"
        );
        assert!(!dir.exists(), "{flag}: something was written");
    }
    // `--seed S` is each group's first seed, recorded in study.json.
    run([
        "generalist",
        "study",
        "plan",
        "cartpole",
        "--runs",
        "2",
        "--out",
        d,
        "--",
        "--seed",
        "5",
    ])
    .unwrap();
    let plan: runfmt::StudyPlan<experiment::ExperimentConfig> =
        runfmt::StudyPlan::read(&dir).unwrap();
    let seeds: Vec<u64> = plan.runs.iter().map(|r| r.config.run.seed).collect();
    assert!(seeds.chunks(2).all(|c| c == [5, 6]), "{seeds:?}");
}

#[test]
fn odd_values_get_a_message_that_leads_somewhere() {
    let tmp = tempfile::tempdir().unwrap();
    let o = tmp.path().join("run");
    let o = o.to_str().unwrap();
    let e = err(&[
        "evolve",
        "--task",
        "cartpole",
        "--threshold",
        "NaN",
        "--out",
        o,
    ]);
    assert!(
        e.contains("finite reward") && e.contains("--no-threshold-stop"),
        "{e}"
    );
    let e = err(&["report", o, "--handled", "NaN"]);
    assert!(e.contains("--handled NaN") && e.contains("finite"), "{e}");
    let noext = tmp.path().join("noext");
    let e = err(&zero_cartpole(
        "render",
        &["--out", noext.to_str().unwrap()],
    ));
    assert!(e.contains(".gif") && e.contains("--frames"), "{e}");
    assert!(!noext.exists());
    let gif = tmp.path().join("r.gif");
    let e = err(&zero_cartpole(
        "render",
        &["--steps", "100000000000", "--out", gif.to_str().unwrap()],
    ));
    assert!(e.contains("steps") && e.contains("10000000"), "{e}");
    assert!(!gif.exists());
    // A study to write Slurm scripts for, with a time limit beyond any partition's.
    let s = tmp.path().join("s");
    run([
        "generalist",
        "study",
        "plan",
        "cartpole",
        "--runs",
        "1",
        "--out",
        s.to_str().unwrap(),
    ])
    .unwrap();
    for t in ["18446744073709551615", "400-00:00:00"] {
        let e = err(&["study", "slurm", s.to_str().unwrap(), "--time", t]);
        assert!(e.contains("--time"), "{t}: {e}");
    }
}

#[test]
fn a_repeated_score_row_is_refused_naming_its_line() {
    let tmp = tempfile::tempdir().unwrap();
    let r = tmp.path().join("runs/run-0");
    let o = r.to_str().unwrap();
    run([
        "generalist",
        "evolve",
        "--task",
        "cartpole",
        "--set-size",
        "4",
        "--generations",
        "3",
        "--out",
        o,
        "-q",
    ])
    .unwrap();
    run([
        "generalist",
        "evaluate",
        o,
        "--set",
        "default,local,global",
        "-q",
    ])
    .unwrap();
    let p = r.join("eval/local-scores.csv");
    let text = read(&p);
    let second = text.lines().nth(1).unwrap().to_string();
    std::fs::write(&p, format!("{text}{second}\n")).unwrap();
    let out = tmp.path().join("report");
    run([
        "generalist",
        "report",
        tmp.path().join("runs").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap();
    let md = read(out.join("report.md"));
    assert!(
        md.contains("local-scores.csv") && md.contains("a second time"),
        "{md}"
    );
    assert!(
        md.contains("from 0 finished run(s)"),
        "the run was averaged in:\n{md}"
    );
}
