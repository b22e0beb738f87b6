//! `cargo xtask bindings [--check]`: runs mujoco-sys's generator of its committed MuJoCo
//! bindings (`mujoco-sys-bindings`, behind the crate's `bindgen` feature), which writes them from
//! the installed headers to a file. libclang is looked for first on the file system
//! (`testbed::bindings::find_libclang`), so that without one nothing builds bindgen:
//! regenerating then installs `libclang-dev`, checking says what to install and fails.
use std::fs;
use std::path::Path;

use anyhow::{anyhow, Context, Result};
use testbed::bindings::{self as tb, COMMITTED, GENERATOR, INSTALL_LIBCLANG};

use crate::{cargo, deps, root, run, target_dir};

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
        return check();
    }
    deps::ensure_packages(&["libmujoco-dev"], "MuJoCo 2.2.2's headers are")?;
    if let Err(why) = tb::find_libclang() {
        eprintln!("note: {why}: bindgen needs it, installing libclang-dev");
        deps::ensure_packages(&["libclang-dev"], "libclang (bindgen's C parser) is")?;
        tb::find_libclang().map_err(|why| {
            anyhow!("{why}, even after installing libclang-dev: set LIBCLANG_PATH to the directory holding libclang.so")
        })?;
    }
    let path = root().join(COMMITTED);
    let old = fs::read_to_string(&path).unwrap_or_default();
    generate(&path)?;
    let new = read(&path)?;
    match tb::difference(&old, &new) {
        None => eprintln!("== {COMMITTED}: unchanged"),
        Some(_) if old.is_empty() => eprintln!("== {COMMITTED}: written; commit it"),
        Some(s) => eprintln!(
            "== {COMMITTED}: rewritten ({s}); review with `git diff {COMMITTED}` and commit it"
        ),
    }
    // The layout tests bindgen wrote are compile-time assertions: compile what was written.
    run(cargo().args(["check", "--quiet", "-p", "mujoco-sys"]))
        .context("the regenerated bindings do not compile")
}

/// Regenerate the bindings into the build directory and fail if the committed file differs.
///
/// # Errors
/// No libclang (saying what to install; nothing is built), a generator that does not build or
/// fails, or a difference (with its summary).
pub fn check() -> Result<()> {
    tb::find_libclang().map_err(|why| {
        anyhow!("cannot check the committed MuJoCo bindings here: {why}; {INSTALL_LIBCLANG}")
    })?;
    let fresh = target_dir().join("mujoco-sys-bindings.rs");
    generate(&fresh)?;
    tb::compare(&read(&root().join(COMMITTED))?, &read(&fresh)?, &fresh).map_err(|e| anyhow!(e))?;
    eprintln!("== {COMMITTED} matches the bindings bindgen generates from the installed headers");
    Ok(())
}

/// Run the generator, writing the bindings to `out`.
fn generate(out: &Path) -> Result<()> {
    run(cargo()
        .args(["run", "--quiet"])
        .args(GENERATOR)
        .args(["--", "--out"])
        .arg(out))
}

fn read(path: &Path) -> Result<String> {
    fs::read_to_string(path).with_context(|| format!("read {}", path.display()))
}
