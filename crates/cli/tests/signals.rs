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

#[test]
fn usr2_then_term_checkpoints_and_exits_75() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    // Long enough that it is still running when signalled (a CartPole generation is ~1 ms).
    let child = Command::new(env!("CARGO_BIN_EXE_generalist"))
        .args(["evolve", "--task", "cartpole", "--set-size", "16"])
        .args([
            "--generations",
            "1000000",
            "--no-threshold-stop",
            "--seed",
            "1",
        ])
        .args(["--threads", "1", "-q", "--out"])
        .arg(&run)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while rows(&run) < 20 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the run did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    signal(child.id(), "USR2");
    signal(child.id(), "TERM");
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(75), "stderr: {stderr}");
    assert!(run.join("checkpoint.bin").is_file(), "no checkpoint");
    assert!(stderr.contains("interrupted at generation"), "{stderr}");
}
