//! The plan of `cargo xtask test`: its steps for each option, and every ignored test of the
//! workspace reached by one of them.
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use testbed::suite::{plan, Action, Options, Step, CLUSTER_TEST, SLOW_TESTS};

fn names(steps: &[Step]) -> Vec<&'static str> {
    steps.iter().map(|s| s.name).collect()
}

/// The cargo arguments of the step called `name`, its first cargo action's.
fn cargo_args<'a>(
    steps: &'a [Step],
    name: &str,
) -> (&'a [String], &'a [(&'static str, &'static str)]) {
    let step = steps.iter().find(|s| s.name == name).unwrap();
    match &step.actions[0] {
        Action::Cargo { args, env } => (args, env),
        other => panic!("{name}: {other:?}"),
    }
}

#[test]
fn the_default_suite_runs_everything_but_the_slow_lane_in_order() {
    let o = Options {
        cargo_test_args: vec!["-q".into()],
        libclang: Ok("/usr/lib/llvm-14/lib/libclang.so".into()),
        ..Default::default()
    };
    let steps = plan(&o);
    assert_eq!(
        names(&steps),
        [
            "the system packages and the Box2D 2.3 archive",
            "cargo fmt --check",
            "the committed MuJoCo bindings against the headers (bindings --check)",
            "cargo clippy -D warnings",
            "cargo test",
            "the library example, run",
            "the Python package: wheel, venv, pytest",
            "the cluster tests, on a single-node Slurm (cargo xtask slurm up)",
        ]
    );
    assert_eq!(steps[0].actions, [Action::Deps]);
    // With libclang: the generator's own tests, then the check.
    let (args, env) = cargo_args(&steps, steps[2].name);
    assert_eq!(
        args.join(" "),
        "test --quiet -p mujoco-sys --features bindgen --bin mujoco-sys-bindings"
    );
    assert!(env.is_empty());
    assert_eq!(steps[2].actions[1..], [Action::Bindings]);
    let (args, env) = cargo_args(&steps, "cargo clippy -D warnings");
    assert_eq!(
        args.join(" "),
        "clippy --workspace --all-targets -- -D warnings"
    );
    assert!(env.is_empty());
    // With clippy's driver the lint step is the test build itself (under `lint_env`).
    let linted = plan(&Options {
        clippy_driver: Some("/toolchain/bin/clippy-driver".into()),
        ..o.clone()
    });
    assert_eq!(names(&linted), names(&steps));
    let (args, _) = cargo_args(&linted, "cargo clippy -D warnings");
    assert_eq!(args.join(" "), "test --workspace --all-targets --no-run");
    let env = testbed::suite::lint_env(Path::new("/toolchain/bin/clippy-driver"));
    assert_eq!(env[0].0, "RUSTC_WORKSPACE_WRAPPER");
    assert_eq!(env[0].1, "/toolchain/bin/clippy-driver");
    assert!(env[1].1.to_string_lossy().contains("warnings"));
    // The extra arguments go to the main `cargo test`, which needs the pybox2d backend.
    let (args, env) = cargo_args(&steps, "cargo test");
    assert_eq!(args.join(" "), "test --workspace -q");
    assert_eq!(env, [("GENERALIST_REQUIRE_PYBOX2D", "1")]);
    // The example: built with the workspace's features, then run.
    assert_eq!(steps[5].actions.len(), 2);
    assert_eq!(
        steps[5].actions[1],
        Action::Built(&["debug", "examples", "own_learning_set"])
    );
    assert_eq!(steps[6].actions, [Action::Python]);
    let Action::OnCluster(args) = &steps[7].actions[0] else {
        panic!("{:?}", steps[7]);
    };
    assert_eq!(
        args.join(" "),
        format!("test --workspace --test {CLUSTER_TEST} -- --ignored --test-threads=1")
    );
}

#[test]
fn the_options_leave_out_python_and_the_cluster_and_add_the_slow_lane_before_it() {
    let steps = plan(&Options {
        slow: true,
        no_python: true,
        ..Default::default()
    });
    let n = steps.len();
    assert_eq!(steps[n - 3].name, "the Python package's suite");
    assert_eq!(steps[n - 3].actions, [Action::LeftOut("--no-python")]);
    let (args, env) = cargo_args(
        &steps,
        "the slow lane: tests ignored for their run time, in release",
    );
    let mut expected = vec!["test", "--release", "--workspace"];
    for t in SLOW_TESTS {
        expected.extend(["--test", t]);
    }
    expected.extend(["--", "--ignored"]);
    assert_eq!(args, expected);
    assert_eq!(env, [("GENERALIST_REQUIRE_PYBOX2D", "1")]);
    assert!(matches!(steps[n - 1].actions[0], Action::OnCluster(_)));
    // With Python: the wheel's lane after the slow lane, before the cluster tests.
    let steps = plan(&Options {
        slow: true,
        ..Default::default()
    });
    let n = steps.len();
    assert_eq!(
        steps[n - 3].name,
        "the slow lane: tests ignored for their run time, in release"
    );
    assert_eq!(steps[n - 2].actions, [Action::Wheel]);
    assert!(!names(&plan(&Options::default()))
        .iter()
        .any(|n| n.contains("wheel: repaired")));
    let steps = plan(&Options {
        no_cluster: true,
        ..Default::default()
    });
    let last = steps.last().unwrap();
    assert_eq!(last.name, "the cluster tests");
    assert_eq!(last.actions, [Action::LeftOut("--no-cluster")]);
    assert!(!names(&steps).iter().any(|n| n.contains("slow lane")));
}

/// Without libclang the bindings step is skipped, saying why and what to install, and no step
/// builds bindgen (the generator, behind mujoco-sys's `bindgen` feature) to learn so.
#[test]
fn without_libclang_the_bindings_are_skipped_saying_why_and_nothing_builds_bindgen() {
    let why = "libclang is not installed where LIBCLANG_PATH=/t/empty points (…)";
    for slow in [false, true] {
        let steps = plan(&Options {
            slow,
            libclang: Err(why.into()),
            ..Default::default()
        });
        let step = steps.iter().find(|s| s.name.contains("bindings")).unwrap();
        let [Action::Skipped(reason)] = &step.actions[..] else {
            panic!("{step:?}");
        };
        assert!(reason.starts_with(why), "{reason}");
        assert!(reason.contains("apt-get install libclang-dev"), "{reason}");
        for a in steps.iter().flat_map(|s| &s.actions) {
            let args = match a {
                Action::Cargo { args, .. } | Action::OnCluster(args) => args,
                Action::Bindings => panic!("the check runs without libclang"),
                _ => continue,
            };
            assert!(!args.iter().any(|a| a.contains("bindgen")), "{args:?}");
        }
    }
    // Options::default has not looked: it does not claim libclang.
    assert!(plan(&Options::default())
        .iter()
        .all(|s| !s.actions.contains(&Action::Bindings)));
}

/// Every `.rs` file under `dir`, recursively (no `target/`).
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() && p.file_name().is_some_and(|n| n != "target") {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Every ignored test says why, and a step reaches each one: one ignored for its run time has a
/// reason naming `cargo xtask test --slow` and sits in one of [`SLOW_TESTS`] (each of which has
/// one); the others need Slurm, and sit in the cluster step's [`CLUSTER_TEST`] targets or
/// say in their reason how to run them (`cargo test …`).
#[test]
fn the_steps_reach_every_ignored_test() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut files = Vec::new();
    for dir in ["crates", "tests"] {
        rust_files(&root.join(dir), &mut files);
    }
    assert!(
        files.len() > 50,
        "{} files under {}",
        files.len(),
        root.display()
    );
    let mut slow_targets = BTreeSet::new();
    let mut cluster_targets = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let target = f.file_stem().unwrap().to_str().unwrap();
        let in_tests = f.parent().and_then(Path::file_name) == Some("tests".as_ref());
        for line in text.lines().map(str::trim) {
            if !line.starts_with("#[ignore") {
                continue;
            }
            let Some(reason) = line.strip_prefix("#[ignore = \"") else {
                panic!("{}: an ignore without a reason: {line}", f.display());
            };
            if reason.contains("cargo xtask test --slow") {
                assert!(
                    in_tests,
                    "{}: a slow test outside an integration-test target",
                    f.display()
                );
                assert!(
                    SLOW_TESTS.contains(&target),
                    "{}: not in SLOW_TESTS",
                    f.display()
                );
                slow_targets.insert(target.to_string());
            } else {
                assert!(reason.contains("Slurm"), "{}: {line}", f.display());
                if in_tests && target == CLUSTER_TEST {
                    cluster_targets += 1;
                } else {
                    assert!(
                        reason.contains("cargo test"),
                        "{}: how to run it? {line}",
                        f.display()
                    );
                }
            }
        }
    }
    let listed: BTreeSet<String> = SLOW_TESTS.iter().map(|s| s.to_string()).collect();
    assert_eq!(slow_targets, listed);
    assert!(cluster_targets > 0, "no test for the cluster step");
}
