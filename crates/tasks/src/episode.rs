//! The episode loop of the reference code: act, step, count; stop on termination or after
//! `max_steps` steps (the reference's `nStep + 1`).

use crate::{Env, Error, Mlp, Reset};

/// Per-worker buffers of the episode loop, allocated once.
#[derive(Clone, Debug)]
pub struct Scratch {
    obs: Vec<f64>,
    prev_obs: Vec<f64>,
    hidden: Vec<f64>,
    act: Vec<f64>,
    pose: [f64; crate::MAX_POSE],
}

impl Scratch {
    /// Buffers for a network of this shape.
    pub fn new(mlp: &Mlp) -> Self {
        let [i, h, o] = mlp.layout;
        Scratch {
            obs: vec![0.0; i],
            prev_obs: vec![0.0; i],
            hidden: vec![0.0; h],
            act: vec![0.0; o],
            pose: [0.0; crate::MAX_POSE],
        }
    }
}

/// The outcome of one episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Episode {
    /// Sum of rewards (of the steps before the simulation went unstable, if it did).
    pub reward: f64,
    /// Steps taken.
    pub steps: usize,
    /// The task's termination rule ended it (rather than the step cap).
    pub terminated: bool,
    /// The simulator went unstable and the episode was cut short there.
    pub unstable: bool,
}

impl Episode {
    /// The episode's score for ranking and selection: its reward, or −∞ when the simulation
    /// went unstable, so that an unstable episode never outranks a stable one (its partial
    /// reward is kept in [`Episode::reward`] for the record; see `docs/fidelity.md`).
    pub fn score(&self) -> f64 {
        if self.unstable {
            f64::NEG_INFINITY
        } else {
            self.reward
        }
    }
}

/// One step of a traced episode.
#[derive(Debug)]
pub struct TraceRow<'a> {
    /// Step number, from 0.
    pub step: usize,
    /// Reward of this step.
    pub reward: f64,
    /// Termination fired on this step.
    pub terminated: bool,
    /// The observation the action was computed from.
    pub obs: &'a [f64],
    /// The action.
    pub act: &'a [f64],
    /// The body's absolute pose after the step ([`crate::Env::pose_columns`] names it).
    pub pose: &'a [f64],
}

/// Run one episode of `policy` (weights `params`) in `env`. When `trace` is given it sees
/// every step, and returning `false` from it ends the episode there (a stop asked for from
/// outside, e.g. a signal; the episode is then shorter than it would have been).
///
/// # Errors
/// When the network does not fit the task or the parameters do not fit the network.
pub fn run_episode<E: Env + ?Sized>(
    env: &mut E,
    policy: &Mlp,
    params: &[f64],
    reset: Reset,
    max_steps: usize,
    scratch: &mut Scratch,
    mut trace: Option<&mut dyn FnMut(&TraceRow<'_>) -> bool>,
) -> Result<Episode, Error> {
    policy.check(params)?;
    let [ni, _, no] = policy.layout;
    // The network must read the task's observation and write its action.
    crate::check_len("network", "input layer", env.obs_dim(), ni)?;
    crate::check_len("network", "output layer", env.act_dim(), no)?;
    let Scratch {
        obs,
        prev_obs,
        hidden,
        act,
        pose,
    } = scratch;
    let n_pose = env.pose_columns().len();
    env.reset(reset, obs)?;
    let mut ep = Episode {
        reward: 0.0,
        steps: 0,
        terminated: false,
        unstable: false,
    };
    while ep.steps < max_steps {
        policy.forward(params, obs, hidden, act);
        if trace.is_some() {
            prev_obs.copy_from_slice(obs);
        }
        let s = env.step(act, obs)?;
        let mut go_on = true;
        if let Some(t) = trace.as_mut() {
            env.pose(&mut pose[..n_pose]);
            go_on = t(&TraceRow {
                step: ep.steps,
                reward: s.reward,
                terminated: s.terminated,
                obs: prev_obs,
                act,
                pose: &pose[..n_pose],
            });
        }
        ep.steps += 1;
        if s.unstable {
            ep.unstable = true;
            break;
        }
        ep.reward += s.reward;
        if s.terminated {
            ep.terminated = true;
            break;
        }
        if !go_on {
            break;
        }
    }
    Ok(ep)
}
