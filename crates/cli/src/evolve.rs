//! `generalist evolve`: run the generalist algorithm (or the baseline) into a run directory.
use std::fs;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use evo::{GenerationRecord, Run};
use serde::{Deserialize, Serialize};

use crate::args::EvolveArgs;
use crate::config::ExperimentConfig;
use crate::evaluator::{compile_models, ParallelEvaluator};
use crate::files::{self, ClusterEntry, ClustersFile, ControllerFile, Manifest, Summary};

/// The generations.csv header (docs/run-format.md).
pub const GENERATIONS_HEADER: &str = "generation,cluster,morph_i,morph_j,pop_best,pop_mean,pop_median,pop_worst,generalist_mean,generalist_std,generalist_best,generalist_worst,evaluations,wall_ms";

/// `checkpoint.json`: the run state between two generations.
#[derive(Serialize, Deserialize)]
struct Checkpoint {
    format: u32,
    config: ExperimentConfig,
    run: Run,
    wall_ms: f64,
    unstable_episodes: u64,
    env_steps: u64,
}

/// Build a thread pool of `threads` workers (all cores when `None`).
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        if t == 0 {
            bail!("--threads must be at least 1");
        }
        b = b.num_threads(t);
    }
    b.build().context("cannot start worker threads")
}

pub fn evolve(a: EvolveArgs) -> Result<()> {
    let pool = pool(a.threads)?;
    pool.install(|| evolve_in_pool(&a))
}

fn csv_row(r: &GenerationRecord, cells: &[(usize, usize)], wall_ms: f64) -> String {
    let (mi, mj) = match r.morph {
        Some(m) => (cells[m].0.to_string(), cells[m].1.to_string()),
        None => (String::new(), String::new()),
    };
    let g = &r.generalist;
    format!(
        "{},{},{mi},{mj},{},{},{},{},{},{},{},{},{},{:.0}\n",
        r.generation,
        r.cluster,
        r.pop.best,
        r.pop.mean,
        r.pop.median,
        r.pop.worst,
        g.mean,
        g.std,
        g.best,
        g.worst,
        r.evaluations,
        wall_ms
    )
}

fn evolve_in_pool(a: &EvolveArgs) -> Result<()> {
    let out = &a.out;
    let (config, mut run, mut wall_offset_ms, unstable_before, steps_before) = if a.resume {
        let path = out.join("checkpoint.json");
        if !path.exists() {
            if out.join("clusters.json").exists() {
                bail!("{} is already finished: nothing to resume", out.display());
            }
            bail!("{} has no checkpoint.json to resume from", out.display());
        }
        let cp: Checkpoint = files::read_json(&path)?;
        if cp.format != files::FORMAT {
            bail!(
                "{}: checkpoint format {} is not supported",
                path.display(),
                cp.format
            );
        }
        (
            cp.config,
            cp.run,
            cp.wall_ms,
            cp.unstable_episodes,
            cp.env_steps,
        )
    } else {
        let config = ExperimentConfig::from_args(a)?;
        files::check_fresh_dir(out)?;
        let mlp = config.mlp();
        let cells = config.grid_spec().learning(config.set_size)?;
        let run = Run::new(
            config.run.clone(),
            mlp.n_params(),
            cells.iter().map(|p| (p.i, p.j)).collect(),
        )?;
        (config, run, 0.0, 0, 0)
    };
    let grid = config.grid_spec();
    let learning = grid.learning(config.set_size)?;
    let cells: Vec<(usize, usize)> = learning.iter().map(|p| (p.i, p.j)).collect();
    let models = compile_models(config.task, &learning, &config.options)?;
    let eval = ParallelEvaluator::new(
        models,
        cells.clone(),
        config.mlp(),
        config.reset,
        config.run.seed,
        config.max_steps(),
    );

    fs::create_dir_all(out.join("controllers"))
        .with_context(|| format!("cannot create {}", out.display()))?;
    let gen_path = out.join("generations.csv");
    if a.resume {
        // Keep exactly the rows the checkpoint had seen.
        let text = fs::read_to_string(&gen_path).unwrap_or_default();
        let mut kept = String::from(GENERATIONS_HEADER);
        kept.push('\n');
        for line in text.lines().skip(1).take(run.generation()) {
            kept.push_str(line);
            kept.push('\n');
        }
        files::write_atomic(&gen_path, kept.as_bytes())?;
    } else {
        files::write_json(&out.join("manifest.json"), &Manifest::new(&config))?;
        files::write_atomic(&gen_path, format!("{GENERATIONS_HEADER}\n").as_bytes())?;
    }
    let mut csv = fs::OpenOptions::new()
        .append(true)
        .open(&gen_path)
        .with_context(|| format!("cannot open {}", gen_path.display()))?;

    let bar = progress_bar(
        a.quiet,
        config.run.generations as u64,
        run.generation() as u64,
    );
    let start = Instant::now();
    let mut last_checkpoint = Instant::now();
    let mut steps_here = 0usize;
    let checkpoint = |run: &Run, wall: f64, unstable: u64, steps: u64| -> Result<()> {
        let cp = Checkpoint {
            format: files::FORMAT,
            config: config.clone(),
            run: run.clone(),
            wall_ms: wall,
            unstable_episodes: unstable,
            env_steps: steps,
        };
        files::write_json(&out.join("checkpoint.json"), &cp)
    };
    if !a.resume {
        checkpoint(&run, 0.0, 0, 0)?;
    }
    while let Some(rec) = run.step(&eval)? {
        let wall = wall_offset_ms + start.elapsed().as_secs_f64() * 1e3;
        csv.write_all(csv_row(&rec, &cells, wall).as_bytes())?;
        bar.set_position(rec.generation as u64);
        bar.set_message(format!(
            "cluster {} · generalist mean {:.1} · best {:.1}",
            rec.cluster, rec.generalist.mean, rec.pop.best
        ));
        steps_here += 1;
        let stop_now = a.stop_after.is_some_and(|n| steps_here >= n) && !run.is_done();
        if !run.is_done()
            && (stop_now || last_checkpoint.elapsed().as_secs_f64() >= a.checkpoint_secs)
        {
            csv.flush()?;
            checkpoint(
                &run,
                wall,
                unstable_before + eval.unstable_episodes(),
                steps_before + eval.env_steps(),
            )?;
            last_checkpoint = Instant::now();
        }
        if stop_now {
            bar.abandon_with_message("stopped; continue with --resume");
            return Ok(());
        }
    }
    csv.flush()?;
    bar.finish_and_clear();
    if eval.failed_episodes() > 0 {
        bail!(
            "{} episodes could not run; the run is kept resumable in {}",
            eval.failed_episodes(),
            out.display()
        );
    }
    wall_offset_ms += start.elapsed().as_secs_f64() * 1e3;
    let counts = Counts {
        wall_ms: wall_offset_ms,
        unstable: unstable_before + eval.unstable_episodes(),
        steps: steps_before + eval.env_steps(),
    };
    finish(out, &config, &run, &cells, counts)
}

/// What a run measured about itself.
struct Counts {
    wall_ms: f64,
    unstable: u64,
    steps: u64,
}

fn finish(
    out: &Path,
    config: &ExperimentConfig,
    run: &Run,
    cells: &[(usize, usize)],
    counts: Counts,
) -> Result<()> {
    let Counts {
        wall_ms,
        unstable,
        steps,
    } = counts;
    let mlp = config.mlp();
    let mut entries = Vec::new();
    for c in run.clusters() {
        let rel = files::controller_path(c.cluster);
        let file = ControllerFile {
            format: files::FORMAT,
            task: config.task,
            layout: mlp.layout,
            variant: mlp.variant,
            cluster: c.cluster,
            params: c.params.clone(),
        };
        files::write_json(&out.join(&rel), &file)?;
        entries.push(ClusterEntry {
            cluster: c.cluster,
            controller: rel.to_string_lossy().into_owned(),
            morphologies: c.morphologies.iter().map(|&m| cells[m]).collect(),
            generations: c.generations,
            evaluations: c.evaluations,
            generalist_mean: c.generalist_mean,
            stop: c.stop,
        });
    }
    let clusters = ClustersFile {
        clusters: entries,
        unassigned: run.unassigned().iter().map(|&m| cells[m]).collect(),
    };
    files::write_json(&out.join("clusters.json"), &clusters)?;
    let mut manifest = Manifest::load(out)?;
    manifest.status = "done".into();
    manifest.summary = Some(Summary {
        clusters: run.clusters().len(),
        generations: run.generation(),
        evaluations: run.evaluations(),
        wall_s: wall_ms / 1e3,
        generalist_mean: run
            .clusters()
            .first()
            .map_or(f64::NAN, |c| c.generalist_mean),
        unstable_episodes: unstable,
        env_steps: steps,
    });
    files::write_json(&out.join("manifest.json"), &manifest)?;
    let cp = out.join("checkpoint.json");
    if cp.exists() {
        fs::remove_file(&cp).with_context(|| format!("cannot remove {}", cp.display()))?;
    }
    eprintln!(
        "{}: {} cluster(s), {} generations, {} episodes, {steps} env steps, generalist mean reward {:.2} ({:.1} s)",
        out.display(),
        run.clusters().len(),
        run.generation(),
        run.evaluations(),
        run.clusters().first().map_or(f64::NAN, |c| c.generalist_mean),
        wall_ms / 1e3
    );
    Ok(())
}

/// A progress bar on stderr (hidden when quiet or when stderr is not a terminal).
pub fn progress_bar(quiet: bool, len: u64, pos: u64) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_position(pos);
    bar
}
