//! Every finished run says why it stopped and what budget it left, on its summary line and in
//! its manifest; a run whose patience is shorter than 10 generations is warned about.
use std::path::Path;
use std::process::Command;

/// `generalist evolve --task cartpole ARGS --out DIR -q`: its stderr, and the manifest's
/// `summary.stop`.
fn evolve(dir: &Path, args: &[&str]) -> (String, serde_json::Value) {
    let out = Command::new(env!("CARGO_BIN_EXE_generalist"))
        .args([
            "evolve",
            "--task",
            "cartpole",
            "--threads",
            "1",
            "-q",
            "--out",
        ])
        .arg(dir)
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).unwrap()).unwrap();
    let generations = m["summary"]["generations"].as_u64().unwrap();
    let stop = m["summary"]["stop"].clone();
    assert_eq!(
        stop["generations_left"].as_u64().unwrap() + generations,
        stop["generation_budget"].as_u64().unwrap(),
        "{stop}"
    );
    (err, stop)
}

#[test]
fn a_short_budget_warns_of_its_patience_and_names_the_cluster_that_stagnated() {
    let tmp = tempfile::tempdir().unwrap();
    let (err, stop) = evolve(
        &tmp.path().join("r"),
        &["--set-size", "4", "--generations", "10"],
    );
    assert!(
        err.contains(
            "warning: the branching patience is 1 generation (⌈6 % of the 10 generations⌉)"
        ),
        "{err}"
    );
    assert_eq!(stop["reason"], "no_outliers", "{stop}");
    assert_eq!(stop["patience"], 1, "{stop}");
    let line = format!(
        "stopped: cluster {} stagnated for its patience (1 generation) with no outlier left to \
         branch; {} of 10 generations unused",
        stop["cluster"], stop["generations_left"]
    );
    assert!(err.contains(&line), "{err}\nwanted: {line}");
}

#[test]
fn the_threshold_and_both_budgets_are_told_apart_and_a_long_patience_is_not_warned_about() {
    let tmp = tempfile::tempdir().unwrap();
    let (err, stop) = evolve(
        &tmp.path().join("threshold"),
        &[
            "--set-size",
            "1",
            "--generations",
            "400",
            "--threshold",
            "60",
        ],
    );
    assert_eq!(stop["reason"], "threshold", "{stop}");
    assert!(
        err.contains("stopped: cluster 0 reached the threshold;"),
        "{err}"
    );
    assert!(!err.contains("warning"), "{err}");

    let (err, stop) = evolve(
        &tmp.path().join("generations"),
        &[
            "--generations",
            "5",
            "--patience",
            "50",
            "--no-threshold-stop",
        ],
    );
    assert_eq!(stop["reason"], "generation_budget", "{stop}");
    assert!(
        err.contains("stopped: the generation budget ran out; 0 of 5 generations unused"),
        "{err}"
    );

    let (err, stop) = evolve(
        &tmp.path().join("episodes"),
        &[
            "--max-evaluations",
            "200",
            "--patience",
            "50",
            "--no-threshold-stop",
        ],
    );
    assert_eq!(stop["reason"], "episode_budget", "{stop}");
    assert_eq!(stop["episode_budget"], 200, "{stop}");
    assert!(
        err.contains("stopped: the episode budget ran out;"),
        "{err}"
    );
    assert!(err.contains("episodes unused"), "{err}");
}
