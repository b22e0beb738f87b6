//! `cargo xtask`: the project's automation — install what is missing, test, run experiments
//! and studies through the `generalist` binary, rebuild reports, benchmark, start a
//! single-node Slurm for the cluster tests, and regenerate or check the committed MuJoCo
//! bindings.
//!
//! It links no simulator (it must build before the system packages are installed): it shells
//! out to cargo and to the `generalist` binary with typed values, and reads run files through
//! `runfmt`. The suite's plan, the test cluster, the bench tables and the bindings' comparison
//! are the `testbed` crate's; the bindings' generator is mujoco-sys's (`mujoco-sys-bindings`).
#![forbid(unsafe_code)]

mod bench;
mod bindings;
mod deps;
mod experiment;
mod python;
mod python_bench;
mod slurm;
mod study;
mod wheel;

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use testbed::steps::Steps;
use testbed::suite::{self, Action};

/// The project's automation.
#[derive(Debug, Parser)]
#[command(name = "cargo xtask", bin_name = "cargo xtask")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Install missing system packages, then fmt check, the committed MuJoCo bindings against
    /// the headers (where libclang is installed; skipped, saying so and building nothing, where
    /// not), clippy -D warnings, every test, the library example, the Python suite, then the
    /// cluster tests on a single-node Slurm started for them (`testbed::suite::plan`).
    Test {
        /// Leave out the cluster tests (they need root, and install Slurm when missing).
        #[arg(long)]
        no_cluster: bool,
        /// Also run the slow lane: the tests ignored for their run time (in release), then
        /// (unless --no-python) `cargo xtask wheel --check` (the repaired release wheel in a
        /// fresh venv), after the rest of the suite and before the cluster tests.
        #[arg(long)]
        slow: bool,
        /// Leave out the Python package's suite (a wheel built into a venv under target/).
        #[arg(long)]
        no_python: bool,
        /// Extra arguments for `cargo test` (after `--`).
        #[arg(last = true)]
        args: Vec<String>,
    },
    /// Install missing system packages (and fetch the Box2D 2.3 sources) only.
    Deps,
    /// Regenerate mujoco-sys's committed MuJoCo bindings (crates/mujoco-sys/src/bindings.rs)
    /// from the installed headers with bindgen, installing libclang-dev when missing; with
    /// `--check`, fail if the committed file differs.
    Bindings(bindings::BindingsArgs),
    /// A single-node Slurm cluster on localhost for the cluster tests (in target/slurm-cluster).
    Slurm {
        #[command(subcommand)]
        cmd: slurm::SlurmCmd,
    },
    /// Evolve R runs of one configuration, score each on default/local/global, print a table.
    Experiment(experiment::ExperimentArgs),
    /// The paper's whole study of a task (plan, run every run, report), resumable.
    Study(study::StudyArgs),
    /// Rebuild the report of a study or a directory of runs from existing runs.
    Report(study::ReportArgs),
    /// The release wheel of the Python package with MuJoCo 2.2.2 and Box2D inside it
    /// (maturin, then `auditwheel repair`): a manylinux wheel that installs without Rust or apt.
    /// With `--check`, also install it into a fresh venv, check that it loads no library from
    /// outside it but glibc's, and run the Python suite against it.
    Wheel(wheel::WheelArgs),
    /// Criterion benches: every task's step cost beside its raw simulator loop.
    Bench {
        /// Shorter measurements.
        #[arg(long)]
        quick: bool,
        /// Also time the Python reference stack in the same run (needs
        /// `pip install gymnasium mujoco box2d pygame imageio`).
        #[arg(long)]
        python: bool,
        /// Instead: a Walker2d study's env steps per second with every core busy, against one
        /// run on one thread and on all threads, in one run.
        #[arg(long)]
        study: bool,
        /// Instead: whole runs (Biped, Walker2d, Ant at the `BENCHMARKS.md` settings) on every
        /// core, each against its simulator's raw step measured in the same session.
        #[arg(long)]
        runs: bool,
        /// Instead: the Python package against Gymnasium's own envs in one process (one env,
        /// 16-body vector envs, whole-population evaluation, the Evaluator's Python overhead),
        /// on a release wheel in the venv under target/ (`crates/python/benches/bench_python.py`).
        #[arg(long)]
        python_package: bool,
        /// Instead: `make_vec` against EnvPool's vector envs, MuJoCo's raw step timed first, in
        /// a venv of its own under target/ (`crates/python/benches/bench_envpool.py`).
        #[arg(long)]
        envpool: bool,
    },
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn real_main() -> Result<()> {
    match Cli::parse().command {
        Cmd::Test {
            no_cluster,
            slow,
            no_python,
            args,
        } => test(&suite::Options {
            slow,
            no_python,
            no_cluster,
            cargo_test_args: args,
            libclang: testbed::bindings::find_libclang(),
            clippy_driver: suite::find_clippy_driver(),
        }),
        Cmd::Deps => deps::ensure(),
        Cmd::Bindings(a) => bindings::main(a),
        Cmd::Slurm { cmd } => slurm::main(cmd),
        Cmd::Experiment(a) => experiment::main(a),
        Cmd::Study(a) => study::main(a),
        Cmd::Report(a) => study::report_cmd(a),
        Cmd::Wheel(a) => wheel::main(a),
        Cmd::Bench { study: true, .. } => bench::study_throughput(),
        Cmd::Bench { runs: true, .. } => bench::whole_runs(),
        Cmd::Bench {
            python_package,
            envpool,
            quick,
            ..
        } if python_package || envpool => python_bench::main(quick, envpool),
        Cmd::Bench { quick, python, .. } => bench::steps(quick, python),
    }
}

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// `p` made absolute against the directory the user ran the command in (commands run in
/// the workspace root).
pub fn abs(p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir()
            .map(|d| d.join(p))
            .unwrap_or_else(|_| p.to_path_buf())
    }
}

/// Run a command in the workspace root, failing with its name if it fails.
pub fn run(cmd: &mut Command) -> Result<()> {
    let shown = format!("{cmd:?}");
    let status = cmd
        .current_dir(root())
        .status()
        .with_context(|| format!("cannot start {shown}"))?;
    if !status.success() {
        bail!("{shown} failed ({status})");
    }
    Ok(())
}

/// `cargo` as invoked by the user (the one running this xtask).
pub fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

/// Build the release `generalist` binary, whole (with rendering: the study report's
/// gallery), and return its path.
pub fn binary() -> Result<PathBuf> {
    build_binary(true)
}

/// Build the release `generalist` binary without the `render` feature (no render crate, no
/// EGL: the experiment path draws nothing) and return its path. It is the same path as
/// [`binary`]'s: the last build wins.
pub fn binary_without_render() -> Result<PathBuf> {
    build_binary(false)
}

fn build_binary(render: bool) -> Result<PathBuf> {
    deps::ensure()?;
    let mut cmd = cargo();
    cmd.args([
        "build",
        "--release",
        "--quiet",
        "-p",
        "generalist-cli",
        "--bin",
        "generalist",
    ]);
    if !render {
        cmd.arg("--no-default-features");
    }
    run(&mut cmd)?;
    Ok(target_dir().join("release").join("generalist"))
}

/// Cargo's target directory (`CARGO_TARGET_DIR` or `target/` in the workspace root).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(|d| abs(Path::new(&d)))
        .unwrap_or_else(|| root().join("target"))
}

fn test(o: &suite::Options) -> Result<()> {
    if let Some(driver) = &o.clippy_driver {
        // Inherited by every command the suite runs (cargo, maturin's cargo): one build.
        for (k, v) in suite::lint_env(driver) {
            std::env::set_var(k, v);
        }
    }
    let mut steps = Steps::new();
    let result = test_steps(&mut steps, o);
    eprintln!("{}", steps.summary());
    result
}

/// Carry out the steps of [`suite::plan`].
fn test_steps(steps: &mut Steps, o: &suite::Options) -> Result<()> {
    for step in suite::plan(o) {
        if let [Action::LeftOut(why)] = step.actions[..] {
            eprintln!("== {}: left out ({why})", step.name);
            continue;
        }
        steps.next(step.name);
        for action in step.actions {
            match action {
                Action::Deps => deps::ensure()?,
                Action::Cargo { args, env } => run(cargo().args(args).envs(env))?,
                Action::Built(path) => run(&mut Command::new(
                    target_dir().join(path.iter().collect::<PathBuf>()),
                ))?,
                Action::Bindings => bindings::check()?,
                Action::Skipped(why) => eprintln!("== SKIPPED: {why}"),
                Action::Python => python::test_suite()?,
                Action::Wheel => wheel::check_lane()?,
                Action::OnCluster(args) => {
                    slurm::with_cluster(|conf| run(cargo().args(args).env("SLURM_CONF", conf)))?
                }
                Action::LeftOut(_) => {}
            }
        }
    }
    Ok(())
}
