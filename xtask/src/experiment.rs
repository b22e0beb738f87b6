//! `cargo xtask experiment`: R runs of one configuration, each evaluated on the default, local
//! and global sets, then a summary table — a thin wrapper over the study commands of the
//! `generalist` binary (the `experiment` crate's study layer): the configuration is planned
//! as a one-group study in `BASE/size-N/ALGO-SCHEDULE/`, run by the library's runner (which
//! takes each run's lock, skips finished runs and resumes interrupted ones) and summarised by
//! `generalist study status --runs`.
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Result};
use evo::{Algo, ScheduleKind};
use registry::Task;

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
    /// Training schedule [default: incremental]
    #[arg(long)]
    schedule: Option<ScheduleKind>,
    /// Algorithm.
    #[arg(long, default_value = "generalist")]
    algo: Algo,
    /// Generation budget (default: the paper's 5000).
    #[arg(long)]
    generations: Option<usize>,
    /// Seed of the first run.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (one pool shared by the runs, which go one per thread at a time).
    #[arg(long)]
    threads: Option<usize>,
    /// Base directory (default results/TASK, with the extra flags appended).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Extra evolve flags for every run (after `--`).
    #[arg(last = true)]
    extra: Vec<String>,
}

impl ExperimentArgs {
    /// The schedule of the runs (the default's when none is given).
    fn schedule(&self) -> ScheduleKind {
        self.schedule.unwrap_or_default()
    }

    fn base(&self) -> PathBuf {
        self.out.as_deref().map(crate::abs).unwrap_or_else(|| {
            root().join("results").join(format!(
                "{}{}",
                self.task,
                config::study::flags_suffix(&self.extra)
            ))
        })
    }

    /// The one-group study of this configuration: its runs are `run-R` in it.
    fn study_dir(&self) -> PathBuf {
        self.base()
            .join(format!("size-{}", self.set_size))
            .join(format!("{}-{}", self.algo, self.schedule()))
    }

    /// The configuration every run gets, resolved by the `config` crate as the binary will
    /// resolve it (the extra flags read as `generalist evolve` reads them, the rules about
    /// which flags combine checked), so a mistake is reported before anything is built.
    fn check(&self) -> Result<()> {
        let (extra, seed) = crate::study::extra_overrides(self.task, &self.extra)?;
        if seed.is_some() {
            bail!("--seed after `--`: give the first run's seed as `--seed S` before `--`");
        }
        config::Overrides {
            set_size: Some(self.set_size),
            // Given only when given: a schedule means nothing for the baseline or on one body,
            // and is refused there as `evolve` refuses it.
            schedule: self.schedule,
            algo: Some(self.algo),
            generations: self.generations,
            seed: Some(self.seed),
            ..extra
        }
        .resolve(None)?;
        Ok(())
    }

    /// `generalist study plan` of the configuration, written into [`Self::study_dir`].
    fn plan(&self, bin: &std::path::Path) -> Command {
        let mut cmd = Command::new(bin);
        // The paper budget only for its 5000 generations: `--runs`, `--sizes` and `--only`
        // replace the rest of it.
        cmd.args(["study", "plan", self.task.name(), "--budget", "paper"])
            .args(["--only", "sizes", "--flat"])
            .args(["--sizes", &self.set_size.to_string()])
            .args(["--runs", &self.runs.to_string()])
            .args(["--algo", self.algo.name()])
            .arg("--out")
            .arg(self.study_dir());
        // Given only when given, as for `evolve`: the baseline has no schedule.
        if let Some(s) = self.schedule {
            cmd.args(["--schedule", s.name()]);
        }
        if let Some(g) = self.generations {
            cmd.args(["--generations", &g.to_string()]);
        }
        // After `--`: the seed of run 0 (run r has seed + r), then the user's extra flags.
        cmd.args(["--", "--seed", &self.seed.to_string()])
            .args(&self.extra);
        cmd
    }
}

pub fn main(a: ExperimentArgs) -> Result<()> {
    a.check()?;
    // An experiment draws nothing: the binary without rendering builds in less time.
    let bin = crate::binary_without_render()?;
    let start = Instant::now();
    let dir = a.study_dir();
    run(&mut a.plan(&bin))?;
    let mut go = Command::new(&bin);
    go.args(["study", "run"])
        .arg(&dir)
        .args(["--all", "--quiet"]);
    if let Some(t) = a.threads {
        go.args(["--threads", &t.to_string()]);
    }
    run(&mut go)?;
    run(Command::new(&bin)
        .args(["study", "status"])
        .arg(&dir)
        .arg("--runs"))?;
    println!("wall time {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}
