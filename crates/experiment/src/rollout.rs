//! One episode of a controller (or the all-zero network) on one body, with a per-step trace,
//! and the text description of a body.

use std::fmt::Write as _;
use std::path::Path;

use morph::Morphology;
use registry::Task;
use tasks::{run_episode, Episode, Mlp, NetworkVariant, Reset, Scratch, TaskModel, TaskOptions};

use crate::Error;

/// The network an episode runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Controller {
    /// Its shape and variant.
    pub mlp: Mlp,
    /// Its weights.
    pub params: Vec<f64>,
}

impl Controller {
    /// The controller saved in `path` (a run's `controllers/cluster-K.json`), which must be
    /// for `task`.
    ///
    /// # Errors
    /// A malformed file, or a controller of another task.
    pub fn load(path: &Path, task: Task) -> Result<Self, Error> {
        let c = runfmt::ControllerFile::read(path)?;
        if c.task != task {
            return Err(Error::Config {
                origin: path.display().to_string(),
                message: format!("is a {} controller, not {task}", c.task),
            });
        }
        let variant: NetworkVariant = c.variant.parse().map_err(|e: String| Error::Config {
            origin: path.display().to_string(),
            message: e,
        })?;
        Ok(Controller {
            mlp: Mlp::new(c.layout, variant),
            params: c.params,
        })
    }

    /// The controller an episode runs, as `rollout` and `render` name it: the saved one in
    /// `file` with the task options of its run (see [`options_for`]), or with `zero` the
    /// all-zero network of `variant` under the default options.
    ///
    /// # Errors
    /// Both or neither given; as [`load`](Self::load) and [`options_for`].
    pub fn chosen(
        task: Task,
        file: Option<&Path>,
        zero: bool,
        variant: NetworkVariant,
    ) -> Result<(Self, TaskOptions), Error> {
        match (file, zero) {
            (Some(path), false) => Ok((Self::load(path, task)?, options_for(path)?)),
            (None, true) => Ok((Self::zero(task, variant), TaskOptions::default())),
            _ => Err(Error::Config {
                origin: "the episode".into(),
                message: "runs one controller: give exactly one of --controller FILE or --zero"
                    .into(),
            }),
        }
    }

    /// The all-zero network of `task`.
    pub fn zero(task: Task, variant: NetworkVariant) -> Self {
        let mlp = Mlp::new(task.info().network, variant);
        Controller {
            params: vec![0.0; mlp.n_params()],
            mlp,
        }
    }
}

/// The task options a saved controller was evolved under: its run's (the manifest two
/// directories up, `RUN/controllers/cluster-K.json`), or the defaults for a file outside a
/// run directory.
///
/// # Errors
/// A run directory whose manifest is malformed.
pub fn options_for(controller: &Path) -> Result<TaskOptions, Error> {
    let run = controller.parent().and_then(Path::parent);
    match run {
        Some(run) if run.join(runfmt::paths::MANIFEST).is_file() => {
            let m = config::run_files::read_manifest(run)?;
            Ok(m.config.options)
        }
        _ => Ok(TaskOptions::default()),
    }
}

/// What one rollout runs: `controller` on `body` of `task`, from `reset`, for at most
/// `max_steps` steps.
#[derive(Clone, Copy, Debug)]
pub struct RolloutRequest<'a> {
    /// The task.
    pub task: Task,
    /// The body.
    pub body: Morphology,
    /// The task's options.
    pub options: &'a TaskOptions,
    /// The controller.
    pub controller: &'a Controller,
    /// How the episode starts.
    pub reset: Reset,
    /// The step cap (1 to [`MAX_STEPS`]).
    pub max_steps: usize,
}

/// The most steps one rollout may run (`--max-steps`): about three hours of Ant at the
/// measured step cost; the paper's episodes are 1001 (Biped 1601) steps.
pub const MAX_STEPS: usize = 10_000_000;

/// Run `controller` on `body` of `task` once, writing the per-step trace as CSV to `trace`
/// when given (`step,reward,terminated,obs0..,act0..,` then the body's absolute pose after
/// the step under the environment's pose column names) as the episode runs: nothing is kept
/// in memory, whatever the length.
///
/// # Errors
/// An impossible body, a controller that does not fit the task, `max_steps` above
/// [`MAX_STEPS`], a trace that cannot be written.
pub fn rollout(
    req: &RolloutRequest<'_>,
    trace: Option<&mut dyn std::io::Write>,
    interrupt: &crate::Interrupt,
) -> Result<Episode, Error> {
    let RolloutRequest {
        task,
        body,
        options,
        controller,
        reset,
        max_steps,
    } = *req;
    if max_steps == 0 || max_steps > MAX_STEPS {
        return Err(Error::Config {
            origin: "--max-steps".into(),
            message: format!("is {max_steps}: give 1 to {MAX_STEPS} steps"),
        });
    }
    let model = TaskModel::build(task, body, options)?;
    let mut env = model.make_env()?;
    let mlp = &controller.mlp;
    let mut scratch = Scratch::new(mlp);
    let stopped = || {
        Err(Error::Config {
            origin: "a stop signal".into(),
            message: "ended the rollout before its end: nothing was written".into(),
        })
    };
    let Some(out) = trace else {
        // Every step asks whether a stop signal came.
        let mut check = |_: &tasks::TraceRow<'_>| !interrupt.is_raised();
        let ep = run_episode(
            &mut env,
            mlp,
            &controller.params,
            reset,
            max_steps,
            &mut scratch,
            Some(&mut check),
        )?;
        return if interrupt.is_raised() {
            stopped()
        } else {
            Ok(ep)
        };
    };
    let [ni, _, no] = mlp.layout;
    let mut head = String::from("step,reward,terminated");
    for k in 0..ni {
        let _ = write!(head, ",obs{k}");
    }
    for k in 0..no {
        let _ = write!(head, ",act{k}");
    }
    for c in tasks::Env::pose_columns(&env) {
        let _ = write!(head, ",{c}");
    }
    head.push('\n');
    let io = |e: std::io::Error| Error::io("cannot write the trace", e);
    out.write_all(head.as_bytes()).map_err(io)?;
    // The first write error is kept and reported once the episode has ended.
    let mut failed: Option<std::io::Error> = None;
    let mut line = String::new();
    let mut row = |r: &tasks::TraceRow<'_>| {
        if failed.is_some() {
            return false;
        }
        line.clear();
        let _ = write!(line, "{},{},{}", r.step, r.reward, r.terminated);
        for v in r.obs.iter().chain(r.act).chain(r.pose) {
            let _ = write!(line, ",{v}");
        }
        line.push('\n');
        if let Err(e) = out.write_all(line.as_bytes()) {
            failed = Some(e);
        }
        failed.is_none() && !interrupt.is_raised()
    };
    let episode = run_episode(
        &mut env,
        mlp,
        &controller.params,
        reset,
        max_steps,
        &mut scratch,
        Some(&mut row),
    )?;
    if let Some(e) = failed {
        return Err(io(e));
    }
    if interrupt.is_raised() {
        return stopped();
    }
    Ok(episode)
}

/// [`rollout`] with its trace streamed into the file `path`: into a temporary file beside
/// it, renamed into place when the episode has ended, removed if it fails (a trace is never
/// left half written).
///
/// # Errors
/// As [`rollout`]; a file that cannot be created, written or renamed.
pub fn rollout_to_file(
    req: &RolloutRequest<'_>,
    path: &Path,
    interrupt: &crate::Interrupt,
) -> Result<Episode, Error> {
    let tmp = path.with_file_name(format!(
        ".{}.partial",
        path.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    ));
    let file = std::fs::File::create(&tmp)
        .map_err(|e| Error::io(format!("cannot create {}", tmp.display()), e))?;
    let mut w = std::io::BufWriter::new(file);
    let written = rollout(req, Some(&mut w), interrupt).and_then(|ep| {
        use std::io::Write as _;
        w.flush()
            .map_err(|e| Error::io(format!("cannot write {}", tmp.display()), e))?;
        std::fs::rename(&tmp, path)
            .map_err(|e| Error::io(format!("cannot write {}", path.display()), e))?;
        Ok(ep)
    });
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// The text description of `body` (MJCF for the MuJoCo tasks) under the default options.
///
/// # Errors
/// A task without a text description, or an impossible body.
pub fn describe(task: Task, body: Morphology) -> Result<String, Error> {
    let env = tasks::environment(task)?;
    match env.describe {
        Some(f) => Ok(f(body, &TaskOptions::default())?),
        None => Err(Error::Config {
            origin: format!("--task {task}"),
            message: format!(
                "has no model text ({} is not simulated from a model file); tasks with one: {}",
                task.info().title,
                tasks::ENVIRONMENTS
                    .iter()
                    .filter(|e| e.describe.is_some())
                    .map(|e| e.task.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }),
    }
}
