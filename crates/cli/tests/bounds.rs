//! Unbounded flags and silently dropped options (issue 19, rows 3, 4, 5 and 17): each is
//! refused by name before any thread starts or anything is allocated, or applied and recorded.
use std::time::{Duration, Instant};

use generalist_cli::run;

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
    let e = err(&[
        "rollout",
        "--task",
        "cartpole",
        "--morph",
        "0.1,0.5",
        "--zero",
        "--max-steps",
        "100000000",
        "--trace",
        trace.to_str().unwrap(),
    ]);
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
