//! End-to-end: the `generalist` command on CartPole, in process.
use std::fs;
use std::path::Path;

mod common;

use common::{ensemble, generalist, generations_without_wall, manifest, read};

#[test]
fn a_cartpole_run_reaches_the_threshold_and_scores_on_every_set() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let out = run.to_str().unwrap();
    generalist(&[
        "evolve",
        "--task",
        "cartpole",
        "--set-size",
        "16",
        "--seed",
        "3",
        "--out",
        out,
        "-q",
    ])
    .unwrap();
    let m = manifest(&run);
    assert_eq!(m.status, runfmt::Status::Done);
    assert_eq!(m.config.set_size, 16);
    assert!(
        !m.versions.git.is_empty() && m.versions.git != "unknown",
        "{:?}",
        m.versions
    );
    let e = ensemble(&run);
    let clusters = &e.clusters;
    let c0 = &clusters.clusters[0];
    assert_eq!(c0.stop, Some(evo::StopReason::Threshold));
    assert!(c0.generalist_mean >= 800.0);
    assert_eq!(c0.cells.len(), 16);
    assert!(!run.join("checkpoint.bin").exists());
    assert!(!clusters.provisional);

    generalist(&["evaluate", out, "--set", "default,local,global", "-q"]).unwrap();
    for (set, n) in [("default", 1), ("local", 10 * 10 - 16), ("global", 324)] {
        let long = read(run.join("eval").join(format!("{set}.csv")));
        let clusters_n = clusters.clusters.len();
        assert_eq!(long.lines().count(), 1 + n * clusters_n, "{set}");
        let scores = read(run.join("eval").join(format!("{set}-scores.csv")));
        assert_eq!(scores.lines().count(), 1 + n, "{set}");
        assert!(scores.starts_with(
            "set,i,j,pole_mass_kg,pole_half_length_m,first,nearest,best,nearest_cluster,unstable\n"
        ));
    }
    // The generalist was evolved on the learning set: the default body (a learning cell) is
    // handled well.
    let default = read(run.join("eval/default-scores.csv"));
    let reward: f64 = default
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(6)
        .unwrap()
        .parse()
        .unwrap();
    assert!(reward >= 800.0, "default reward {reward}");
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let mut dirs = Vec::new();
    for threads in ["1", "2"] {
        let run = tmp.path().join(format!("t{threads}"));
        generalist(&[
            "evolve",
            "--task",
            "cartpole",
            "--set-size",
            "25",
            "--seed",
            "11",
            "--threads",
            threads,
            "--generations",
            "40",
            "--threshold",
            "2000",
            "--out",
            run.to_str().unwrap(),
            "-q",
        ])
        .unwrap();
        dirs.push(run);
    }
    assert_eq!(
        generations_without_wall(&dirs[0]),
        generations_without_wall(&dirs[1])
    );
    // Patience ⌈0.06·40⌉ = 3 and an unreachable threshold: the run branches, so restarts are
    // covered too.
    assert!(generations_without_wall(&dirs[0]).lines().count() > 10);
    let clusters = ensemble(&dirs[0]).clusters;
    assert!(clusters.clusters.len() >= 2, "{clusters:?}");
    let c = |d: &Path| fs::read(d.join("controllers/cluster-0.json")).unwrap();
    assert_eq!(c(&dirs[0]), c(&dirs[1]));
    assert_eq!(
        read(dirs[0].join("clusters.json")),
        read(dirs[1].join("clusters.json"))
    );
}

#[test]
fn a_resumed_run_ends_where_an_uninterrupted_one_does() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    let parts = tmp.path().join("parts");
    let common = [
        "evolve",
        "--task",
        "cartpole",
        "--set-size",
        "16",
        "--seed",
        "5",
        "--generations",
        "30",
        "--threshold",
        "5000",
        "--patience",
        "7",
        "-q",
    ];
    let mut a: Vec<&str> = common.to_vec();
    a.extend(["--out", whole.to_str().unwrap()]);
    generalist(&a).unwrap();

    let mut b: Vec<&str> = common.to_vec();
    b.extend(["--out", parts.to_str().unwrap(), "--stop-after", "12"]);
    generalist(&b).unwrap();
    assert!(parts.join("checkpoint.bin").exists());
    // Mid-run, the current generalist is there to look at, marked provisional.
    let provisional = ensemble(&parts);
    assert!(provisional.clusters.provisional, "{provisional:?}");
    assert!(provisional.controllers[0].provisional);
    assert_eq!(manifest(&parts).status, runfmt::Status::Running);
    // A second interruption, then the rest.
    generalist(&[
        "evolve",
        "--resume",
        "--out",
        parts.to_str().unwrap(),
        "--stop-after",
        "5",
        "-q",
    ])
    .unwrap();
    generalist(&["evolve", "--resume", "--out", parts.to_str().unwrap(), "-q"]).unwrap();
    assert_eq!(
        generations_without_wall(&whole),
        generations_without_wall(&parts)
    );
    assert_eq!(
        read(whole.join("clusters.json")),
        read(parts.join("clusters.json"))
    );
    let clusters = ensemble(&whole).clusters.clusters.len();
    assert!(clusters >= 1);
    for k in 0..clusters {
        let f = format!("controllers/cluster-{k}.json");
        assert_eq!(read(whole.join(&f)), read(parts.join(&f)));
    }
    // A damaged checkpoint is refused and the run directory is left as it was.
    let broken = tmp.path().join("broken");
    let mut c: Vec<&str> = common.to_vec();
    c.extend(["--out", broken.to_str().unwrap(), "--stop-after", "4"]);
    generalist(&c).unwrap();
    let cp = broken.join("checkpoint.bin");
    let text = fs::read(&cp).unwrap();
    fs::write(&cp, &text[..text.len() / 2]).unwrap();
    let before = read(broken.join("generations.csv"));
    let err = generalist(&[
        "evolve",
        "--resume",
        "--out",
        broken.to_str().unwrap(),
        "-q",
    ])
    .unwrap_err();
    assert!(
        err.contains("checkpoint.bin") && err.contains("truncated"),
        "{err}"
    );
    assert_eq!(read(broken.join("generations.csv")), before);
    assert_eq!(fs::read(&cp).unwrap().len(), text.len() / 2);

    // Nothing left to resume.
    let err =
        generalist(&["evolve", "--resume", "--out", parts.to_str().unwrap(), "-q"]).unwrap_err();
    assert!(err.contains("already finished"), "{err}");
}

#[test]
fn the_baseline_runs_and_counts_every_episode() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("b");
    generalist(&[
        "evolve",
        "--task",
        "cartpole",
        "--set-size",
        "4",
        "--algo",
        "baseline",
        "--generations",
        "3",
        "--threshold",
        "5000",
        "--out",
        run.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    let m = manifest(&run);
    // λ = 18 for 121 parameters; 4 morphologies; 3 generations.
    assert_eq!(m.summary.unwrap().evaluations, 18 * 4 * 3);
    let rows = read(run.join("generations.csv"));
    assert!(rows.lines().nth(1).unwrap().starts_with("1,0,,,"));
}

#[test]
fn bad_input_is_refused_and_changes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x");
    let o = out.to_str().unwrap();
    let err = generalist(&["evolve", "--task", "pogo", "--out", o]).unwrap_err();
    assert!(err.contains("'pogo'") && err.contains("cartpole"), "{err}");
    let err = generalist(&[
        "evolve",
        "--task",
        "cartpole",
        "--set-size",
        "15",
        "--out",
        o,
    ])
    .unwrap_err();
    assert!(err.contains("learning set size 15"), "{err}");
    assert!(!out.exists(), "a refused run created its directory");

    // A non-empty output directory is left alone.
    fs::create_dir_all(&out).unwrap();
    fs::write(out.join("notes.txt"), "mine").unwrap();
    let err = generalist(&["evolve", "--task", "cartpole", "--out", o]).unwrap_err();
    assert!(err.contains("not empty"), "{err}");
    assert_eq!(fs::read_dir(&out).unwrap().count(), 1);

    // A malformed config file.
    let cfg = tmp.path().join("cfg.json");
    fs::write(&cfg, r#"{"task": "cartpole", "set_sise": 16}"#).unwrap();
    let err = generalist(&[
        "evolve",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        tmp.path().join("y").to_str().unwrap(),
    ])
    .unwrap_err();
    assert!(err.contains("set_sise"), "{err}");
    fs::write(&cfg, r#"{"task": "ant"}"#).unwrap();
    let y = tmp.path().join("y");
    let err = generalist(&[
        "evolve",
        "--config",
        cfg.to_str().unwrap(),
        "--task",
        "cartpole",
        "--out",
        y.to_str().unwrap(),
    ])
    .unwrap_err();
    assert!(err.contains("--task is cartpole"), "{err}");
    assert!(!y.exists());

    // Corrupt and mismatched controller files.
    let rollout_with = |controller: &Path| {
        let c = controller.to_str().unwrap();
        generalist(&[
            "rollout",
            "--task",
            "cartpole",
            "--morph",
            "0.1,0.5",
            "--controller",
            c,
        ])
        .unwrap_err()
    };
    let bad = tmp.path().join("bad.json");
    fs::write(&bad, "{ not json").unwrap();
    let err = rollout_with(&bad);
    assert!(err.contains("malformed"), "{err}");
    let short = tmp.path().join("short.json");
    fs::write(&short, r#"{"format":2,"task":"cartpole","layout":[4,20,1],"variant":"reference","cluster":0,"provisional":false,"params":[0.0,1.0]}"#).unwrap();
    let err = rollout_with(&short);
    assert!(err.contains("121"), "{err}");
    let other = tmp.path().join("other.json");
    let params = vec!["0.0"; 728].join(",");
    fs::write(&other, format!(r#"{{"format":2,"task":"ant","layout":[27,20,8],"variant":"reference","cluster":0,"provisional":false,"params":[{params}]}}"#)).unwrap();
    let err = rollout_with(&other);
    assert!(err.contains("ant controller"), "{err}");
    // An impossible body.
    let err = generalist(&[
        "rollout", "--task", "cartpole", "--morph", "-1,0.5", "--zero",
    ])
    .unwrap_err();
    assert!(err.contains("pole mass"), "{err}");
}

#[test]
fn rollout_writes_a_trace_of_every_step() {
    let tmp = tempfile::tempdir().unwrap();
    let trace = tmp.path().join("t.csv");
    generalist(&[
        "rollout",
        "--task",
        "cartpole",
        "--morph",
        "0.1,0.5",
        "--zero",
        "--trace",
        trace.to_str().unwrap(),
    ])
    .unwrap();
    let text = read(&trace);
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "step,reward,terminated,obs0,obs1,obs2,obs3,act0,cart_x,pole_angle"
    );
    let rows: Vec<&str> = lines.collect();
    // The zero network always pushes left: the pole falls within a few dozen steps.
    assert!(rows.len() > 5 && rows.len() < 100, "{} rows", rows.len());
    assert!(rows.last().unwrap().split(',').nth(2) == Some("true"));
    // The first observation is the reference seed-0 start, as f32.
    let obs0: f64 = rows[0].split(',').nth(3).unwrap().parse().unwrap();
    assert_eq!(obs0, tasks::cartpole::REFERENCE_START[0] as f32 as f64);
}
