//! Runs that survive (issue 9), tested by making the failures happen: stopping at every
//! generation (cluster starts and splits included), SIGKILL and SIGTERM at random moments, a
//! full disk, a second process on the same run directory, damaged and tampered files.
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod common;

use common::read;

const BIN: &str = env!("CARGO_BIN_EXE_generalist");

/// The `generalist` command in process (no signal handling), as a user sees its errors.
fn generalist(args: &[&str]) -> Result<generalist_cli::Exit, String> {
    let mut full = vec!["generalist"];
    full.extend_from_slice(args);
    generalist_cli::run(full).map_err(|e| format!("{e:#}"))
}

/// Everything reproducible a run wrote: controllers, ensemble, log without wall times.
fn outcome(run: &Path) -> String {
    let mut out = String::new();
    let log = read(run.join("generations.csv"));
    for line in log.lines() {
        out.push_str(line.rsplit_once(',').map_or(line, |(head, _)| head));
        out.push('\n');
    }
    out.push_str(&read(run.join("clusters.json")));
    let mut ctrls: Vec<PathBuf> = fs::read_dir(run.join("controllers"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    ctrls.sort();
    for c in ctrls {
        out.push_str(&read(c));
    }
    out
}

fn evolve_args<'a>(spec: &'a [&'a str], out: &'a str) -> Vec<&'a str> {
    let mut a = vec!["evolve"];
    a.extend_from_slice(spec);
    a.extend(["--out", out, "-q"]);
    a
}

/// Walker2d on a 2×2 set, 30 generations: the first cluster ends after 6 generations with an
/// outlier that becomes a second cluster (a branching run).
const WALKER: &[&str] = &[
    "--task",
    "walker2d",
    "--set-size",
    "4",
    "--generations",
    "30",
    "--seed",
    "7",
    "--threads",
    "2",
];

/// Biped (Box2D 2.3) on a 2×2 set with short episodes and patience 3: branches too.
const BIPED: &[&str] = &[
    "--task",
    "biped",
    "--set-size",
    "4",
    "--generations",
    "12",
    "--patience",
    "3",
    "--seed",
    "5",
    "--threads",
    "2",
];

fn uninterrupted(spec: &[&str], dir: &Path) -> String {
    let out = dir.join("whole");
    generalist(&evolve_args(spec, out.to_str().unwrap())).unwrap();
    outcome(&out)
}

fn stop_at_every_generation(spec: &[&str], dir: &Path) -> String {
    let out = dir.join("parts");
    let o = out.to_str().unwrap();
    let mut a = evolve_args(spec, o);
    a.extend(["--stop-after", "1"]);
    generalist(&a).unwrap();
    let mut invocations = 1;
    while !fs::read_to_string(out.join("manifest.json"))
        .unwrap()
        .contains("\"done\"")
    {
        generalist(&["evolve", "--resume", "--out", o, "--stop-after", "1", "-q"]).unwrap();
        invocations += 1;
        assert!(invocations < 100, "never finished");
    }
    outcome(&out)
}

#[test]
fn walker2d_stopped_at_every_generation_ends_as_the_uninterrupted_run() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = uninterrupted(WALKER, tmp.path());
    let clusters = read(tmp.path().join("whole/clusters.json"));
    assert!(
        clusters.matches("\"cluster\"").count() >= 2,
        "does not branch: {clusters}"
    );
    assert_eq!(stop_at_every_generation(WALKER, tmp.path()), whole);
}

#[test]
fn biped_stopped_at_every_generation_ends_as_the_uninterrupted_run() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("short.json");
    fs::write(&cfg, r#"{"n_step": 200}"#).unwrap();
    let c = cfg.to_str().unwrap();
    let mut spec = BIPED.to_vec();
    spec.extend(["--config", c]);
    let whole = uninterrupted(&spec, tmp.path());
    let clusters = read(tmp.path().join("whole/clusters.json"));
    assert!(
        clusters.matches("\"cluster\"").count() >= 2,
        "does not branch: {clusters}"
    );
    assert_eq!(stop_at_every_generation(&spec, tmp.path()), whole);
}

fn spawn(args: &[&str]) -> Child {
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn rows(run: &Path) -> usize {
    fs::read_to_string(run.join("generations.csv"))
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

fn wait_for_rows(run: &Path, n: usize, child: &mut Child) {
    let t0 = Instant::now();
    while rows(run) < n {
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        assert!(t0.elapsed() < Duration::from_secs(120), "no progress");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {sig}");
}

/// Walker2d, 40 generations, checkpoint after every generation so that kills land in the middle
/// of checkpoint writes too. Its second cluster holds one morphology, which here runs on to the
/// budget (`--single-stagnation continue`) so that the run lasts all 40 generations.
const LONG: &[&str] = &[
    "--task",
    "walker2d",
    "--set-size",
    "4",
    "--generations",
    "40",
    "--seed",
    "3",
    "--threads",
    "1",
    "--checkpoint-secs",
    "0",
    "--single-stagnation",
    "continue",
];

#[test]
fn sigkill_at_random_moments_then_resume_gives_the_uninterrupted_result() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = uninterrupted(LONG, tmp.path());
    let out = tmp.path().join("killed");
    let o = out.to_str().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut child = spawn(&evolve_args(LONG, o));
    let mut kills = 0;
    for _ in 0..4 {
        // Kill somewhere after the run has started (generations take a few ms each).
        std::thread::sleep(Duration::from_millis(rng.gen_range(30..400)));
        if child.try_wait().unwrap().is_some() {
            break;
        }
        signal(&child, "-KILL");
        child.wait().unwrap();
        kills += 1;
        if !out.join("checkpoint.bin").exists() && !out.join("manifest.json").exists() {
            // Killed before anything was written: start again.
            child = spawn(&evolve_args(LONG, o));
            continue;
        }
        child = spawn(&["evolve", "--resume", "--out", o, "-q"]);
    }
    let status = child.wait().unwrap();
    assert!(status.success(), "{status}");
    assert!(kills >= 2, "only {kills} kills landed before the run ended");
    assert_eq!(outcome(&out), whole);
}

#[test]
fn sigterm_checkpoints_exits_75_and_the_resumed_run_is_the_uninterrupted_one() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = uninterrupted(LONG, tmp.path());
    let out = tmp.path().join("termed");
    let o = out.to_str().unwrap();
    for sig in ["-TERM", "-USR2", "-INT", "-HUP"] {
        let mut child = if out.exists() {
            spawn(&["evolve", "--resume", "--out", o, "-q"])
        } else {
            spawn(&evolve_args(LONG, o))
        };
        let at = rows(&out) + 3;
        wait_for_rows(&out, at, &mut child);
        signal(&child, sig);
        let result = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(75), "{sig}: {err}");
        let name = format!("SIG{}", &sig[1..]);
        assert!(
            err.contains(&format!("stopped by {name} at generation")),
            "{err}"
        );
        assert!(out.join("checkpoint.bin").exists());
        // The manifest says what stopped it, until the run is resumed.
        let m: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
        assert_eq!(m["interrupted"]["signal"], name.as_str(), "{m}");
        assert_eq!(m["interrupted"]["generation"], rows(&out) as u64, "{m}");
    }
    generalist(&["evolve", "--resume", "--out", o, "-q"]).unwrap();
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    assert!(
        m.get("interrupted").is_none(),
        "a finished run is not interrupted: {m}"
    );
    assert_eq!(outcome(&out), whole);
}

#[test]
fn a_second_process_is_refused_and_a_dead_holder_does_not_block() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("held");
    let o = out.to_str().unwrap();
    let mut spec = LONG.to_vec();
    spec[5] = "100000"; // a budget it will not reach while the test runs
    let mut child = spawn(&evolve_args(&spec, o));
    wait_for_rows(&out, 2, &mut child);
    let pid = child.id().to_string();
    let err = generalist(&["evolve", "--resume", "--out", o, "-q"]).unwrap_err();
    assert!(
        err.contains("in use by process") && err.contains(&pid),
        "{err}"
    );
    let mut again = evolve_args(&spec, o);
    again.retain(|a| *a != "-q");
    let err = generalist(&again).unwrap_err();
    assert!(
        err.contains("in use") || err.contains("unfinished"),
        "{err}"
    );
    signal(&child, "-KILL");
    child.wait().unwrap();
    // The lock died with its holder: the resume takes it (and is stopped right away).
    let r = generalist(&["evolve", "--resume", "--out", o, "--stop-after", "1", "-q"]);
    assert_eq!(r, Ok(generalist_cli::Exit::Done));
}

#[test]
fn a_full_disk_loses_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = uninterrupted(LONG, tmp.path());
    let mnt = tmp.path().join("small");
    fs::create_dir(&mnt).unwrap();
    // A 700 kB file system: a Walker2d checkpoint is about 0.5 MB, so the second one (written
    // beside the first before the rename) does not fit.
    let mount = |opts: &str| {
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", opts, "tmpfs", mnt.to_str().unwrap()])
            .status()
            .map(|s| s.success())
            .unwrap_or(false);
        assert!(ok, "cannot mount a tmpfs (the test needs root): {opts}");
    };
    mount("size=700k");
    struct Unmount<'a>(&'a Path);
    impl Drop for Unmount<'_> {
        fn drop(&mut self) {
            let _ = Command::new("umount").arg(self.0).status();
        }
    }
    let _guard = Unmount(&mnt);
    let out = mnt.join("run");
    let o = out.to_str().unwrap();
    let err = generalist(&evolve_args(LONG, o)).unwrap_err();
    assert!(err.contains("No space left"), "{err}");
    assert!(
        out.join("checkpoint.bin").exists(),
        "the last checkpoint is gone"
    );
    // No temporary file is left behind, and the checkpoint that is there is whole.
    let names: Vec<String> = fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.ends_with(".tmp")), "{names:?}");
    let ok = Command::new("mount")
        .args(["-o", "remount,size=50m", mnt.to_str().unwrap()])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    assert!(ok, "cannot grow the tmpfs");
    generalist(&["evolve", "--resume", "--out", o, "-q"]).unwrap();
    assert_eq!(outcome(&out), whole);
}
