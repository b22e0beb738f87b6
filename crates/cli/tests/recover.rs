//! A run directory is recoverable from any moment (issue 19, rows 8, 12, 18): a run that died
//! before its first checkpoint begins again on `--resume` or a new start, an impossible body
//! leaves nothing behind, and a study's run whose manifest was deleted is set aside and run
//! afresh by `study run`.
use std::fs;
use std::path::Path;

mod common;

use common::{gen, plan_sizes, read};

const SPEC: &[&str] = &[
    "evolve",
    "--task",
    "cartpole",
    "--set-size",
    "4",
    "--generations",
    "12",
    "--seed",
    "4",
    "-q",
];

fn evolve(out: &Path, extra: &[&str]) -> Result<(), String> {
    let mut a = SPEC.to_vec();
    a.extend(["--out", out.to_str().unwrap()]);
    a.extend_from_slice(extra);
    gen(&a)
}

/// The state a run is in when it was killed after writing its manifest and before its first
/// checkpoint (or when a full disk refused that checkpoint): manifest `running`, a log, no
/// checkpoint.
fn unstarted_copy_of(done: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    let mut m: runfmt::Manifest<experiment::ExperimentConfig> =
        runfmt::Manifest::read(done).unwrap();
    m.status = runfmt::Status::Running;
    m.summary = None;
    m.write(to).unwrap();
    let log = read(done.join("generations.csv"));
    let head: Vec<&str> = log.lines().take(3).collect();
    fs::write(to.join("generations.csv"), head.join("\n") + "\n").unwrap();
}

fn controllers(run: &Path) -> Vec<u8> {
    fs::read(run.join("controllers/cluster-0.json")).unwrap()
}

#[test]
fn a_run_killed_before_its_first_checkpoint_begins_again() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    evolve(&whole, &[]).unwrap();
    // --resume on it: the stored run begins again and ends as an uninterrupted one.
    let a = tmp.path().join("a");
    unstarted_copy_of(&whole, &a);
    gen(&["evolve", "--resume", "--out", a.to_str().unwrap(), "-q"]).unwrap();
    assert_eq!(controllers(&a), controllers(&whole));
    // A new start on it does the same.
    let b = tmp.path().join("b");
    unstarted_copy_of(&whole, &b);
    evolve(&b, &[]).unwrap();
    assert_eq!(controllers(&b), controllers(&whole));
    // A finished or checkpointed run is still refused as before.
    let e = evolve(&whole, &[]).unwrap_err();
    assert!(e.contains("is not empty"), "{e}");
}

#[test]
fn an_impossible_body_leaves_no_run_behind() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("bad.json");
    fs::write(
        &cfg,
        r#"{"task": "walker2d", "set_size": 4, "options": {"walker2d": {"spec": {"left_foot_friction": -5}}}}"#,
    )
    .unwrap();
    let out = tmp.path().join("run");
    let e = gen(&[
        "evolve",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap_err();
    assert!(e.contains("cannot be built"), "{e}");
    assert!(!out.exists(), "the refused run left {out:?}");
}

#[test]
fn a_study_run_whose_manifest_was_deleted_is_set_aside_and_run_afresh() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("study");
    let d = dir.to_str().unwrap();
    plan_sizes(&dir, "4");
    gen(&["study", "run", d, "--all", "-q"]).unwrap();
    let r = dir.join("size-4/generalist-incremental/run-0");
    let before = controllers(&r);
    fs::remove_file(r.join("manifest.json")).unwrap();
    gen(&["study", "run", d, "--all", "-q"]).unwrap();
    assert_eq!(
        controllers(&r),
        before,
        "the slot's run ran again, the same"
    );
    let aside = dir.join("size-4/generalist-incremental/run-0.orphaned");
    assert!(
        aside.join("generations.csv").is_file() && aside.join("clusters.json").is_file(),
        "the orphaned files were kept"
    );
    let s = experiment::study::status(&dir, 1).unwrap();
    assert_eq!(s.counts(), (1, 0, 0, 0));
}

#[test]
fn run_files_with_data_appended_are_refused_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    evolve(&whole, &[]).unwrap();
    for file in [
        "controllers/cluster-0.json",
        "manifest.json",
        "clusters.json",
    ] {
        let copy = tmp.path().join(file.replace('/', "-"));
        let st = std::process::Command::new("cp")
            .args(["-r"])
            .arg(&whole)
            .arg(&copy)
            .status()
            .unwrap();
        assert!(st.success());
        let p = copy.join(file);
        let mut text = fs::read(&p).unwrap();
        text.extend_from_slice(b"\n{\"appended\": true}\0\0");
        fs::write(&p, text).unwrap();
        let e = gen(&["evaluate", copy.to_str().unwrap(), "--set", "default", "-q"]).unwrap_err();
        let name = Path::new(file).file_name().unwrap().to_str().unwrap();
        assert!(
            e.contains(name) && e.contains("after the end"),
            "{file}: {e}"
        );
    }
}

/// Replace `from` by `to` once in `path` (the file must contain it).
fn edit(path: &Path, from: &str, to: &str) {
    let text = read(path);
    assert!(text.contains(from), "{} lacks {from:?}", path.display());
    fs::write(path, text.replacen(from, to, 1)).unwrap();
}

#[test]
fn an_edited_task_field_is_refused_by_resume_evaluate_and_status() {
    let tmp = tempfile::tempdir().unwrap();
    let r = tmp.path().join("r");
    evolve(&r, &["--stop-after", "3"]).unwrap();
    edit(
        &r.join("manifest.json"),
        "\"task\": \"cartpole\"",
        "\"task\": \"ant\"",
    );
    let e = gen(&["evolve", "--resume", "--out", r.to_str().unwrap(), "-q"]).unwrap_err();
    assert!(
        e.contains("manifest.json") && e.contains("`task` is ant"),
        "{e}"
    );
    let e = gen(&["evaluate", r.to_str().unwrap(), "--set", "default", "-q"]).unwrap_err();
    assert!(e.contains("disagrees with its own configuration"), "{e}");

    let dir = tmp.path().join("study");
    let d = dir.to_str().unwrap();
    gen(&[
        "study", "plan", "cartpole", "--runs", "1", "--sizes", "4", "--only", "sizes", "--out", d,
    ])
    .unwrap();
    edit(
        &dir.join("study.json"),
        "\"task\": \"cartpole\"",
        "\"task\": \"ant\"",
    );
    let e = gen(&["study", "status", d]).unwrap_err();
    assert!(
        e.contains("study.json") && e.contains("plan's task is ant"),
        "{e}"
    );
}

#[test]
fn a_run_copied_into_another_slot_is_neither_done_nor_reported() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("study");
    let d = dir.to_str().unwrap();
    plan_sizes(&dir, "1,4");
    gen(&["study", "run", d, "--all", "-q"]).unwrap();
    let one = dir.join("size-1/generalist-incremental/run-0");
    fs::remove_dir_all(&one).unwrap();
    let st = std::process::Command::new("cp")
        .arg("-r")
        .arg(dir.join("size-4/generalist-incremental/run-0"))
        .arg(&one)
        .status()
        .unwrap();
    assert!(st.success());
    let s = experiment::study::status(&dir, 1).unwrap();
    assert_eq!(s.counts(), (1, 0, 0, 1));
    let out = tmp.path().join("report");
    gen(&["report", d, "--out", out.to_str().unwrap()]).unwrap();
    let md = read(out.join("report.md"));
    assert!(
        md.contains("another configuration than the plan's slot"),
        "{md}"
    );
    assert!(
        md.contains("from 1 finished run(s) in 1 configuration group(s)"),
        "{md}"
    );
}

#[test]
fn a_report_on_a_full_disk_fails_and_leaves_no_truncated_figure() {
    // Needs root for its tmpfs (CI runs as root): without it the test fails, it never passes
    // unrun.
    let tmp = tempfile::tempdir().unwrap();
    let r = tmp.path().join("runs/run-0");
    evolve(&r, &[]).unwrap();
    gen(&["evaluate", r.to_str().unwrap(), "-q"]).unwrap();
    // The whole report, on a disk with room: what every file must be, byte for byte.
    let whole = tmp.path().join("whole");
    gen(&[
        "report",
        tmp.path().join("runs").to_str().unwrap(),
        "--out",
        whole.to_str().unwrap(),
    ])
    .unwrap();
    let complete = files_under(&whole);
    assert!(
        complete.iter().any(|(n, _)| n.ends_with(".png"))
            && complete.iter().any(|(n, _)| n.ends_with(".gif")),
        "{:?}",
        complete.iter().map(|(n, _)| n).collect::<Vec<_>>()
    );
    // 96 kB: the first figure does not fit; 500 kB: the figures and tables fit (460 kB), the
    // gallery's animation does not.
    for size in ["96k", "500k"] {
        full_disk_report(tmp.path(), size, &complete);
    }
}

/// Every file under `dir`: its path below `dir` and its bytes, sorted.
fn files_under(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for f in fs::read_dir(&d).unwrap().flatten() {
            let p = f.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let name = p.strip_prefix(dir).unwrap().display().to_string();
                out.push((name, fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// `generalist report` into a tmpfs of `size`: it fails for the full disk, and every file it
/// leaves is whole — the same bytes as in the `complete` report — never truncated or empty.
fn full_disk_report(tmp: &Path, size: &str, complete: &[(String, Vec<u8>)]) {
    let mnt = tmp.join(format!("small-{size}"));
    fs::create_dir(&mnt).unwrap();
    let ok = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
        .arg(&mnt)
        .status()
        .is_ok_and(|s| s.success());
    assert!(ok, "cannot mount a tmpfs (the test needs root)");
    struct Unmount<'a>(&'a Path);
    impl Drop for Unmount<'_> {
        fn drop(&mut self) {
            let _ = std::process::Command::new("umount").arg(self.0).status();
        }
    }
    let _guard = Unmount(&mnt);
    let out = mnt.join("report");
    let e = gen(&[
        "report",
        tmp.join("runs").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap_err();
    assert!(e.contains("No space left"), "{size}: {e}");
    let left = files_under(&out);
    for (name, bytes) in &left {
        let whole = &complete
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("{size}: {name} left, which a whole report has not"))
            .1;
        // `report.md` is written whole before the gallery is drawn, and again with it: where
        // the gallery did not fit, it is the report without its gallery section.
        let before_gallery = name == "report.md"
            && whole.starts_with(bytes)
            && whole[bytes.len()..].starts_with(b"\n## Gallery\n");
        assert!(
            bytes == whole || before_gallery,
            "{size}: {name} left with {} bytes, not the whole report's {}",
            bytes.len(),
            whole.len()
        );
    }
    // The disk did fill up: some file of the whole report is missing.
    assert!(left.len() < complete.len(), "{size}: {} files", left.len());
}
