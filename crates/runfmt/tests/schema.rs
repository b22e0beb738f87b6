//! Every run file type round-trips through its writer and reader, refuses formats it does not
//! know, and — fed arbitrary or mutated bytes — answers with an error, never a panic.
use std::fs;
use std::path::Path;

use morph::{GridSpec, SetKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use registry::GridPreset;
use registry::{Algo, ScheduleKind, StopReason};
use runfmt::{
    Checkpoint, ClusterEntry, ClustersFile, ConfigDoc, ControllerFile, EvalRow, GenerationRow,
    GenerationsLog, Manifest, PlannedRun, ScoreRow, Status, StudyPlan, Summary, Versions,
};

fn manifest() -> Manifest<ConfigDoc> {
    let mut m = Manifest {
        format: runfmt::FORMAT,
        status: Status::Done,
        task: registry::WALKER2D,
        algo: Algo::Generalist,
        schedule: ScheduleKind::Walk5,
        set_size: 16,
        seed: 9,
        generations: 5000,
        threshold: 1800.0,
        grid: GridSpec::new(registry::WALKER2D, GridPreset::Reference),
        nearest: Some("physical".into()),
        config: ConfigDoc(serde_json::json!({"task": "walker2d", "run": {"seed": 9}})),
        config_hash: String::new(),
        versions: Versions {
            generalist: "0.1.0".into(),
            git: "abc".into(),
            rustc: "rustc".into(),
            profile: "release".into(),
            mujoco: "2.2.2".into(),
            box2d: "2.3.0".into(),
        },
        summary: Some(Summary {
            clusters: 2,
            generations: 120,
            evaluations: 4000,
            wall_s: 1.5,
            // A mean over episodes of which one was unstable.
            generalist_mean: f64::NEG_INFINITY,
            unstable_episodes: 1,
            env_steps: 99,
            stop: Some(runfmt::RunStop {
                reason: runfmt::EndReason::NoOutliers,
                cluster: 1,
                patience: 5,
                generation_budget: 120,
                generations_left: 3,
                episode_budget: Some(5000),
                episodes_left: Some(1000),
            }),
        }),
        failure: None,
        interrupted: None,
    };
    m.rehash().unwrap();
    m
}

fn controller(cluster: usize) -> ControllerFile {
    ControllerFile {
        format: runfmt::FORMAT,
        task: registry::WALKER2D,
        layout: [17, 10, 6],
        variant: "reference".into(),
        cluster,
        provisional: false,
        params: (0..246).map(|k| (k as f64).sin() * 1e-3).collect(),
    }
}

fn ensemble(run: &Path) -> ClustersFile {
    fs::create_dir_all(run.join("controllers")).unwrap();
    for k in 0..2 {
        controller(k)
            .write(&run.join(format!("controllers/cluster-{k}.json")))
            .unwrap();
    }
    let c = ClustersFile {
        format: runfmt::FORMAT,
        provisional: false,
        clusters: vec![
            ClusterEntry {
                cluster: 0,
                controller: "controllers/cluster-0.json".into(),
                cells: vec![(0, 0), (0, 1), (1, 0)],
                generations: 6,
                evaluations: 144,
                generalist_mean: 99.5,
                stop: Some(StopReason::NoOutliers),
            },
            ClusterEntry {
                cluster: 1,
                controller: "controllers/cluster-1.json".into(),
                cells: vec![(1, 1)],
                generations: 24,
                evaluations: 480,
                generalist_mean: f64::NEG_INFINITY,
                stop: Some(StopReason::Budget),
            },
        ],
        unassigned: vec![],
    };
    c.write(run).unwrap();
    c
}

#[test]
fn the_manifest_round_trips_with_non_finite_numbers_and_checks_its_hash() {
    let tmp = tempfile::tempdir().unwrap();
    let m = manifest();
    m.write(tmp.path()).unwrap();
    let back: Manifest<ConfigDoc> = Manifest::read(tmp.path()).unwrap();
    assert_eq!(
        back.summary.as_ref().unwrap().generalist_mean,
        f64::NEG_INFINITY
    );
    assert_eq!(back, m);
    // An edited configuration no longer matches its hash.
    let p = tmp.path().join("manifest.json");
    let text = fs::read_to_string(&p)
        .unwrap()
        .replace("\"seed\": 9\n", "\"seed\": 8\n");
    fs::write(&p, text).unwrap();
    let e = Manifest::<ConfigDoc>::read(tmp.path())
        .unwrap_err()
        .to_string();
    assert!(e.contains("config_hash"), "{e}");
}

#[test]
fn unknown_formats_are_refused_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("manifest.json");
    manifest().write(tmp.path()).unwrap();
    for (format, says) in [(3, "newer"), (1, "older")] {
        let text = fs::read_to_string(&p).unwrap();
        let text = text.replacen(
            &format!("\"format\": {}", runfmt::FORMAT),
            &format!("\"format\": {format}"),
            1,
        );
        fs::write(&p, &text).unwrap();
        let e = Manifest::<ConfigDoc>::read(tmp.path())
            .unwrap_err()
            .to_string();
        assert!(e.contains("manifest.json") && e.contains(says), "{e}");
        fs::write(
            &p,
            text.replacen(&format!("\"format\": {format}"), "\"format\": 2", 1),
        )
        .unwrap();
    }
}

#[test]
fn the_ensemble_round_trips_and_keeps_its_paths_inside_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    let c = ensemble(tmp.path());
    let e = ClustersFile::read_ensemble(tmp.path()).unwrap();
    assert_eq!(e.clusters, c);
    assert_eq!(e.controllers, vec![controller(0), controller(1)]);
    // A path out of the run directory is refused, not followed.
    let p = tmp.path().join("clusters.json");
    let text = fs::read_to_string(&p).unwrap();
    fs::write(
        &p,
        text.replace("controllers/cluster-1.json", "../../../etc/passwd"),
    )
    .unwrap();
    let err = ClustersFile::read_ensemble(tmp.path())
        .unwrap_err()
        .to_string();
    assert!(err.contains("../../../etc/passwd"), "{err}");
    // A controller that does not fit its task.
    fs::write(&p, text).unwrap();
    let mut bad = controller(1);
    bad.params.pop();
    bad.write(&tmp.path().join("controllers/cluster-1.json"))
        .unwrap();
    let err = ClustersFile::read_ensemble(tmp.path())
        .unwrap_err()
        .to_string();
    assert!(err.contains("245 weights"), "{err}");
}

fn row(g: usize) -> GenerationRow {
    GenerationRow {
        generation: g,
        cluster: g / 5,
        i: g.is_multiple_of(2).then_some(g % 3),
        j: g.is_multiple_of(2).then_some(1),
        p1: g.is_multiple_of(2).then_some(0.1 * (g % 3) as f64 + 0.05),
        p2: g.is_multiple_of(2).then_some(1.25),
        pop_best: g as f64 + 0.1,
        pop_mean: f64::NEG_INFINITY,
        pop_median: -0.0,
        pop_worst: f64::NAN,
        generalist_mean: 1.0 / 3.0,
        generalist_std: 0.0,
        generalist_best: 2.0,
        generalist_worst: -2.0,
        evaluations: 24 * g as u64,
        wall_ms: 3 * g as u64,
    }
}

fn same_rows(a: &[GenerationRow], b: &[GenerationRow]) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        let bits = |r: &GenerationRow| {
            [
                r.pop_best,
                r.pop_mean,
                r.pop_median,
                r.pop_worst,
                r.generalist_mean,
            ]
            .map(f64::to_bits)
        };
        assert_eq!(
            (x.generation, x.i, x.j, x.evaluations),
            (y.generation, y.i, y.j, y.evaluations)
        );
        assert_eq!((x.p1, x.p2), (y.p1, y.p2));
        assert_eq!(bits(x), bits(y));
    }
}

#[test]
fn the_generation_log_appends_round_trips_and_resumes_to_a_prefix() {
    let tmp = tempfile::tempdir().unwrap();
    let mut log = GenerationsLog::create(tmp.path(), registry::CARTPOLE).unwrap();
    let rows: Vec<GenerationRow> = (1..=9).map(row).collect();
    for r in &rows {
        log.append(r).unwrap();
    }
    log.sync().unwrap();
    same_rows(&read_generations(tmp.path()), &rows);
    // The body columns carry the task's names and units, beside the cell indices.
    let text = fs::read_to_string(tmp.path().join("generations.csv")).unwrap();
    assert!(
        text.starts_with("generation,cluster,i,j,pole_mass_kg,pole_half_length_m,pop_best,"),
        "{text}"
    );
    assert!(text.contains("\n2,0,2,1,0.25,1.25,"), "{text}");
    // A log of another task's body columns does not read as this task's bodies.
    let other = runfmt::read_generations(tmp.path(), registry::WALKER2D).unwrap();
    assert!(other.iter().all(|r| r.p1.is_none()));
    // A resumed run keeps the rows its checkpoint saw, even behind a half-written line.
    let p = tmp.path().join("generations.csv");
    let mut text = fs::read_to_string(&p).unwrap();
    text.push_str("10,2,0,1,3.");
    fs::write(&p, text).unwrap();
    GenerationsLog::resume(tmp.path(), 4, registry::CARTPOLE).unwrap();
    same_rows(&read_generations(tmp.path()), &rows[..4]);
    assert!(GenerationsLog::resume(tmp.path(), 5, registry::CARTPOLE).is_err());
}

fn read_generations(run: &Path) -> Vec<GenerationRow> {
    runfmt::read_generations(run, registry::CARTPOLE).unwrap()
}

#[test]
fn a_log_written_before_the_body_columns_reads_and_resumes_under_the_new_header() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("generations.csv");
    let old = "generation,cluster,i,j,pop_best,pop_mean,pop_median,pop_worst,generalist_mean,\
               generalist_std,generalist_best,generalist_worst,evaluations,wall_ms\n\
               1,0,0,1,9.5,8,8,7,9.5,0,9.5,9.5,20,3\n\
               2,0,1,1,9.75,8,8,7,9.75,0,9.75,9.75,40,6\n";
    fs::write(&p, old).unwrap();
    let rows = read_generations(tmp.path());
    assert_eq!(rows.len(), 2);
    assert_eq!(
        (rows[1].i, rows[1].p1, rows[1].pop_best),
        (Some(1), None, 9.75)
    );
    let mut log = GenerationsLog::resume(tmp.path(), 2, registry::CARTPOLE).unwrap();
    log.append(&row(4)).unwrap();
    log.sync().unwrap();
    let text = fs::read_to_string(&p).unwrap();
    assert!(
        text.starts_with("generation,cluster,i,j,pole_mass_kg,pole_half_length_m,"),
        "{text}"
    );
    let back = read_generations(tmp.path());
    assert_eq!(back.len(), 3);
    same_rows(&back[..2], &rows);
    assert_eq!((back[2].p1, back[2].p2), (row(4).p1, row(4).p2));
}

#[test]
fn evaluation_tables_round_trip() {
    let tmp = tempfile::tempdir().unwrap();
    let eval = vec![EvalRow {
        set: SetKind::Global,
        cluster: 1,
        i: 17,
        j: 0,
        p1: 0.65,
        p2: 0.25,
        reward: -12.5,
        steps: 3,
        unstable: true,
    }];
    let scores = vec![ScoreRow {
        set: SetKind::Local,
        i: 4,
        j: 5,
        p1: 0.325,
        p2: 0.5,
        first: f64::NEG_INFINITY,
        nearest: 17.25,
        best: 17.25,
        nearest_cluster: 1,
        unstable: 1,
    }];
    let (pe, ps) = (tmp.path().join("e.csv"), tmp.path().join("s.csv"));
    let task = registry::CARTPOLE;
    runfmt::write_set_csv(&pe, task, &eval).unwrap();
    runfmt::write_set_csv(&ps, task, &scores).unwrap();
    assert_eq!(runfmt::read_set_csv::<EvalRow>(&pe, task).unwrap(), eval);
    assert_eq!(runfmt::read_set_csv::<ScoreRow>(&ps, task).unwrap(), scores);
    // The body columns carry the task's names, as in the report's tables.
    let header = fs::read_to_string(&ps).unwrap();
    assert!(
        header.starts_with(
            "set,i,j,pole_mass_kg,pole_half_length_m,first,nearest,best,nearest_cluster,unstable\n"
        ),
        "{header}"
    );
    let e = runfmt::read_set_csv::<ScoreRow>(&pe, task)
        .unwrap_err()
        .to_string();
    assert!(e.contains("e.csv"), "{e}");
    // Read as another task's table: the error names both sets of columns.
    let e = runfmt::read_set_csv::<ScoreRow>(&ps, registry::ANT)
        .unwrap_err()
        .to_string();
    assert!(e.contains("s.csv") && e.contains("pole_mass_kg"), "{e}");
    // Tables written with the generic columns `p1`, `p2` read the same.
    runfmt::write_csv(&ps, &scores).unwrap();
    assert_eq!(runfmt::read_set_csv::<ScoreRow>(&ps, task).unwrap(), scores);
}

fn checkpoint() -> Checkpoint<Vec<f64>> {
    Checkpoint {
        wall_ms: 1234.5,
        unstable_episodes: 2,
        env_steps: 77,
        generations_logged: 6,
        state: vec![f64::NEG_INFINITY, f64::NAN, -0.0, 1e-300, f64::MAX],
    }
}

#[test]
fn checkpoints_round_trip_bit_for_bit_and_detect_damage() {
    let hash = manifest().config_hash;
    let cp = checkpoint();
    let bytes = cp.encode(&hash).unwrap();
    let p = Path::new("checkpoint.bin");
    let back = Checkpoint::<Vec<f64>>::decode(p, &bytes, &hash).unwrap();
    let bits = |c: &Checkpoint<Vec<f64>>| c.state.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&back), bits(&cp));
    assert_eq!((back.wall_ms, back.generations_logged), (cp.wall_ms, 6));
    // Every single flipped bit is caught (header, hash, length, checksum or payload).
    for k in 0..bytes.len() {
        let mut b = bytes.clone();
        b[k] ^= 1 << (k % 8);
        assert!(
            Checkpoint::<Vec<f64>>::decode(p, &b, &hash).is_err(),
            "byte {k}"
        );
    }
    for cut in [0, 7, 20, 83, bytes.len() - 1] {
        let e = Checkpoint::<Vec<f64>>::decode(p, &bytes[..cut], &hash).unwrap_err();
        assert!(e.to_string().contains("checkpoint.bin"), "{e}");
    }
    let other = runfmt::config_hash(&"another configuration").unwrap();
    let e = Checkpoint::<Vec<f64>>::decode(p, &bytes, &other)
        .unwrap_err()
        .to_string();
    assert!(e.contains("another configuration"), "{e}");
}

#[test]
fn the_study_plan_round_trips_and_checks_its_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |k: usize, dir: &str| PlannedRun {
        index: k,
        dir: dir.into(),
        group: "size 1".into(),
        evaluate: SetKind::TEST_SETS.to_vec(),
        evaluate_bodies: Vec::new(),
        config: ConfigDoc(serde_json::json!({"seed": k})),
    };
    let plan = StudyPlan::new(
        registry::CARTPOLE,
        "small",
        vec![run(0, "a/run-0"), run(1, "a/run-1")],
    );
    plan.write(tmp.path()).unwrap();
    assert_eq!(StudyPlan::<ConfigDoc>::read(tmp.path()).unwrap(), plan);
    for bad in [
        StudyPlan::new(registry::CARTPOLE, "small", vec![run(1, "a")]),
        StudyPlan::new(registry::CARTPOLE, "small", vec![run(0, "a"), run(1, "a")]),
        StudyPlan::new(registry::CARTPOLE, "small", vec![run(0, "../x")]),
    ] {
        bad.write(tmp.path()).unwrap();
        assert!(StudyPlan::<ConfigDoc>::read(tmp.path()).is_err());
    }
}

#[test]
fn config_documents_name_their_differences() {
    let a = ConfigDoc(serde_json::json!({"run": {"seed": 1, "generations": 10}, "task": "ant"}));
    let b = ConfigDoc(
        serde_json::json!({"run": {"seed": 2, "generations": 10}, "grid": "paper", "task": "ant"}),
    );
    let d = a.diff(&b);
    let keys: Vec<&str> = d.iter().map(|x| x.0.as_str()).collect();
    assert_eq!(keys, ["grid", "run.seed"]);
    assert_ne!(a.hash(), b.hash());
    let reordered =
        ConfigDoc(serde_json::json!({"task": "ant", "run": {"generations": 10, "seed": 1}}));
    assert_eq!(a.hash(), reordered.hash());
}

/// Mutations of valid bytes: bit flips, truncations, insertions, random bytes.
fn mutants(valid: &[u8], seed: u64, n: usize) -> Vec<Vec<u8>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let mut b = valid.to_vec();
        match k % 5 {
            0 => {
                for _ in 0..rng.gen_range(1..4) {
                    let i = rng.gen_range(0..b.len());
                    b[i] ^= 1 << rng.gen_range(0..8);
                }
            }
            1 => b.truncate(rng.gen_range(0..b.len())),
            2 => {
                let i = rng.gen_range(0..=b.len());
                let junk: Vec<u8> = (0..rng.gen_range(1..16)).map(|_| rng.gen()).collect();
                b.splice(i..i, junk);
            }
            3 => {
                // Replace a run of characters with printable ones (keeps it text-like).
                let i = rng.gen_range(0..b.len());
                let end = (i + rng.gen_range(1..8)).min(b.len());
                for c in &mut b[i..end] {
                    *c = rng.gen_range(b' '..=b'~');
                }
            }
            _ => b = (0..rng.gen_range(0..200)).map(|_| rng.gen()).collect(),
        }
        out.push(b);
    }
    out
}

/// Feed every mutant of `file` (inside a run directory laid out by `setup`) to `read`.
fn fuzz(name: &str, setup: &dyn Fn(&Path), file: &str, read: &dyn Fn(&Path) -> bool) {
    let tmp = tempfile::tempdir().unwrap();
    setup(tmp.path());
    let p = tmp.path().join(file);
    let valid = fs::read(&p).unwrap();
    assert!(read(tmp.path()), "{name}: the valid file does not read");
    let mut errors = 0;
    for (k, m) in mutants(&valid, name.len() as u64, 600)
        .into_iter()
        .enumerate()
    {
        fs::write(&p, &m).unwrap();
        let ok = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| read(tmp.path())))
            .unwrap_or_else(|_| {
                panic!(
                    "{name}: mutant {k} panicked: {:?}",
                    String::from_utf8_lossy(&m)
                )
            });
        errors += usize::from(!ok);
    }
    assert!(
        errors > 400,
        "{name}: only {errors} of 600 mutants were refused"
    );
}

#[test]
fn parsers_answer_arbitrary_and_mutated_bytes_with_errors_not_panics() {
    fuzz(
        "manifest",
        &|d| manifest().write(d).unwrap(),
        "manifest.json",
        &|d| Manifest::<ConfigDoc>::read(d).is_ok(),
    );
    fuzz(
        "clusters",
        &|d| {
            ensemble(d);
        },
        "clusters.json",
        &|d| ClustersFile::read_ensemble(d).is_ok(),
    );
    fuzz(
        "controller",
        &|d| {
            ensemble(d);
        },
        "controllers/cluster-0.json",
        &|d| ClustersFile::read_ensemble(d).is_ok(),
    );
    let hash = manifest().config_hash;
    fuzz(
        "checkpoint",
        &|d| {
            checkpoint().write(d, &manifest().config_hash).unwrap();
        },
        "checkpoint.bin",
        &|d| Checkpoint::<Vec<f64>>::read(d, &hash).is_ok(),
    );
    fuzz(
        "generations",
        &|d| {
            let mut log = GenerationsLog::create(d, registry::CARTPOLE).unwrap();
            for g in 1..6 {
                log.append(&row(g)).unwrap();
            }
        },
        "generations.csv",
        &|d| runfmt::read_generations(d, registry::CARTPOLE).is_ok(),
    );
}
