//! Body sets beyond the paper's grid on the command line: a run's ensemble scored on a CSV of
//! bodies, a lattice and a sample, in the paper's space and in another; bad body files refused
//! with line and column, writing nothing.
mod common;

use std::path::Path;

use common::{gen, read};

/// A finished 2×2 CartPole run of a few generations, scored on the default set.
fn small_run(dir: &Path) {
    let run = dir.to_str().unwrap();
    gen(&[
        "evolve",
        "--task",
        "cartpole",
        "--set-size",
        "4",
        "--generations",
        "6",
        "--threshold",
        "1e9",
        "--seed",
        "3",
        "--threads",
        "1",
        "-q",
        "--out",
        run,
    ])
    .unwrap();
    gen(&[
        "evaluate",
        run,
        "--set",
        "default,learning",
        "--threads",
        "1",
        "-q",
    ])
    .unwrap();
}

/// `column -> values` of a CSV with a header.
/// Evolve a CartPole run into `out` on the 2×2×2 lattice of the `cart-mass` space (seed 4, no
/// threshold stop within reach), with `extra` evolve flags.
fn learn_cart_lattice(threads: &str, out: &str, extra: &[&str]) -> Result<(), String> {
    let mut args = vec![
        "evolve",
        "--task",
        "cartpole",
        "--space",
        "cart-mass",
        "--lattice",
        "0.1:0.1:2,0.5:0.2:2,0.8:0.4:2",
        "--threshold",
        "1e9",
        "--seed",
        "4",
        "--threads",
        threads,
        "-q",
        "--out",
        out,
    ];
    args.extend_from_slice(extra);
    gen(&args)
}

fn column(csv: &str, name: &str) -> Vec<String> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("{name} in {header:?}"));
    lines
        .map(|l| l.split(',').nth(k).unwrap().to_string())
        .collect()
}

#[test]
fn a_csv_body_set_scores_like_the_named_sets_on_the_same_bodies() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    small_run(&run);
    // The learning set's four cells and the default body, in another order and column order.
    let file = tmp.path().join("my bodies.csv");
    std::fs::write(
        &file,
        "# the learning cells\npole_half_length_m,pole_mass_kg\n0.6,0.2\n0.5,0.1\n0.5,0.2\n0.6,0.1\n",
    )
    .unwrap();
    let r = run.to_str().unwrap();
    gen(&[
        "evaluate",
        r,
        "--bodies",
        file.to_str().unwrap(),
        "--threads",
        "2",
        "-q",
    ])
    .unwrap();
    let scores = read(run.join("eval/bodies-my_bodies-scores.csv"));
    assert!(
        scores.starts_with(
            "body,pole_mass_kg,pole_half_length_m,first,nearest,best,nearest_cluster,unstable\n"
        ),
        "{scores}"
    );
    assert_eq!(scores.lines().count(), 5);
    // Each body's scores equal the learning set's scores of the same cell, bit for bit.
    let learning = read(run.join("eval/learning-scores.csv"));
    let key = |csv: &str, a: &str, b: &str| -> Vec<(String, String)> {
        column(csv, a).into_iter().zip(column(csv, b)).collect()
    };
    let mut mine: Vec<_> = key(&scores, "pole_mass_kg", "pole_half_length_m")
        .into_iter()
        .zip(
            column(&scores, "nearest")
                .into_iter()
                .zip(column(&scores, "best")),
        )
        .collect();
    let mut theirs: Vec<_> = key(&learning, "pole_mass_kg", "pole_half_length_m")
        .into_iter()
        .zip(
            column(&learning, "nearest")
                .into_iter()
                .zip(column(&learning, "best")),
        )
        .collect();
    mine.sort();
    theirs.sort();
    assert_eq!(mine, theirs);
    let about: serde_json::Value =
        serde_json::from_str(&read(run.join("eval/bodies-my_bodies.json"))).unwrap();
    assert_eq!(
        (
            about["task"].as_str(),
            about["space"].as_str(),
            about["bodies"].as_u64()
        ),
        (Some("cartpole"), Some("paper"), Some(4))
    );
    // every controller on every body
    let long = read(run.join("eval/bodies-my_bodies.csv"));
    assert!(
        long.starts_with("cluster,body,pole_mass_kg,pole_half_length_m,reward,steps,unstable\n")
    );
}

#[test]
fn lattices_and_samples_are_scored_under_their_names_and_are_reproducible() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    small_run(&run);
    let r = run.to_str().unwrap();
    gen(&[
        "evaluate",
        r,
        "--lattice",
        "0.1:0.3:3,0.5:0.4:3",
        "--threads",
        "1",
        "-q",
    ])
    .unwrap();
    let lattice = read(run.join("eval/bodies-lattice-scores.csv"));
    assert_eq!(lattice.lines().count(), 10);
    assert_eq!(column(&lattice, "pole_mass_kg")[8], "0.7");
    // One thread against two on the same sample. Enough bodies that the second worker takes
    // part: with a handful of short CartPole episodes the first worker had run them all before
    // the second one woke, and "two threads" ran on one.
    for (name, threads) in [("a", "1"), ("b", "2")] {
        gen(&[
            "evaluate",
            r,
            "--sample",
            "lhs:400:11",
            "--name",
            name,
            "--threads",
            threads,
            "-q",
        ])
        .unwrap();
    }
    let a = read(run.join("eval/bodies-a-scores.csv"));
    assert_eq!(a.lines().count(), 401);
    assert!(
        a == read(run.join("eval/bodies-b-scores.csv")),
        "the thread count changed the scores"
    );
}

#[test]
fn bad_body_sets_are_refused_with_line_and_column_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    small_run(&run);
    let r = run.to_str().unwrap();
    let cases: [(&str, &str); 5] = [
        (
            "pole_mass,pole_length\n0.1,0.5\n",
            "line 1, column 2: unknown column `pole_length`",
        ),
        (
            "pole_mass\n0.1\n",
            "line 1: missing column `pole_half_length`",
        ),
        (
            "pole_mass,pole_half_length\n0.1,0.5\n0.1,NaN\n",
            "line 3, column 2: pole_half_length = NaN is outside its range",
        ),
        (
            "pole_mass,pole_half_length\n0.1,0.5\n0.1,0.5\n",
            "line 3: the body (0.1, 0.5) is already on line 2",
        ),
        ("pole_mass,pole_half_length\n", "holds no body"),
    ];
    for (k, (text, want)) in cases.iter().enumerate() {
        let file = tmp.path().join(format!("bad{k}.csv"));
        std::fs::write(&file, text).unwrap();
        let e = gen(&["evaluate", r, "--bodies", file.to_str().unwrap(), "-q"]).unwrap_err();
        assert!(
            e.contains(want) && e.contains(&format!("bad{k}.csv")),
            "{text:?}: {e}"
        );
        assert!(!run.join(format!("eval/bodies-bad{k}-scores.csv")).exists());
    }
    let e = gen(&["evaluate", r, "--sample", "3:1", "--space", "per-leg", "-q"]).unwrap_err();
    assert!(
        e.contains("cartpole has no body space `per-leg`: expected one of paper, cart-mass"),
        "{e}"
    );
    let e = gen(&["evaluate", r, "--sample", "3:1", "--name", "../x", "-q"]).unwrap_err();
    assert!(e.contains("the body set name `../x`"), "{e}");
    let e = gen(&["evaluate", r, "--lattice", "0.1:0.1:2", "-q"]).unwrap_err();
    assert!(
        e.contains("has 2 axes (pole_mass, pole_half_length), not 1"),
        "{e}"
    );
    let e = gen(&[
        "rollout",
        "--task",
        "ant",
        "--morph",
        "0.2,0.4,0.2",
        "--space",
        "per-leg",
        "--zero",
    ])
    .unwrap_err();
    assert!(e.contains("space `per-leg` has 8 values"), "{e}");
    let e = gen(&[
        "rollout",
        "--task",
        "ant",
        "--morph",
        "0.2,0.4,0.2",
        "--zero",
    ])
    .unwrap_err();
    assert!(
        e.contains("a body of ant's space `paper` has 2 values (upper_leg, lower_leg), not 3"),
        "{e}"
    );
}

#[test]
fn a_run_learned_on_a_body_set_is_scored_on_its_bodies_and_reported_on_them() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    let run = runs.join("cart");
    let r = run.to_str().unwrap();
    let go = |threads: &str, out: &str, extra: &[&str]| {
        let mut args = vec!["--schedule", "walk1", "--generations", "8"];
        args.extend_from_slice(extra);
        learn_cart_lattice(threads, out, &args)
    };
    go("1", r, &[]).unwrap();
    let twin = runs.join("twin");
    go("2", twin.to_str().unwrap(), &[]).unwrap();
    let without_wall = |dir: &Path| {
        read(dir.join("generations.csv"))
            .lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect::<Vec<_>>()
    };
    let log = without_wall(&run);
    // The header and every generation, numbered from 1: two empty logs would compare equal.
    assert!(log.len() > 1, "{log:?}");
    assert!(
        log[1..]
            .iter()
            .enumerate()
            .all(|(k, l)| l.starts_with(&format!("{},", k + 1))),
        "{log:?}"
    );
    assert_eq!(log, without_wall(&twin), "thread count changed the run");
    let m: serde_json::Value = serde_json::from_str(&read(run.join("manifest.json"))).unwrap();
    assert_eq!(m["config"]["set_size"], 8);
    assert_eq!(m["config"]["bodies"]["space"], "cart-mass");
    assert_eq!(m["config"]["bodies"]["bodies"].as_array().unwrap().len(), 8);
    // Walks move on the body graph: every cell is (k, 0), k a row of the set.
    let cells = column(&read(run.join("generations.csv")), "j");
    assert!(cells.iter().all(|j| j == "0" || j.is_empty()), "{cells:?}");
    // Its named sets are its learning bodies and the default body; no grid sets.
    gen(&["evaluate", r, "--set", "learning,default", "-q"]).unwrap();
    let learning = read(run.join("eval/bodies-learning-scores.csv"));
    assert!(
        learning.starts_with("body,pole_mass_kg,pole_half_length_m,cart_mass_kg,"),
        "{learning}"
    );
    assert_eq!(learning.lines().count(), 9);
    assert_eq!(
        read(run.join("eval/bodies-default-scores.csv"))
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .take(4)
            .collect::<Vec<_>>(),
        ["0", "0.1", "0.5", "1.0"]
    );
    let e = gen(&["evaluate", r, "--set", "global", "-q"]).unwrap_err();
    assert!(e.contains("it has no global grid set"), "{e}");
    // An interrupted body-set run resumes to the uninterrupted result and refuses another
    // body set.
    let part = runs.join("part");
    let p = part.to_str().unwrap();
    let e = go("1", p, &["--stop-after", "3"]);
    assert!(
        e.is_ok() || e.as_ref().unwrap_err().contains("--resume"),
        "{e:?}"
    );
    let e = gen(&[
        "evolve",
        "--resume",
        "--out",
        p,
        "--lattice",
        "0.1:0.1:2,0.5:0.2:2,0.8:0.4:3",
        "--space",
        "cart-mass",
        "-q",
    ])
    .unwrap_err();
    assert!(e.contains("bodies"), "{e}");
    gen(&["evolve", "--resume", "--out", p, "-q", "--threads", "2"]).unwrap();
    assert_eq!(
        std::fs::read(part.join("clusters.json")).unwrap(),
        std::fs::read(run.join("clusters.json")).unwrap()
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_generalist"))
        .args(["report", runs.to_str().unwrap(), "--no-gallery"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The report holds the run learned on the body set, with its bodies' parameter columns;
    // the unscored runs (`twin`, `part`) are named as such.
    let report = read(runs.join("report/report.md"));
    assert!(
        report.contains("#### `bodies-learning`: 8 bodies of space `cart-mass`"),
        "{report}"
    );
    assert!(report.contains("`part` ("), "{report}");
    let scores = read(runs.join("report/scores.csv"));
    assert!(
        scores.lines().next().unwrap().contains(",cart_mass_kg,"),
        "{scores}"
    );
    assert_eq!(
        scores
            .lines()
            .filter(|l| l.contains(",bodies-learning,"))
            .count(),
        8
    );
}

#[test]
fn a_lattice_order_is_the_order_the_incremental_schedule_visits_the_bodies_in() {
    let tmp = tempfile::tempdir().unwrap();
    // The bodies each generation trained on, read from generations.csv, and the order the
    // configuration records.
    let visits = |name: &str, order: Option<&str>| {
        let run = tmp.path().join(name);
        let mut args = vec![
            "evolve",
            "--task",
            "cartpole",
            "--lattice",
            "0.1:0.1:2,0.5:0.2:2",
            "--generations",
            "8",
            "--patience",
            "100",
            "--threshold",
            "1e9",
            "--seed",
            "2",
            "--threads",
            "1",
            "-q",
            "--out",
            run.to_str().unwrap(),
        ];
        if let Some(o) = order {
            args.extend(["--lattice-order", o]);
        }
        gen(&args).unwrap();
        let log = read(run.join("generations.csv"));
        let bodies: Vec<(String, String)> = column(&log, "pole_mass_kg")
            .into_iter()
            .zip(column(&log, "pole_half_length_m"))
            .collect();
        let m: serde_json::Value = serde_json::from_str(&read(run.join("manifest.json"))).unwrap();
        (bodies, m["config"]["bodies"]["source"]["lattice"].clone())
    };
    let pair = |a: &str, b: &str| (a.to_string(), b.to_string());
    let (plain, source) = visits("plain", None);
    // The space's order: the pole mass outermost, the half-length fastest; twice round.
    let space_order = [
        pair("0.1", "0.5"),
        pair("0.1", "0.7"),
        pair("0.2", "0.5"),
        pair("0.2", "0.7"),
    ];
    assert_eq!(plain, [space_order.clone(), space_order].concat());
    assert!(
        source.get("order").is_none(),
        "no order is written unless one is given: {source}"
    );
    let (swapped, source) = visits("swapped", Some("pole_half_length_m,pole_mass"));
    let mass_fastest = [
        pair("0.1", "0.5"),
        pair("0.2", "0.5"),
        pair("0.1", "0.7"),
        pair("0.2", "0.7"),
    ];
    assert_eq!(swapped, [mass_fastest.clone(), mass_fastest].concat());
    assert_eq!(
        source["order"],
        serde_json::json!(["pole_half_length", "pole_mass"])
    );
    // An order that leaves a parameter out is refused before anything is written.
    let bad = tmp.path().join("bad");
    let e = gen(&[
        "evolve",
        "--task",
        "cartpole",
        "--lattice",
        "0.1:0.1:2,0.5:0.2:2",
        "--lattice-order",
        "pole_mass",
        "-q",
        "--out",
        bad.to_str().unwrap(),
    ])
    .unwrap_err();
    assert!(e.contains("leaves out pole_half_length"), "{e}");
    assert!(!bad.join("manifest.json").exists());
    let e = gen(&[
        "grid",
        "--task",
        "cartpole",
        "--lattice-order",
        "pole_mass,pole_half_length",
    ])
    .unwrap_err();
    assert!(e.contains("--lattice"), "{e}");
}

#[test]
fn what_grid_writes_for_a_body_set_the_bodies_flag_reads_back() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_generalist"))
            .arg("grid")
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "grid {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let written = grid(&["--task", "ant", "--space", "per-leg", "--sample", "3:7"]);
    assert!(written.starts_with("body,"), "{written}");
    // Three bodies of eight lengths each, numbered: a header alone would read back as itself.
    let rows: Vec<Vec<&str>> = written
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 3, "{written}");
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), 1 + 8, "{written}");
        assert_eq!(r[0], k.to_string(), "{written}");
        assert!(
            r[1..]
                .iter()
                .all(|v| v.parse::<f64>().is_ok_and(|x| x > 0.0)),
            "{written}"
        );
    }
    assert_ne!(
        rows[0][1..],
        rows[1][1..],
        "the sample repeats a body: {written}"
    );
    let file = tmp.path().join("bodies.csv");
    std::fs::write(&file, &written).unwrap();
    let read_back = grid(&[
        "--task",
        "ant",
        "--space",
        "per-leg",
        "--bodies",
        file.to_str().unwrap(),
    ]);
    assert_eq!(read_back, written, "the same bodies, in the same order");
}

#[test]
fn evaluate_reads_a_body_set_in_the_space_its_file_or_its_run_names() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("cart");
    let r = run.to_str().unwrap();
    learn_cart_lattice("1", r, &["--generations", "4"]).unwrap();
    // A file with the cart-mass space's columns, and no --space: read in that space.
    let file = tmp.path().join("heavy.csv");
    std::fs::write(
        &file,
        "body,pole_mass_kg,pole_half_length_m,cart_mass_kg\n0,0.1,0.5,2.0\n1,0.2,0.6,3.0\n",
    )
    .unwrap();
    let f = file.to_str().unwrap();
    gen(&["evaluate", r, "--bodies", f, "-q"]).unwrap();
    let scores = read(run.join("eval/bodies-heavy-scores.csv"));
    assert!(scores.contains(",cart_mass_kg,"), "{scores}");
    assert_eq!(scores.lines().count(), 3, "{scores}");
    // A lattice and no --space: the run's own learning space (three axes).
    gen(&[
        "evaluate",
        r,
        "--lattice",
        "0.1:0.1:2,0.5:0.1:1,1.5:0.5:1",
        "--name",
        "near",
        "-q",
    ])
    .unwrap();
    assert!(read(run.join("eval/bodies-near-scores.csv")).contains(",cart_mass_kg,"));
    // A --space the file's columns contradict is refused, naming both; nothing is written.
    let e = gen(&[
        "evaluate", r, "--bodies", f, "--space", "paper", "--name", "x", "-q",
    ])
    .unwrap_err();
    assert!(e.contains("`paper`") && e.contains("`cart-mass`"), "{e}");
    assert!(!run.join("eval/bodies-x-scores.csv").exists());
    // --space without a body set means nothing.
    let e = gen(&["evaluate", r, "--space", "cart-mass", "-q"]).unwrap_err();
    assert!(e.contains("means nothing"), "{e}");
}

#[test]
fn the_nearest_rule_is_named_and_a_grid_reading_is_refused_on_body_sets() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    small_run(&run);
    let r = run.to_str().unwrap();
    // A body set is scored by span units, and its file says so.
    gen(&["evaluate", r, "--sample", "3:1", "-q"]).unwrap();
    let about: serde_json::Value =
        serde_json::from_str(&read(run.join("eval/bodies-sample.json"))).unwrap();
    assert_eq!(about["nearest"], "span", "{about}");
    gen(&["evaluate", r, "--sample", "3:1", "--nearest", "span", "-q"]).unwrap();
    // The grid's readings mean nothing there: refused, and nothing is written.
    for m in ["grid", "physical"] {
        let e = gen(&[
            "evaluate",
            r,
            "--sample",
            "3:2",
            "--name",
            m,
            "--nearest",
            m,
            "-q",
        ])
        .unwrap_err();
        assert!(
            e.contains(&format!("--nearest {m}")) && e.contains("give span"),
            "{e}"
        );
        assert!(!run.join(format!("eval/bodies-{m}-scores.csv")).exists());
    }
    // On the grid's sets all three readings are taken.
    for m in ["grid", "physical", "span"] {
        gen(&["evaluate", r, "--set", "local", "--nearest", m, "-q"]).unwrap();
    }
}
