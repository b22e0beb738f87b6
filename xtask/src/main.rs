//! `cargo xtask`: the project's automation — install what is missing, test, run experiments
//! and studies, rebuild reports, benchmark.
//!
//! Kept dependency-light on purpose (anyhow, serde_json): it shells out to cargo and to the
//! `generalist` binary.

mod deps;
mod experiment;
mod study;

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};

const USAGE: &str = "\
usage: cargo xtask <command> [options]

commands:
  test                      install missing system packages, then fmt check, clippy -D warnings, all tests
  deps                      install missing system packages only
  experiment TASK --set-size N [--runs R] [--schedule S] [--algo A] [--generations G]
             [--seed S] [--threads K] [--out DIR] [-- EXTRA evolve flags]
                            evolve R runs, evaluate each on default/local/global, print a table
  study TASK [--budget small|paper] [--runs R] [--generations G] [--threads K] [--out DIR]
        [-- EXTRA evolve flags]
                            the paper's whole plan for a task, then the report (a variant such as
                            `-- --grid paper` goes to its own results/TASK-study-grid_paper)
  report DIR [--out OUT] [--score first|nearest|best]
                            rebuild the report from existing runs
  bench [--quick] [--python]
                            criterion benches; prints every task's step cost beside its raw simulator
                            loop (and, with --python, beside the Python reference stack's step,
                            measured in the same run; needs `pip install gymnasium mujoco box2d pygame imageio`)
";

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn real_main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((cmd, rest)) = args.split_first() else {
        print!("{USAGE}");
        return Ok(());
    };
    match cmd.as_str() {
        "test" => test(rest),
        "deps" => deps::ensure(),
        "experiment" => experiment::main(rest),
        "study" => study::main(rest),
        "report" => study::report_cmd(rest),
        "bench" => bench(rest),
        "help" | "--help" | "-h" => {
            print!("{USAGE}");
            Ok(())
        }
        other => bail!("unknown command `{other}`\n\n{USAGE}"),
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
pub fn abs(p: &str) -> PathBuf {
    let p = PathBuf::from(p);
    if p.is_absolute() {
        p
    } else {
        std::env::current_dir().map(|d| d.join(&p)).unwrap_or(p)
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

fn test(rest: &[String]) -> Result<()> {
    deps::ensure()?;
    eprintln!("== cargo fmt --check");
    run(cargo().args(["fmt", "--all", "--check"]))?;
    eprintln!("== cargo clippy -D warnings");
    run(cargo().args([
        "clippy",
        "--workspace",
        "--all-targets",
        "--",
        "-D",
        "warnings",
    ]))?;
    eprintln!("== cargo test");
    run(cargo().args(["test", "--workspace"]).args(rest))?;
    Ok(())
}

fn bench(rest: &[String]) -> Result<()> {
    deps::ensure()?;
    let quick = rest.iter().any(|a| a == "--quick");
    let python = rest.iter().any(|a| a == "--python");
    if let Some(bad) = rest
        .iter()
        .find(|a| !matches!(a.as_str(), "--quick" | "--python"))
    {
        bail!("unknown option `{bad}` for bench");
    }
    let timing: &[&str] = if quick {
        &["--warm-up-time", "1", "--measurement-time", "2"]
    } else {
        &["--warm-up-time", "2", "--measurement-time", "5"]
    };
    for (pkg, bench) in [
        ("tasks", "cartpole_step"),
        ("tasks", "biped_step"),
        ("tasks", "mujoco_step"),
        ("evo", "xnes"),
    ] {
        eprintln!("== cargo bench -p {pkg} --bench {bench}");
        run(cargo()
            .args(["bench", "-p", pkg, "--bench", bench, "--"])
            .args(timing))?;
    }
    let reference = if python {
        python_reference()?
    } else {
        serde_json::Value::Null
    };
    let dir = root().join("target").join("criterion");
    println!();
    println!("| task | our env step | raw simulator loop | ours ÷ raw | Python reference step | reference ÷ ours |");
    println!("|---|---:|---:|---:|---:|---:|");
    for task in ["cartpole", "biped", "ant", "walker2d"] {
        let env = estimate(&dir.join(format!("step_{task}")).join("env"));
        let raw = estimate(&dir.join(format!("step_{task}")).join("raw"));
        let py = reference[task].as_f64().map(|us| us * 1e3);
        let (py_col, speedup) = match (py, env) {
            (Some(p), Some(e)) => (fmt_ns(p), format!("{:.1}×", p / e)),
            _ => ("—".into(), "—".into()),
        };
        match (env, raw) {
            (Some(e), Some(r)) => println!(
                "| {task} | {} | {} | {:.3}× | {py_col} | {speedup} |",
                fmt_ns(e),
                fmt_ns(r),
                e / r
            ),
            _ => println!("| {task} | (missing) | (missing) | | {py_col} | |"),
        }
    }
    println!();
    println!("| xNES generation (ask + tell) | time |");
    println!("|---|---:|");
    for d in [121, 246, 584, 728] {
        if let Some(t) = find_estimate(&dir, &format!("{d}")) {
            println!("| d = {d} | {} |", fmt_ns(t));
        }
    }
    Ok(())
}

/// Per-step µs of the Python reference stack (`xtask/python/reference_bench.py`).
fn python_reference() -> Result<serde_json::Value> {
    eprintln!("== python3 xtask/python/reference_bench.py");
    let out = Command::new("python3")
        .args(["-W", "ignore", "xtask/python/reference_bench.py"])
        .current_dir(root())
        .output()
        .context("cannot run python3")?;
    if !out.status.success() {
        bail!(
            "the Python reference bench failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().last().unwrap_or("{}");
    serde_json::from_str(line).context("the Python reference bench printed no JSON")
}

/// Mean point estimate (ns) of a criterion benchmark directory.
fn estimate(bench_dir: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(bench_dir.join("new").join("estimates.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["mean"]["point_estimate"].as_f64()
}

/// The xNES bench result for dimension `d`: criterion's `xnes_generation/lambdaΛ/d`.
fn find_estimate(dir: &Path, d: &str) -> Option<f64> {
    std::fs::read_dir(dir.join("xnes_generation"))
        .ok()?
        .flatten()
        .find_map(|lambda| estimate(&lambda.path().join(d)))
}

fn fmt_ns(ns: f64) -> String {
    if ns >= 1e6 {
        format!("{:.3} ms", ns / 1e6)
    } else if ns >= 1e3 {
        format!("{:.2} µs", ns / 1e3)
    } else {
        format!("{ns:.1} ns")
    }
}
