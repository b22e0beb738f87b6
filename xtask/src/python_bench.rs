//! `cargo xtask bench --python-package`: the Python package against Gymnasium's own envs
//! (`crates/python/benches/bench_python.py`) in the suite's venv with its oracles; `--envpool`:
//! `make_vec` against EnvPool's vector envs (`bench_envpool.py`) in a venv of its own, with
//! the criterion bench's raw MuJoCo loops timed first. Both in one process, on a release wheel.

use std::process::Command;

use anyhow::Result;

use crate::{python, root, run};

/// The EnvPool bench's venv: EnvPool 1.2.5 (the newest release pip offers this Python here,
/// built against numpy 1) and Gymnasium; the wheel's builder as the suite's venv has it.
const ENVPOOL_DEPS: &[&str] = &["envpool==1.2.5", "numpy<2", "gymnasium>=1,<2"];

/// Build the release wheel into the venv, run the bench script (`--quick`: a quarter of the
/// steps, fewer repeats); it prints its tables and a JSON object, also written to
/// `target/bench-python.json` (`target/bench-envpool.json`).
///
/// # Errors
/// A failed set-up or a failing bench.
pub fn main(quick: bool, envpool: bool) -> Result<()> {
    crate::deps::ensure()?;
    let (venv, name) = if envpool {
        let v = python::venv("envpool-venv", ENVPOOL_DEPS)?;
        python::pip(&v, &python::TEST_DEPS[..2])?; // maturin, patchelf
        (v, "envpool")
    } else {
        (python::venv("python-venv", python::TEST_DEPS)?, "python")
    };
    python::install_wheel(&venv, "release")?;
    let script = root()
        .join("crates/python/benches")
        .join(format!("bench_{name}.py"));
    let mut cmd = Command::new(venv.join("bin").join("python"));
    cmd.arg(&script).arg("--json");
    cmd.arg(root().join("target").join(format!("bench-{name}.json")));
    if envpool {
        eprintln!("== cargo bench -p tasks --bench mujoco_step -- step/");
        let bench = "bench -p tasks --bench mujoco_step -- step/ --warm-up-time 1";
        run(crate::cargo()
            .args(bench.split(' '))
            .args(["--measurement-time", "3"]))?;
        let tasks: Vec<&str> = registry::Task::all().map(registry::Task::name).collect();
        let raw = testbed::bench::raw_us(&root().join("target").join("criterion"), &tasks);
        cmd.arg("--raw-us").arg(serde_json::to_string(&raw)?);
    }
    if quick {
        cmd.arg("--quick");
    }
    eprintln!("== python {}", script.display());
    run(&mut cmd)
}
