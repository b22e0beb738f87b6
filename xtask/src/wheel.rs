//! `cargo xtask wheel`: the release wheel of `crates/python` that installs without Rust or apt.
//! maturin builds it against the system's MuJoCo 2.2.2 and Box2D (as every build does), then
//! `auditwheel repair` copies every shared library the extension needs outside glibc and the
//! manylinux policy's list (libmujoco and what it pulls in, libbox2d, libEGL) into the wheel's
//! `generalist.libs/`, sets the RPATHs and gives the wheel the manylinux tag it satisfies.
//!
//! `--check` then proves it: the unrepaired wheel, installed into a fresh venv, must fail
//! `crates/python/tests/test_wheel.py` (it loads the system's libraries), and the repaired one,
//! installed over it, must pass it and then the whole Python suite.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Context, Result};

use crate::{abs, python, root, run};

/// The wheel's build tools, in their own venv (`target/wheel-tools`).
const TOOLS: &[&str] = &["maturin>=1.5,<2", "auditwheel>=6", "patchelf"];

/// `cargo xtask wheel`.
#[derive(Debug, clap::Args)]
pub struct WheelArgs {
    /// The directory to write the repaired wheel into (default: target/wheelhouse); earlier
    /// `generalist-*.whl` files there are removed first.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Then check it: install it into a fresh venv (target/wheel-check), check that the module
    /// loads no library from outside the wheel but glibc's (and that the unrepaired wheel fails
    /// that check), and run the Python suite against it. Uses GENERALIST_BIN as the suite's
    /// command-line oracle, else builds the release `generalist`.
    #[arg(long)]
    check: bool,
}

/// The two wheels a build leaves: maturin's, linking the system's libraries, and the repaired.
pub struct Built {
    /// maturin's wheel (`linux_x86_64`), under `target/wheel-build/`.
    pub unrepaired: PathBuf,
    /// auditwheel's (`manylinux_2_NN_x86_64`).
    pub repaired: PathBuf,
}

/// `cargo xtask wheel [--out DIR] [--check]`.
///
/// # Errors
/// A failed build, repair, or check.
pub fn main(a: WheelArgs) -> Result<()> {
    let out = a
        .out
        .as_deref()
        .map_or_else(|| root().join("target").join("wheelhouse"), abs);
    let mut times = Vec::new();
    let t = Instant::now();
    let built = build(&out)?;
    times.push(("build and repair", t.elapsed().as_secs_f64()));
    if a.check {
        check(&built, &mut times)?;
    }
    let tag = testbed::wheel::platform_tag(&built.repaired);
    let mb = std::fs::metadata(&built.repaired)
        .map(|m| m.len() as f64 / 1e6)
        .unwrap_or(0.0);
    for (what, s) in &times {
        eprintln!("== {what}: {s:.0} s");
    }
    println!("{}", built.repaired.display());
    println!(
        "{tag}, {mb:.1} MB: installs with `pip install {}` where glibc is {} or newer, without \
         Rust or apt",
        built.repaired.display(),
        testbed::wheel::glibc_of(&tag)
    );
    Ok(())
}

/// The slow lane's `cargo xtask wheel --check`, into `target/wheelhouse`.
///
/// # Errors
/// As [`main`]'s.
pub fn check_lane() -> Result<()> {
    main(WheelArgs {
        out: None,
        check: true,
    })
}

/// The wheel's tools venv, created when missing, with [`TOOLS`] installed.
fn tools() -> Result<PathBuf> {
    let dir = root().join("target").join("wheel-tools");
    python::make_venv(&dir, false)?;
    eprintln!("== pip install {}", TOOLS.join(" "));
    python::pip(&dir, TOOLS)?;
    Ok(dir)
}

/// Build the release wheel with maturin into `target/wheel-build/` and repair it with
/// auditwheel into `out`.
///
/// # Errors
/// A missing system package that cannot be installed, a failed build or repair.
pub fn build(out: &Path) -> Result<Built> {
    crate::deps::ensure()?;
    let tools = tools()?;
    let raw_dir = root().join("target").join("wheel-build");
    if raw_dir.exists() {
        std::fs::remove_dir_all(&raw_dir)
            .with_context(|| format!("cannot empty {}", raw_dir.display()))?;
    }
    std::fs::create_dir_all(&raw_dir)
        .with_context(|| format!("cannot create {}", raw_dir.display()))?;
    eprintln!("== maturin build --release --strip (crates/python)");
    run(Command::new(tools.join("bin").join("maturin"))
        .args(["build", "--release", "--strip", "-m"])
        .arg(root().join("crates").join("python").join("Cargo.toml"))
        .arg("--out")
        .arg(&raw_dir)
        .arg("--interpreter")
        .arg(tools.join("bin").join("python"))
        .env("VIRTUAL_ENV", &tools)
        .env("PATH", python::path_with(&tools.join("bin"))))
    .context("maturin could not build the wheel (its output is above)")?;
    let unrepaired = only_wheel(&raw_dir)?;

    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    for p in wheels(out)? {
        std::fs::remove_file(&p).with_context(|| format!("cannot remove {}", p.display()))?;
    }
    eprintln!("== auditwheel repair {}", unrepaired.display());
    run(Command::new(tools.join("bin").join("auditwheel"))
        .arg("repair")
        .arg(&unrepaired)
        .arg("--wheel-dir")
        .arg(out)
        .env("PATH", python::path_with(&tools.join("bin"))))
    .with_context(|| {
        format!(
            "auditwheel could not repair {} (a library it cannot find or that needs a newer \
             glibc than any manylinux policy: its message is above)",
            unrepaired.display()
        )
    })?;
    let repaired = only_wheel(out)?;
    run(Command::new(tools.join("bin").join("auditwheel"))
        .arg("show")
        .arg(&repaired))?;
    Ok(Built {
        unrepaired,
        repaired,
    })
}

/// `--check`: the unrepaired wheel fails `test_wheel.py`, the repaired one passes it and the
/// Python suite, each in the fresh venv `target/wheel-check`.
///
/// # Errors
/// A failed install, a check that passes on the unrepaired wheel, a failing test.
pub fn check(built: &Built, times: &mut Vec<(&'static str, f64)>) -> Result<()> {
    let bin = match std::env::var_os("GENERALIST_BIN") {
        Some(b) => abs(Path::new(&b)),
        None => {
            let t = Instant::now();
            eprintln!("== the suite's command-line oracle: the release generalist");
            let b = crate::binary()?;
            times.push(("the release generalist (oracle)", t.elapsed().as_secs_f64()));
            b
        }
    };
    let t = Instant::now();
    let venv = root().join("target").join("wheel-check");
    python::make_venv(&venv, true)?;
    eprintln!(
        "== pip install the unrepaired wheel and the suite's packages into {}",
        venv.display()
    );
    let deps: Vec<&str> = python::TEST_DEPS
        .iter()
        .copied()
        .filter(|d| !d.starts_with("maturin") && *d != "patchelf")
        .collect();
    python::pip(&venv, &deps)?;
    python::pip_wheel(&venv, &built.unrepaired)?;
    times.push(("fresh venv and installs", t.elapsed().as_secs_f64()));

    let t = Instant::now();
    let test = root()
        .join("crates")
        .join("python")
        .join("tests")
        .join("test_wheel.py");
    eprintln!("== pytest test_wheel.py on the unrepaired wheel: must fail");
    let out = pytest(&venv, &bin)
        .arg(&test)
        .output()
        .context("cannot start pytest")?;
    let text = String::from_utf8_lossy(&out.stdout);
    if out.status.success() || !text.contains("outside the wheel") {
        bail!(
            "the wheel check does not catch an unrepaired wheel, which loads the system's \
             libraries: crates/python/tests/test_wheel.py {} on {}; its output:\n{text}",
            if out.status.success() {
                "passed"
            } else {
                "failed for another reason"
            },
            built.unrepaired.display()
        );
    }
    let failed = testbed::wheel::failed_tests(&text);
    eprintln!(
        "== it fails, as it must ({} failed):\n{}",
        failed.len(),
        failed.join("\n")
    );

    python::pip_wheel(&venv, &built.repaired)?;
    eprintln!("== pytest test_wheel.py on the repaired wheel");
    run(pytest(&venv, &bin).arg("-v").arg(&test)).context(
        "the repaired wheel loads a library from outside it: see the failures above, and \
         `auditwheel show` of the wheel",
    )?;
    times.push(("the library check, both wheels", t.elapsed().as_secs_f64()));

    let t = Instant::now();
    eprintln!("== pytest crates/python/tests on the repaired wheel");
    run(pytest(&venv, &bin).arg(root().join("crates").join("python").join("tests")))
        .context("the Python suite fails on the repaired wheel")?;
    times.push(("the Python suite", t.elapsed().as_secs_f64()));
    Ok(())
}

/// pytest in `venv`, as the wheel check runs it: the installed package only (no
/// LD_LIBRARY_PATH, no PYTHONPATH), the check's tests on.
fn pytest(venv: &Path, bin: &Path) -> Command {
    let mut cmd = Command::new(venv.join("bin").join("python"));
    cmd.args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .current_dir(root())
        .env("GENERALIST_WHEEL_CHECK", "1")
        .env("GENERALIST_BIN", bin)
        .env("VIRTUAL_ENV", venv)
        .env("PATH", python::path_with(&venv.join("bin")))
        .env_remove("LD_LIBRARY_PATH")
        .env_remove("LD_PRELOAD")
        .env_remove("PYTHONPATH")
        .env_remove("PYTHONHOME");
    cmd
}

/// The `generalist-*.whl` files in `dir`.
fn wheels(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut found = Vec::new();
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let p = e?.path();
        let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
        if name.is_some_and(|n| n.starts_with("generalist-") && n.ends_with(".whl")) {
            found.push(p);
        }
    }
    Ok(found)
}

/// The one `generalist-*.whl` in `dir`.
fn only_wheel(dir: &Path) -> Result<PathBuf> {
    let mut found = wheels(dir)?;
    match found.len() {
        1 => Ok(found.remove(0)),
        0 => bail!("no generalist wheel was written into {}", dir.display()),
        n => bail!(
            "{n} generalist wheels in {}: remove the extra ones",
            dir.display()
        ),
    }
}
