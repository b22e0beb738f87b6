//! A study over body sets end to end on CartPole: `study plan` with a learning lattice and two
//! evaluation body sets (one of another body space), kept in `study.json`; `study run` evolves
//! and scores every run on them; `study status` and the Slurm array count a run done only once
//! every body set is scored; a run missing one set's scores is scored again, not evolved
//! again; `report` holds the runs and their body sets; plans that cannot be run are refused
//! before anything is written.
use std::fs;
use std::path::Path;

mod common;

use common::{generalist, read};

fn counts(dir: &Path) -> (usize, usize, usize, usize) {
    experiment::study::status(dir, 1).unwrap().counts()
}

#[test]
fn a_study_learns_on_a_lattice_and_scores_every_run_on_its_body_sets() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("study");
    let d = dir.to_str().unwrap();
    let plan = [
        "study",
        "plan",
        "cartpole",
        "--runs",
        "2",
        "--only",
        "sizes",
        "--generations",
        "4",
        "--lattice",
        "0.1:0.1:2,0.5:0.2:2",
        "--eval-bodies",
        "between=lattice:0.15:0.1:2,0.6:0.2:2",
        "--eval-bodies",
        "heavy@cart-mass=sample:3:7",
        "--out",
        d,
    ];
    generalist(&plan).unwrap();
    // Planning the same again is a no-op.
    generalist(&plan).unwrap();
    let study: runfmt::StudyPlan<experiment::ExperimentConfig> =
        runfmt::StudyPlan::read(&dir).unwrap();
    assert_eq!(study.runs.len(), 2);
    assert_eq!(
        study.groups[0].group,
        "4 bodies of paper · generalist · incremental"
    );
    let names: Vec<(&str, &str, usize)> = study
        .bodies
        .iter()
        .map(|b| (b.name.as_str(), b.space.as_str(), b.bodies.len()))
        .collect();
    assert_eq!(names, [("between", "paper", 4), ("heavy", "cart-mass", 3)]);
    for r in &study.runs {
        assert_eq!(r.config.set_size, 4);
        assert_eq!(r.config.bodies.as_ref().unwrap().bodies.len(), 4);
        // A body-set run's named sets are its learning and default bodies.
        assert_eq!(
            r.evaluate,
            [morph::SetKind::Learning, morph::SetKind::Default]
        );
        assert_eq!(r.evaluate_bodies, ["between", "heavy"]);
    }
    assert_eq!(counts(&dir), (0, 0, 2, 0));

    generalist(&["study", "run", d, "--all", "--threads", "1", "-q"]).unwrap();
    assert_eq!(counts(&dir), (2, 0, 0, 0));
    let run0 = dir.join(&study.runs[0].dir);
    for name in ["learning", "default", "between", "heavy"] {
        assert!(
            run0.join(format!("eval/bodies-{name}-scores.csv"))
                .is_file(),
            "{name}"
        );
    }
    let heavy = read(run0.join("eval/bodies-heavy-scores.csv"));
    assert!(
        heavy.starts_with("body,pole_mass_kg,pole_half_length_m,cart_mass_kg,"),
        "{heavy}"
    );
    assert_eq!(heavy.lines().count(), 4);
    // The summaries show each run's body-set means.
    let rows = experiment::study::run_summaries(&dir).unwrap();
    assert!(rows
        .iter()
        .all(|r| r.bodies.len() == 2 && r.bodies.iter().all(|b| b.1.is_some())));
    assert!(rows.iter().all(|r| r.sets.iter().all(|s| s.1.is_some())));
    generalist(&["study", "status", d, "--runs"]).unwrap();
    // The nearest-body rule the runs were scored by: in their configuration, the body sets'
    // files and the status.
    assert!(study
        .runs
        .iter()
        .all(|r| r.config.nearest == experiment::score::NearestMetric::Span));
    let about = read(run0.join("eval/bodies-heavy.json"));
    assert!(about.contains(r#""nearest": "span""#), "{about}");
    let status = experiment::study::status(&dir, 1)
        .unwrap()
        .describe(&dir, 1);
    assert!(
        status.contains("nearest body (the ensemble's `nearest` score): span units"),
        "{status}"
    );

    // A run that lost one body set's scores is not done: status, the Slurm array and the next
    // `study run` see it, which scores it again without evolving it again.
    let log = read(run0.join("generations.csv"));
    // Generations 1, 2, …: two logs that hold nothing would compare equal below.
    assert!(log.lines().count() > 1, "{log}");
    assert!(
        log.lines()
            .skip(1)
            .enumerate()
            .all(|(k, l)| l.starts_with(&format!("{},", k + 1))),
        "{log}"
    );
    fs::remove_file(run0.join("eval/bodies-heavy-scores.csv")).unwrap();
    assert_eq!(counts(&dir), (1, 0, 1, 0));
    generalist(&["study", "slurm", d, "--binary", "generalist"]).unwrap();
    let array = read(dir.join("slurm/array.sbatch"));
    assert!(array.contains("--array=0"), "{array}");
    generalist(&["study", "run", d, "--all", "--threads", "1", "-q"]).unwrap();
    assert_eq!(counts(&dir), (2, 0, 0, 0));
    assert_eq!(read(run0.join("generations.csv")), log, "evolved again");
    assert_eq!(read(run0.join("eval/bodies-heavy-scores.csv")), heavy);

    // The report holds both runs and their four body sets.
    generalist(&["report", d, "--no-gallery"]).unwrap();
    let md = read(dir.join("report/report.md"));
    assert!(md.contains("2 of 2 planned runs"), "{md}");
    assert!(md.contains("`nearest` = span"), "{md}");
    for set in [
        "bodies-learning",
        "bodies-default",
        "bodies-between",
        "bodies-heavy",
    ] {
        assert!(md.contains(&format!("`{set}`")), "{set}: {md}");
    }
    let scores = read(dir.join("report/scores.csv"));
    assert!(
        scores.lines().next().unwrap().contains("cart_mass_kg"),
        "{scores}"
    );
    assert_eq!(
        scores
            .lines()
            .filter(|l| l.contains(",bodies-heavy,"))
            .count(),
        6,
        "3 bodies × 2 runs"
    );
}

#[test]
fn a_body_set_plan_that_cannot_be_run_is_refused_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("study");
    let d = dir.to_str().unwrap();
    let base = [
        "study",
        "plan",
        "cartpole",
        "--runs",
        "1",
        "--only",
        "sizes",
        "--lattice",
        "0.1:0.1:2,0.5:0.2:2",
        "--out",
        d,
    ];
    let refused = |extra: &[&str]| {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        let e = generalist(&args).unwrap_err();
        assert!(!dir.join("study.json").exists(), "{extra:?} wrote a plan");
        e
    };
    let e = refused(&["--sizes", "4"]);
    assert!(e.contains("--sizes and a learning body set"), "{e}");
    let e = refused(&["--evaluate", "default,global"]);
    assert!(e.contains("names the global set"), "{e}");
    let e = refused(&["--eval-bodies", "learning=lattice:0.1:0.1:2,0.5:0.2:2"]);
    assert!(e.contains("a body-set run's own learning set"), "{e}");
    let missing = tmp.path().join("nowhere.csv");
    let e = refused(&["--eval-bodies", &format!("far={}", missing.display())]);
    assert!(
        e.contains("--eval-bodies far") && e.contains("nowhere.csv: cannot be read"),
        "{e}"
    );
    let e = refused(&["--eval-bodies", "x@per-leg=sample:3:1"]);
    assert!(e.contains("no body space `per-leg`"), "{e}");
    let e = refused(&["--eval-bodies", "a/b=sample:3:1"]);
    assert!(e.contains("1 to 64 letters"), "{e}");
    let e = refused(&[
        "--eval-bodies",
        "two=sample:3:1",
        "--eval-bodies",
        "two=sample:3:2",
    ]);
    assert!(e.contains("given twice"), "{e}");
}

#[test]
fn a_study_compares_learning_sets_planned_run_and_reported_as_a_series() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("study");
    let d = dir.to_str().unwrap();
    let plan = [
        "study",
        "plan",
        "cartpole",
        "--runs",
        "2",
        "--generations",
        "4",
        "--learn",
        "one=lattice:0.1:0:1,0.5:0:1",
        "--learn",
        "four=lattice:0.1:0.1:2,0.5:0.2:2",
        "--eval-bodies",
        "far@cart-mass=sample:3:7",
        "--out",
        d,
    ];
    generalist(&plan).unwrap();
    // Planning the same again is a no-op; another set of learning sets is refused.
    generalist(&plan).unwrap();
    let mut other = plan.to_vec();
    other[8] = "one=lattice:0.2:0:1,0.5:0:1";
    let e = generalist(&other).unwrap_err();
    assert!(e.contains("already holds another study plan"), "{e}");
    let study: runfmt::StudyPlan<experiment::ExperimentConfig> =
        runfmt::StudyPlan::read(&dir).unwrap();
    let groups: Vec<&str> = study.groups.iter().map(|g| g.group.as_str()).collect();
    assert_eq!(
        groups,
        [
            "one: 1 body of paper · generalist · incremental",
            "four: 4 bodies of paper · generalist · incremental"
        ]
    );
    assert_eq!(study.runs.len(), 4);
    generalist(&["study", "run", d, "--all", "--threads", "1", "-q"]).unwrap();
    assert_eq!(counts(&dir), (4, 0, 0, 0));
    for r in &study.runs {
        assert!(dir
            .join(&r.dir)
            .join("eval/bodies-far-scores.csv")
            .is_file());
    }
    generalist(&["study", "slurm", d, "--binary", "generalist"]).unwrap();
    generalist(&["report", d, "--no-gallery"]).unwrap();
    let md = read(dir.join("report/report.md"));
    assert!(
        md.contains("### Learning-set series: inc-one-1bodies-g4, inc-four-4bodies-g4 "),
        "{md}"
    );
    assert!(
        md.contains("#### Verdicts: learning-set series, inc-one-1bodies-g4 → inc-four-4bodies-g4"),
        "{md}"
    );
    assert!(
        md.contains("| more bodies → better fitness on `bodies-far` |"),
        "{md}"
    );
    assert!(md.contains("#### `bodies-learning-four`: 4 bodies"), "{md}");
}
