//! Configuration identity (issue 18): a run's configuration holds its own task's options only,
//! and every comparison of configurations (resume, the report's pooling) uses its typed normal
//! form. `tests/fixtures/old-run/` holds two CartPole run directories and a study of one run
//! written by the binary of commit 19626e1, whose configurations still carried every task's
//! options (`record.sh` says how): they must still read, evaluate, resume, pool with fresh runs
//! and count as their study's planned runs.
use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

use serde_json::Value;

mod common;

use common::{ensemble, generalist, generations_without_wall, read};

/// The flags the fixtures were recorded with (`record.sh`).
const FLAGS: [&str; 11] = [
    "--task",
    "cartpole",
    "--set-size",
    "4",
    "--generations",
    "8",
    "--patience",
    "3",
    "--no-threshold-stop",
    "--threads",
    "1",
];

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/old-run")
        .join(name)
}

/// Copy the directory tree `from` to `to`.
fn copy_tree(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &target);
        } else {
            fs::copy(e.path(), &target).unwrap();
        }
    }
}

fn manifest_json(run: &Path) -> Value {
    serde_json::from_str(&read(run.join("manifest.json"))).unwrap()
}

/// Write `run`'s manifest back with `edit` applied to its JSON, the hash made to match (so
/// the manifest is a valid file whose configuration is what `edit` made of it).
fn edit_manifest(run: &Path, edit: impl FnOnce(&mut Value)) {
    let mut m = manifest_json(run);
    edit(&mut m);
    m["config_hash"] = Value::from(runfmt::config_hash(&m["config"]).unwrap());
    fs::write(
        run.join("manifest.json"),
        serde_json::to_string_pretty(&m).unwrap(),
    )
    .unwrap();
}

/// `generalist evolve` with [`FLAGS`] (`changed` replacing the value of its flags), the seed,
/// `--out` and `extra`.
fn evolve_changed(
    out: &Path,
    seed: &str,
    changed: &[(&str, &str)],
    extra: &[&str],
) -> Result<(), String> {
    let o = out.to_str().unwrap();
    let mut args = vec!["evolve"];
    args.extend_from_slice(&FLAGS);
    for (flag, value) in changed {
        match args.iter().position(|a| a == flag) {
            Some(k) => args[k + 1] = value,
            None => args.extend_from_slice(&[flag, value]),
        }
    }
    args.extend_from_slice(&["--seed", seed, "--out", o, "-q"]);
    args.extend_from_slice(extra);
    generalist(&args)
}

fn evolve(out: &Path, seed: &str, extra: &[&str]) -> Result<(), String> {
    evolve_changed(out, seed, &[], extra)
}

fn evaluate(run: &Path) {
    generalist(&[
        "evaluate",
        run.to_str().unwrap(),
        "--set",
        "default,local,global",
        "--threads",
        "1",
        "-q",
    ])
    .unwrap();
}

/// `generalist report ROOT --out OUT`; returns `report.md` and the group of each run
/// (`runs.csv`).
fn report(root: &Path, out: &Path) -> (String, BTreeMap<String, String>) {
    generalist(&[
        "report",
        root.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap();
    let text = read(out.join("runs.csv"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (run, group) = (col("run"), col("group"));
    let groups = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[run].to_string(), f[group].to_string())
        })
        .collect();
    (read(out.join("report.md")), groups)
}

/// A cluster's cells and its controller's weights as bits.
type Cluster = (Vec<(usize, usize)>, Vec<u64>);

/// Every controller weight of a run, bit for bit, with its cluster's cells.
fn weights(run: &Path) -> Vec<Cluster> {
    let e = ensemble(run);
    e.clusters
        .clusters
        .iter()
        .zip(&e.controllers)
        .map(|(c, ctrl)| {
            (
                c.cells.clone(),
                ctrl.params.iter().map(|p| p.to_bits()).collect(),
            )
        })
        .collect()
}

#[test]
fn the_fixtures_are_old_runs_with_every_tasks_options() {
    let plan: Value = serde_json::from_str(&read(fixture("study/study.json"))).unwrap();
    assert_eq!(
        plan["runs"][0]["config"]["options"]
            .as_object()
            .unwrap()
            .len(),
        4
    );
    for name in ["done", "interrupted", "study/run-0"] {
        let m = manifest_json(&fixture(name));
        let options: BTreeSet<&str> = m["config"]["options"]
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        assert_eq!(
            options,
            BTreeSet::from(["ant", "biped", "cartpole", "walker2d"]),
            "{name}"
        );
        assert_eq!(m["versions"]["git"], "19626e1ecb81", "{name}");
    }
    assert!(fixture("interrupted/checkpoint.bin").is_file());
}

#[test]
fn an_old_run_reads_evaluates_resumes_and_pools_with_fresh_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("runs");

    // Reads: typed, with its own task's options only.
    let old = root.join("old/run-1");
    copy_tree(&fixture("done"), &old);
    let m = common::manifest(&old);
    assert_eq!(
        (m.config.task, m.seed, m.set_size),
        (registry::CARTPOLE, 1, 4)
    );
    let own: Vec<String> = m.config.identity().unwrap()["options"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    assert_eq!(own, ["cartpole"]);

    // Evaluates, to the scores the old binary wrote.
    fs::remove_dir_all(old.join("eval")).unwrap();
    evaluate(&old);
    for set in ["default", "local", "global"] {
        let name = format!("eval/{set}-scores.csv");
        assert_eq!(
            read(old.join(&name)),
            read(fixture("done").join(&name)),
            "{name}"
        );
    }

    // The same configuration and seed run fresh: the same run, bit for bit, now written with
    // its own task's options only.
    let fresh_1 = tmp.path().join("fresh-1");
    evolve(&fresh_1, "1", &[]).unwrap();
    assert_eq!(weights(&fresh_1), weights(&old));
    assert_eq!(
        generations_without_wall(&fresh_1),
        generations_without_wall(&old)
    );
    let written = manifest_json(&fresh_1);
    let keys: Vec<&String> = written["config"]["options"]
        .as_object()
        .unwrap()
        .keys()
        .collect();
    assert_eq!(keys, ["cartpole"]);

    // Resumes: a genuinely different configuration is refused, the same one (as flags or
    // none) continues, to the run a fresh invocation makes.
    let resumed = root.join("old/run-2");
    copy_tree(&fixture("interrupted"), &resumed);
    let e = evolve_changed(&resumed, "2", &[("--generations", "9")], &["--resume"]).unwrap_err();
    assert!(
        e.contains("another configuration") && e.contains("run.generations"),
        "{e}"
    );
    let e = evolve(&resumed, "2", &["--resume", "--split", "non-strict"]).unwrap_err();
    assert!(e.contains("run.split"), "{e}");
    // A checkpoint of another run is refused whatever the flags say.
    let other = tmp.path().join("other");
    copy_tree(&fixture("interrupted"), &other);
    edit_manifest(&other, |m| m["config"]["run"]["popsize"] = Value::from(9));
    let e =
        generalist(&["evolve", "--resume", "--out", other.to_str().unwrap(), "-q"]).unwrap_err();
    assert!(e.contains("another configuration"), "{e}");
    // The same configuration, as the same flags or none, continues.
    evolve(&resumed, "2", &["--resume", "--stop-after", "1"]).unwrap();
    assert_eq!(common::manifest(&resumed).status, runfmt::Status::Running);
    generalist(&[
        "evolve",
        "--resume",
        "--out",
        resumed.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    let fresh_2 = tmp.path().join("fresh-2");
    evolve(&fresh_2, "2", &[]).unwrap();
    assert_eq!(weights(&resumed), weights(&fresh_2));
    assert_eq!(
        generations_without_wall(&resumed),
        generations_without_wall(&fresh_2)
    );
    // The old manifest keeps its configuration as written (its checkpoint was bound to it).
    assert_eq!(
        manifest_json(&resumed)["config"],
        manifest_json(&fixture("interrupted"))["config"]
    );
    evaluate(&resumed);

    // Pools: the two old runs and a fresh run of the same configuration are one group.
    let new_3 = root.join("new/run-3");
    evolve(&new_3, "3", &[]).unwrap();
    evaluate(&new_3);
    let (md, groups) = report(&root, &tmp.path().join("report"));
    assert!(
        md.contains("from 3 finished run(s) in 1 configuration group(s)"),
        "{md}"
    );
    let ids: BTreeSet<&String> = groups.values().collect();
    assert_eq!(groups.len(), 3, "{groups:?}");
    assert_eq!(ids.len(), 1, "{groups:?}");
}

#[test]
fn pooling_compares_the_typed_configuration_and_never_merges_an_unreadable_one() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("runs");
    let base = tmp.path().join("base");
    evolve(&base, "1", &[]).unwrap();
    evaluate(&base);
    // Copies of one scored run, each given its own seed (and the manifest its own edits).
    let copy = |name: &str, seed: u64, edit: &dyn Fn(&mut Value)| {
        let dir = root.join(name);
        copy_tree(&base, &dir);
        edit_manifest(&dir, |m| {
            m["seed"] = Value::from(seed);
            m["config"]["run"]["seed"] = Value::from(seed);
            edit(m);
        });
    };
    copy("plain", 1, &|_| {});
    // (b) Another task's options present (not even at their defaults), and a field left out
    // as if it had been added since: the same configuration, the same group.
    copy("extra-task", 2, &|m| {
        let c = &mut m["config"];
        c["options"]["ant"] = serde_json::json!({"healthy_reward": 4.0});
        c["options"]["walker2d"] = serde_json::json!({"healthy_z_range": [0.5, 3.0]});
        c["run"]
            .as_object_mut()
            .unwrap()
            .remove("single_stagnation");
    });
    // (c) A real option differs: another group.
    copy("other-split", 3, &|m| {
        m["config"]["run"]["split"] = Value::from("nonstrict");
    });
    // (d) A configuration this build cannot read (a valid manifest otherwise): left out, with
    // the reason, never merged into a group.
    copy("unreadable", 4, &|m| {
        m["config"]["options"]["cartpole"] = serde_json::json!({"pole_colour": "red"});
    });
    let (md, groups) = report(&root, &tmp.path().join("report"));
    assert_eq!(groups.len(), 3, "{groups:?}");
    assert!(!groups.contains_key("unreadable"), "{groups:?}");
    assert_eq!(groups["plain"], groups["extra-task"], "{groups:?}");
    assert_ne!(groups["plain"], groups["other-split"], "{groups:?}");
    assert!(
        md.contains("from 3 finished run(s) in 2 configuration group(s)"),
        "{md}"
    );
    let line = md
        .lines()
        .find(|l| l.contains("`unreadable`"))
        .unwrap_or_else(|| panic!("report.md does not name the unreadable run:\n{md}"));
    assert!(
        line.contains("cannot be read") && line.contains("pole_colour"),
        "{line}"
    );
}

#[test]
fn a_study_planned_and_run_by_the_old_binary_is_done_for_the_new_one() {
    let tmp = tempfile::tempdir().unwrap();
    let study = tmp.path().join("study");
    copy_tree(&fixture("study"), &study);
    let s = study.to_str().unwrap();
    let slot = study.join("run-0");
    let plan_before = read(study.join("study.json"));
    let manifest_before = read(slot.join("manifest.json"));
    // Planning the same study again keeps the old plan: the same runs in the normal form.
    let plan = |generations: &str| {
        generalist(&[
            "study",
            "plan",
            "cartpole",
            "--only",
            "sizes",
            "--flat",
            "--sizes",
            "4",
            "--runs",
            "1",
            "--generations",
            generations,
            "--out",
            s,
        ])
    };
    plan("8").unwrap();
    assert_eq!(read(study.join("study.json")), plan_before);
    let e = plan("9").unwrap_err();
    assert!(e.contains("another study plan"), "{e}");
    // Its run is the plan's, done and scored: `study status` says so, `study run` leaves it
    // as it is.
    let typed: runfmt::StudyPlan<experiment::ExperimentConfig> =
        runfmt::StudyPlan::read(&study).unwrap();
    let planned = &typed.runs[0];
    let state = experiment::study::run_state(
        &slot,
        &planned.evaluate,
        &planned.evaluate_bodies,
        &planned.config,
        &typed.bodies,
    );
    assert!(
        matches!(state, experiment::study::RunState::Done { .. }),
        "{state:?}"
    );
    generalist(&["study", "run", s, "--all", "--threads", "1", "-q"]).unwrap();
    assert_eq!(read(slot.join("manifest.json")), manifest_before);
    let (md, groups) = report(&study, &tmp.path().join("report"));
    assert!(
        md.contains("from 1 finished run(s) in 1 configuration group(s)"),
        "{md}"
    );
    assert_eq!(groups.len(), 1, "{groups:?}");
    // A slot holding a run of another configuration is refused, nothing changed.
    edit_manifest(&slot, |m| m["config"]["run"]["popsize"] = Value::from(9));
    let edited = read(slot.join("manifest.json"));
    let _ = generalist(&["study", "run", s, "--all", "--threads", "1", "-q"]);
    assert_eq!(read(slot.join("manifest.json")), edited);
    let state = experiment::study::run_state(
        &slot,
        &planned.evaluate,
        &planned.evaluate_bodies,
        &planned.config,
        &typed.bodies,
    );
    assert!(
        matches!(&state, experiment::study::RunState::Failed { message } if message.contains("another configuration")),
        "{state:?}"
    );
    let (md, groups) = report(&study, &tmp.path().join("report-2"));
    assert!(
        groups.is_empty() && md.contains("another configuration"),
        "{md}"
    );
}
