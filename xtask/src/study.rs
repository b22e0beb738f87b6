//! `cargo xtask study` (the paper's whole plan for a task, then the report) and
//! `cargo xtask report` (rebuild the report from existing runs).
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Context, Result};

use crate::experiment::{binary, ensure_run, Plan};
use crate::{root, run};

/// The paper's learning-set sizes.
const SIZES: [usize; 5] = [1, 16, 25, 49, 64];

/// Runs and generation budget of a study.
#[derive(Clone, Copy, Debug)]
struct Budget {
    runs: usize,
    generations: usize,
}

fn budget(task: &str, name: &str) -> Result<Budget> {
    Ok(match (name, task) {
        ("paper", _) => Budget {
            runs: 30,
            generations: 5000,
        },
        // CartPole reaches its threshold within tens of generations: the full budget is cheap.
        ("small", "cartpole") => Budget {
            runs: 10,
            generations: 5000,
        },
        ("small", "biped") | ("small", "walker2d") => Budget {
            runs: 3,
            generations: 100,
        },
        ("small", "ant") => Budget {
            runs: 3,
            generations: 40,
        },
        ("small", other) => bail!("unknown task `{other}`"),
        (other, _) => bail!("unknown budget `{other}`: expected small or paper"),
    })
}

/// Every configuration of the study of `task` (paper §4–5): the five set sizes with the
/// incremental schedule; for CartPole and Biped also the baseline and the other three
/// schedules at set size 64.
fn plans(task: &str, b: Budget, out: &Path, threads: Option<usize>, extra: &[String]) -> Vec<Plan> {
    let plan = |set_size: usize, algo: &str, schedule: &str| Plan {
        task: task.to_string(),
        set_size,
        runs: b.runs,
        schedule: schedule.into(),
        algo: algo.into(),
        generations: Some(b.generations),
        seed: 1,
        threads,
        out: Some(out.to_path_buf()),
        extra: extra.to_vec(),
    };
    let mut plans: Vec<Plan> = SIZES
        .iter()
        .map(|&n| plan(n, "generalist", "incremental"))
        .collect();
    if matches!(task, "cartpole" | "biped") {
        plans.push(plan(64, "baseline", "incremental"));
        for s in ["random", "walk1", "walk5"] {
            plans.push(plan(64, "generalist", s));
        }
    }
    plans
}

pub fn main(args: &[String]) -> Result<()> {
    let Some(task) = args.first().filter(|a| !a.starts_with('-')).cloned() else {
        bail!("usage: cargo xtask study TASK [--budget small|paper] [--runs R] [--generations G] [--threads K] [--out DIR] [-- EXTRA evolve flags]");
    };
    let mut budget_name = "small".to_string();
    let (mut runs, mut generations, mut threads, mut out) = (None, None, None, None);
    let mut extra = Vec::new();
    let mut i = 1;
    while i < args.len() {
        let flag = args[i].clone();
        if flag == "--" {
            extra = args[i + 1..].to_vec();
            break;
        }
        i += 1;
        let val = args
            .get(i)
            .with_context(|| format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--budget" => budget_name = val.clone(),
            "--runs" => runs = Some(val.parse::<usize>().context("--runs")?),
            "--generations" => generations = Some(val.parse::<usize>().context("--generations")?),
            "--threads" => threads = Some(val.parse::<usize>().context("--threads")?),
            "--out" => out = Some(crate::abs(val)),
            _ => bail!("unknown option `{flag}`"),
        }
        i += 1;
    }
    let mut b = budget(&task, &budget_name)?;
    if let Some(r) = runs {
        b.runs = r;
    }
    if let Some(g) = generations {
        b.generations = g;
    }
    if b.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let out = out.unwrap_or_else(|| {
        root().join("results").join(format!(
            "{task}-study{}",
            crate::experiment::variant_suffix(&extra)
        ))
    });
    let plans = plans(&task, b, &out, threads, &extra);
    let bin = binary()?;
    let total: usize = plans.iter().map(|p| p.runs).sum();
    eprintln!(
        "== study of {task}: {} configurations × {} runs = {total} runs, budget {} generations, in {}",
        plans.len(),
        b.runs,
        b.generations,
        out.display()
    );
    let start = Instant::now();
    let (mut done, mut worked) = (0usize, 0usize);
    for plan in &plans {
        for r in 0..plan.runs {
            let t0 = Instant::now();
            let did = ensure_run(&bin, plan, r, true)?;
            done += 1;
            if did {
                worked += 1;
            }
            let elapsed = start.elapsed().as_secs_f64();
            let eta = if worked > 0 {
                format!(
                    "ETA {:.0} s",
                    elapsed / worked as f64 * (total - done) as f64
                )
            } else {
                "ETA —".into()
            };
            eprintln!(
                "[{done}/{total}] size {} {} {} run {r}: {} ({:.1} s) · {eta}",
                plan.set_size,
                plan.algo,
                plan.schedule,
                if did { "done" } else { "already done" },
                t0.elapsed().as_secs_f64()
            );
        }
    }
    report(&bin, &out, &out.join("report"), &[])?;
    eprintln!("study finished in {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}

fn report(bin: &Path, dir: &Path, out: &Path, extra: &[String]) -> Result<()> {
    run(Command::new(bin)
        .arg("report")
        .arg(dir)
        .arg("--out")
        .arg(out)
        .args(extra))
}

pub fn report_cmd(args: &[String]) -> Result<()> {
    let Some(dir) = args.first().filter(|a| !a.starts_with('-')) else {
        bail!("usage: cargo xtask report DIR [--out OUT] [--score first|nearest|best] [--threshold R]");
    };
    let dir = crate::abs(dir);
    let mut out = dir.join("report");
    let mut extra = Vec::new();
    let mut i = 1;
    while i < args.len() {
        match args[i].as_str() {
            "--out" => {
                i += 1;
                out = crate::abs(args.get(i).context("--out needs a value")?);
            }
            "--score" | "--threshold" => {
                extra.push(args[i].clone());
                i += 1;
                extra.push(args.get(i).context("option needs a value")?.clone());
            }
            other => bail!("unknown option `{other}`"),
        }
        i += 1;
    }
    let bin = binary()?;
    report(&bin, &dir, &out, &extra)
}
