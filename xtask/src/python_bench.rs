//! `cargo xtask bench --python-package`: the Python package against Gymnasium's own envs, in
//! one process (`crates/python/benches/bench_python.py`), on a release wheel installed into
//! the suite's virtual environment under `target/` with the oracles (Gymnasium, the MuJoCo
//! 2.3.3 and Box2D wheels).

use std::process::Command;

use anyhow::Result;

use crate::{python, root, run};

/// Build the release wheel, install it and the oracles, run the bench script (`--quick`: a
/// quarter of the steps, fewer repeats); the script prints its tables and a JSON object, and
/// the JSON is also written to `target/bench-python.json`.
///
/// # Errors
/// A failed set-up or a failing bench.
pub fn main(quick: bool) -> Result<()> {
    crate::deps::ensure()?;
    let venv = python::venv()?;
    python::install_wheel(&venv, "release")?;
    let script = root()
        .join("crates")
        .join("python")
        .join("benches")
        .join("bench_python.py");
    eprintln!("== python {}", script.display());
    let mut cmd = Command::new(venv.join("bin").join("python"));
    cmd.arg(&script)
        .arg("--json")
        .arg(root().join("target").join("bench-python.json"));
    if quick {
        cmd.arg("--quick");
    }
    run(&mut cmd)
}
