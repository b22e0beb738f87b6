//! `generalist-python`: the native module `generalist._native` under the Python package —
//! task environments for any body (one, or many stepped in native threads), whole-population
//! evaluation, saved controllers, and the evolve / evaluate / rollout drivers, each a thin
//! binding over the library crates.
//!
//! Nothing here decides anything about a task: the facts come from `registry`, the physics
//! from `tasks`, the runs from `experiment`. Every Rust error becomes a Python exception with
//! its message, one of the package's classes (`generalist/errors.py`: each a
//! `generalist.Error` and the built-in a Gymnasium user expects); a long native call raises
//! `KeyboardInterrupt` on Ctrl-C (`signals`); no panic crosses into Python (PyO3 turns one
//! into `PanicException`, and the bindings validate before they index).

mod alloc;
mod crew;
mod envs;
mod errors;
mod eval;
mod numpy_rng;
mod options;
mod runs;
mod signals;
mod study;

use pyo3::prelude::*;

/// The native half of the `generalist` package (use the package, not this module).
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<envs::Env>()?;
    m.add_class::<envs::VecEnv>()?;
    m.add_class::<eval::Evaluator>()?;
    m.add_class::<eval::Controller>()?;
    m.add_function(wrap_pyfunction!(alloc::allocations, m)?)?;
    m.add_function(wrap_pyfunction!(envs::task_facts, m)?)?;
    m.add_function(wrap_pyfunction!(options::task_options, m)?)?;
    m.add_function(wrap_pyfunction!(options::check_options, m)?)?;
    m.add_function(wrap_pyfunction!(runs::run_evolve, m)?)?;
    m.add_function(wrap_pyfunction!(runs::evaluate_run, m)?)?;
    m.add_function(wrap_pyfunction!(runs::check_run, m)?)?;
    m.add_function(wrap_pyfunction!(runs::rollout, m)?)?;
    m.add_function(wrap_pyfunction!(options::run_options, m)?)?;
    m.add_function(wrap_pyfunction!(study::study_plan, m)?)?;
    m.add_function(wrap_pyfunction!(study::study_run, m)?)?;
    m.add_function(wrap_pyfunction!(study::study_status, m)?)?;
    m.add_function(wrap_pyfunction!(study::study_report, m)?)?;
    Ok(())
}
