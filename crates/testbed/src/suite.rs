//! The steps of `cargo xtask test` as data: which steps run, in which order, with which cargo
//! arguments, for the options given. xtask carries them out (it installs, builds the wheel,
//! starts the cluster); `tests/suite.rs` checks the plan and that every ignored test of the
//! workspace is reached by a step.

use std::path::PathBuf;

use crate::bindings::{GENERATOR, INSTALL_LIBCLANG};

/// The test targets holding tests `#[ignore]`d for their run time only (their reason says
/// `cargo xtask test --slow`); the slow lane runs their ignored tests. The Slurm tests are
/// ignored too but need a cluster: they have their own step.
pub const SLOW_TESTS: &[&str] = &["simulated_tasks", "committed_studies"];

/// The test target of the cluster tests (`crates/cli/tests/slurm.rs`), run on a single-node
/// Slurm started for them.
pub const CLUSTER_TEST: &str = "slurm";

/// The options of `cargo xtask test`, and what the plan depends on of the machine.
#[derive(Debug, Clone)]
pub struct Options {
    /// Also the slow lane (after the rest, before the cluster tests).
    pub slow: bool,
    /// Leave out the Python package's suite.
    pub no_python: bool,
    /// Leave out the cluster tests.
    pub no_cluster: bool,
    /// Extra arguments for the main `cargo test`.
    pub cargo_test_args: Vec<String>,
    /// Where libclang is ([`crate::bindings::find_libclang`]), or why it is not found: the
    /// bindings are checked only where it is (skipped, saying why, where not; default: not
    /// looked for).
    pub libclang: Result<PathBuf, String>,
    /// Clippy's driver ([`find_clippy_driver`]): when found, clippy lints the workspace's
    /// crates while the test build compiles them ([`lint_env`]), so the workspace is compiled
    /// once, not once for clippy and again for the tests; when not, a separate `cargo clippy`.
    pub clippy_driver: Option<PathBuf>,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            slow: false,
            no_python: false,
            no_cluster: false,
            cargo_test_args: Vec::new(),
            libclang: Err("not looked for".to_string()),
            clippy_driver: None,
        }
    }
}

/// What a step does.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Action {
    /// Install the missing system packages and fetch the Box2D 2.3 archive.
    Deps,
    /// Run `cargo` with these arguments and environment variables.
    Cargo {
        /// The arguments.
        args: Vec<String>,
        /// The environment variables set for it.
        env: Vec<(&'static str, &'static str)>,
    },
    /// Run a program cargo built: its path under the target directory.
    Built(&'static [&'static str]),
    /// `cargo xtask bindings --check`: the bindings' generator run into the target directory,
    /// and what it wrote compared with the committed file (only where libclang is found).
    Bindings,
    /// The Python package: a wheel built into a venv, then pytest.
    Python,
    /// `cargo xtask wheel --check`: the release wheel repaired by auditwheel, installed into a
    /// fresh venv, checked to load no library from outside it but glibc's (and the unrepaired
    /// wheel checked to fail that), then the Python suite on it (in the slow lane).
    Wheel,
    /// Run `cargo` with these arguments on a single-node Slurm started for it (`SLURM_CONF`
    /// set), and stop the cluster afterwards whatever they return.
    OnCluster(Vec<String>),
    /// Nothing: the step is left out, for this reason (an option).
    LeftOut(&'static str),
    /// Nothing: the step cannot run on this machine, for this reason and with what to install
    /// (announced as SKIPPED).
    Skipped(String),
}

/// One step: its name (announced and timed) and what it does, in order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Step {
    /// What `cargo xtask test` announces.
    pub name: &'static str,
    /// What it runs, one after the other.
    pub actions: Vec<Action>,
}

/// The environment under which every cargo command of the suite compiles the workspace's own
/// crates through clippy's driver with `-D warnings` (what `cargo clippy -- -D warnings` sets
/// for its check build): lint errors fail the build that compiles them, and every later
/// command (the tests, the example, the Python wheel's cargo, the cluster tests) finds the
/// crates built under the same settings. Dependencies are compiled by rustc, once.
pub fn lint_env(driver: &std::path::Path) -> [(&'static str, std::ffi::OsString); 2] {
    [
        ("RUSTC_WORKSPACE_WRAPPER", driver.as_os_str().to_owned()),
        (
            "CLIPPY_ARGS",
            "-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__".into(),
        ),
    ]
}

/// Clippy's driver of the toolchain cargo runs: `rustup which clippy-driver`, else a
/// `clippy-driver` on `PATH`; `None` when neither is there (no clippy component).
pub fn find_clippy_driver() -> Option<PathBuf> {
    let rustup = std::process::Command::new("rustup")
        .args(["which", "clippy-driver"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()));
    rustup.filter(|p| p.is_file()).or_else(|| {
        std::env::split_paths(&std::env::var_os("PATH")?)
            .map(|d| d.join("clippy-driver"))
            .find(|p| p.is_file())
    })
}

fn strings(a: &[&str]) -> Vec<String> {
    a.iter().map(|s| s.to_string()).collect()
}

fn cargo(args: &[&str], env: &[(&'static str, &'static str)]) -> Action {
    Action::Cargo {
        args: strings(args),
        env: env.to_vec(),
    }
}

/// The steps of `cargo xtask test` with options `o`.
pub fn plan(o: &Options) -> Vec<Step> {
    // The archive is fetched by the first step: the pybox2d backend's tests must not skip.
    let pybox2d = [("GENERALIST_REQUIRE_PYBOX2D", "1")];
    let step = |name, actions| Step { name, actions };
    let mut main_test = strings(&["test", "--workspace"]);
    main_test.extend(o.cargo_test_args.iter().cloned());
    let mut steps = vec![
        step(
            "the system packages and the Box2D 2.3 archive",
            vec![Action::Deps],
        ),
        step(
            "cargo fmt --check",
            vec![cargo(&["fmt", "--all", "--check"], &[])],
        ),
        // libclang is off the default install list (~500 MB): checked where it is installed,
        // and where it is not, nothing builds bindgen (the generator) to learn so.
        step(
            "the committed MuJoCo bindings against the headers (bindings --check)",
            match &o.libclang {
                Ok(_) => {
                    let mut test = strings(&["test", "--quiet"]);
                    test.extend(strings(&GENERATOR));
                    vec![
                        Action::Cargo {
                            args: test,
                            env: vec![],
                        },
                        Action::Bindings,
                    ]
                }
                Err(why) => vec![Action::Skipped(format!(
                    "{why}; {INSTALL_LIBCLANG}; or run `cargo xtask bindings --check` where it is \
                     installed"
                ))],
            },
        ),
        step(
            "cargo clippy -D warnings",
            vec![match o.clippy_driver {
                // Under `lint_env`: every target clippy would check, compiled for the tests.
                Some(_) => cargo(&["test", "--workspace", "--all-targets", "--no-run"], &[]),
                None => cargo(
                    &[
                        "clippy",
                        "--workspace",
                        "--all-targets",
                        "--",
                        "-D",
                        "warnings",
                    ],
                    &[],
                ),
            }],
        ),
        step(
            "cargo test",
            vec![Action::Cargo {
                args: main_test,
                env: pybox2d.to_vec(),
            }],
        ),
        // Built with the workspace's features, as `cargo test --workspace` built it (nothing
        // is compiled again); `cargo run -p experiment` would resolve other features and
        // rebuild half the workspace for it.
        step(
            "the library example, run",
            vec![
                cargo(
                    &[
                        "build",
                        "--quiet",
                        "--workspace",
                        "--example",
                        "own_learning_set",
                    ],
                    &[],
                ),
                Action::Built(&["debug", "examples", "own_learning_set"]),
            ],
        ),
    ];
    steps.push(match o.no_python {
        true => step(
            "the Python package's suite",
            vec![Action::LeftOut("--no-python")],
        ),
        false => step(
            "the Python package: wheel, venv, pytest",
            vec![Action::Python],
        ),
    });
    if o.slow {
        let mut args = strings(&["test", "--release", "--workspace"]);
        for t in SLOW_TESTS {
            args.extend(strings(&["--test", t]));
        }
        args.extend(strings(&["--", "--ignored"]));
        steps.push(step(
            "the slow lane: tests ignored for their run time, in release",
            vec![Action::Cargo {
                args,
                env: pybox2d.to_vec(),
            }],
        ));
    }
    if o.slow && !o.no_python {
        steps.push(step(
            "the wheel: repaired, in a fresh venv, no system library, the Python suite",
            vec![Action::Wheel],
        ));
    }
    steps.push(match o.no_cluster {
        true => step("the cluster tests", vec![Action::LeftOut("--no-cluster")]),
        // --workspace: the features of the suite above, so nothing is built again.
        false => step(
            "the cluster tests, on a single-node Slurm (cargo xtask slurm up)",
            vec![Action::OnCluster(strings(&[
                "test",
                "--workspace",
                "--test",
                CLUSTER_TEST,
                "--",
                "--ignored",
                "--test-threads=1",
            ]))],
        ),
    });
    steps
}
