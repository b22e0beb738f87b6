//! Task options as Python dicts, both ways: a dict given as `options=` is read by the rule a
//! configuration's `options` is read by (`config::TaskOptions::from_json`: every task entry and
//! key strictly, the ranges checked), and the options of a preset or of a run come back as the
//! same dicts. Nothing here decides what options are valid: the dict only becomes JSON values.

use std::path::{Path, PathBuf};

use ::tasks::TaskOptions;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::Value;

use crate::errors::{experiment as exp_err, value, ArgumentTypeError};

/// `v` (a value of an options dict at `at`) as JSON: None, bools, integers, finite floats,
/// strings, lists or tuples, and dicts keyed by strings.
fn json_of(v: &Bound<'_, PyAny>, at: &str) -> PyResult<Value> {
    if v.is_none() {
        return Ok(Value::Null);
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(Value::from(i));
        }
        if let Ok(u) = v.extract::<u64>() {
            return Ok(Value::from(u));
        }
        return Err(value(format!("{at} is {v}: too large a number")));
    }
    if v.is_instance_of::<PyFloat>() {
        let x: f64 = v.extract()?;
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| value(format!("{at} is {x}: give a finite number")));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut m = serde_json::Map::new();
        for (k, x) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                ArgumentTypeError::new_err(format!("{at} has the key {k}: its keys are names"))
            })?;
            let inner = json_of(&x, &format!("{at}.{key}"))?;
            m.insert(key, inner);
        }
        return Ok(Value::Object(m));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items = v
            .try_iter()?
            .enumerate()
            .map(|(i, x)| json_of(&x?, &format!("{at}[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(Value::Array(items));
    }
    // numpy's scalars: its floats are Python floats (above); its integers and bools are not.
    if let Ok(b) = v.extract::<bool>() {
        return Ok(Value::Bool(b));
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(Value::from(i));
    }
    let kind = v.get_type().name()?;
    Err(ArgumentTypeError::new_err(format!(
        "{at} is of type {kind}: give a number, a string, a bool, a list or a dict"
    )))
}

/// `v` as the Python value JSON reads to (dicts, lists, floats, ints, strings, bools, None).
fn py_of<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| py_of(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, py_of(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// The task options of the dict `options` (None: Gymnasium's own), read and checked as a
/// configuration's `options` is (`TaskOptions::from_json`); an `ArgumentError` says what is
/// wrong and where (`options.ant.healthy_z_range`).
pub(crate) fn options_of(options: Option<&Bound<'_, PyDict>>) -> PyResult<TaskOptions> {
    match options {
        None => Ok(TaskOptions::gymnasium()),
        Some(d) => TaskOptions::from_json(json_of(d.as_any(), "options")?).map_err(value),
    }
}

/// `o` as a dict of every task's entry.
fn dict_of<'py>(py: Python<'py>, o: &TaskOptions) -> PyResult<Bound<'py, PyAny>> {
    py_of(py, &serde_json::to_value(o).map_err(value)?)
}

/// The whole task options (every task's entry, every key) of the dict `options` laid over
/// the authors' defaults, checked as `options=` is everywhere.
#[pyfunction]
pub(crate) fn check_options<'py>(
    py: Python<'py>,
    options: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyAny>> {
    dict_of(py, &options_of(Some(options))?)
}

/// The task options of a preset: `gymnasium` (Gymnasium's own envs) or `paper` (the authors'
/// variant, what evolution runs by default).
#[pyfunction]
pub(crate) fn task_options<'py>(py: Python<'py>, preset: &str) -> PyResult<Bound<'py, PyAny>> {
    let o = match preset {
        "gymnasium" => TaskOptions::gymnasium(),
        "paper" | "reference" => TaskOptions::default(),
        other => {
            return Err(value(format!(
                "unknown options preset `{other}`: give gymnasium or paper, a run directory, \
                 or a dict of task options"
            )))
        }
    };
    dict_of(py, &o)
}

/// The task options a run (a run directory, or a controller file inside one) was evolved
/// under.
#[pyfunction]
pub(crate) fn run_options(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyAny>> {
    let controller = if path.join(runfmt::paths::MANIFEST).is_file() {
        path.join("controllers").join("cluster-0.json")
    } else if path.is_file() {
        path.clone()
    } else {
        return Err(pyo3::exceptions::PyFileNotFoundError::new_err(format!(
            "{} is neither a run directory (no manifest.json) nor a controller file",
            path.display()
        )));
    };
    let o = experiment::rollout::options_for(Path::new(&controller)).map_err(exp_err)?;
    dict_of(py, &o)
}
