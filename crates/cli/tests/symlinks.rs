//! Nothing is written through a symbolic link or outside the run directory, and nothing is
//! read through one (issue 19, rows 2 and 15): the lock, `controllers/`, `eval/`, a study's
//! run directory, and the report's inputs.
use std::fs;
use std::os::unix::fs::symlink;
use std::path::Path;

mod common;

use common::{gen, plan_sizes, read};

fn evolve(out: &Path, generations: &str) -> Result<(), String> {
    gen(&[
        "evolve",
        "--task",
        "cartpole",
        "--set-size",
        "4",
        "--generations",
        generations,
        "--no-threshold-stop",
        "--patience",
        "100",
        "--checkpoint-secs",
        "0",
        "--stop-after",
        "2",
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
}

#[test]
fn the_lock_and_the_run_subdirectories_are_never_written_through_a_link() {
    let tmp = tempfile::tempdir().unwrap();
    let outside = tmp.path().join("outside");
    fs::create_dir(&outside).unwrap();
    let important = outside.join("important.txt");
    fs::write(&important, "keep me").unwrap();

    // The lock file a link to an outside file.
    let r = tmp.path().join("r1");
    evolve(&r, "10").unwrap();
    fs::remove_file(r.join(".lock")).ok();
    symlink(&important, r.join(".lock")).unwrap();
    let e = gen(&["evolve", "--resume", "--out", r.to_str().unwrap(), "-q"]).unwrap_err();
    assert!(e.contains("symbolic link"), "{e}");
    assert_eq!(read(&important), "keep me");

    // controllers/ a link to an outside directory.
    let r = tmp.path().join("r2");
    evolve(&r, "10").unwrap();
    fs::remove_dir_all(r.join("controllers")).unwrap();
    symlink(&outside, r.join("controllers")).unwrap();
    let e = gen(&["evolve", "--resume", "--out", r.to_str().unwrap(), "-q"]).unwrap_err();
    assert!(e.contains("symbolic link"), "{e}");
    assert_eq!(
        fs::read_dir(&outside).unwrap().count(),
        1,
        "written outside"
    );

    // eval/ a link to an outside directory.
    let r = tmp.path().join("r3");
    gen(&[
        "evolve",
        "--task",
        "cartpole",
        "--set-size",
        "4",
        "--generations",
        "3",
        "--out",
        r.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    symlink(&outside, r.join("eval")).unwrap();
    let e = gen(&["evaluate", r.to_str().unwrap(), "--set", "default", "-q"]).unwrap_err();
    assert!(e.contains("symbolic link"), "{e}");
    assert_eq!(
        fs::read_dir(&outside).unwrap().count(),
        1,
        "written outside"
    );
}

#[test]
fn a_study_run_directory_that_is_a_link_is_refused_and_a_report_reads_no_link() {
    let tmp = tempfile::tempdir().unwrap();
    let outside = tmp.path().join("outside");
    fs::create_dir(&outside).unwrap();
    let dir = tmp.path().join("study");
    let d = dir.to_str().unwrap();
    plan_sizes(&dir, "4");
    fs::create_dir_all(dir.join("size-4/generalist-incremental")).unwrap();
    symlink(&outside, dir.join("size-4/generalist-incremental/run-0")).unwrap();
    let e = gen(&["study", "run", d, "--all", "-q"]).unwrap_err();
    assert!(
        e.contains("size-4/generalist-incremental/run-0") && e.contains("outside"),
        "{e}"
    );
    assert_eq!(
        fs::read_dir(&outside).unwrap().count(),
        0,
        "written outside"
    );
    // A link one level up (the group directory) is refused the same way.
    fs::remove_file(dir.join("size-4/generalist-incremental/run-0")).unwrap();
    fs::remove_dir(dir.join("size-4/generalist-incremental")).unwrap();
    symlink(&outside, dir.join("size-4/generalist-incremental")).unwrap();
    assert!(gen(&["study", "run", d, "--all", "-q"]).is_err());
    assert_eq!(
        fs::read_dir(&outside).unwrap().count(),
        0,
        "written outside"
    );
    fs::remove_file(dir.join("size-4/generalist-incremental")).unwrap();

    // A report input that is a link to a file outside is not read.
    gen(&["study", "run", d, "--all", "-q"]).unwrap();
    let scores = dir.join("size-4/generalist-incremental/run-0/eval/default-scores.csv");
    let secret = outside.join("secret.csv");
    fs::write(&secret, "SECRET-LINE\n").unwrap();
    fs::remove_file(&scores).unwrap();
    symlink(&secret, &scores).unwrap();
    let out = tmp.path().join("report");
    gen(&["report", d, "--out", out.to_str().unwrap()]).unwrap();
    let md = read(out.join("report.md"));
    assert!(!md.contains("SECRET-LINE"), "{md}");
    assert!(md.contains("symbolic link"), "{md}");
}
