//! `generalist rollout`, `grid` and `model`.
use std::fmt::Write as _;

use anyhow::{bail, Context, Result};
use morph::{GridSpec, Morphology, SetKind, Task};
use tasks::{run_episode, Mlp, NetworkVariant, Reset, Scratch, TaskModel, TaskOptions, TraceRow};

use crate::args::{GridArgs, ModelArgs, RolloutArgs};
use crate::files::{self, ControllerFile};

fn morph_arg(v: &[f64]) -> Result<Morphology> {
    match v {
        [p1, p2] => Ok(Morphology::new(*p1, *p2)),
        _ => bail!("--morph takes two numbers: P1,P2"),
    }
}

fn parse_reset(s: &str) -> Result<Reset> {
    match s.split_once(':') {
        None if s == "reference" => Ok(Reset::Reference),
        None if s == "seeded" => Ok(Reset::Seeded(0)),
        Some(("seeded", seed)) => Ok(Reset::Seeded(
            seed.parse().with_context(|| format!("bad seed `{seed}`"))?,
        )),
        _ => bail!("unknown reset `{s}`: expected reference or seeded:SEED"),
    }
}

pub fn rollout(a: RolloutArgs) -> Result<()> {
    let task: Task = a.task.parse()?;
    let morph = morph_arg(&a.morph)?;
    let (mlp, params) = match (&a.controller, a.zero) {
        (Some(path), false) => {
            let c = ControllerFile::load(path)?;
            if c.task != task {
                bail!("{} is a {} controller, not {task}", path.display(), c.task);
            }
            (c.mlp(), c.params)
        }
        (None, true) => {
            let variant: NetworkVariant = a.network.parse().map_err(anyhow::Error::msg)?;
            let mlp = Mlp::new(task.network(), variant);
            (mlp, vec![0.0; mlp.n_params()])
        }
        _ => bail!("give exactly one of --controller FILE or --zero"),
    };
    let model = TaskModel::build(task, morph, &TaskOptions::default())?;
    let mut env = model.make_env()?;
    let mut scratch = Scratch::new(&mlp);
    let max_steps = a.max_steps.unwrap_or(task.n_step() + 1);
    let [ni, _, no] = mlp.layout;
    let mut csv = String::from("step,reward,terminated");
    for k in 0..ni {
        write!(csv, ",obs{k}")?;
    }
    for k in 0..no {
        write!(csv, ",act{k}")?;
    }
    csv.push('\n');
    let mut row = |r: &TraceRow<'_>| {
        let _ = write!(csv, "{},{},{}", r.step, r.reward, r.terminated);
        for v in r.obs.iter().chain(r.act) {
            let _ = write!(csv, ",{v}");
        }
        csv.push('\n');
    };
    let ep = run_episode(
        &mut env,
        &mlp,
        &params,
        parse_reset(&a.reset)?,
        max_steps,
        &mut scratch,
        Some(&mut row),
    )?;
    if let Some(path) = &a.trace {
        files::write_atomic(path, csv.as_bytes())?;
    }
    println!(
        "return {} over {} steps ({})",
        ep.reward,
        ep.steps,
        if ep.unstable {
            "simulation went unstable"
        } else if ep.terminated {
            "terminated"
        } else {
            "step cap reached"
        }
    );
    Ok(())
}

pub fn grid(a: GridArgs) -> Result<()> {
    let task: Task = a.task.parse()?;
    let set: SetKind = a.set.parse()?;
    let grid = GridSpec::new(task, a.grid.parse()?);
    let points = grid.set(set, a.set_size)?;
    let [n1, n2] = task.parameter_names();
    println!("i,j,{n1},{n2}");
    for p in points {
        println!("{},{},{},{}", p.i, p.j, p.morph.p1, p.morph.p2);
    }
    Ok(())
}

pub fn model(a: ModelArgs) -> Result<()> {
    let task: Task = a.task.parse()?;
    print!("{}", model_xml(task, morph_arg(&a.morph)?)?);
    Ok(())
}

/// The MJCF `generalist model` prints: the body of `task` with morphology `morph`, as the
/// default task options generate it.
///
/// # Errors
/// A task that is not simulated by MuJoCo, or an impossible body.
pub fn model_xml(task: Task, morph: Morphology) -> Result<String> {
    let opts = TaskOptions::default();
    Ok(match task {
        Task::Ant => tasks::ant::mjcf(morph, &opts.ant)?,
        Task::Walker2d => tasks::walker2d::mjcf(morph, &opts.walker2d)?,
        _ => bail!("{task} is not a MuJoCo task: `model` prints MJCF for ant and walker2d"),
    })
}
