//! The cluster's lifecycle through its public API. The one test that starts daemons needs root
//! and Slurm and is ignored; the others run anywhere.
//!
//! `cargo xtask test` starts and stops the cluster around the cluster tests of
//! `crates/cli/tests/slurm.rs`; run the start-and-stop test here with
//! `cargo test -p testbed --test cluster -- --ignored` (as root, Slurm installed).
use std::fs;
use std::path::Path;
use std::process::Command;

use testbed::slurm::{self, Cluster, DaemonState, Error};

#[test]
fn stopping_a_cluster_that_does_not_run_signals_no_one_and_clears_stale_pid_files() {
    let dir = tempfile::tempdir().unwrap();
    // pid files naming a live process that is none of the daemons (a pid reused since): this
    // test process.
    let me = std::process::id().to_string();
    fs::create_dir_all(dir.path().join("munge")).unwrap();
    fs::write(dir.path().join("slurmd.pid"), &me).unwrap();
    fs::write(dir.path().join("slurmctld.pid"), &me).unwrap();
    fs::write(dir.path().join("munge").join("munged.pid"), &me).unwrap();
    let stopped = slurm::stop(dir.path()).unwrap();
    assert!(stopped.daemons.is_empty(), "{stopped:?}");
    assert_eq!(stopped.to_string(), "no daemon of the test cluster runs");
    for f in ["slurmd.pid", "slurmctld.pid", "munge/munged.pid"] {
        assert!(!dir.path().join(f).exists(), "{f} is left");
    }
}

#[test]
fn a_cluster_that_does_not_run_says_so_and_how_to_start_it() {
    let dir = tempfile::tempdir().unwrap();
    let status = slurm::status(dir.path()).unwrap();
    let names: Vec<&str> = status.daemons.iter().map(|(n, _)| *n).collect();
    assert_eq!(names, ["slurmd", "slurmctld", "munged"]);
    assert_eq!(status.daemons[0].1, DaemonState::Stopped);
    assert_eq!(status.daemons[1].1, DaemonState::Stopped);
    assert!(status.tables.is_none());
    let text = status.to_string();
    assert!(text.contains("slurmd     not running"), "{text}");
    assert!(
        text.ends_with("`cargo xtask slurm up` starts it)"),
        "{text}"
    );
}

#[test]
fn a_directory_slurm_conf_cannot_name_is_refused_before_anything_starts() {
    let dir = tempfile::tempdir().unwrap();
    let spaced = dir.path().join("a b");
    match Cluster::start(&spaced) {
        Err(e @ Error::BadDir { .. }) => {
            let text = e.to_string();
            assert!(
                text.contains("a b") && text.contains("without spaces"),
                "{text}"
            );
        }
        other => panic!("expected BadDir, got {other:?}"),
    }
    assert!(!spaced.exists(), "nothing is created");
}

/// Whether the node of the cluster with configuration `conf` answers `sinfo` as idle.
fn idle(conf: &Path) -> bool {
    Command::new("sinfo")
        .args(["-h", "-N", "-o", "%T"])
        .env("SLURM_CONF", conf)
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
}

#[test]
#[ignore = "starts Slurm's daemons: as root with Slurm installed, `cargo test -p testbed --test cluster -- --ignored`"]
fn a_cluster_starts_idle_reports_itself_and_stops() {
    let dir = tempfile::tempdir().unwrap();
    let cluster = Cluster::start(dir.path().join("c")).unwrap();
    let conf = cluster.conf();
    assert!(!cluster.startup().already_up);
    assert!(idle(&conf), "the node is not idle after start");
    let status = slurm::status(&dir.path().join("c")).unwrap();
    assert!(
        matches!(status.daemons[0].1, DaemonState::Running(_)),
        "{status}"
    );
    assert!(
        matches!(status.daemons[1].1, DaemonState::Running(_)),
        "{status}"
    );
    assert!(
        status.tables.as_deref().unwrap_or("").contains("localhost"),
        "{status}"
    );
    // A second start finds it up and starts nothing.
    let again = Cluster::start(dir.path().join("c")).unwrap();
    assert!(again.startup().already_up);
    again.keep_running();
    let stopped = cluster.stop().unwrap();
    let names: Vec<&str> = stopped.daemons.iter().map(|(n, _)| *n).collect();
    assert!(names.starts_with(&["slurmd", "slurmctld"]), "{stopped:?}");
    assert!(!idle(&conf), "the node still answers after stop");
    let status = slurm::status(&dir.path().join("c")).unwrap();
    assert!(status.tables.is_none(), "{status}");
}
