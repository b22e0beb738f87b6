//! Every study committed under `docs/studies` re-runs cell for cell from its `study.json`: a
//! finished run of each, run again from the plan alone into a fresh directory, writes the same
//! generations (all but the wall-time column), the same ensemble and the same scores on every
//! set, and a manifest equal but for its versions and wall time.
//!
//! The suite re-runs the cheapest finished run of each study whose run is cheap (the CartPole
//! studies); the slow lane (`cargo xtask test --slow`) re-runs the cheapest run of every one,
//! the MuJoCo studies included.
use std::fs;
use std::path::{Path, PathBuf};

mod common;

use common::{generalist, generations_without_wall, read};

/// Environment steps up to which a run is re-run in the suite (CartPole's cheapest runs are
/// 10³–10⁵ steps; a Hopper run is ≥ 3·10⁵ steps of ~100 µs).
const SUITE_STEPS: u64 = 200_000;

fn studies() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.join("study.json").is_file() {
                out.push(p);
            } else if p.is_dir() && !e.file_name().to_string_lossy().starts_with("run-") {
                walk(&p, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/studies"),
        &mut out,
    );
    out.sort();
    out
}

/// The finished run of `study` with the fewest environment steps: (plan index, directory,
/// its steps).
fn cheapest_run(study: &Path) -> Option<(usize, String, u64)> {
    let plan: runfmt::StudyPlan<runfmt::ConfigDoc> = runfmt::StudyPlan::read(study).unwrap();
    plan.runs
        .iter()
        .filter_map(|r| {
            let m = runfmt::Manifest::<runfmt::ConfigDoc>::read(&study.join(&r.dir)).ok()?;
            let steps = m.summary.as_ref()?.env_steps;
            (m.status == runfmt::Status::Done).then(|| (r.index, r.dir.clone(), steps))
        })
        .min_by_key(|r| (r.2, r.0))
}

/// A manifest as JSON without what differs between machines and builds.
fn manifest_without_versions_and_wall(run: &Path) -> serde_json::Value {
    let mut m: serde_json::Value = serde_json::from_str(&read(run.join("manifest.json"))).unwrap();
    let o = m.as_object_mut().unwrap();
    assert!(
        o.remove("versions").is_some(),
        "{}: no versions",
        run.display()
    );
    let summary = o
        .get_mut("summary")
        .and_then(|s| s.as_object_mut())
        .unwrap();
    assert!(
        summary.remove("wall_s").is_some(),
        "{}: no wall_s",
        run.display()
    );
    // A manifest written before the nearest-body rule was recorded has no `nearest`: the
    // rule is its configuration's (as read), which a fresh manifest names.
    if !o.contains_key("nearest") {
        let typed: runfmt::Manifest<experiment::ExperimentConfig> =
            runfmt::Manifest::read(run).unwrap();
        o.insert("nearest".into(), typed.config.nearest.name().into());
    }
    m
}

/// Every file of a run directory but its manifest and generations log, by relative path.
fn other_files(run: &Path) -> Vec<(String, Vec<u8>)> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        for e in fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                walk(root, &p, out);
            } else if rel != "manifest.json" && rel != "generations.csv" && !rel.starts_with('.') {
                out.push((rel, fs::read(&p).unwrap()));
            }
        }
    }
    let mut out = Vec::new();
    walk(run, run, &mut out);
    out.sort();
    out
}

/// Re-run run `index` of `study` from its plan alone and compare it with the committed one.
fn rerun_matches(study: &Path, index: usize, dir: &str) {
    let tmp = tempfile::tempdir().unwrap();
    fs::copy(study.join("study.json"), tmp.path().join("study.json")).unwrap();
    let d = tmp.path().to_str().unwrap();
    let i = index.to_string();
    generalist(&[
        "study",
        "run",
        d,
        "--index",
        &i,
        "--threads",
        "2",
        "--quiet",
    ])
    .unwrap_or_else(|e| panic!("{}: re-running index {index}: {e}", study.display()));
    let (committed, fresh) = (study.join(dir), tmp.path().join(dir));
    let name = format!("{} run {dir}", study.display());
    assert_eq!(
        generations_without_wall(&fresh),
        generations_without_wall(&committed),
        "{name}: generations.csv differs"
    );
    assert_eq!(
        manifest_without_versions_and_wall(&fresh),
        manifest_without_versions_and_wall(&committed),
        "{name}: manifest.json differs"
    );
    let (a, b) = (other_files(&fresh), other_files(&committed));
    let names = |v: &[(String, Vec<u8>)]| v.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&a), names(&b), "{name}: other files");
    assert!(
        names(&b).iter().any(|n| n.ends_with("-scores.csv")),
        "{name}: no scores to compare: {:?}",
        names(&b)
    );
    for ((f, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{name}: {f} differs");
    }
}

fn rerun_each(max_steps: Option<u64>) -> usize {
    let studies = studies();
    assert!(studies.len() >= 5, "found only {studies:?}");
    let mut checked = 0;
    for study in &studies {
        let Some((index, dir, steps)) = cheapest_run(study) else {
            panic!("{}: no finished run", study.display());
        };
        if max_steps.is_some_and(|m| steps > m) {
            continue;
        }
        rerun_matches(study, index, &dir);
        checked += 1;
    }
    checked
}

#[test]
fn the_cheap_committed_studies_re_run_cell_for_cell_from_their_plans() {
    // The CartPole set-size and schedule studies and Fig. 5's threshold-stop reading at least.
    let checked = rerun_each(Some(SUITE_STEPS));
    assert!(
        checked >= 3,
        "only {checked} studies have a run under {SUITE_STEPS} steps"
    );
}

#[test]
#[ignore = "slow: re-runs a Hopper and a Walker2d run (minutes); cargo xtask test --slow"]
fn every_committed_study_re_runs_cell_for_cell_from_its_plan() {
    rerun_each(None);
}

#[test]
fn a_committed_run_that_was_edited_is_caught() {
    // The comparison itself: a run re-run against a copy whose scores were edited fails.
    let study = studies()
        .into_iter()
        .find(|s| s.ends_with("cartpole-study-paper-sizes"))
        .unwrap();
    let (index, dir, _) = cheapest_run(&study).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let copy = tmp.path().join("study");
    fs::create_dir_all(copy.join(&dir)).unwrap();
    fs::copy(study.join("study.json"), copy.join("study.json")).unwrap();
    for (rel, bytes) in other_files(&study.join(&dir)) {
        let p = copy.join(&dir).join(&rel);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(p, bytes).unwrap();
    }
    for f in ["manifest.json", "generations.csv"] {
        fs::copy(study.join(&dir).join(f), copy.join(&dir).join(f)).unwrap();
    }
    // Unedited, the copy matches.
    rerun_matches(&copy, index, &dir);
    let scores = copy.join(&dir).join("eval/global-scores.csv");
    let text = read(&scores);
    let edited = text.replacen(",1001.0,", ",1000.0,", 1);
    assert_ne!(edited, text, "nothing to edit in {}", scores.display());
    fs::write(&scores, edited).unwrap();
    let caught = std::panic::catch_unwind(|| rerun_matches(&copy, index, &dir));
    assert!(caught.is_err(), "an edited score went unnoticed");
}
