//! `generalist_cli`: the `generalist` command — argument parsing, progress display and calls
//! into the `experiment` and `report` libraries, nothing more.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

#[macro_use]
pub mod streams;
mod args;
mod progress;
pub mod reference;

use std::ffi::OsString;
use std::path::Path;
use std::time::Duration;

use anyhow::{bail, Context, Result};
use clap::Parser;
use experiment::evolve::{self, EvolveOptions, Outcome};
use experiment::study::{self, RunResult, Select, StudyEvent, StudyRunOptions, Tally};
use experiment::Interrupt;
use morph::GridSpec;
use registry::Task;

use args::{Command, StudyCommand};
use progress::{hms, Display};

/// How a command ended: the library's rule ([`experiment::Ending`]), whose
/// [`code`](experiment::Ending::code) is the exit status. A command that failed returns its
/// error instead.
pub use experiment::Ending as Exit;

/// A command line that does not parse: the binary exits with status 2 ([`EXIT_USAGE`]), as
/// clap and most Unix tools do, instead of 1 (a command that failed).
#[derive(Debug)]
pub struct Usage(pub String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

/// Exit status of a command line that does not parse.
pub const EXIT_USAGE: u8 = 2;

/// The command tree with every command's flags and help, as the binary parses them (for the
/// generated `docs/cli.md` and the tests of the help).
pub fn command() -> clap::Command {
    <args::Cli as clap::CommandFactory>::command()
}

/// Run the command line `args` (the first item is the program name) with no signal handling,
/// as the tests do.
///
/// # Errors
/// Whatever the command reports; the message names the problem.
pub fn run<I, T>(args: I) -> Result<Exit>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    run_with(args, Interrupt::new())
}

/// Run the command line `args`; `interrupt` stops long commands cleanly (the binary raises it
/// on SIGTERM, SIGINT and SIGUSR2).
///
/// # Errors
/// Whatever the command reports; the message names the problem.
pub fn run_with<I, T>(args: I, interrupt: Interrupt) -> Result<Exit>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match args::Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            // clap's text starts with its own "error: "; the binary adds one.
            let text = e.render().to_string();
            let text = text.trim_end();
            return Err(anyhow::Error::new(Usage(
                text.strip_prefix("error: ").unwrap_or(text).to_string(),
            )));
        }
        Err(e) => {
            // --help and --version
            // A reader that closed early (`--help | head -1`) had what it wanted.
            return match outp!("{}", e.render()) {
                Err(e) if e.downcast_ref::<streams::Closed>().is_none() => Err(e),
                _ => Ok(Exit::Done),
            };
        }
    };
    let ended = match cli.command {
        Command::Evolve(a) => evolve(*a, interrupt),
        Command::Evaluate(a) => {
            let selection = a.body_set.selection()?;
            config::bodies::check_space(a.space.as_deref(), selection.as_ref())?;
            match selection {
                Some(sel) => evaluate_bodies(&a, &sel, &interrupt),
                None => evaluate(&a.run_dir, &a.set, a.nearest, &a.run, &interrupt),
            }
        }
        Command::Spaces(a) => spaces(a).map(|()| Exit::Done),
        Command::Rollout(a) => rollout(a, &interrupt).map(|()| Exit::Done),
        Command::Grid(a) => grid(a).map(|()| Exit::Done),
        Command::Model(a) => {
            let body = morph::bodies::place(a.task, &a.space, a.morph)?;
            outp!("{}", experiment::rollout::describe(a.task, body)?)?;
            Ok(Exit::Done)
        }
        Command::Render(a) => render(a, &interrupt).map(|()| Exit::Done),
        Command::Report(a) => report(a).map(|()| Exit::Done),
        Command::Study(StudyCommand::Plan(a)) => plan(a).map(|()| Exit::Done),
        Command::Study(StudyCommand::Run(a)) => study_run(a, interrupt),
        Command::Study(StudyCommand::Status(a)) => status(a).map(|()| Exit::Done),
        Command::Study(StudyCommand::Slurm(a)) => study_slurm(a).map(|()| Exit::Done),
    };
    match ended {
        // The reader of stdout went away (`| head -1`): what it wanted it has.
        Err(e) if e.downcast_ref::<streams::Closed>().is_some() => Ok(Exit::Done),
        other => other,
    }
}

fn secs(s: f64, flag: &str) -> Result<Duration> {
    if !(0.0..1e9).contains(&s) {
        bail!("{flag} must be a number of seconds (0 or more), not {s}");
    }
    Ok(Duration::from_secs_f64(s))
}

fn evolve(a: args::EvolveArgs, interrupt: Interrupt) -> Result<Exit> {
    secs(a.run.log_every, "--log-every")?;
    let opts = EvolveOptions {
        checkpoint_every: secs(a.checkpoint_secs, "--checkpoint-secs")?,
        stop_after: a.stop_after,
        interrupt,
        pool: None,
    };
    let pool = experiment::pool(a.run.threads)?;
    let mut overrides = a.config.overrides();
    overrides.bodies = a.body_set.source(&a.space)?;
    let display = Display::new(a.out.display().to_string(), a.run.quiet, a.run.log_every);
    let mut show = |e: evolve::Event<'_>| display.evolve(&e);
    let outcome = pool.install(|| {
        if a.resume {
            evolve::resume(&a.out, &overrides, &opts, &mut show)
        } else {
            let config = overrides.resolve(a.config_file.as_deref())?;
            evolve::start(config, &a.out, &opts, &mut show)
        }
    });
    display.finish();
    let out = a.out.display();
    let outcome = outcome?;
    match &outcome {
        Outcome::Done(s) => {
            let unstable = if s.unstable_episodes > 0 {
                format!(
                    ", {} unstable episodes (scored −∞, see docs/fidelity.md)",
                    s.unstable_episodes
                )
            } else {
                String::new()
            };
            let stopped = s.stop.as_ref().map_or_else(String::new, |stop| {
                format!("; stopped: {}", stop.describe())
            });
            noteln!(
                "{out}: {} cluster(s), {} generations, {} episodes, {} env steps, generalist \
                 mean reward {:.2}{unstable} ({:.1} s){stopped}",
                s.clusters,
                s.generations,
                s.evaluations,
                s.env_steps,
                s.generalist_mean,
                s.wall_s
            );
        }
        Outcome::Paused { generation } => {
            noteln!("{out}: stopped at generation {generation}; continue with --resume");
        }
        Outcome::Interrupted { generation, cause } => {
            noteln!(
                "{out}: stopped by {cause} at generation {generation}, checkpoint written; \
                 continue with `generalist evolve --resume --out {out}`"
            );
        }
    }
    Ok(outcome.ending())
}

fn evaluate(
    run: &Path,
    sets: &[morph::SetKind],
    nearest: experiment::score::NearestMetric,
    flags: &args::RunFlags,
    interrupt: &Interrupt,
) -> Result<Exit> {
    let pool = experiment::pool(flags.threads)?;
    let display = Display::new(run.display().to_string(), flags.quiet, flags.log_every);
    let every =
        Duration::from_secs_f64(flags.log_every.clamp(0.1, 1e6)).min(Duration::from_secs(1));
    let scores = pool.install(|| {
        experiment::score::evaluate_with(run, sets, nearest, every, interrupt, &|p| {
            display.evaluate(p)
        })
    });
    display.finish();
    let scores = scores?;
    let done = scores.len();
    for s in scores {
        let unstable: usize = s.unstable.iter().sum();
        noteln!(
            "{}: {} set{}, {} morphologies, mean nearest score {:.2}{}",
            run.display(),
            s.set,
            if s.provisional {
                " (provisional ensemble: the run is not finished; written to eval/provisional/)"
            } else {
                ""
            },
            s.morphologies,
            s.nearest_mean,
            if unstable > 0 {
                format!(", unstable episodes per controller {:?}", s.unstable)
            } else {
                String::new()
            }
        );
    }
    if done < sets.len() {
        let left: Vec<String> = sets[done..].iter().map(|s| s.to_string()).collect();
        noteln!(
            "{}: interrupted before the {} set(s) were scored; the sets above are written, \
             score the rest with `--set` again",
            run.display(),
            left.join(", ")
        );
        return Ok(Exit::Resume);
    }
    Ok(Exit::Done)
}

fn evaluate_bodies(
    a: &args::EvaluateArgs,
    sel: &morph::Selection,
    interrupt: &Interrupt,
) -> Result<Exit> {
    let run = &a.run_dir;
    let pool = experiment::pool(a.run.threads)?;
    let display = Display::new(run.display().to_string(), a.run.quiet, a.run.log_every);
    let every =
        Duration::from_secs_f64(a.run.log_every.clamp(0.1, 1e6)).min(Duration::from_secs(1));
    let scored = pool.install(|| {
        let (space, name) = (a.space.as_deref(), a.name.as_deref());
        experiment::score::evaluate_selection(run, sel, space, name, every, interrupt, &|p| {
            display.evaluate(p)
        })
    });
    display.finish();
    let experiment::score::ScoredBodies { set, name, score } = scored?;
    let Some(s) = score else {
        noteln!(
            "{}: interrupted before the body set {name} was scored; nothing written, score it again",
            run.display()
        );
        return Ok(Exit::Resume);
    };
    let unstable: usize = s.unstable.iter().sum();
    noteln!(
        "{}: {} ({} bodies of space `{}`, {}){}, mean nearest score {:.2}{}",
        run.display(),
        s.set,
        s.morphologies,
        set.space_info().name,
        set.source,
        if s.provisional {
            " (provisional ensemble: written to eval/provisional/)"
        } else {
            ""
        },
        s.nearest_mean,
        if unstable > 0 {
            format!(", unstable episodes per controller {:?}", s.unstable)
        } else {
            String::new()
        }
    );
    Ok(Exit::Done)
}

fn spaces(a: args::SpacesArgs) -> Result<()> {
    let tasks: Vec<Task> = match a.task {
        Some(t) => vec![t],
        None => registry::Task::all().collect(),
    };
    for t in tasks {
        for s in t.info().spaces {
            outln!(
                "{t} {}: {} ({} parameters)",
                s.name,
                s.about,
                s.params.len()
            )?;
            for p in s.params {
                outln!(
                    "    {:<30} {} default {}, range [{}, {}], span [{}, {}]: {}",
                    p.column,
                    p.unit,
                    p.default,
                    p.range[0],
                    p.range[1],
                    p.span[0],
                    p.span[1],
                    p.maps
                )?;
            }
        }
    }
    Ok(())
}

/// The controller of `--controller FILE` or `--zero`, and the task options it runs under
/// (its run's, when the file is in a run directory).
fn controller_arg(
    task: Task,
    e: &args::EpisodeFlags,
) -> Result<(experiment::rollout::Controller, tasks::TaskOptions)> {
    use experiment::rollout::{options_for, Controller};
    match (&e.controller, e.zero) {
        (Some(path), false) => Ok((Controller::load(path, task)?, options_for(path)?)),
        (None, true) => Ok((
            Controller::zero(task, e.network),
            tasks::TaskOptions::default(),
        )),
        _ => bail!("give exactly one of --controller FILE or --zero"),
    }
}

fn rollout(a: args::RolloutArgs, interrupt: &Interrupt) -> Result<()> {
    let (controller, options) = controller_arg(a.task, &a.episode)?;
    let max_steps = a.max_steps.unwrap_or(a.task.info().max_steps());
    let req = experiment::rollout::RolloutRequest {
        task: a.task,
        body: morph::bodies::place(a.task, &a.space, a.morph)?,
        options: &options,
        controller: &controller,
        reset: a.episode.reset,
        max_steps,
    };
    let run = |trace: Option<&mut dyn std::io::Write>| {
        experiment::rollout::rollout(&req, trace, interrupt)
    };
    let ep = match &a.trace {
        None => run(None)?,
        Some(path) => {
            // Streamed into a temporary file beside the trace, renamed into place when the
            // episode has ended; removed if it fails.
            let tmp = path.with_file_name(format!(
                ".{}.partial",
                path.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default()
            ));
            let file = std::fs::File::create(&tmp)
                .with_context(|| format!("cannot create {}", tmp.display()))?;
            let mut w = std::io::BufWriter::new(file);
            let written = run(Some(&mut w))
                .map_err(anyhow::Error::from)
                .and_then(|ep| {
                    use std::io::Write as _;
                    w.flush()
                        .with_context(|| format!("cannot write {}", tmp.display()))?;
                    std::fs::rename(&tmp, path)
                        .with_context(|| format!("cannot write {}", path.display()))?;
                    Ok(ep)
                });
            if written.is_err() {
                let _ = std::fs::remove_file(&tmp);
            }
            written?
        }
    };
    outln!(
        "return {} over {} steps ({})",
        ep.reward,
        ep.steps,
        if ep.unstable {
            "the simulation went unstable: the episode scores −∞"
        } else if ep.terminated {
            "terminated"
        } else {
            "step cap reached"
        }
    )?;
    Ok(())
}

/// What a binary built without the `render` feature says when asked to draw.
#[cfg(not(feature = "render"))]
const NO_RENDER: &str = "this `generalist` was built without rendering (cargo feature `render`, \
     left out by --no-default-features): install the full binary with \
     `cargo install --path crates/cli`";

#[cfg(not(feature = "render"))]
fn render(_: args::RenderArgs, _: &Interrupt) -> Result<()> {
    bail!("cannot render: {NO_RENDER}")
}

#[cfg(feature = "render")]
fn render(a: args::RenderArgs, interrupt: &Interrupt) -> Result<()> {
    let bodies: Vec<morph::Morphology> = a
        .bodies
        .iter()
        .map(|&b| morph::bodies::place(a.task, &a.space, b))
        .collect::<Result<_, _>>()?;
    let bodies = &bodies;
    let (controller, options) = controller_arg(a.task, &a.episode)?;
    let mut req = render::RenderRequest::new(a.task);
    // The first SIGTERM, SIGINT or SIGHUP stops it: the partial output is removed.
    req.stop = Some(render::StopFlag(interrupt.flag()));
    req.options = options;
    req.reset = a.episode.reset;
    if let Some(n) = a.steps {
        req.max_steps = n;
    }
    if let Some(f) = a.fps {
        req.fps = f;
    }
    req.width = a.width.unwrap_or(req.width);
    req.height = a.height.unwrap_or(req.height);
    req.labels = !a.no_labels;
    if a.effects {
        req.effects = render::Effects {
            shadows: true,
            reflections: true,
            skybox: true,
        };
    }
    let (target, mut sink): (&Path, Box<dyn render::encode::FrameSink>) = match (&a.out, &a.frames)
    {
        (Some(out), None) => {
            if render::encode::VideoFormat::from_path(out)? == render::encode::VideoFormat::Frames {
                bail!(
                    "--out {}: give a file ending in .gif, .png, .mp4 or .webm; for a directory \
                     of frames use --frames DIR",
                    out.display()
                );
            }
            (out, render::encode::sink_for_path(out)?)
        }
        (None, Some(dir)) => (dir, Box::new(render::encode::FramesDir::new(dir))),
        _ => bail!("give exactly one of --out FILE or --frames DIR"),
    };
    let s = render::render_to(
        &req,
        &controller.mlp,
        &controller.params,
        bodies,
        sink.as_mut(),
    )?;
    noteln!(
        "{}: {} frames of {}×{}",
        target.display(),
        s.frames,
        s.width,
        s.height
    );
    for (b, e) in bodies.iter().zip(&s.episodes) {
        noteln!(
            "  {b}: reward {:.2} in {} steps{}",
            e.reward,
            e.steps,
            if e.unstable { " (unstable)" } else { "" }
        );
    }
    Ok(())
}

fn grid(a: args::GridArgs) -> Result<()> {
    if let Some(sel) = a.body_set.selection()? {
        let set = morph::BodySet::select(a.task, &a.space, &sel)?;
        let cols: Vec<String> = set
            .space_info()
            .params
            .iter()
            .map(|p| p.column_with_unit())
            .collect();
        outln!("{},{}", morph::bodies::INDEX_COLUMN, cols.join(","))?;
        for (k, b) in set.bodies.iter().enumerate() {
            let v: Vec<String> = b.values().iter().map(f64::to_string).collect();
            outln!("{k},{}", v.join(","))?;
        }
        return Ok(());
    }
    let grid = GridSpec::new(a.task, a.grid);
    let [n1, n2] = a.task.info().params();
    outln!("i,j,{},{}", n1.column_with_unit(), n2.column_with_unit())?;
    for p in grid.set(a.set, a.set_size)? {
        outln!("{},{},{},{}", p.i, p.j, p.morph[0], p.morph[1])?;
    }
    Ok(())
}

fn report(a: args::ReportArgs) -> Result<()> {
    if let Some(h) = a.handled {
        if !h.is_finite() {
            bail!("--handled {h}: give a finite reward (a morphology counts as handled well at or above it)");
        }
    }
    let opts = report::ReportOptions {
        score: a.score,
        handled: a.handled,
        slice: a.slice.clone(),
        ..Default::default()
    };
    if let Some([x, y]) = a.compare.as_deref() {
        let out = a.out.clone().unwrap_or_else(|| x.join("compare"));
        let c = report::compare::compare(x, y, &out, &opts)
            .with_context(|| format!("cannot compare {} with {}", x.display(), y.display()))?;
        outp!("{}", c.markdown)?;
        noteln!(
            "{} matching groups; {} files written to {}",
            c.matched,
            c.written.len(),
            out.display()
        );
        return Ok(());
    }
    let Some(dir) = a.dir else {
        bail!("give a directory to report on, or --compare A B");
    };
    let out = a.out.clone().unwrap_or_else(|| dir.join("report"));
    let summary = report::build(&dir, &out, &opts)
        .with_context(|| format!("cannot build the report from {}", dir.display()))?;
    #[cfg(feature = "render")]
    if !a.no_gallery {
        let opts = report::gallery::GalleryOptions::default();
        let mut frames = render::Renderer;
        if let Some(e) = report::gallery::add_to_report(&dir, &out, &opts, &mut frames)? {
            noteln!("note: no gallery: {e}");
        }
    }
    #[cfg(not(feature = "render"))]
    if !a.no_gallery {
        noteln!("note: no gallery: {NO_RENDER}");
    }
    if summary.skipped.len() <= 20 {
        for s in &summary.skipped {
            noteln!("note: {}: {}", s.what, s.reason);
        }
    } else {
        noteln!(
            "note: {} runs or files left out (listed in report.md)",
            summary.skipped.len()
        );
    }
    if let Some(p) = &summary.study {
        noteln!(
            "study: {} of {} planned runs finished and in the report",
            p.reported,
            p.planned
        );
    }
    noteln!(
        "{} finished runs in {} groups; {} files written; report at {}",
        summary.runs,
        summary.groups,
        summary.written.len(),
        out.join("report.md").display()
    );
    Ok(())
}

fn plan(a: args::PlanArgs) -> Result<()> {
    let extra = config::flags::parse_extra(&a.extra).map_err(|e| {
        let text = e.render().to_string();
        let text = text.trim_end();
        anyhow::Error::new(Usage(format!(
            "in the extra evolve flags after `--`: {}",
            text.strip_prefix("error: ").unwrap_or(text)
        )))
    })?;
    let (mut overrides, seed) = study::extra_flags(a.task, extra)?;
    overrides.bodies = a.body_set.source(&a.space)?;
    let evaluate = a
        .evaluate
        .as_deref()
        .map(study::sets_to_score)
        .transpose()?;
    let eval_bodies = a
        .eval_bodies
        .iter()
        .map(|b| {
            (
                b.name.clone(),
                b.space.clone().unwrap_or_else(|| a.space.clone()),
                b.selection.clone(),
            )
        })
        .collect();
    let dir = a.out.clone().unwrap_or_else(|| {
        study::default_dir(a.task, a.budget, a.variant.map(|v| v.name()), &a.extra)
    });
    let spec = study::PlanSpec {
        evaluate,
        eval_bodies,
        budget: a.budget,
        runs: a.runs,
        generations: a.generations,
        sizes: a.sizes,
        algo: a.algo,
        schedule: a.schedule,
        flat: a.flat,
        compare_evaluations: a.compare_evaluations,
        schedule_generations: a.schedule_generations,
        schedule_fixed_budget: a.schedule_fixed_budget,
        compare_threshold_stop: a.compare_threshold_stop,
        only: a.only,
        overrides,
        variant: a.variant,
        config_file: a.config_file,
        // `-- --seed S` is the seed of each group's first run (the others S + 1, S + 2, …).
        first_seed: seed.unwrap_or(study::FIRST_SEED),
    };
    if a.dry_run {
        let plan = study::plan(&spec)?;
        outp!("{}", study::describe_groups(&plan))?;
        for w in study::plan_warnings(&plan) {
            noteln!("warning: {w}");
        }
        outln!(
            "{} runs of {} ({} budget); nothing written (--dry-run)",
            plan.runs.len(),
            plan.task,
            plan.budget
        )?;
        return Ok(());
    }
    let plan = study::write_plan(&dir, &spec)?;
    notep!("{}", study::describe_groups(&plan));
    for w in study::plan_warnings(&plan) {
        noteln!("warning: {w}");
    }
    noteln!(
        "{}: {} runs of {} ({} budget); run them with `generalist study run {} --all`",
        dir.join(runfmt::paths::STUDY).display(),
        plan.runs.len(),
        plan.task,
        plan.budget,
        dir.display()
    );
    Ok(())
}

fn study_run(a: args::StudyRunArgs, interrupt: Interrupt) -> Result<Exit> {
    let select = match (a.index, a.shard, a.all) {
        (Some(i), None, false) => Select::Index(i),
        (None, Some(shard), false) => shard,
        (None, None, true) => Select::All,
        _ => bail!("give exactly one of --index I, --shard I/N or --all"),
    };
    let opts = StudyRunOptions {
        parallel: a.parallel,
        threads: a.run.threads,
        evolve: EvolveOptions {
            checkpoint_every: secs(a.checkpoint_secs, "--checkpoint-secs")?,
            stop_after: None,
            interrupt,
            pool: None,
        },
        progress_every: Duration::from_secs_f64(a.run.log_every.clamp(0.1, 1e6)),
    };
    let quiet = a.run.quiet;
    let shown = |i: usize| format!("[{i}]");
    let show = |e: StudyEvent<'_>| match e {
        StudyEvent::RunStarted { index, dir, group } if !quiet => {
            noteln!("{} {group}: {}", shown(index), dir.display())
        }
        StudyEvent::RunEnded {
            index,
            result,
            stop,
        } => match stop {
            Some(stop) if matches!(result, RunResult::Completed) => {
                noteln!("{} {result}: stopped: {}", shown(index), stop.describe())
            }
            _ => noteln!("{} {result}", shown(index)),
        },
        _ => {}
    };
    let results = study::run_study(&a.dir, select, &opts, &show)?;
    let tally = Tally::of(&results);
    noteln!("{}: {tally}", a.dir.display());
    match tally.ending() {
        Exit::Failed => {
            let (k, e) = results
                .iter()
                .find_map(|(k, r)| match r {
                    RunResult::Failed(e) => Some((k, e.as_str())),
                    _ => None,
                })
                .unwrap_or((&0, "?"));
            bail!(
                "{} runs failed (first: run {k}: {e}); run the same command again to retry them",
                tally.failed
            )
        }
        ending => Ok(ending),
    }
}

fn status(a: args::StatusArgs) -> Result<()> {
    let parallel = a
        .parallel
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let s = study::status(&a.dir, parallel)?;
    let (done, running, pending, failed) = s.counts();
    outln!(
        "{}: {} runs of {}: {done} done, {running} running, {pending} pending, {failed} failed",
        a.dir.display(),
        s.runs.len(),
        s.task
    )?;
    for g in &s.groups {
        // A group whose runs are another group's counts that group's runs.
        let label = g.same_runs_as.as_deref().unwrap_or(&g.group);
        let done = s
            .runs
            .iter()
            .filter(|(n, st)| n == label && matches!(st, study::RunState::Done { .. }))
            .count();
        outln!(
            "  {done:>3}/{:<3} {} [{}]: {}",
            g.runs,
            g.group,
            g.comparison,
            g.budget_line()
        )?;
    }
    for (k, (group, state)) in s.runs.iter().enumerate() {
        if let study::RunState::Failed { message } = state {
            outln!("  run {k} ({group}) failed: {message}")?;
        }
    }
    match s.eta {
        Some(eta) => outln!("ETA ≈ {} with {parallel} runs at a time", hms(eta))?,
        None => outln!("ETA: unknown until a run has finished")?,
    }
    if a.runs {
        run_tables(&study::run_summaries(&a.dir)?)?;
    }
    Ok(())
}

/// `study status --runs`: one table per group, a row per run, then the medians.
fn run_tables(runs: &[study::RunSummary]) -> Result<()> {
    let Some(first) = runs.first() else {
        return Ok(outln!("\nno run has a manifest yet")?);
    };
    let sets: Vec<morph::SetKind> = first.sets.iter().map(|s| s.0).collect();
    let bodies: Vec<&str> = first.bodies.iter().map(|b| b.0.as_str()).collect();
    let mut names: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    names.extend(bodies.iter().map(|b| format!("bodies-{b}")));
    outln!(
        "\nmean rewards (the paper plots fitness = −reward); on M: each learning cell by the \
         controller owning it; {}: the `nearest` score",
        names.join("/")
    )?;
    let mut groups: Vec<&str> = runs.iter().map(|r| r.group.as_str()).collect();
    groups.dedup();
    for group in groups {
        let rows: Vec<&study::RunSummary> = runs.iter().filter(|r| r.group == group).collect();
        outln!("\n{group}")?;
        let mut head = format!(
            "{:>5} {:>6} {:>9} {:>9} {:>11} {:>10}",
            "run", "seed", "clusters", "gens", "episodes", "on M"
        );
        for s in &names {
            head.push_str(&format!(" {s:>10}"));
        }
        outln!("{head}")?;
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 4 + names.len()];
        for r in &rows {
            let mut vals = vec![
                r.clusters.map_or(f64::NAN, |v| v as f64),
                r.generations.map_or(f64::NAN, |v| v as f64),
                r.episodes.map_or(f64::NAN, |v| v as f64),
                r.on_learning_set.unwrap_or(f64::NAN),
            ];
            vals.extend(sets.iter().map(|s| r.set_mean(*s).unwrap_or(f64::NAN)));
            vals.extend(bodies.iter().map(|b| {
                r.bodies
                    .iter()
                    .find(|x| x.0 == *b)
                    .and_then(|x| x.1)
                    .unwrap_or(f64::NAN)
            }));
            outln!(
                "{}",
                table_row(&r.index.to_string(), &r.seed.to_string(), &vals)
            )?;
            for (c, v) in cols.iter_mut().zip(vals) {
                c.push(v);
            }
        }
        let med: Vec<f64> = cols
            .iter()
            .map(|c| study::median(c).unwrap_or(f64::NAN))
            .collect();
        outln!("{}", table_row("med", "", &med))?;
    }
    Ok(())
}

fn table_row(run: &str, seed: &str, v: &[f64]) -> String {
    let mut line = format!("{run:>5} {seed:>6} {:>9} {:>9} {:>11}", v[0], v[1], v[2]);
    for x in &v[3..] {
        line.push_str(&format!(" {x:>10.2}"));
    }
    line
}

fn study_slurm(a: args::SlurmArgs) -> Result<()> {
    use experiment::slurm;
    let binary = match a.binary {
        Some(b) => b,
        None => std::env::current_exe()
            .and_then(std::fs::canonicalize)
            .context("cannot find this executable's path: give --binary")?,
    };
    let opts = slurm::SlurmOptions {
        partition: a.partition,
        time: a.time,
        cpus_per_task: a.cpus_per_task,
        max_parallel: a.max_parallel,
        account: a.account,
        mem: a.mem,
        runs_per_task: a.runs_per_task,
        binary,
        sbatch_args: a.sbatch_arg,
        report_sbatch_args: a.report_sbatch_arg,
        setup: a.setup,
        report_time: a.report_time,
        report_mem: a.report_mem,
    };
    let scripts = slurm::write_scripts(&a.dir, &opts)?;
    let logs = a.dir.join(slurm::SLURM_DIR).join("logs");
    let left = scripts.runs - scripts.done;
    if left == 0 {
        noteln!(
            "{}: all {} runs are already done: no job array, only the report job; logs in {}",
            a.dir.display(),
            scripts.runs,
            logs.display()
        );
    } else {
        let per = if opts.runs_per_task == 1 {
            String::new()
        } else {
            format!(" of up to {} runs", opts.runs_per_task)
        };
        let verb = if a.submit { "submitting" } else { "writing" };
        let done = if scripts.done == 0 {
            format!("{} runs", scripts.runs)
        } else {
            format!(
                "{} of {} runs already done; {verb} {left}",
                scripts.done, scripts.runs
            )
        };
        noteln!(
            "{}: {done} as {} array task(s){per} in {} job array(s), then the report; logs in {}",
            a.dir.display(),
            scripts.tasks,
            scripts.arrays.len(),
            logs.display()
        );
    }
    if scripts.running > 0 {
        noteln!(
            "warning: {} runs are running now (a job of an earlier submission?): their new tasks \
             will find them busy and end; `squeue -u $USER` shows what is queued",
            scripts.running
        );
    }
    if !a.submit {
        noteln!("submit with --submit, or by hand:\n{}", scripts.commands());
        return Ok(());
    }
    let ids = slurm::submit(&scripts)?;
    for (s, id) in scripts.arrays.iter().zip(&ids.arrays) {
        outln!("{id}\t{}", s.path.display())?;
    }
    outln!("{}\t{}", ids.report, scripts.report.display())?;
    noteln!(
        "follow it with `generalist study status {}` (finished runs, from the run directories)",
        a.dir.display()
    );
    Ok(())
}

#[cfg(all(test, not(feature = "render")))]
mod without_render {
    #[test]
    fn render_says_the_binary_was_built_without_it() {
        let err = crate::run([
            "generalist",
            "render",
            "--task",
            "cartpole",
            "--morph",
            "0.1,0.5",
            "--zero",
            "--out",
            "never-written.gif",
        ])
        .expect_err("a binary without rendering cannot render");
        let msg = format!("{err:#}");
        assert!(msg.contains("without rendering"), "{msg}");
        assert!(msg.contains("cargo install --path crates/cli"), "{msg}");
        assert!(!std::path::Path::new("never-written.gif").exists());
    }
}
