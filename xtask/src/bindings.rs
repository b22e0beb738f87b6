//! `cargo xtask bindings [--check]`: runs mujoco-sys's generator of its committed MuJoCo
//! bindings (`crates/mujoco-sys/src/bin/mujoco-sys-bindings.rs`, built with the crate's
//! `bindgen` feature), which regenerates them from the installed headers or, with `--check`,
//! compares. The generator finds libclang itself (as bindgen loads it) and exits with
//! [`NO_LIBCLANG`] without one: regenerating then installs `libclang-dev`, checking says so.
use anyhow::{bail, Context, Result};

use crate::{cargo, deps, root, run, target_dir};

/// The generator's exit status when it finds no libclang (its `NO_LIBCLANG`).
const NO_LIBCLANG: i32 = 3;

/// `cargo xtask bindings`.
#[derive(Debug, clap::Args)]
pub struct BindingsArgs {
    /// Compare instead of writing: regenerate into the build directory and fail, with a summary
    /// of the difference, if the committed file differs. Installs nothing.
    #[arg(long)]
    check: bool,
}

pub fn main(a: BindingsArgs) -> Result<()> {
    if a.check {
        if !check()? {
            bail!("cannot check the committed MuJoCo bindings here: no libclang (above)");
        }
        return Ok(());
    }
    deps::ensure_packages(&["libmujoco-dev"], "MuJoCo 2.2.2's headers are")?;
    if !generator(&[])? {
        eprintln!("note: bindgen needs libclang: installing libclang-dev");
        deps::ensure_packages(&["libclang-dev"], "libclang (bindgen's C parser) is")?;
        if !generator(&[])? {
            bail!(
                "no libclang even after installing libclang-dev: set LIBCLANG_PATH to the \
                 directory holding libclang.so"
            );
        }
    }
    // The layout tests bindgen wrote are compile-time assertions: compile what was written.
    run(cargo().args(["check", "--quiet", "-p", "mujoco-sys"]))
        .context("the regenerated bindings do not compile")
}

/// Regenerate the bindings into the build directory and compare them with the committed file:
/// `Ok(false)` when there is no libclang to do it with (the generator said so).
///
/// # Errors
/// A generator that does not build or fails, or a difference (with its summary).
pub fn check() -> Result<bool> {
    let out = target_dir().join("mujoco-sys-bindings.rs");
    generator(&["--check".as_ref(), "--out".as_ref(), out.as_os_str()])
}

/// The generator, for `cargo test` and `cargo run`.
const GENERATOR: [&str; 7] = [
    "--quiet",
    "-p",
    "mujoco-sys",
    "--features",
    "bindgen",
    "--bin",
    "mujoco-sys-bindings",
];

/// The generator's own unit tests (they need no libclang).
pub fn test_generator() -> Result<()> {
    run(cargo().arg("test").args(GENERATOR))
}

/// Run the generator with `args`: `Ok(true)` when it succeeded, `Ok(false)` when it found no
/// libclang.
fn generator(args: &[&std::ffi::OsStr]) -> Result<bool> {
    let mut cmd = cargo();
    cmd.arg("run").args(GENERATOR).arg("--").args(args);
    let status = cmd
        .current_dir(root())
        .status()
        .with_context(|| format!("cannot start {cmd:?}"))?;
    match status.code() {
        Some(0) => Ok(true),
        Some(NO_LIBCLANG) => Ok(false),
        _ => bail!("{cmd:?} failed ({status}): its error is above"),
    }
}
