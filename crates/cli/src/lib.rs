//! `generalist_cli`: the `generalist` command — its command tree, calls into the libraries
//! (`experiment`, `report`, `render`) and what it prints, nothing more. The flag sets that
//! fill a library type, the rules about which flags combine and the progress display are the
//! libraries' (`config::flags`, `experiment::flags`, `experiment::progress`), the same for
//! every front end.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

#[macro_use]
pub mod streams;
mod args;

use std::ffi::OsString;
use std::time::Duration;

use anyhow::{bail, Context, Result};
use clap::Parser;
use experiment::evolve::{self, EvolveOptions};
use experiment::flags::{PlanFlags, SlurmFlags, StatusFlags, StudyRunFlags};
use experiment::progress::Display;
use experiment::study::{self, StudyEvent, StudyRunOptions, Tally};
use experiment::Interrupt;
use morph::{BodySet, GridSpec};
use registry::Task;

use args::{Command, StudyCommand};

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
        Err(e) if e.use_stderr() => return Err(usage("", &e)),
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
        Command::Evaluate(a) => evaluate(a, &interrupt),
        Command::Spaces(a) => spaces(a).map(|()| Exit::Done),
        Command::Rollout(a) => rollout(a, &interrupt).map(|()| Exit::Done),
        Command::Grid(a) => grid(a, &interrupt).map(|()| Exit::Done),
        Command::Model(a) => {
            let body = morph::bodies::place(a.task, &a.space, a.morph)?;
            outp!("{}", experiment::rollout::describe(a.task, body)?)?;
            Ok(Exit::Done)
        }
        Command::Render(a) => render(a, &interrupt).map(|()| Exit::Done),
        Command::Report(a) => report(a).map(|()| Exit::Done),
        Command::Study(StudyCommand::Plan(a)) => plan(a, &interrupt).map(|()| Exit::Done),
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

/// clap's error `e` as a [`Usage`] error, after `context`; clap's text starts with its own
/// "error: ", which the binary adds.
fn usage(context: &str, e: &clap::Error) -> anyhow::Error {
    let text = e.render().to_string();
    let text = text.trim_end();
    let text = text.strip_prefix("error: ").unwrap_or(text);
    anyhow::Error::new(Usage(format!("{context}{text}")))
}

fn secs(s: f64, flag: &str) -> Result<Duration> {
    if !(0.0..1e9).contains(&s) {
        bail!("{flag} must be a number of seconds (0 or more), not {s}");
    }
    Ok(Duration::from_secs_f64(s))
}

/// The configuration `generalist evolve ARGS` (`args` from the program name on, without
/// `--resume`) would start, resolved and checked as `evolve` resolves it, without writing or
/// evolving anything: a flag that is refused, or means nothing for the run, is refused here
/// with the same message.
///
/// # Errors
/// A command line that is not an `evolve` one or does not parse; whatever the configuration's
/// rules refuse.
pub fn evolve_config<I, T>(args: I) -> Result<config::ExperimentConfig>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = args::Cli::try_parse_from(args).map_err(|e| usage("", &e))?;
    let Command::Evolve(a) = cli.command else {
        bail!("not an `evolve` command line");
    };
    if a.resume {
        bail!("--resume continues a stored configuration: there is none to resolve");
    }
    Ok(evolve_overrides(&a)?.resolve(a.config_file.as_deref())?)
}

/// The overrides of `generalist evolve`'s flags, its body set included.
fn evolve_overrides(a: &args::EvolveArgs) -> Result<config::Overrides> {
    let mut overrides = a.config.overrides();
    config::bodies::check_space(a.space.as_deref(), a.body_set.selection()?.as_ref())?;
    overrides.bodies = a
        .body_set
        .source(a.space.as_deref().unwrap_or(registry::PAPER))?;
    Ok(overrides)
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
    let overrides = evolve_overrides(&a)?;
    let display = Display::new(a.out.display().to_string(), a.run.quiet, a.run.log_every);
    let mut show = |e: evolve::Event<'_>| display.evolve(&e);
    let outcome = pool.install(|| {
        if a.resume {
            evolve::resume(&a.out, &overrides, &opts, &mut show)
        } else {
            let read = || overrides.resolve(a.config_file.as_deref());
            let config = opts
                .interrupt
                .reading("the configuration and its body set", read)?;
            evolve::start(config, &a.out, &opts, &mut show)
        }
    });
    display.finish();
    let outcome = outcome?;
    noteln!("{}", outcome.describe(&a.out));
    Ok(outcome.ending())
}

fn evaluate(a: args::EvaluateArgs, interrupt: &Interrupt) -> Result<Exit> {
    use experiment::score;
    let selection = a.body_set.selection()?;
    config::bodies::check_space(a.space.as_deref(), selection.as_ref())?;
    let (run, flags) = (&a.run_dir, &a.run);
    let pool = experiment::pool(flags.threads)?;
    let display = Display::new(run.display().to_string(), flags.quiet, flags.log_every);
    let every =
        Duration::from_secs_f64(flags.log_every.clamp(0.1, 1e6)).min(Duration::from_secs(1));
    let show = |p| display.evaluate(p);
    let (space, name) = (a.space.as_deref(), a.name.as_deref());
    let said = pool.install(|| -> Result<_, experiment::Error> {
        Ok(match &selection {
            Some(sel) => {
                score::NearestMetric::for_scoring(a.nearest, true)?;
                let s = score::evaluate_selection(
                    run, sel, space, name, a.force, every, interrupt, &show,
                )?;
                (vec![s.describe(run)], s.score.is_some())
            }
            None => {
                let scores = score::evaluate_sets(run, &a.set, a.nearest, every, interrupt, &show)?;
                score::describe_sets(run, &a.set, &scores)
            }
        })
    });
    display.finish();
    let (lines, complete) = said?;
    for line in lines {
        noteln!("{line}");
    }
    Ok(if complete { Exit::Done } else { Exit::Resume })
}

fn spaces(a: args::SpacesArgs) -> Result<()> {
    for t in a.task.map_or_else(|| Task::all().collect(), |t| vec![t]) {
        outp!("{}", t.spaces_listing())?;
    }
    Ok(())
}

/// `--controller FILE` (a stop signal ends its read) or `--zero`, and the options it runs under.
fn controller_arg(
    task: Task,
    e: &args::EpisodeFlags,
    interrupt: &Interrupt,
) -> Result<(experiment::rollout::Controller, tasks::TaskOptions)> {
    let file = e.controller.as_deref();
    let chosen = interrupt.reading("the controller", || {
        experiment::rollout::Controller::chosen(task, file, e.zero, e.network)
    });
    Ok(chosen?)
}

fn rollout(a: args::RolloutArgs, interrupt: &Interrupt) -> Result<()> {
    let (controller, options) = controller_arg(a.task, &a.episode, interrupt)?;
    let max_steps = a.max_steps.unwrap_or(a.task.info().max_steps());
    let req = experiment::rollout::RolloutRequest {
        task: a.task,
        body: morph::bodies::place(a.task, &a.space, a.morph)?,
        options: &options,
        controller: &controller,
        reset: a.episode.reset,
        max_steps,
    };
    let ep = match &a.trace {
        None => experiment::rollout::rollout(&req, None, interrupt)?,
        Some(path) => experiment::rollout::rollout_to_file(&req, path, interrupt)?,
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
    let (controller, options) = controller_arg(a.task, &a.episode, interrupt)?;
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
    let (target, mut sink) =
        render::encode::sink_for_target(a.out.as_deref(), a.frames.as_deref())?;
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

fn grid(a: args::GridArgs, interrupt: &Interrupt) -> Result<()> {
    let csv = match a.body_set.selection()? {
        Some(sel) => interrupt
            .reading("the body set", || BodySet::select(a.task, &a.space, &sel))?
            .to_indexed_csv(),
        None => GridSpec::new(a.task, a.grid).set_csv(a.set, a.set_size)?,
    };
    outp!("{csv}")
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
    for line in summary.notes(&out) {
        noteln!("{line}");
    }
    Ok(())
}

fn plan(a: PlanFlags, interrupt: &Interrupt) -> Result<()> {
    let extra = config::flags::parse_extra(&a.extra)
        .map_err(|e| usage("in the extra evolve flags after `--`: ", &e))?;
    let (dir, spec) = a.spec(extra)?;
    // A stop signal while the body sets are read ends it at once; the plan is written after.
    let plan = interrupt.reading("the study's body sets", || study::plan(&spec))?;
    if a.dry_run {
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
    let plan = study::write_planned(&dir, plan)?;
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

fn study_run(a: StudyRunFlags, interrupt: Interrupt) -> Result<Exit> {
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
    let select = a.select()?;
    let show = |e: StudyEvent<'_>| {
        if let Some(line) = e.describe(a.run.quiet) {
            noteln!("{line}");
        }
    };
    let results = study::run_study(&a.dir, select, &opts, &show)?;
    let tally = Tally::of(&results);
    noteln!("{}: {tally}", a.dir.display());
    match tally.failure(&results) {
        Some(failed) => bail!("{failed}"),
        None => Ok(tally.ending()),
    }
}

fn status(a: StatusFlags) -> Result<()> {
    let parallel = a
        .parallel
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let s = study::status(&a.dir, parallel)?;
    outln!("{}", s.describe(&a.dir, parallel))?;
    if a.runs {
        outln!("{}", study::run_tables(&study::run_summaries(&a.dir)?))?;
    }
    Ok(())
}

fn study_slurm(a: SlurmFlags) -> Result<()> {
    use experiment::slurm;
    let opts = a.options()?;
    let scripts = slurm::write_scripts(&a.dir, &opts)?;
    for line in scripts.summary(&a.dir, opts.runs_per_task, a.submit) {
        noteln!("{line}");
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
