//! `cargo xtask study` (plan a task's whole study, run every run, then the report) and
//! `cargo xtask report`: thin wrappers over `generalist study plan|run` and `generalist report`.
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use anyhow::{anyhow, Result};
use config::study::Budget;
use config::Overrides;
use registry::Task;

use crate::{root, run};

/// The evolve flags after `--` of a plan of `task`, read and checked as `generalist study
/// plan` reads and checks them (the `config` crate's flags and rules), before anything is
/// built: the overrides for every run, and the first run's seed when `--seed` gave one.
///
/// # Errors
/// Flags that do not parse, or that a plan sets for each of its groups.
pub fn extra_overrides(task: Task, extra: &[String]) -> Result<(Overrides, Option<u64>)> {
    let flags = config::flags::parse_extra(extra).map_err(|e| {
        let text = e.render().to_string();
        let text = text.trim_end();
        // clap's text starts with its own "error: ", which anyhow's report adds.
        let text = text.strip_prefix("error: ").unwrap_or(text);
        anyhow!("in the extra evolve flags after `--`: {text}")
    })?;
    Ok(config::study::extra_flags(task, flags)?)
}

/// `cargo xtask study`.
#[derive(Debug, clap::Args)]
pub struct StudyArgs {
    /// Task.
    task: Task,
    /// Budget.
    #[arg(long, value_enum, default_value = "small")]
    budget: Budget,
    /// Runs per configuration instead of the budget's.
    #[arg(long)]
    runs: Option<usize>,
    /// Generation budget of the set-size runs instead of the budget's.
    #[arg(long)]
    generations: Option<usize>,
    /// Flags of `generalist study plan` for the comparisons and the selection, passed on as
    /// they are (e.g. `--plan-flag=--only=sizes`, `--plan-flag=--compare-evaluations=20000`).
    #[arg(long = "plan-flag", value_name = "FLAG", allow_hyphen_values = true)]
    plan_flags: Vec<String>,
    /// Learning-set sizes instead of the paper's (comma-separated).
    #[arg(long, value_delimiter = ',')]
    sizes: Option<Vec<usize>>,
    /// Runs at once (default: `generalist study run --all`'s, 4 per core).
    #[arg(long)]
    parallel: Option<usize>,
    /// The study directory (default results/TASK-study, `-reduced` or `-medium` for those budgets,
    /// with the variant and the extra flags appended).
    #[arg(long)]
    out: Option<PathBuf>,
    /// A named study variant of `generalist study plan --variant` (e.g. paper-numbers).
    #[arg(long)]
    variant: Option<String>,
    /// Extra evolve flags for every run (a study variant), after `--`.
    #[arg(last = true)]
    extra: Vec<String>,
}

/// `cargo xtask report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// A study directory or a directory of runs.
    dir: PathBuf,
    /// Where to write the report (default DIR/report).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Which ensemble score the figures use (first, nearest, best).
    #[arg(long)]
    score: Option<String>,
    /// Reward at which a morphology counts as handled well.
    #[arg(long, allow_hyphen_values = true)]
    handled: Option<f64>,
}

pub fn main(a: StudyArgs) -> Result<()> {
    extra_overrides(a.task, &a.extra)?;
    let bin = crate::binary()?;
    let dir = a.out.as_deref().map(crate::abs).unwrap_or_else(|| {
        root().join(config::study::default_dir(
            a.task,
            a.budget,
            a.variant.as_deref(),
            &a.extra,
        ))
    });
    let start = Instant::now();
    let mut plan = Command::new(&bin);
    plan.args(["study", "plan", a.task.name(), "--out"])
        .arg(&dir)
        .args(["--budget", a.budget.name()]);
    if let Some(r) = a.runs {
        plan.args(["--runs", &r.to_string()]);
    }
    if let Some(g) = a.generations {
        plan.args(["--generations", &g.to_string()]);
    }
    if let Some(s) = &a.sizes {
        let s: Vec<String> = s.iter().map(usize::to_string).collect();
        plan.args(["--sizes", &s.join(",")]);
    }
    if let Some(v) = &a.variant {
        plan.args(["--variant", v]);
    }
    plan.args(&a.plan_flags);
    if !a.extra.is_empty() {
        plan.arg("--").args(&a.extra);
    }
    run(&mut plan)?;
    let mut go = Command::new(&bin);
    go.args(["study", "run"])
        .arg(&dir)
        .args(["--all", "--quiet"]);
    if let Some(p) = a.parallel {
        go.args(["--parallel", &p.to_string()]);
    }
    run(&mut go)?;
    run(Command::new(&bin).arg("report").arg(&dir))?;
    eprintln!("study finished in {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}

pub fn report_cmd(a: ReportArgs) -> Result<()> {
    let bin = crate::binary()?;
    let dir = crate::abs(&a.dir);
    let mut cmd = Command::new(bin);
    cmd.arg("report").arg(&dir);
    if let Some(o) = &a.out {
        cmd.arg("--out").arg(crate::abs(o));
    }
    if let Some(s) = &a.score {
        cmd.args(["--score", s]);
    }
    if let Some(h) = a.handled {
        cmd.args(["--handled", &h.to_string()]);
    }
    run(&mut cmd)
}
