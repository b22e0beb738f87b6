//! `cargo xtask bench`: the criterion benches and their tables, whole runs against the raw
//! simulator, a study against one run (the tables and the run readers are `testbed`'s).
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result};

use crate::{binary, binary_without_render, cargo, deps, root, run};

/// The step, forward and xNES benches of every task, and their tables.
pub fn steps(quick: bool, python: bool) -> Result<()> {
    deps::ensure()?;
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
        Default::default()
    };
    let dir = root().join("target").join("criterion");
    let tasks: Vec<&str> = registry::Task::all().map(registry::Task::name).collect();
    println!("\n{}", testbed::bench::step_table(&dir, &tasks, &reference));
    println!("{}", testbed::bench::forward_table(&dir, &tasks));
    let dims = registry::Task::all().map(|t| t.info().n_params());
    print!("{}", testbed::bench::xnes_table(&dir, dims));
    Ok(())
}

/// A Walker2d study's throughput (env steps per second of evolution) run with `study run --all`
/// (runs side by side on one pool) against its runs one at a time on one thread, and one of
/// them alone on every thread.
pub fn study_throughput() -> Result<()> {
    let bin = binary()?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let base = testbed::runs::emptied(&root().join("target").join("bench-study"))?;
    let plan = |dir: &Path| {
        run(Command::new(&bin)
            .args(["study", "plan", "walker2d", "--runs", "8", "--sizes", "16"])
            .args(["--generations", "60", "--evaluate", "none", "--out"])
            .arg(dir))
    };
    let rate = |runs: &[PathBuf], wall: Option<f64>| -> Result<f64> {
        let (mut steps, mut secs) = (0u64, 0f64);
        for r in runs {
            let (s, w, _) = testbed::runs::summary(r)?;
            steps += s;
            secs += w;
        }
        Ok(steps as f64 / wall.unwrap_or(secs))
    };
    let run_dir = |d: &Path, k: usize| d.join(format!("size-16/generalist-incremental/run-{k}"));
    let runs = |d: &Path| (0..8).map(|k| run_dir(d, k)).collect::<Vec<PathBuf>>();
    // Planned, then run with `args`; returns the study command's wall time.
    let go = |name: &str, args: &[&str]| -> Result<(PathBuf, f64)> {
        let dir = base.join(name);
        plan(&dir)?;
        let t0 = std::time::Instant::now();
        run(Command::new(&bin)
            .args(["study", "run"])
            .arg(&dir)
            .arg("--quiet")
            .args(args))?;
        Ok((dir, t0.elapsed().as_secs_f64()))
    };
    // The baseline: all 8 runs one after another on one thread (their summed evolution wall
    // time), so one short run's luck on this shared machine does not set the ratio.
    let (seq, _) = go("single-t1", &["--all", "--parallel", "1", "--threads", "1"])?;
    let (alone, _) = go("single", &["--index", "0", "--threads", &cores.to_string()])?;
    let (study, wall) = go("study", &["--all"])?;
    let rows = [
        (
            "the 8 runs one at a time, 1 thread".to_string(),
            rate(&runs(&seq), None)?,
        ),
        (
            format!("run 0 alone, {cores} threads"),
            rate(&[run_dir(&alone, 0)], None)?,
        ),
        (
            format!("study run --all on {cores} threads"),
            rate(&runs(&study), Some(wall))?,
        ),
    ];
    println!(
        "\n{}",
        testbed::runs::study_table("Walker2d, set 16, 60 generations", &rows)
    );
    Ok(())
}

/// Whole runs (`testbed::runs::WHOLE_RUNS`) on every core, each against its simulator's raw
/// step measured by criterion in the same session.
pub fn whole_runs() -> Result<()> {
    let bin = binary_without_render()?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let base = testbed::runs::emptied(&root().join("target").join("bench-runs"))?;
    let mut rows = Vec::new();
    for (task, size, generations) in testbed::runs::WHOLE_RUNS {
        let bench = if task == "biped" {
            "biped_step"
        } else {
            "mujoco_step"
        };
        eprintln!("== the raw {task} step");
        run(cargo()
            .args(["bench", "-p", "tasks", "--bench", bench, "--"])
            .args(["--warm-up-time", "1", "--measurement-time", "3"])
            .arg(format!("^step/{task}/raw$")))?;
        let criterion = root().join("target").join("criterion");
        let raw_ns = testbed::bench::estimate(&criterion.join(format!("step_{task}")).join("raw"))
            .with_context(|| format!("criterion wrote no step/{task}/raw"))?;
        let out = base.join(task);
        run(Command::new(&bin)
            .args(["evolve", "--task", task, "--set-size", &size.to_string()])
            .args(["--generations", &generations.to_string()])
            .args(["--threads", &threads.to_string(), "-q", "--out"])
            .arg(&out))?;
        let (env_steps, wall_s, ran) = testbed::runs::summary(&out)?;
        rows.push(testbed::runs::WholeRun {
            label: format!("{task}, {size}, {generations} gens"),
            generations: ran,
            env_steps,
            wall_s,
            raw_ns,
            threads,
        });
    }
    println!("\n{}", testbed::runs::whole_run_table(&rows));
    Ok(())
}

/// Per-step µs of the Python reference stack (`xtask/python/reference_bench.py`), by task:
/// each task's layout, Gymnasium id and simulator, from the registry.
fn python_reference() -> Result<std::collections::BTreeMap<String, f64>> {
    let tasks: serde_json::Map<String, serde_json::Value> = registry::Task::all()
        .map(|t| {
            let info = t.info();
            let gym_id = info.gym_id.split_whitespace().next().unwrap_or(info.gym_id);
            let value = serde_json::json!([info.network, gym_id, info.simulator]);
            (info.name.to_string(), value)
        })
        .collect();
    Ok(testbed::bench::python_reference(&root(), &tasks.into())?)
}
