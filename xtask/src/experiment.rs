//! `cargo xtask experiment`: R runs of one configuration, each evaluated on the default, local
//! and global sets, then a summary table.
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use serde_json::Value;

use crate::{cargo, root, run};

/// One configuration's runs.
#[derive(Clone, Debug)]
pub struct Plan {
    pub task: String,
    pub set_size: usize,
    pub runs: usize,
    pub schedule: String,
    pub algo: String,
    pub generations: Option<usize>,
    pub seed: u64,
    pub threads: Option<usize>,
    pub out: Option<PathBuf>,
    pub extra: Vec<String>,
}

impl Plan {
    /// Run directory of run `r`.
    pub fn run_dir(&self, base: &Path, r: usize) -> PathBuf {
        base.join(format!("size-{}", self.set_size))
            .join(format!("{}-{}", self.algo, self.schedule))
            .join(format!("run-{r}"))
    }

    /// Base directory: `--out`, or `results/TASK` (with the extra evolve flags appended, so a
    /// variant never mixes with the default runs).
    pub fn base(&self) -> PathBuf {
        self.out.clone().unwrap_or_else(|| {
            root()
                .join("results")
                .join(format!("{}{}", self.task, variant_suffix(&self.extra)))
        })
    }
}

/// `-grid_paper_network_paper` for the extra flags `--grid paper --network paper`; empty for none.
pub fn variant_suffix(extra: &[String]) -> String {
    if extra.is_empty() {
        return String::new();
    }
    let words: Vec<String> = extra
        .iter()
        .map(|a| {
            a.trim_start_matches('-')
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '.' {
                        c
                    } else {
                        '-'
                    }
                })
                .collect()
        })
        .collect();
    format!("-{}", words.join("_"))
}

fn value<'a>(args: &'a [String], i: &mut usize, flag: &str) -> Result<&'a str> {
    *i += 1;
    args.get(*i)
        .map(String::as_str)
        .with_context(|| format!("{flag} needs a value"))
}

fn parse(args: &[String]) -> Result<Plan> {
    let Some(task) = args.first().filter(|a| !a.starts_with('-')) else {
        bail!("usage: cargo xtask experiment TASK --set-size N [--runs R] ...");
    };
    let mut plan = Plan {
        task: task.clone(),
        set_size: 16,
        runs: 1,
        schedule: "incremental".into(),
        algo: "generalist".into(),
        generations: None,
        seed: 1,
        threads: None,
        out: None,
        extra: Vec::new(),
    };
    let mut i = 1;
    while i < args.len() {
        let flag = args[i].as_str();
        match flag {
            "--set-size" => {
                plan.set_size = value(args, &mut i, flag)?.parse().context("--set-size")?
            }
            "--runs" => plan.runs = value(args, &mut i, flag)?.parse().context("--runs")?,
            "--schedule" => plan.schedule = value(args, &mut i, flag)?.into(),
            "--algo" => plan.algo = value(args, &mut i, flag)?.into(),
            "--generations" => {
                plan.generations = Some(
                    value(args, &mut i, flag)?
                        .parse()
                        .context("--generations")?,
                )
            }
            "--seed" => plan.seed = value(args, &mut i, flag)?.parse().context("--seed")?,
            "--threads" => {
                plan.threads = Some(value(args, &mut i, flag)?.parse().context("--threads")?)
            }
            "--out" => plan.out = Some(crate::abs(value(args, &mut i, flag)?)),
            "--" => {
                plan.extra = args[i + 1..].to_vec();
                break;
            }
            _ => bail!("unknown option `{flag}` (see `cargo xtask help`)"),
        }
        i += 1;
    }
    if plan.runs == 0 {
        bail!("--runs must be at least 1");
    }
    Ok(plan)
}

/// Build the release `generalist` binary once and return its path.
pub fn binary() -> Result<PathBuf> {
    crate::deps::ensure()?;
    run(cargo().args([
        "build",
        "--release",
        "--quiet",
        "-p",
        "generalist-cli",
        "--bin",
        "generalist",
    ]))?;
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"));
    Ok(target.join("release").join("generalist"))
}

/// Read a run's manifest.
pub fn manifest(dir: &Path) -> Option<Value> {
    let text = std::fs::read_to_string(dir.join("manifest.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// Make run `r` of `plan` exist, finished and evaluated: skip what is done, resume what was
/// interrupted. Returns whether any work was done.
pub fn ensure_run(bin: &Path, plan: &Plan, r: usize, quiet: bool) -> Result<bool> {
    let dir = plan.run_dir(&plan.base(), r);
    if let Some(m) = manifest(&dir) {
        check_same(plan, r, &dir, &m)?;
    }
    let done = manifest(&dir).is_some_and(|m| m["status"] == "done");
    let mut worked = false;
    if !done {
        let mut cmd = Command::new(bin);
        cmd.arg("evolve").arg("--out").arg(&dir);
        if dir.join("checkpoint.json").exists() {
            cmd.arg("--resume");
        } else {
            if dir.exists() {
                // A run that died before its first checkpoint: nothing to keep.
                std::fs::remove_dir_all(&dir)
                    .with_context(|| format!("cannot clear {}", dir.display()))?;
            }
            cmd.args(["--task", &plan.task])
                .args(["--set-size", &plan.set_size.to_string()])
                .args(["--schedule", &plan.schedule])
                .args(["--algo", &plan.algo])
                .args(["--seed", &(plan.seed + r as u64).to_string()]);
            if let Some(g) = plan.generations {
                cmd.args(["--generations", &g.to_string()]);
            }
            cmd.args(&plan.extra);
        }
        if let Some(t) = plan.threads {
            cmd.args(["--threads", &t.to_string()]);
        }
        if quiet {
            cmd.arg("--quiet");
        }
        run(&mut cmd)?;
        worked = true;
    }
    let evaluated = ["default", "local", "global"]
        .iter()
        .all(|s| dir.join("eval").join(format!("{s}-scores.csv")).exists());
    if !evaluated || worked {
        let mut cmd = Command::new(bin);
        cmd.arg("evaluate")
            .arg(&dir)
            .args(["--set", "default,local,global", "--quiet"]);
        if let Some(t) = plan.threads {
            cmd.args(["--threads", &t.to_string()]);
        }
        run(&mut cmd)?;
        worked = true;
    }
    Ok(worked)
}

/// Refuse to reuse (or resume) a run directory that holds another configuration.
fn check_same(plan: &Plan, r: usize, dir: &Path, m: &Value) -> Result<()> {
    let seed = plan.seed + r as u64;
    let mut differs = Vec::new();
    let mut cmp = |what: &str, have: &Value, want: Value| {
        if *have != want {
            differs.push(format!("{what} {have} ≠ {want}"));
        }
    };
    cmp("task", &m["task"], Value::from(plan.task.as_str()));
    cmp("set size", &m["set_size"], Value::from(plan.set_size));
    cmp("algorithm", &m["algo"], Value::from(plan.algo.as_str()));
    cmp(
        "schedule",
        &m["schedule"],
        Value::from(plan.schedule.as_str()),
    );
    cmp("seed", &m["seed"], Value::from(seed));
    if let Some(g) = plan.generations {
        cmp(
            "generations",
            &m["config"]["run"]["generations"],
            Value::from(g),
        );
    }
    if differs.is_empty() {
        return Ok(());
    }
    bail!(
        "{} holds a run of another configuration ({}): nothing was changed; give this experiment its own --out",
        dir.display(),
        differs.join(", ")
    )
}

/// Mean reward of the ensemble on its learning set: every learning cell scored by the
/// controller that owns it (`clusters.json`), cells left unassigned by the budget excluded.
pub fn ensemble_mean(dir: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(dir.join("clusters.json")).ok()?;
    let v: Value = serde_json::from_str(&text).ok()?;
    let (mut sum, mut n) = (0.0, 0usize);
    for c in v["clusters"].as_array()? {
        let owned = c["morphologies"].as_array()?.len();
        sum += c["generalist_mean"].as_f64()? * owned as f64;
        n += owned;
    }
    (n > 0).then(|| sum / n as f64)
}

/// Mean of a scores file's `nearest` column.
pub fn set_mean(dir: &Path, set: &str) -> Option<f64> {
    let text = std::fs::read_to_string(dir.join("eval").join(format!("{set}-scores.csv"))).ok()?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next()?.split(',').collect();
    let col = header.iter().position(|h| *h == "nearest")?;
    let vals: Vec<f64> = lines
        .filter_map(|l| l.split(',').nth(col)?.parse().ok())
        .collect();
    (!vals.is_empty()).then(|| vals.iter().sum::<f64>() / vals.len() as f64)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Print the summary table of `plan`'s runs.
pub fn table(plan: &Plan) {
    let base = plan.base();
    println!(
        "\n{} · set size {} · {} · {} · mean rewards (the paper plots fitness = −reward); \
         on M: each learning cell by the controller owning it; default/local/global: the \
         `nearest` score\n",
        plan.task, plan.set_size, plan.algo, plan.schedule
    );
    println!(
        "{:>4} {:>6} {:>9} {:>9} {:>11} {:>10} {:>10} {:>10} {:>8}",
        "run", "seed", "clusters", "gens", "episodes", "on M", "default", "local", "global"
    );
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 7];
    for r in 0..plan.runs {
        let dir = plan.run_dir(&base, r);
        let Some(m) = manifest(&dir) else { continue };
        let s = &m["summary"];
        let row = [
            s["clusters"].as_f64().unwrap_or(f64::NAN),
            s["generations"].as_f64().unwrap_or(f64::NAN),
            s["evaluations"].as_f64().unwrap_or(f64::NAN),
            ensemble_mean(&dir).unwrap_or(f64::NAN),
            set_mean(&dir, "default").unwrap_or(f64::NAN),
            set_mean(&dir, "local").unwrap_or(f64::NAN),
            set_mean(&dir, "global").unwrap_or(f64::NAN),
        ];
        println!(
            "{:>4} {:>6} {:>9} {:>9} {:>11} {:>10.2} {:>10.2} {:>10.2} {:>8.2}",
            r,
            m["seed"]
                .as_u64()
                .map_or_else(|| "?".to_string(), |s| s.to_string()),
            row[0],
            row[1],
            row[2],
            row[3],
            row[4],
            row[5],
            row[6]
        );
        for (c, v) in cols.iter_mut().zip(row) {
            c.push(v);
        }
    }
    let med: Vec<f64> = cols.into_iter().map(median).collect();
    println!(
        "{:>4} {:>6} {:>9} {:>9} {:>11} {:>10.2} {:>10.2} {:>10.2} {:>8.2}",
        "med", "", med[0], med[1], med[2], med[3], med[4], med[5], med[6]
    );
    println!("\nruns in {}", base.display());
}

pub fn main(args: &[String]) -> Result<()> {
    let plan = parse(args)?;
    let bin = binary()?;
    let start = Instant::now();
    for r in 0..plan.runs {
        eprintln!(
            "== run {}/{} (seed {})",
            r + 1,
            plan.runs,
            plan.seed + r as u64
        );
        ensure_run(&bin, &plan, r, false)?;
    }
    table(&plan);
    println!("wall time {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}
