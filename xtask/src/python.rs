//! The Python package in a virtual environment under `target/`: created when missing, the
//! test oracles installed from PyPI, the wheel built by maturin and installed, the pytest
//! suite run against the workspace's `generalist` binary.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};

use crate::{root, run};

/// What the suite needs besides the package: the build tool, the test runner, the tables, and
/// the oracles — Gymnasium's own envs (MuJoCo 2.3.3, the version the Rust tests' fixtures
/// came from; the Box2D 2.3.10 wheel, pybox2d's core) — tqdm for the progress bar test, and
/// the type checkers of `tests/test_types.py` (mypy with its stubtest; basedpyright, which
/// brings its own Node.js as a wheel, nothing downloaded at run time).
pub(crate) const TEST_DEPS: &[&str] = &[
    "maturin>=1.5,<2",
    "patchelf",
    "pytest>=7",
    "numpy",
    "pandas",
    "gymnasium>=1.0,<2",
    "box2d==2.3.10",
    "pygame",
    "mujoco==2.3.3",
    "imageio",
    "tqdm",
    "mypy>=1.11",
    "basedpyright>=1.20",
];

/// The virtual environment `target/<name>` (the suite's: `python-venv`), made when missing,
/// with `deps` (the suite's: [`TEST_DEPS`]) installed.
///
/// # Errors
/// No `python3` on `PATH`, or an install that fails.
pub fn venv(name: &str, deps: &[&str]) -> Result<PathBuf> {
    let dir = root().join("target").join(name);
    make_venv(&dir, false)?;
    eprintln!("== pip install {}", deps.join(" "));
    pip(&dir, deps)?;
    Ok(dir)
}

/// A venv at `dir`: made when missing, or, with `fresh`, always anew (no system site
/// packages either way).
///
/// # Errors
/// No `python3` with the venv module, or a directory that cannot be removed.
pub fn make_venv(dir: &Path, fresh: bool) -> Result<()> {
    if fresh && dir.exists() {
        std::fs::remove_dir_all(dir).with_context(|| format!("cannot remove {}", dir.display()))?;
    }
    if !dir.join("bin").join("python").is_file() {
        eprintln!("== python3 -m venv {}", dir.display());
        run(Command::new("python3").arg("-m").arg("venv").arg(dir))
            .context("needs python3 with the venv module (Debian: apt-get install python3-venv)")?;
    }
    Ok(())
}

/// `pip install` into `venv` (quietly).
fn pip_install(venv: &Path) -> Command {
    let mut cmd = Command::new(venv.join("bin").join("python"));
    cmd.args([
        "-m",
        "pip",
        "install",
        "--quiet",
        "--disable-pip-version-check",
    ]);
    cmd
}

/// Install `pkgs` into `venv`.
///
/// # Errors
/// The install fails.
pub(crate) fn pip(venv: &Path, pkgs: &[&str]) -> Result<()> {
    run(pip_install(venv).args(pkgs)).with_context(|| {
        format!(
            "pip could not install {} into {}",
            pkgs.join(" "),
            venv.display()
        )
    })
}

/// Install `wheel` into `venv` in place of any other `generalist` (its dependencies are there).
///
/// # Errors
/// The install fails.
pub(crate) fn pip_wheel(venv: &Path, wheel: &Path) -> Result<()> {
    run(pip_install(venv)
        .args(["--force-reinstall", "--no-deps"])
        .arg(wheel))
    .with_context(|| format!("pip could not install {}", wheel.display()))
}

/// Build the wheel of `crates/python` with cargo profile `profile` into `target/wheels` and
/// install it into `venv`; returns the wheel.
///
/// # Errors
/// A failed build or install.
pub fn install_wheel(venv: &Path, profile: &str) -> Result<PathBuf> {
    let out = root().join("target").join("wheels");
    if out.is_dir() {
        for e in std::fs::read_dir(&out)? {
            let p = e?.path();
            if p.extension().is_some_and(|x| x == "whl") {
                std::fs::remove_file(&p)
                    .with_context(|| format!("cannot remove {}", p.display()))?;
            }
        }
    }
    eprintln!("== maturin build --profile {profile}");
    run(Command::new(venv.join("bin").join("maturin"))
        .args([
            "build",
            "--quiet",
            "--profile",
            profile,
            "--features",
            "workspace-features",
        ])
        .arg("-m")
        .arg(root().join("crates").join("python").join("Cargo.toml"))
        .arg("--out")
        .arg(&out)
        .arg("--interpreter")
        .arg(venv.join("bin").join("python"))
        .env("VIRTUAL_ENV", venv)
        .env("PATH", path_with(&venv.join("bin"))))?;
    let wheel = std::fs::read_dir(&out)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|x| x == "whl"))
        .with_context(|| format!("maturin wrote no wheel into {}", out.display()))?;
    pip_wheel(venv, &wheel)?;
    Ok(wheel)
}

/// `PATH` with `dir` first.
pub(crate) fn path_with(dir: &Path) -> std::ffi::OsString {
    let mut paths = vec![dir.to_path_buf()];
    if let Some(p) = std::env::var_os("PATH") {
        paths.extend(std::env::split_paths(&p));
    }
    std::env::join_paths(paths).unwrap_or_default()
}

/// The pytest suite of `crates/python/tests` on a freshly built and installed wheel, against
/// the workspace's debug `generalist` binary (`generalist rollout` is one oracle).
///
/// # Errors
/// A failed set-up or a failing test.
pub fn test_suite() -> Result<()> {
    let venv = venv("python-venv", TEST_DEPS)?;
    install_wheel(&venv, "dev")?;
    // The binary `cargo test --workspace` builds, with the workspace's features (`cargo build
    // -p generalist-cli` would resolve others and build the CLI's crates a second time).
    run(crate::cargo().args(["test", "--quiet", "--workspace", "--no-run"]))?;
    let bin = crate::target_dir().join("debug").join("generalist");
    if !bin.is_file() {
        bail!("no {} after cargo test --workspace --no-run", bin.display());
    }
    eprintln!("== pytest crates/python/tests");
    run(Command::new(venv.join("bin").join("python"))
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root().join("crates").join("python").join("tests"))
        .env("GENERALIST_BIN", &bin))
}
