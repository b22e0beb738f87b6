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
            let m: runfmt::Manifest<crate::ExperimentConfig> = runfmt::Manifest::read(run)?;
            Ok(m.config.options)
        }
        _ => Ok(TaskOptions::default()),
    }
}

/// An episode with its trace as CSV text (`step,reward,terminated,obs0..,act0..,` then the
/// body's absolute pose after the step under the environment's pose column names).
#[derive(Clone, Debug, PartialEq)]
pub struct Rollout {
    /// The episode.
    pub episode: Episode,
    /// The per-step trace.
    pub trace_csv: String,
}

/// Run `controller` on `body` of `task` once.
///
/// # Errors
/// An impossible body, a controller that does not fit the task.
pub fn rollout(
    task: Task,
    body: Morphology,
    options: &TaskOptions,
    controller: &Controller,
    reset: Reset,
    max_steps: usize,
) -> Result<Rollout, Error> {
    let model = TaskModel::build(task, body, options)?;
    let mut env = model.make_env()?;
    let mlp = &controller.mlp;
    let mut scratch = Scratch::new(mlp);
    let [ni, _, no] = mlp.layout;
    let mut csv = String::from("step,reward,terminated");
    for k in 0..ni {
        let _ = write!(csv, ",obs{k}");
    }
    for k in 0..no {
        let _ = write!(csv, ",act{k}");
    }
    for c in tasks::Env::pose_columns(&env) {
        let _ = write!(csv, ",{c}");
    }
    csv.push('\n');
    let mut row = |r: &tasks::TraceRow<'_>| {
        let _ = write!(csv, "{},{},{}", r.step, r.reward, r.terminated);
        for v in r.obs.iter().chain(r.act).chain(r.pose) {
            let _ = write!(csv, ",{v}");
        }
        csv.push('\n');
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
    Ok(Rollout {
        episode,
        trace_csv: csv,
    })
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
