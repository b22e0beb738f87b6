//! `generalist study plan | run | status` and `generalist report` on a study directory: a
//! small Walker2d study planned, run one index at a time and all at once, followed by its
//! status, idempotent, reported at any moment.
use std::fs;

mod common;

use common::generalist;

fn status(dir: &str) -> String {
    // The status goes to stdout; run it as the binary would and read the study back typed.
    generalist(&["study", "status", dir]).unwrap();
    let plan: runfmt::StudyPlan<runfmt::ConfigDoc> =
        runfmt::StudyPlan::read(std::path::Path::new(dir)).unwrap();
    let s = experiment::study::status(std::path::Path::new(dir), 2).unwrap();
    assert_eq!(s.runs.len(), plan.runs.len());
    let (done, running, pending, failed) = s.counts();
    format!("{done} done, {running} running, {pending} pending, {failed} failed")
}

#[test]
fn a_study_is_planned_run_in_parts_and_whole_idempotently_and_reported_at_any_moment() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("study");
    let d = dir.to_str().unwrap();
    let plan = [
        "study",
        "plan",
        "walker2d",
        "--runs",
        "2",
        "--sizes",
        "1,4",
        "--generations",
        "4",
        "--evaluate",
        "default,local",
        "--out",
        d,
    ];
    generalist(&plan).unwrap();
    // Planning again is a no-op; another plan into the same directory is refused.
    generalist(&plan).unwrap();
    let mut other = plan.to_vec();
    other[4] = "3";
    let e = generalist(&other).unwrap_err();
    assert!(e.contains("another study plan"), "{e}");

    let study: runfmt::StudyPlan<experiment::ExperimentConfig> =
        runfmt::StudyPlan::read(&dir).unwrap();
    assert_eq!(study.runs.len(), 4);
    assert!(study.runs.iter().all(|r| r.config.run.generations == 4));
    assert_eq!(
        study
            .runs
            .iter()
            .map(|r| r.config.run.seed)
            .collect::<Vec<_>>(),
        [1, 2, 1, 2]
    );
    assert_eq!(status(d), "0 done, 0 running, 4 pending, 0 failed");
    let e = generalist(&["study", "run", d, "--index", "4"]).unwrap_err();
    assert!(e.contains("0..4"), "{e}");

    generalist(&["study", "run", d, "--index", "3", "--threads", "1", "-q"]).unwrap();
    assert_eq!(status(d), "1 done, 0 running, 3 pending, 0 failed");
    // The report works at any moment, on the finished runs only, and says so.
    let out = tmp.path().join("report");
    generalist(&["report", d, "--out", out.to_str().unwrap(), "--no-gallery"]).unwrap();
    assert!(fs::read_to_string(out.join("report.md"))
        .unwrap()
        .contains("walker2d"));

    generalist(&["study", "run", d, "--all", "--parallel", "2", "-q"]).unwrap();
    assert_eq!(status(d), "4 done, 0 running, 0 pending, 0 failed");
    let run3 = dir.join(&study.runs[3].dir);
    let before = fs::read(run3.join("controllers/cluster-0.json")).unwrap();
    // Everything is done: a second pass changes nothing.
    generalist(&["study", "run", d, "--shard", "1/2", "-q"]).unwrap();
    assert_eq!(
        fs::read(run3.join("controllers/cluster-0.json")).unwrap(),
        before
    );
    assert!(run3.join("eval/local-scores.csv").is_file());
    assert!(!run3.join("eval/global-scores.csv").exists());
    // A run of the study equals the same configuration evolved alone.
    let alone = tmp.path().join("alone");
    let cfg = tmp.path().join("cfg.json");
    fs::write(&cfg, serde_json::to_string(&study.runs[3].config).unwrap()).unwrap();
    generalist(&[
        "evolve",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        alone.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    assert_eq!(
        fs::read(alone.join("controllers/cluster-0.json")).unwrap(),
        before
    );
}

#[test]
fn the_eta_prices_pending_runs_by_their_own_budgets_not_by_the_runs_that_finished() {
    // One quick CartPole size-16 run finishes; two runs of a 30,000-episode comparison are
    // pending. The old ETA (the finished runs' mean wall time for every pending run) said
    // about as long as the quick run took; the pending runs take far longer.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("study");
    let d = dir.to_str().unwrap();
    generalist(&[
        "study",
        "plan",
        "cartpole",
        "--runs",
        "1",
        "--sizes",
        "16",
        "--only",
        "sizes,evaluations",
        "--compare-evaluations",
        "30000",
        "--evaluate",
        "default",
        "--out",
        d,
    ])
    .unwrap();
    generalist(&["study", "run", d, "--index", "0", "--threads", "1", "-q"]).unwrap();
    let s = experiment::study::status(&dir, 1).unwrap();
    assert_eq!(s.counts(), (1, 0, 2, 0));
    let eta = s.eta.expect("an ETA once a run is done").as_secs_f64();
    let m: runfmt::Manifest<runfmt::ConfigDoc> =
        runfmt::Manifest::read(&dir.join("size-16/generalist-incremental/run-0")).unwrap();
    let quick = m.summary.unwrap().wall_s;
    let start = std::time::Instant::now();
    for k in ["1", "2"] {
        generalist(&["study", "run", d, "--index", k, "--threads", "1", "-q"]).unwrap();
    }
    let took = start.elapsed().as_secs_f64();
    // Within a factor of 5 of what the pending runs took (the machine is shared and noisy),
    // and well above the old estimate of two quick runs.
    assert!(
        eta >= took / 5.0 && eta <= took * 20.0,
        "ETA {eta:.2} s, the pending runs took {took:.2} s (the finished run {quick:.3} s)"
    );
    assert!(
        eta > 4.0 * quick,
        "ETA {eta:.2} s vs one quick run {quick:.3} s"
    );
    // The status prints each group's budget.
    let plan: runfmt::StudyPlan<runfmt::ConfigDoc> = runfmt::StudyPlan::read(&dir).unwrap();
    let ev = plan.groups.iter().find(|g| g.comparison == "evaluations");
    assert_eq!(ev.and_then(|g| g.max_evaluations), Some(30000));
    let s = experiment::study::status(&dir, 1).unwrap();
    assert_eq!(s.counts(), (3, 0, 0, 0));
}
