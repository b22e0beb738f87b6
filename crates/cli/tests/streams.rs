//! Closed and full output streams (issue 19, row 1): a reader that goes away ends a listing
//! quietly with status 0, a full stdout is an error with status 1, and a run whose stderr
//! closes or fills still finishes. Run on the real binary with real pipes and `/dev/full`.
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};

mod common;

use common::read;

const BIN: &str = env!("CARGO_BIN_EXE_generalist");

/// Commands that print more than one line on stdout.
fn listings(study: &Path) -> Vec<Vec<String>> {
    let s = study.to_str().unwrap().to_string();
    [
        vec!["--help"],
        vec!["grid", "--task", "cartpole", "--set", "global"],
        vec!["model", "--task", "ant", "--morph", "0.5,0.9"],
        vec!["study", "plan", "biped", "--budget", "paper", "--dry-run"],
        vec!["study", "status", &s],
        vec![
            "rollout", "--task", "cartpole", "--morph", "0.1,0.5", "--zero",
        ],
    ]
    .into_iter()
    .map(|v| v.into_iter().map(str::to_string).collect())
    .collect()
}

fn planned_study(tmp: &Path) -> std::path::PathBuf {
    let dir = tmp.join("study");
    let st = Command::new(BIN)
        .args(["study", "plan", "cartpole", "--runs", "1", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(st.status.success(), "{st:?}");
    dir
}

#[test]
fn a_closed_stdout_ends_a_listing_quietly_and_a_full_one_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let study = planned_study(tmp.path());
    for args in listings(&study) {
        // `| head -1`: read one line, then close the pipe.
        let mut child = Command::new(BIN)
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        assert!(!first.is_empty(), "{args:?} printed nothing");
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        // `>/dev/full`: an error naming the stream, status 1.
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = Command::new(BIN).args(&args).stdout(full).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("cannot write to standard output") && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn a_run_whose_stderr_closes_or_fills_still_finishes() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |dir: &str| {
        let mut c = Command::new(BIN);
        c.args([
            "evolve",
            "--task",
            "cartpole",
            "--set-size",
            "4",
            "--generations",
            "40",
            "--no-threshold-stop",
            "--patience",
            "1000",
            "--log-every",
            "0",
            "--out",
        ])
        .arg(tmp.path().join(dir));
        c
    };
    let status = |dir: &str| {
        runfmt::Manifest::<runfmt::ConfigDoc>::read(&tmp.path().join(dir))
            .unwrap()
            .status
    };
    // `2>&1 | head -2`: the log pipe closes after two lines; the run goes on to its end.
    let mut child = run("closed")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut r = BufReader::new(child.stderr.take().unwrap());
    for _ in 0..2 {
        let mut l = String::new();
        r.read_line(&mut l).unwrap();
    }
    drop(r);
    let st = child.wait().unwrap();
    assert!(st.success(), "{st}");
    assert_eq!(status("closed"), runfmt::Status::Done);
    let rows = read(tmp.path().join("closed/generations.csv"));
    assert_eq!(rows.lines().count(), 1 + 40);
    // `2>/dev/full`.
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let st = run("full").stderr(full).status().unwrap();
    assert!(st.success(), "{st}");
    assert_eq!(status("full"), runfmt::Status::Done);
}

#[test]
fn every_error_is_said_once() {
    // A directory where a run file should be: the system's reason once, not twice.
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(tmp.path().join("run/manifest.json")).unwrap();
    let out = Command::new(BIN)
        .args(["evaluate", "-q"])
        .arg(tmp.path().join("run"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.matches("Is a directory").count(), 1, "{err}");
    assert_eq!(err.matches("error:").count(), 1, "{err}");
}
