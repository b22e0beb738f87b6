//! Strict input, failures in the open, progress outside a terminal (issue 9): every bad value a
//! user can type is refused up front with a message that names it, nothing aborts the process,
//! and a run under a batch scheduler reports its progress.
use std::fs;
use std::path::Path;
use std::process::{Command, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_generalist");

fn generalist(args: &[&str]) -> Result<generalist_cli::Exit, String> {
    let mut full = vec!["generalist"];
    full.extend_from_slice(args);
    generalist_cli::run(full).map_err(|e| format!("{e:#}"))
}

fn cartpole(out: &Path, extra: &[&str]) -> Result<generalist_cli::Exit, String> {
    let mut a = vec![
        "evolve",
        "--task",
        "cartpole",
        "--set-size",
        "4",
        "--out",
        out.to_str().unwrap(),
        "-q",
    ];
    a.extend_from_slice(extra);
    generalist(&a)
}

#[test]
fn non_finite_and_impossible_values_are_refused_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    for (flags, says) in [
        (&["--threshold", "inf"][..], "threshold"),
        (&["--threshold", "NaN"][..], "threshold"),
        (&["--stdev-init", "1e308"][..], "stdev_init"),
        (&["--stdev-init", "0"][..], "stdev_init"),
        (&["--checkpoint-secs", "nan"][..], "--checkpoint-secs"),
        (&["--checkpoint-secs", "-1"][..], "--checkpoint-secs"),
        (&["--generations", "0"][..], "budget"),
        (&["--popsize", "1"][..], "popsize"),
        (&["--threads", "0"][..], "--threads"),
        (&["--box2d", "debian"][..], "a cartpole run has no Box2D"),
        (
            &["--sample", "3:1"][..],
            "both say what the learning set is",
        ),
    ] {
        let e = cartpole(&out, flags).unwrap_err();
        assert!(e.contains(says), "{flags:?}: {e}");
        assert!(!out.exists(), "{flags:?} created the run directory");
    }
    let e = generalist(&["evolve", "--task", "ant", "--set-size", "15", "--out", "x"]).unwrap_err();
    assert!(e.contains("learning set size 15"), "{e}");
}

#[test]
fn a_typo_in_a_nested_key_is_refused_with_its_path_and_the_manifest_config_is_a_valid_config() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("c.json");
    for (text, path) in [
        (r#"{"run":{"generation":7}}"#, "run"),
        (
            r#"{"options":{"ant":{"spec":{"torso_zz":1}}}}"#,
            "options.ant.spec",
        ),
    ] {
        fs::write(&cfg, text).unwrap();
        let e = cartpole(&tmp.path().join("x"), &["--config", cfg.to_str().unwrap()]).unwrap_err();
        assert!(e.contains(path) && e.contains("c.json"), "{e}");
    }
    // A run with a fixed patience, its manifest's config fed back as --config: the same run.
    let first = tmp.path().join("first");
    cartpole(
        &first,
        &["--patience", "5", "--seed", "3", "--generations", "20"],
    )
    .unwrap();
    let manifest: runfmt::Manifest<experiment::ExperimentConfig> =
        runfmt::Manifest::read(&first).unwrap();
    assert_eq!(manifest.config.run.patience, evo::Patience::Fixed(5));
    fs::write(&cfg, serde_json::to_string(&manifest.config).unwrap()).unwrap();
    let second = tmp.path().join("second");
    generalist(&[
        "evolve",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        second.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    let read = |d: &Path| fs::read(d.join("controllers/cluster-0.json")).unwrap();
    assert_eq!(read(&first), read(&second));
}

#[test]
fn resume_refuses_flags_that_contradict_the_stored_run() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let o = out.to_str().unwrap();
    cartpole(
        &out,
        &[
            "--generations",
            "40",
            "--threshold",
            "5000",
            "--stop-after",
            "3",
        ],
    )
    .unwrap();
    for (flags, key) in [
        (&["--generations", "80"][..], "run.generations"),
        (&["--seed", "9"][..], "run.seed"),
        (&["--task", "ant"][..], "task"),
    ] {
        let mut a = vec!["evolve", "--resume", "--out", o, "-q"];
        a.extend_from_slice(flags);
        let e = generalist(&a).unwrap_err();
        assert!(
            e.contains(key) && e.contains("another configuration"),
            "{flags:?}: {e}"
        );
    }
    // The same values are accepted.
    let a = [
        "evolve",
        "--resume",
        "--out",
        o,
        "-q",
        "--task",
        "cartpole",
        "--generations",
        "40",
    ];
    assert_eq!(generalist(&a), Ok(generalist_cli::Exit::Done));
}

#[test]
fn impossible_bodies_are_errors_never_aborts() {
    for (task, body) in [
        ("biped", "0.01,0.01"),
        ("biped", "1e9,34"),
        ("ant", "0,0.4"),
        ("walker2d", "nan,0.3"),
        ("cartpole", "-1,0.5"),
    ] {
        // In a child process, so that an abort would show as a signal, not a test crash.
        let out = Command::new(BIN)
            .args(["rollout", "--task", task, "--morph", body, "--zero"])
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{task} {body}: {err}");
        assert!(err.contains("error:"), "{task} {body}: {err}");
    }
}

#[test]
fn evaluate_follows_no_path_out_of_the_run_directory() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    cartpole(&out, &["--generations", "5"]).unwrap();
    let p = out.join("clusters.json");
    let text = fs::read_to_string(&p)
        .unwrap()
        .replace("controllers/cluster-0.json", "../../../etc/passwd");
    fs::write(&p, text).unwrap();
    let e = generalist(&["evaluate", out.to_str().unwrap(), "--set", "default", "-q"]).unwrap_err();
    assert!(
        e.contains("../../../etc/passwd") && e.contains("clusters.json"),
        "{e}"
    );
}

#[test]
fn outside_a_terminal_runs_and_evaluations_print_progress_lines() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let o = out.to_str().unwrap();
    let run = |args: &[&str]| {
        let r = Command::new(BIN)
            .args(args)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        assert!(r.status.success());
        String::from_utf8_lossy(&r.stderr).into_owned()
    };
    // A branching Walker2d run of 12 generations into `dir`, logging every generation.
    let evolve = |dir: &str, flags: &[&str]| {
        let mut args = vec![
            "evolve",
            "--task",
            "walker2d",
            "--set-size",
            "4",
            "--generations",
            "12",
            "--seed",
            "2",
            "--out",
            dir,
            "--log-every",
            "0",
        ];
        args.extend_from_slice(flags);
        let log = run(&args);
        let lines: Vec<String> = log
            .lines()
            .filter(|l| l.contains(" · cluster "))
            .map(String::from)
            .collect();
        assert!(lines.len() >= 5, "{log}");
        lines
    };
    let lines = evolve(o, &["--threads", "1"]);
    // The run stops at its threshold if it reaches it: the budget is an upper bound.
    for key in [
        " of at most 12 · ",
        "cluster",
        "generalist mean",
        "episodes",
        "elapsed",
        "ETA ≤ ",
    ] {
        assert!(lines[2].contains(key), "{key}: {}", lines[2]);
    }
    // Without the threshold stop the budget is the work; with an episode budget it counts
    // episodes.
    for (flags, key) in [
        (&["--no-threshold-stop"][..], "/12 · "),
        (
            &["--no-threshold-stop", "--max-evaluations", "200"][..],
            "/200 episodes",
        ),
    ] {
        let again = tmp.path().join(format!("r{}", flags.len()));
        let lines = evolve(again.to_str().unwrap(), flags);
        assert!(
            lines[2].contains(key) && lines[2].contains("ETA ") && !lines[2].contains("ETA ≤"),
            "{key}: {lines:?}"
        );
    }
    let log = run(&["evaluate", o, "--set", "local", "--log-every", "0"]);
    assert!(
        log.lines()
            .any(|l| l.contains("local set") && l.contains("episodes") && l.contains("ETA")),
        "{log}"
    );
}
