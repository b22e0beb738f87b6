//! The `generalist` binary under a scheduler's signals: Slurm sends its warning (USR2) and, at
//! the time limit or on a cancel, a TERM to every process of the job. The run must write its
//! checkpoint and exit with status 75 (resume me), not die on the TERM that follows the USR2.
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn signal(pid: u32, sig: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{sig}"), &pid.to_string()])
        .status()
        .expect("kill runs")
        .success();
    assert!(ok, "kill -{sig} {pid}");
}

fn rows(run: &Path) -> usize {
    std::fs::read_to_string(run.join("generations.csv"))
        .map(|s| s.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

/// Start `generalist evolve FLAGS --threads 1 -q --out RUN` and return once it has logged
/// `at_least` generations (within ten minutes: a loaded machine runs the debug build's Ant
/// slowly).
fn evolve_until(run: &Path, flags: &[&str], at_least: usize) -> std::process::Child {
    let mut child = Command::new(env!("CARGO_BIN_EXE_generalist"))
        .arg("evolve")
        .args(flags)
        .args(["--threads", "1", "-q", "--out"])
        .arg(run)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while rows(run) < at_least {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
            panic!("the run ended ({status}) before generation {at_least}: {err}");
        }
        assert!(
            t0.elapsed() < Duration::from_secs(600),
            "the run did not reach generation {at_least} in ten minutes"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

#[test]
fn usr2_then_term_checkpoints_and_exits_75() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    // Long enough that it is still running when signalled (a CartPole generation is ~1 ms).
    let child = evolve_until(
        &run,
        &[
            "--task",
            "cartpole",
            "--set-size",
            "16",
            "--generations",
            "1000000",
            "--no-threshold-stop",
            "--seed",
            "1",
        ],
        20,
    );
    signal(child.id(), "USR2");
    signal(child.id(), "TERM");
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(75), "stderr: {stderr}");
    assert!(run.join("checkpoint.bin").is_file(), "no checkpoint");
    // One of the two stopped it: sent back to back, they may reach two threads at once, so
    // which handler ran first is not fixed.
    assert!(
        stderr.contains("stopped by SIGUSR2 at generation")
            || stderr.contains("stopped by SIGTERM at generation"),
        "{stderr}"
    );
}

#[test]
fn a_signal_stops_an_evaluation_between_episodes_and_writes_nothing_half_done() {
    use std::io::{BufRead, BufReader};
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("ant");
    let bin = env!("CARGO_BIN_EXE_generalist");
    let ok = Command::new(bin)
        .args([
            "evolve",
            "--task",
            "ant",
            "--set-size",
            "1",
            "--generations",
            "1",
        ])
        .args(["--seed", "1", "-q", "--out"])
        .arg(&run)
        .status()
        .unwrap()
        .success();
    assert!(ok);
    // The Ant's global set is 324 episodes of up to 1001 steps: about a minute on 2 cores.
    let mut child = Command::new(bin)
        .args(["evaluate", "--set", "default,global", "--log-every", "0.1"])
        .arg(&run)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut seen = Vec::new();
    let started = loop {
        let Some(Ok(line)) = lines.next() else {
            break false;
        };
        let under_way = line.contains("global set, ") && !line.contains("global set, 0/");
        seen.push(line);
        if under_way {
            break true;
        }
    };
    assert!(started, "no progress on the global set: {seen:?}");
    let t0 = Instant::now();
    signal(child.id(), "USR2");
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(75), "{seen:?} {rest:?}");
    assert!(
        t0.elapsed() < Duration::from_secs(20),
        "took {:?} to stop",
        t0.elapsed()
    );
    assert!(
        rest.iter()
            .any(|l| l.contains("interrupted before the global set(s) were scored")),
        "{rest:?}"
    );
    // The set finished before the signal is written; the interrupted one is not.
    assert!(run.join("eval/default-scores.csv").is_file());
    assert!(!run.join("eval/global-scores.csv").exists());
    assert!(!run.join("eval/global.csv").exists());
}

#[test]
fn render_stops_on_the_first_signal_and_leaves_no_partial_file() {
    // Ant drawn headless (EGL): the zero controller never falls, so 1001 steps are ~1000
    // frames, tens of seconds of drawing, stopped by the first TERM, INT
    // or HUP (issue 19, row 7: the first signal used to be swallowed and the second left a
    // `.r.gif.partial`).
    for sig in ["TERM", "INT", "HUP"] {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("r.gif");
        let child = Command::new(env!("CARGO_BIN_EXE_generalist"))
            .args(["render", "--task", "ant", "--zero", "--steps", "1001"])
            .args(["--morph", "0.2,0.4", "--morph", "0.4,0.6", "--out"])
            .arg(&out)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(1500));
        let t0 = Instant::now();
        signal(child.id(), sig);
        let got = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&got.stderr);
        assert!(
            t0.elapsed() < Duration::from_secs(3),
            "{sig}: still running"
        );
        assert_eq!(got.status.code(), Some(1), "{sig}: {err}");
        assert!(err.contains("stopped by a signal"), "{sig}: {err}");
        let left: Vec<String> = std::fs::read_dir(tmp.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        assert!(left.is_empty(), "{sig}: left {left:?}");
    }
}

#[test]
fn a_second_stop_signal_ends_at_once_says_so_and_the_run_resumes() {
    // Ant on 16 bodies, one thread: a generation takes seconds, so the second Ctrl-C lands
    // while the first is still waiting for the generation to end.
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    // Once the first generation is logged the second one is under way (seconds long): the
    // first INT waits for its end, the second arrives while it waits.
    let child = evolve_until(
        &run,
        &["--task", "ant", "--set-size", "16", "--generations", "3"],
        1,
    );
    // Past the check between generations: well inside the second one.
    std::thread::sleep(Duration::from_millis(1000));
    signal(child.id(), "INT");
    std::thread::sleep(Duration::from_millis(200));
    signal(child.id(), "INT");
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("a second stop signal"), "{err}");
    let st = Command::new(env!("CARGO_BIN_EXE_generalist"))
        .args(["evolve", "--resume", "--stop-after", "1", "-q", "--out"])
        .arg(&run)
        .status()
        .unwrap();
    assert!(st.success(), "{st}");
}

#[test]
fn rollout_stops_on_the_first_signal_and_leaves_no_trace_behind() {
    // An Ant with the zero controller never falls over: 2,000,000 steps would take minutes.
    for trace in [false, true] {
        let tmp = tempfile::tempdir().unwrap();
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_generalist"));
        cmd.args(["rollout", "--task", "ant", "--morph", "0.2,0.4", "--zero"])
            .args(["--max-steps", "2000000"])
            .stderr(Stdio::piped())
            .stdout(Stdio::null());
        if trace {
            cmd.arg("--trace").arg(tmp.path().join("t.csv"));
        }
        let child = cmd.spawn().unwrap();
        std::thread::sleep(Duration::from_millis(1000));
        let t0 = Instant::now();
        signal(child.id(), "TERM");
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            t0.elapsed() < Duration::from_secs(3),
            "still running after TERM"
        );
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains("stop signal"), "{err}");
        assert_eq!(
            std::fs::read_dir(tmp.path()).unwrap().count(),
            0,
            "left a file"
        );
    }
}
