//! The second hostile probe (issue 27), as tests that make each defect happen: evaluations
//! that would replace results (another set under a used name, a study's planned set, two
//! evaluations at once), damaged and edited run files, symbolic links inside a run, endless
//! and huge inputs, and the messages that named the wrong thing.
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

mod common;

use common::{gen, read};

const BIN: &str = env!("CARGO_BIN_EXE_generalist");

/// A finished CartPole run of `learning` (`--set-size 4`, or a body set's flags) in `dir/name`.
fn finished(dir: &Path, name: &str, learning: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut a = vec![
        "evolve",
        "--task",
        "cartpole",
        "--generations",
        "3",
        "--patience",
        "10",
        "--out",
        out.to_str().unwrap(),
        "-q",
    ];
    a.extend_from_slice(learning);
    gen(&a).unwrap();
    out
}

fn evaluate(run: &Path, args: &[&str]) -> Result<(), String> {
    let mut a = vec!["evaluate", run.to_str().unwrap(), "-q"];
    a.extend_from_slice(args);
    gen(&a)
}

/// Every file under `dir` with its bytes, sorted by path.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.file_name().is_some_and(|n| n == ".lock") {
                continue;
            }
            if e.file_type().unwrap().is_dir() {
                stack.push(p);
            } else {
                out.push((p.clone(), fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn a_used_name_holding_another_set_is_refused_unless_forced() {
    let tmp = tempfile::tempdir().unwrap();
    let run = finished(tmp.path(), "r", &["--set-size", "4"]);
    evaluate(&run, &["--sample", "3:9", "--name", "far"]).unwrap();
    let before = snapshot(&run);
    // The same set under its name again: idempotent.
    evaluate(&run, &["--sample", "3:9", "--name", "far"]).unwrap();
    assert_eq!(snapshot(&run), before);
    // Another set under the name: refused, nothing written.
    for other in [
        &["--sample", "3:10"][..],
        &["--sample", "4:9"],
        &["--lattice", "0.1:0.1:3,0.5:0:1"],
    ] {
        let mut a = other.to_vec();
        a.extend(["--name", "far"]);
        let e = evaluate(&run, &a).unwrap_err();
        assert!(
            e.contains("`far`") && e.contains("a set scored before") && e.contains("--force"),
            "{e}"
        );
        assert_eq!(snapshot(&run), before, "{other:?} replaced results");
    }
    // --force replaces it.
    evaluate(&run, &["--sample", "4:9", "--name", "far", "--force"]).unwrap();
    let scores = read(run.join("eval/bodies-far-scores.csv"));
    assert_eq!(scores.lines().count(), 5, "{scores}");
}

#[test]
fn a_body_set_runs_own_learning_and_default_names_are_not_taken_by_another_set() {
    let tmp = tempfile::tempdir().unwrap();
    let run = finished(tmp.path(), "b", &["--sample", "4:1"]);
    evaluate(&run, &["--set", "learning,default"]).unwrap();
    let before = snapshot(&run);
    for name in ["learning", "default"] {
        let e = evaluate(&run, &["--sample", "4:2", "--name", name]).unwrap_err();
        assert!(
            e.contains(&format!("its own {name} set")) && e.contains("--force"),
            "{e}"
        );
        assert_eq!(snapshot(&run), before);
    }
    // Its learning set under its own name is the same set: scored again, the same files.
    evaluate(&run, &["--sample", "4:1", "--name", "learning"]).unwrap();
    assert_eq!(
        read(run.join("eval/bodies-learning-scores.csv")),
        String::from_utf8(
            before
                .iter()
                .find(|(p, _)| p.ends_with("eval/bodies-learning-scores.csv"))
                .unwrap()
                .1
                .clone()
        )
        .unwrap()
    );
}

/// `study plan` of a one-run CartPole study in `dir` that scores every run on the body set
/// `far` (`far` its selection).
fn plan_with_far(dir: &Path, far: &str) -> Vec<String> {
    let eval = format!("far={far}");
    [
        "study",
        "plan",
        "cartpole",
        "--runs",
        "1",
        "--sizes",
        "1",
        "--only",
        "sizes",
        "--evaluate",
        "default",
        "--eval-bodies",
        &eval,
        "--out",
        dir.to_str().unwrap(),
    ]
    .map(String::from)
    .to_vec()
}

/// That study ([`plan_with_far`]) planned and run: its run directory.
fn study_with_far(dir: &Path, far: &str) -> PathBuf {
    let plan = plan_with_far(dir, far);
    gen(&plan.iter().map(String::as_str).collect::<Vec<_>>()).unwrap();
    gen(&["study", "run", dir.to_str().unwrap(), "--all", "-q"]).unwrap();
    let plan: serde_json::Value = serde_json::from_str(&read(dir.join("study.json"))).unwrap();
    dir.join(plan["runs"][0]["dir"].as_str().unwrap())
}

#[test]
fn a_studys_planned_body_set_is_not_replaced_by_another() {
    let tmp = tempfile::tempdir().unwrap();
    let run = study_with_far(&tmp.path().join("s"), "sample:3:9");
    // Its scores removed (say, to score again): the plan still names the set.
    fs::remove_file(run.join("eval/bodies-far-scores.csv")).unwrap();
    let before = snapshot(&run);
    let e = evaluate(&run, &["--sample", "3:10", "--name", "far"]).unwrap_err();
    assert!(e.contains("the study in") && e.contains("--force"), "{e}");
    assert_eq!(snapshot(&run), before);
    // The planned set itself is scored.
    evaluate(&run, &["--sample", "3:9", "--name", "far"]).unwrap();
    assert!(run.join("eval/bodies-far-scores.csv").is_file());
}

/// `generalist ARGS` as a process: its exit code, stdout and stderr.
fn outputs(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_studys_planned_body_set_replaced_by_a_forced_evaluation_is_neither_done_nor_replaced() {
    let tmp = tempfile::tempdir().unwrap();
    let study = tmp.path().join("s");
    let s = study.to_str().unwrap();
    let run = study_with_far(&study, "sample:4:9");
    let r = run.to_str().unwrap();
    let planned_scores = read(run.join("eval/bodies-far-scores.csv"));
    // Another set forced under the planned name.
    evaluate(&run, &["--sample", "3:9", "--name", "far", "--force"]).unwrap();
    let forced = snapshot(&run);
    let (code, out, err) = outputs(&["study", "status", s, "--runs"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.contains("0 done") && out.contains("1 failed"),
        "counted as done: {out}"
    );
    assert!(
        out.contains("is not scored on its planned body set")
            && out.contains("not of the body set `far`")
            && out.contains("3 bodies")
            && out.contains("4 bodies"),
        "{out}"
    );
    assert!(
        out.contains("bodies-far holds the scores of other bodies"),
        "{out}"
    );
    // `study run` refuses it, naming the run, the set and the fixes, and changes nothing.
    let (code, _, err) = outputs(&["study", "run", s, "--all", "-q"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains(r)
            && err.contains("`far`")
            && err.contains("generalist study run")
            && err.contains("--sample 4:9 --name far --force"),
        "{err}"
    );
    assert_eq!(
        snapshot(&run),
        forced,
        "study run replaced the forced scores"
    );
    // Fix 1: the planned bodies scored again under the name, as the message says.
    evaluate(
        &run,
        &[
            "--space", "paper", "--sample", "4:9", "--name", "far", "--force",
        ],
    )
    .unwrap();
    assert_eq!(read(run.join("eval/bodies-far-scores.csv")), planned_scores);
    let (code, out, err) = outputs(&["study", "run", s, "--all"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("1 skipped"), "{out}{err}");
    // Fix 2: the forced set moved aside under another name; `study run` scores the planned
    // set, and the other stays.
    evaluate(&run, &["--sample", "3:9", "--name", "far", "--force"]).unwrap();
    let other = read(run.join("eval/bodies-far-scores.csv"));
    for (from, to) in [
        ("bodies-far.json", "bodies-mine.json"),
        ("bodies-far.csv", "bodies-mine.csv"),
        ("bodies-far-scores.csv", "bodies-mine-scores.csv"),
    ] {
        fs::rename(run.join("eval").join(from), run.join("eval").join(to)).unwrap();
    }
    let (code, _, err) = outputs(&["study", "run", s, "--all"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("1 completed"), "{err}");
    assert_eq!(read(run.join("eval/bodies-far-scores.csv")), planned_scores);
    assert_eq!(read(run.join("eval/bodies-mine-scores.csv")), other);
    let (_, out, _) = outputs(&["study", "status", s]);
    assert!(out.contains("1 done"), "{out}");
}

#[test]
fn evaluate_takes_the_runs_lock() {
    let tmp = tempfile::tempdir().unwrap();
    let run = finished(tmp.path(), "r", &["--set-size", "4"]);
    let before = snapshot(&run);
    // Another process holds the run (an evolve, a resume or an evaluation of it).
    let held = experiment::RunDir::open(&run).unwrap();
    assert!(held.is_locked());
    for args in [
        &["--set", "default"][..],
        &["--sample", "3:9", "--name", "cc"],
    ] {
        let out = Command::new(BIN)
            .arg("evaluate")
            .arg(&run)
            .args(args)
            .arg("-q")
            .stdin(Stdio::null())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains("holds its lock"), "{err}");
        assert_eq!(snapshot(&run), before);
    }
    drop(held);
    evaluate(&run, &["--sample", "3:9", "--name", "cc"]).unwrap();
}

#[test]
fn two_evaluations_of_one_run_at_once_do_not_both_write() {
    let tmp = tempfile::tempdir().unwrap();
    let run = finished(tmp.path(), "r", &["--set-size", "4"]);
    // Long enough (thousands of episodes) that the two overlap.
    let spawn = || {
        Command::new(BIN)
            .arg("evaluate")
            .arg(&run)
            .args([
                "--sample",
                "20000:1",
                "--name",
                "cc",
                "-q",
                "--threads",
                "1",
            ])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(), spawn());
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let codes = [a.status.code(), b.status.code()];
    assert!(
        codes.contains(&Some(0)) && codes.contains(&Some(1)),
        "{codes:?}"
    );
    let loser = if a.status.success() { &b } else { &a };
    let err = String::from_utf8_lossy(&loser.stderr);
    assert!(err.contains("holds its lock"), "{err}");
}

/// Edit `run`'s manifest with `edit` and store the hash of the edited configuration, as a
/// careful attacker (or a hand fixing a field) would.
fn edit_manifest(run: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let p = run.join("manifest.json");
    let mut m: serde_json::Value = serde_json::from_str(&read(&p)).unwrap();
    edit(&mut m["config"]);
    m["config_hash"] = runfmt::config_hash_value(&m["config"]).into();
    fs::write(&p, serde_json::to_string_pretty(&m).unwrap()).unwrap();
}

/// Edit `run`'s `clusters.json`: cluster 0's first cell becomes `cell`.
fn damage_clusters(run: &Path, cell: [usize; 2]) {
    let p = run.join("clusters.json");
    let mut c: serde_json::Value = serde_json::from_str(&read(&p)).unwrap();
    c["clusters"][0]["cells"][0] = serde_json::json!(cell);
    fs::write(&p, serde_json::to_string_pretty(&c).unwrap()).unwrap();
}

/// `generalist ARGS` as a process: its exit code and stderr.
fn binary(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_cell_outside_the_learning_set_is_refused_by_every_reader_without_a_panic() {
    let tmp = tempfile::tempdir().unwrap();
    let body_run = finished(tmp.path(), "b", &["--sample", "4:1"]);
    damage_clusters(&body_run, [99, 0]);
    let grid_run = finished(tmp.path(), "g", &["--set-size", "4"]);
    damage_clusters(&grid_run, [99, 99]);
    for (run, set) in [(&body_run, "learning"), (&grid_run, "default")] {
        let before = snapshot(run);
        let (code, err) = binary(&["evaluate", run.to_str().unwrap(), "--set", set, "-q"]);
        assert_eq!(code, Some(1), "{err}");
        assert!(
            err.contains("clusters.json") && err.contains("[99, ") && !err.contains("panicked"),
            "{err}"
        );
        assert_eq!(snapshot(run), before);
        // The report leaves it out, saying why.
        let out = tmp.path().join("report");
        let (code, err) = binary(&[
            "report",
            run.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-gallery",
        ]);
        assert!(
            err.contains("clusters.json") && err.contains("[99, ") && !err.contains("panicked"),
            "{code:?} {err}"
        );
    }
}

#[test]
fn an_edited_manifest_with_its_hash_recomputed_is_held_to_the_configurations_bounds() {
    let tmp = tempfile::tempdir().unwrap();
    for (k, (key, value, says)) in [
        (
            "n_step",
            serde_json::json!(1_000_000_000_000_000u64),
            "n_step",
        ),
        ("popsize", serde_json::json!(1_000_000_000u64), "popsize"),
    ]
    .into_iter()
    .enumerate()
    {
        let run = finished(tmp.path(), &format!("r{k}"), &["--set-size", "4"]);
        edit_manifest(&run, |c| {
            if key == "popsize" {
                c["run"]["popsize"] = value.clone();
            } else {
                c[key] = value.clone();
            }
        });
        let before = snapshot(&run);
        let e = evaluate(&run, &["--set", "default"]).unwrap_err();
        assert!(
            e.contains(says) && e.contains("manifest.json"),
            "{key}: {e}"
        );
        let e = evaluate(&run, &["--sample", "3:9"]).unwrap_err();
        assert!(e.contains(says), "{key}: {e}");
        assert_eq!(snapshot(&run), before);
        let (_, err) = binary(&[
            "report",
            run.to_str().unwrap(),
            "--out",
            tmp.path().join(format!("rep{k}")).to_str().unwrap(),
            "--no-gallery",
        ]);
        assert!(
            err.contains(says) && err.contains("manifest.json"),
            "{key}: {err}"
        );
    }
}

#[test]
fn no_run_file_is_read_through_a_symbolic_link() {
    let tmp = tempfile::tempdir().unwrap();
    let other = finished(tmp.path(), "other", &["--set-size", "4"]);
    // generations.csv of an interrupted run a link to another run's: not read on --resume.
    let run = tmp.path().join("r");
    gen(&[
        "evolve",
        "--task",
        "cartpole",
        "--set-size",
        "4",
        "--generations",
        "10",
        "--patience",
        "100",
        "--no-threshold-stop",
        "--checkpoint-secs",
        "0",
        "--stop-after",
        "2",
        "--out",
        run.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    fs::remove_file(run.join("generations.csv")).unwrap();
    std::os::unix::fs::symlink(other.join("generations.csv"), run.join("generations.csv")).unwrap();
    let theirs = read(other.join("generations.csv"));
    let e = gen(&["evolve", "--resume", "--out", run.to_str().unwrap(), "-q"]).unwrap_err();
    assert!(
        e.contains("symbolic link") && e.contains("generations.csv"),
        "{e}"
    );
    assert_eq!(read(other.join("generations.csv")), theirs);
    // eval/ of a finished run a link: neither evaluate nor the report reads through it.
    let fin = finished(tmp.path(), "f", &["--set-size", "4"]);
    evaluate(&other, &["--set", "default"]).unwrap();
    std::os::unix::fs::symlink(other.join("eval"), fin.join("eval")).unwrap();
    let e = evaluate(&fin, &["--set", "default"]).unwrap_err();
    assert!(e.contains("symbolic link"), "{e}");
    let (_, err) = binary(&[
        "report",
        fin.to_str().unwrap(),
        "--out",
        tmp.path().join("rep").to_str().unwrap(),
        "--no-gallery",
    ]);
    assert!(err.contains("symbolic link"), "{err}");
}

/// Send `sig` (`TERM`, `INT`) to `pid` with kill(1).
fn signal(sig: &str, pid: u32) {
    let ok = Command::new("kill")
        .args([&format!("-{sig}"), &pid.to_string()])
        .status()
        .expect("kill runs")
        .success();
    assert!(ok, "kill -{sig} {pid}");
}

#[test]
fn an_endless_body_file_is_refused_at_a_stated_bound_not_read_into_memory() {
    let start = std::time::Instant::now();
    let (code, err) = binary(&["grid", "--task", "cartpole", "--bodies", "/dev/zero"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("/dev/zero") && err.contains("65536 bytes"),
        "{err}"
    );
    assert!(start.elapsed().as_secs() < 10, "{:?}", start.elapsed());
    // An edited manifest's configuration file path, a config of /dev/zero, likewise.
    let (code, err) = binary(&[
        "evolve",
        "--task",
        "cartpole",
        "--config",
        "/dev/zero",
        "--out",
        "/nonexistent/x",
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("/dev/zero") && err.contains("more than"),
        "{err}"
    );
}

#[test]
fn the_duplicate_check_of_a_body_file_is_linear() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("many.csv");
    let mut text = String::from("pole_mass,pole_half_length\n");
    for k in 0..300_000u32 {
        text.push_str(&format!(
            "{},{}\n",
            0.1 + f64::from(k % 1000) * 1e-3,
            0.5 + f64::from(k / 1000) * 1e-3
        ));
    }
    fs::write(&file, &text).unwrap();
    let start = std::time::Instant::now();
    let (code, err) = binary(&[
        "grid",
        "--task",
        "cartpole",
        "--bodies",
        file.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    // Quadratic, 300,000 rows took minutes; linear, a second or two.
    assert!(start.elapsed().as_secs() < 20, "{:?}", start.elapsed());
    // A repeat is still found, naming both lines.
    text.push_str("0.1,0.5\n");
    fs::write(&file, &text).unwrap();
    let (code, err) = binary(&[
        "grid",
        "--task",
        "cartpole",
        "--bodies",
        file.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("line 300002") && err.contains("already on line 2"),
        "{err}"
    );
}

#[test]
fn the_first_stop_signal_ends_a_read_of_a_pipe_with_no_writer_with_a_fitting_message() {
    let tmp = tempfile::tempdir().unwrap();
    let run = finished(tmp.path(), "r", &["--set-size", "4"]);
    let fifo = tmp.path().join("fifo.csv");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let f = fifo.to_str().unwrap();
    let r = run.to_str().unwrap();
    for (args, sig) in [
        (vec!["grid", "--task", "cartpole", "--bodies", f], "TERM"),
        (vec!["grid", "--task", "cartpole", "--bodies", f], "INT"),
        (vec!["evaluate", r, "--bodies", f, "-q"], "TERM"),
        (
            vec![
                "evolve",
                "--task",
                "cartpole",
                "--bodies",
                f,
                "--out",
                tmp.path().join("e").to_str().unwrap(),
                "-q",
            ],
            "TERM",
        ),
    ] {
        stops_at_the_first_signal(&args, sig, "stopped by a signal while reading");
    }
    assert!(!tmp.path().join("e").exists());
    assert!(!run.join("eval").exists());
}

/// Run `generalist ARGS` (blocked reading a pipe with no writer), send it one `sig` and check
/// that it ends within 10 s, with status 130, saying `said` and nothing about a checkpoint.
fn stops_at_the_first_signal(args: &[&str], sig: &str, said: &str) {
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Time to start and block opening the pipe.
    std::thread::sleep(std::time::Duration::from_millis(1500));
    signal(sig, child.id());
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed().as_secs() >= 10 {
            child.kill().unwrap();
            panic!("{args:?}: still running 10 s after the first SIG{sig}");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{args:?}: {err}");
    assert!(
        err.contains(said) && err.contains("nothing was written") && !err.contains("checkpoint"),
        "{args:?}: {err}"
    );
}

#[test]
fn the_first_stop_signal_ends_a_read_of_a_controller_or_a_planned_body_set_from_a_pipe() {
    let tmp = tempfile::tempdir().unwrap();
    let fifo = tmp.path().join("fifo");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let f = fifo.to_str().unwrap();
    let trace = tmp.path().join("trace.csv");
    let study = tmp.path().join("s");
    for sig in ["TERM", "INT"] {
        stops_at_the_first_signal(
            &[
                "rollout",
                "--task",
                "cartpole",
                "--morph",
                "0.1,0.5",
                "--controller",
                f,
                "--trace",
                trace.to_str().unwrap(),
            ],
            sig,
            "stopped by a signal while reading the controller",
        );
        let plan = plan_with_far(&study, f);
        stops_at_the_first_signal(
            &plan.iter().map(String::as_str).collect::<Vec<_>>(),
            sig,
            "stopped by a signal while reading the study's body sets",
        );
    }
    assert!(!trace.exists());
    assert!(!study.exists());
}

#[test]
fn messages_name_what_went_wrong_as_a_person_writes_it() {
    let tmp = tempfile::tempdir().unwrap();
    // 1e308 as written, not its 309 digits.
    let (_, err) = binary(&["model", "--task", "hopper", "--morph", "1e308,1"]);
    assert!(err.contains("= 1e308 ") && err.len() < 300, "{err}");
    // A byte-order mark inside a file (two files joined) is named as one.
    let joined = tmp.path().join("joined.csv");
    fs::write(
        &joined,
        "pole_mass,pole_half_length\n0.1,0.5\n\u{feff}pole_mass,pole_half_length\n0.2,0.5\n",
    )
    .unwrap();
    let (_, err) = binary(&[
        "grid",
        "--task",
        "cartpole",
        "--bodies",
        joined.to_str().unwrap(),
    ]);
    assert!(
        err.contains("line 3") && err.contains("byte-order mark"),
        "{err}"
    );
    // A file of another space with a BOM is read in the space its columns name.
    let run = finished(tmp.path(), "r", &["--set-size", "4"]);
    let bom = tmp.path().join("bom.csv");
    fs::write(
        &bom,
        "\u{feff}pole_mass,pole_half_length,cart_mass\n0.2,0.5,1\n",
    )
    .unwrap();
    evaluate(&run, &["--bodies", bom.to_str().unwrap()]).unwrap();
    // A run learned in space `cart-mass` scored on bodies of `paper`: the message names the
    // space that works, not the one it refused.
    let b = finished(
        tmp.path(),
        "b",
        &["--sample", "4:1", "--space", "cart-mass"],
    );
    let e = evaluate(&b, &["--sample", "3:9", "--space", "paper"]).unwrap_err();
    assert!(
        e.contains("give bodies of space `cart-mass`") && !e.contains("or `paper`"),
        "{e}"
    );
}

/// A learning set of 20,000 sampled bodies evolves in memory linear in their number: under a
/// 2 GiB address-space limit (the walks' graph and the duplicate check were quadratic: 1 GB
/// at 8,000 bodies, an aborted allocation at 20,000).
#[test]
fn a_large_sampled_learning_set_evolves_in_linear_memory() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("big");
    let script = format!(
        "ulimit -v 2097152 && exec '{BIN}' evolve --task cartpole --sample 20000:1 \
         --generations 1 --threads 2 -q --out '{}'",
        out.display()
    );
    let o = Command::new("sh")
        .args(["-c", &script])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{:?}: {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    let m: serde_json::Value = serde_json::from_str(&read(out.join("manifest.json"))).unwrap();
    assert_eq!(m["status"], "done", "{m}");
}
