//! `generalist evaluate` (score a run's ensemble on morphology sets) and `generalist report`.
use std::fmt::Write as _;
use std::path::Path;

use anyhow::{bail, Context, Result};
use morph::{GridPoint, SetKind};

use crate::args::{EvaluateArgs, ReportArgs};
use crate::evaluator::{compile_models, ParallelEvaluator};
use crate::evolve::pool;
use crate::files::{self, ClustersFile, Manifest};

pub fn evaluate(a: EvaluateArgs) -> Result<()> {
    let sets: Vec<SetKind> = a
        .set
        .iter()
        .map(|s| s.parse::<SetKind>().map_err(anyhow::Error::from))
        .collect::<Result<_>>()?;
    let pool = pool(a.threads)?;
    pool.install(|| {
        for set in sets {
            let mean = evaluate_set(&a.run_dir, set)?;
            if !a.quiet {
                eprintln!("{}: {set} set, mean reward {mean:.2}", a.run_dir.display());
            }
        }
        Ok(())
    })
}

/// Per-morphology scores of an ensemble (docs/run-format.md, `SET-scores.csv`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scores {
    /// The first cluster's controller.
    pub first: f64,
    /// The controller owning the nearest learning cell.
    pub nearest: f64,
    /// The best controller of the ensemble.
    pub best: f64,
    /// Which cluster `nearest` used.
    pub nearest_cluster: usize,
}

/// The cluster that owns the learning cell nearest to `cell` (Euclidean distance in grid
/// steps; ties go to the earlier owned cell in grid order).
pub fn nearest_owner(clusters: &ClustersFile, cell: (usize, usize)) -> Option<usize> {
    let mut owned: Vec<((usize, usize), usize)> = clusters
        .clusters
        .iter()
        .flat_map(|c| c.morphologies.iter().map(move |&m| (m, c.cluster)))
        .collect();
    owned.sort_unstable();
    let d2 = |m: (usize, usize)| {
        let di = m.0 as i64 - cell.0 as i64;
        let dj = m.1 as i64 - cell.1 as i64;
        di * di + dj * dj
    };
    owned.iter().min_by_key(|(m, _)| d2(*m)).map(|&(_, c)| c)
}

/// Score every controller of the run in `run` on `set`; writes `eval/SET.csv` and
/// `eval/SET-scores.csv`. Returns the mean of the `nearest` score.
///
/// # Errors
/// When the run is unfinished or its files are malformed.
pub fn evaluate_set(run: &Path, set: SetKind) -> Result<f64> {
    let manifest = Manifest::load(run)?;
    if manifest.status != "done" {
        bail!(
            "{} is not finished (status {}): resume it first",
            run.display(),
            manifest.status
        );
    }
    let (clusters, ctrls) = ClustersFile::load_with_controllers(run)?;
    if ctrls.is_empty() {
        bail!("{}: clusters.json lists no controller", run.display());
    }
    let config = &manifest.config;
    for c in &ctrls {
        if c.task != config.task {
            bail!(
                "{}: controller of cluster {} is for {}, the run is {}",
                run.display(),
                c.cluster,
                c.task,
                config.task
            );
        }
    }
    let points: Vec<GridPoint> = config.grid_spec().set(set, config.set_size)?;
    let models = compile_models(config.task, &points, &config.options)?;
    let cells: Vec<(usize, usize)> = points.iter().map(|p| (p.i, p.j)).collect();
    let eval = ParallelEvaluator::new(
        models,
        cells,
        ctrls[0].mlp(),
        config.reset,
        config.run.seed,
        config.max_steps(),
    );
    let jobs: Vec<(&[f64], usize)> = ctrls
        .iter()
        .flat_map(|c| (0..points.len()).map(move |m| (c.params.as_slice(), m)))
        .collect();
    let episodes = eval.episodes(&jobs)?;

    let mut long = String::from("set,cluster,i,j,p1,p2,reward,steps\n");
    for (k, c) in ctrls.iter().enumerate() {
        for (m, p) in points.iter().enumerate() {
            let ep = &episodes[k * points.len() + m];
            writeln!(
                long,
                "{set},{},{},{},{},{},{},{}",
                c.cluster, p.i, p.j, p.morph.p1, p.morph.p2, ep.reward, ep.steps
            )?;
        }
    }
    let mut scores = String::from("set,i,j,p1,p2,first,nearest,best,nearest_cluster\n");
    let mut sum = 0.0;
    for (m, p) in points.iter().enumerate() {
        let reward = |k: usize| episodes[k * points.len() + m].reward;
        let owner = nearest_owner(&clusters, (p.i, p.j)).unwrap_or(ctrls[0].cluster);
        let owner_k = ctrls
            .iter()
            .position(|c| c.cluster == owner)
            .context("owner cluster has no controller")?;
        let s = Scores {
            first: reward(0),
            nearest: reward(owner_k),
            best: (0..ctrls.len())
                .map(reward)
                .fold(f64::NEG_INFINITY, f64::max),
            nearest_cluster: owner,
        };
        sum += s.nearest;
        writeln!(
            scores,
            "{set},{},{},{},{},{},{},{},{}",
            p.i, p.j, p.morph.p1, p.morph.p2, s.first, s.nearest, s.best, s.nearest_cluster
        )?;
    }
    let dir = run.join("eval");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    files::write_atomic(&dir.join(format!("{set}.csv")), long.as_bytes())?;
    files::write_atomic(&dir.join(format!("{set}-scores.csv")), scores.as_bytes())?;
    Ok(sum / points.len() as f64)
}

pub fn report(a: ReportArgs) -> Result<()> {
    let out = a.out.clone().unwrap_or_else(|| a.dir.join("report"));
    let score = a.score.parse().map_err(anyhow::Error::msg)?;
    let opts = report::ReportOptions {
        score,
        threshold: a.threshold,
        ..Default::default()
    };
    let summary = report::build(&a.dir, &out, &opts)
        .with_context(|| format!("cannot build the report from {}", a.dir.display()))?;
    for s in &summary.skipped {
        eprintln!("note: {s:?}");
    }
    eprintln!(
        "{} runs in {} groups; {} files written; report at {}",
        summary.runs,
        summary.groups,
        summary.written.len(),
        out.join("report.md").display()
    );
    Ok(())
}
