//! `cargo xtask experiment`: R runs of one configuration, each evaluated on the default, local
//! and global sets, then a summary table read from the run files (`runfmt`).
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Result};
use evo::{Algo, ScheduleKind};
use morph::SetKind;
use registry::Task;
use runfmt::{ClustersFile, ConfigDoc, Manifest, ScoreRow, Status};

use crate::{root, run};

/// `cargo xtask experiment`.
#[derive(Debug, clap::Args)]
pub struct ExperimentArgs {
    /// Task.
    task: Task,
    /// Learning-set size.
    #[arg(long, default_value_t = 16)]
    set_size: usize,
    /// Runs (seeds S, S+1, …).
    #[arg(long, default_value_t = 1)]
    runs: usize,
    /// Training schedule.
    #[arg(long, default_value = "incremental")]
    schedule: ScheduleKind,
    /// Algorithm.
    #[arg(long, default_value = "generalist")]
    algo: Algo,
    /// Generation budget (default: the paper's 5000).
    #[arg(long)]
    generations: Option<usize>,
    /// Seed of the first run.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads of each run.
    #[arg(long)]
    threads: Option<usize>,
    /// Base directory (default results/TASK, with the extra flags appended).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Extra evolve flags for every run (after `--`).
    #[arg(last = true)]
    extra: Vec<String>,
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

impl ExperimentArgs {
    fn base(&self) -> PathBuf {
        self.out.as_deref().map(crate::abs).unwrap_or_else(|| {
            root()
                .join("results")
                .join(format!("{}{}", self.task, variant_suffix(&self.extra)))
        })
    }

    fn run_dir(&self, r: usize) -> PathBuf {
        self.base()
            .join(format!("size-{}", self.set_size))
            .join(format!("{}-{}", self.algo, self.schedule))
            .join(format!("run-{r}"))
    }
}

fn manifest(dir: &Path) -> Result<Option<Manifest<ConfigDoc>>> {
    if !dir.join(runfmt::paths::MANIFEST).is_file() {
        return Ok(None);
    }
    Ok(Some(Manifest::read(dir)?))
}

/// Make run `r` exist, finished and evaluated: skip what is done, resume what was
/// interrupted, refuse a directory that holds another configuration.
fn ensure_run(bin: &Path, a: &ExperimentArgs, r: usize) -> Result<()> {
    let dir = a.run_dir(r);
    let seed = a.seed + r as u64;
    let m = manifest(&dir)?;
    if let Some(m) = &m {
        let differs = m.task != a.task
            || m.set_size != a.set_size
            || m.algo != a.algo
            || m.schedule != a.schedule
            || m.seed != seed
            || a.generations.is_some_and(|g| m.generations != g);
        if differs {
            bail!(
                "{} holds a run of another configuration ({} {} {} size {} seed {}): nothing \
                 was changed; give this experiment its own --out",
                dir.display(),
                m.task,
                m.algo,
                m.schedule,
                m.set_size,
                m.seed
            );
        }
    }
    let done = m.as_ref().is_some_and(|m| m.status == Status::Done);
    if !done {
        let mut cmd = Command::new(bin);
        cmd.arg("evolve").arg("--out").arg(&dir);
        if dir.join(runfmt::paths::CHECKPOINT).exists() {
            cmd.arg("--resume");
        } else {
            if dir.exists() {
                // A run that died before its first checkpoint: nothing to keep.
                std::fs::remove_dir_all(&dir)?;
            }
            cmd.args(["--task", a.task.name()])
                .args(["--set-size", &a.set_size.to_string()])
                .args(["--schedule", a.schedule.name()])
                .args(["--algo", a.algo.name()])
                .args(["--seed", &seed.to_string()]);
            if let Some(g) = a.generations {
                cmd.args(["--generations", &g.to_string()]);
            }
            cmd.args(&a.extra);
        }
        if let Some(t) = a.threads {
            cmd.args(["--threads", &t.to_string()]);
        }
        run(&mut cmd)?;
    }
    let sets = SetKind::TEST_SETS;
    let evaluated = sets
        .iter()
        .all(|&s| dir.join(runfmt::paths::scores(s, false)).is_file());
    if !evaluated || !done {
        let mut cmd = Command::new(bin);
        cmd.arg("evaluate")
            .arg(&dir)
            .args(["--set", "default,local,global", "--quiet"]);
        if let Some(t) = a.threads {
            cmd.args(["--threads", &t.to_string()]);
        }
        run(&mut cmd)?;
    }
    Ok(())
}

/// Mean reward of the ensemble on its learning set: every learning cell scored by the
/// controller that owns it, cells left unassigned by the budget excluded.
fn ensemble_mean(dir: &Path) -> Option<f64> {
    let c = ClustersFile::read(dir).ok()?;
    let (mut sum, mut n) = (0.0, 0usize);
    for e in &c.clusters {
        sum += e.generalist_mean * e.cells.len() as f64;
        n += e.cells.len();
    }
    (n > 0).then(|| sum / n as f64)
}

/// Mean of a scores file's `nearest` column.
fn set_mean(dir: &Path, task: Task, set: SetKind) -> Option<f64> {
    let rows: Vec<ScoreRow> =
        runfmt::read_set_csv(&dir.join(runfmt::paths::scores(set, false)), task).ok()?;
    (!rows.is_empty()).then(|| rows.iter().map(|r| r.nearest).sum::<f64>() / rows.len() as f64)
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

fn table(a: &ExperimentArgs) {
    println!(
        "\n{} · set size {} · {} · {} · mean rewards (the paper plots fitness = −reward); \
         on M: each learning cell by the controller owning it; default/local/global: the \
         `nearest` score\n",
        a.task, a.set_size, a.algo, a.schedule
    );
    println!(
        "{:>4} {:>6} {:>9} {:>9} {:>11} {:>10} {:>10} {:>10} {:>8}",
        "run", "seed", "clusters", "gens", "episodes", "on M", "default", "local", "global"
    );
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 7];
    for r in 0..a.runs {
        let dir = a.run_dir(r);
        let Ok(Some(m)) = manifest(&dir) else {
            continue;
        };
        let s = m.summary.as_ref();
        let row = [
            s.map_or(f64::NAN, |s| s.clusters as f64),
            s.map_or(f64::NAN, |s| s.generations as f64),
            s.map_or(f64::NAN, |s| s.evaluations as f64),
            ensemble_mean(&dir).unwrap_or(f64::NAN),
            set_mean(&dir, m.task, SetKind::Default).unwrap_or(f64::NAN),
            set_mean(&dir, m.task, SetKind::Local).unwrap_or(f64::NAN),
            set_mean(&dir, m.task, SetKind::Global).unwrap_or(f64::NAN),
        ];
        println!(
            "{:>4} {:>6} {:>9} {:>9} {:>11} {:>10.2} {:>10.2} {:>10.2} {:>8.2}",
            r, m.seed, row[0], row[1], row[2], row[3], row[4], row[5], row[6]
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
    println!("\nruns in {}", a.base().display());
}

pub fn main(a: ExperimentArgs) -> Result<()> {
    if a.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let bin = crate::binary()?;
    let start = Instant::now();
    for r in 0..a.runs {
        eprintln!("== run {}/{} (seed {})", r + 1, a.runs, a.seed + r as u64);
        ensure_run(&bin, &a, r)?;
    }
    table(&a);
    println!("wall time {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}
