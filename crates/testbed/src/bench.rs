//! Criterion's results read back as the tables of `BENCHMARKS.md`: each task's env step, alone
//! and in lockstep, against its raw simulator loop (and, when timed, the Python reference
//! stack), the network's forward pass alone and batched, and one xNES generation by search
//! dimension.
//!
//! Criterion writes each benchmark's estimates to
//! `target/criterion/<group>/<function>/new/estimates.json`, with `/` in a group's name
//! written as `_` (the step benches' `step/<task>` is `step_<task>`).
use std::collections::BTreeMap;
use std::path::Path;

/// Criterion's estimate file: the fields read here.
#[derive(serde::Deserialize)]
struct Estimates {
    mean: Estimate,
}

#[derive(serde::Deserialize)]
struct Estimate {
    point_estimate: f64,
}

/// The mean point estimate (ns) of the criterion benchmark in `bench_dir`, if it has one.
pub fn estimate(bench_dir: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(bench_dir.join("new").join("estimates.json")).ok()?;
    serde_json::from_str::<Estimates>(&text)
        .ok()
        .map(|e| e.mean.point_estimate)
}

/// The xNES bench result for dimension `d`: criterion's `xnes_generation/lambdaΛ/d`, whatever
/// the population size Λ.
pub fn xnes_estimate(criterion: &Path, d: usize) -> Option<f64> {
    let mut lambdas: Vec<_> = std::fs::read_dir(criterion.join("xnes_generation"))
        .ok()?
        .flatten()
        .map(|e| e.path())
        .collect();
    lambdas.sort();
    lambdas
        .iter()
        .find_map(|lambda| estimate(&lambda.join(d.to_string())))
}

/// The raw simulator loop's step in µs (criterion's `step_<task>/raw`, the MuJoCo tasks'),
/// by task, for those of `tasks` that have one under `criterion`.
pub fn raw_us(criterion: &Path, tasks: &[&str]) -> BTreeMap<String, f64> {
    tasks
        .iter()
        .filter_map(|&t| {
            let ns = estimate(&criterion.join(format!("step_{t}")).join("raw"))?;
            Some((t.to_string(), ns / 1e3))
        })
        .collect()
}

/// `ns` nanoseconds with a unit that keeps three or four digits (`12.3 ns`, `4.56 µs`,
/// `7.890 ms`).
pub fn fmt_ns(ns: f64) -> String {
    if ns >= 1e6 {
        format!("{:.3} ms", ns / 1e6)
    } else if ns >= 1e3 {
        format!("{:.2} µs", ns / 1e3)
    } else {
        format!("{ns:.1} ns")
    }
}

/// The step-cost table (Markdown) of `tasks` from the results under `criterion`: each task's
/// `step_<task>/env` (one episode at a time) and `step_<task>/lockstep` (episodes in lockstep,
/// as a generation runs them) against `step_<task>/raw`, and beside them `python_us[task]`,
/// the Python reference's step in µs, where it was timed.
pub fn step_table(criterion: &Path, tasks: &[&str], python_us: &BTreeMap<String, f64>) -> String {
    let mut s = String::from(
        "| task | our env step | raw simulator loop | ours ÷ raw | lockstep step | lockstep ÷ raw | Python reference step | reference ÷ ours |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for &task in tasks {
        let get = |f: &str| estimate(&criterion.join(format!("step_{task}")).join(f));
        let (env, raw, lock) = (get("env"), get("raw"), get("lockstep"));
        let py = python_us.get(task).map(|us| us * 1e3);
        let (py_col, speedup) = match (py, env) {
            (Some(p), Some(e)) => (fmt_ns(p), format!("{:.1}×", p / e)),
            _ => ("—".into(), "—".into()),
        };
        let (lock_col, lock_ratio) = match (lock, raw) {
            (Some(l), Some(r)) => (fmt_ns(l), format!("{:.3}×", l / r)),
            (Some(l), None) => (fmt_ns(l), String::new()),
            _ => ("—".into(), "—".into()),
        };
        s.push_str(&match (env, raw) {
            (Some(e), Some(r)) => format!(
                "| {task} | {} | {} | {:.3}× | {lock_col} | {lock_ratio} | {py_col} | {speedup} |\n",
                fmt_ns(e),
                fmt_ns(r),
                e / r
            ),
            _ => format!("| {task} | (missing) | (missing) | | {lock_col} | | {py_col} | |\n"),
        });
    }
    s
}

/// The forward-pass table (Markdown): per state, each task's network one state at a time
/// (`forward_<task>/one`) against a batch (`batch`, and `batch-sign` without the output tanh,
/// which a reader of signs skips), and how many times cheaper the batch is.
pub fn forward_table(criterion: &Path, tasks: &[&str]) -> String {
    let mut s = String::from(
        "| task | one state at a time | batched | one ÷ batched | batched, signs only | one ÷ signs only |\n\
         |---|---:|---:|---:|---:|---:|\n",
    );
    for &task in tasks {
        let get = |f: &str| estimate(&criterion.join(format!("forward_{task}")).join(f));
        let Some(one) = get("one") else { continue };
        let cols = |b: Option<f64>| {
            b.map_or_else(
                || ("—".to_string(), "—".to_string()),
                |b| (fmt_ns(b), format!("{:.2}×", one / b)),
            )
        };
        let ((b, rb), (g, rg)) = (cols(get("batch")), cols(get("batch-sign")));
        s.push_str(&format!(
            "| {task} | {} | {b} | {rb} | {g} | {rg} |\n",
            fmt_ns(one)
        ));
    }
    s
}

/// The xNES table (Markdown): one generation (ask + tell) for each of `dims` (sorted, each
/// once) that has a result under `criterion`.
pub fn xnes_table(criterion: &Path, dims: impl IntoIterator<Item = usize>) -> String {
    let mut dims: Vec<usize> = dims.into_iter().collect();
    dims.sort_unstable();
    dims.dedup();
    let mut s = String::from("| xNES generation (ask + tell) | time |\n|---|---:|\n");
    for d in dims {
        if let Some(t) = xnes_estimate(criterion, d) {
            s.push_str(&format!("| d = {d} | {} |\n", fmt_ns(t)));
        }
    }
    s
}

/// The Python reference bench that failed, and why.
#[derive(Debug, thiserror::Error)]
#[error("the Python reference bench (xtask/python/reference_bench.py) {0}")]
pub struct ReferenceError(String);

/// Per-step µs of the Python reference stack, by task: `python3
/// xtask/python/reference_bench.py --tasks TASKS` run in `root` (TASKS: name → [layout,
/// Gymnasium id, simulator]), its last output line read as a JSON object of numbers.
///
/// # Errors
/// python3 cannot start, the script fails, or it prints no such object.
pub fn python_reference(
    root: &Path,
    tasks: &serde_json::Value,
) -> Result<BTreeMap<String, f64>, ReferenceError> {
    eprintln!("== python3 xtask/python/reference_bench.py");
    let out = std::process::Command::new("python3")
        .args(["-W", "ignore", "xtask/python/reference_bench.py", "--tasks"])
        .arg(tasks.to_string())
        .current_dir(root)
        .output()
        .map_err(|e| ReferenceError(format!("cannot start: {e}")))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(ReferenceError(format!("failed: {err}")));
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(stdout.lines().last().unwrap_or("{}"))
        .map_err(|e| ReferenceError(format!("printed no JSON object of numbers: {e}")))
}
