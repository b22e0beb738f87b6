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
    let mut ep = Episode::start();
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
        if ep.record(&s) || !go_on {
            break;
        }
    }
    Ok(ep)
}

impl Episode {
    fn start() -> Self {
        Episode {
            reward: 0.0,
            steps: 0,
            terminated: false,
            unstable: false,
        }
    }

    /// Count step `s`; whether it ended the episode (unstable, whose reward is not counted, or
    /// terminated). The one rule of [`run_episode`] and [`Lockstep`].
    fn record(&mut self, s: &crate::Step) -> bool {
        self.steps += 1;
        if s.unstable {
            self.unstable = true;
            return true;
        }
        self.reward += s.reward;
        if s.terminated {
            self.terminated = true;
            return true;
        }
        false
    }
}

/// An episode for [`Lockstep::run`] to run: `params` in `env` from `reset`; `id` names it
/// when it is handed back.
pub struct LaneJob<'p, E> {
    /// The caller's name for the job.
    pub id: usize,
    /// The environment, handed back with the result.
    pub env: E,
    /// The controller's weights.
    pub params: &'p [f64],
    /// How the episode starts.
    pub reset: Reset,
}

/// What a [`Lockstep`] runs: it asks for the next job as a lane frees up, and hands each
/// job's environment and result back as its episode ends (in the order they end).
pub trait LaneJobs<'p, E> {
    /// The next job, or `None` when there are no more.
    fn next(&mut self) -> Option<LaneJob<'p, E>>;
    /// Job `id` ended: its environment and its episode (or why it could not run).
    fn done(&mut self, id: usize, env: E, result: Result<Episode, Error>);
}

/// A live episode of a [`Lockstep`].
#[derive(Debug)]
struct Lane<E> {
    id: usize,
    env: E,
    sign: bool,
    obs: Vec<f64>,
    act: Vec<f64>,
    ep: Episode,
}

/// Episodes stepped in lockstep, up to `width` at a time, their controllers' forward passes
/// done together as one [`Batch`](evo::mlp::Batch): every step computes the actions of all
/// live episodes, then steps each. An episode that ends leaves the batch and the next job
/// takes its place, so the batch stays full while jobs remain. Each episode's result is
/// bit-identical to [`run_episode`]'s (the batch computes each lane in the one-state order),
/// whatever the width and whichever episodes share a batch. Buffers are made once and reused:
/// after the first fill nothing is allocated per step or per episode.
#[derive(Debug)]
pub struct Lockstep<E> {
    batch: evo::mlp::Batch,
    max_steps: usize,
    lanes: Vec<Lane<E>>,
    spare: Vec<(Vec<f64>, Vec<f64>)>,
}

impl<E: Env> Lockstep<E> {
    /// Room for `width` episodes (at least 1) of `policy`, each at most `max_steps` steps.
    pub fn new(policy: Mlp, width: usize, max_steps: usize) -> Self {
        let batch = evo::mlp::Batch::new(policy, width);
        Lockstep {
            lanes: Vec::with_capacity(batch.width()),
            batch,
            max_steps,
            spare: Vec::new(),
        }
    }

    /// The network, the width and the episode length it was made for.
    pub fn fits(&self, policy: &Mlp, width: usize, max_steps: usize) -> bool {
        self.batch.fits(policy, width) && self.max_steps == max_steps
    }

    /// Run every job of `jobs` until it has no more, up to the width at once. A job whose
    /// parameters or environment do not fit the network, or whose environment fails, is
    /// handed back with its error; the others go on.
    pub fn run<'p>(&mut self, jobs: &mut impl LaneJobs<'p, E>) {
        let mut more = true;
        loop {
            while more && self.lanes.len() < self.batch.width() {
                match jobs.next() {
                    Some(job) => self.start(job, jobs),
                    None => more = false,
                }
            }
            if self.lanes.is_empty() {
                return;
            }
            self.batch.forward();
            let mut i = 0;
            while i < self.lanes.len() {
                let lane = &mut self.lanes[i];
                if lane.sign {
                    self.batch.action_sign(i, &mut lane.act);
                } else {
                    self.batch.action(i, &mut lane.act);
                }
                let ended = match lane.env.step(&lane.act, &mut lane.obs) {
                    Err(e) => Some(Err(e)),
                    Ok(s) if lane.ep.record(&s) || lane.ep.steps >= self.max_steps => {
                        Some(Ok(lane.ep))
                    }
                    Ok(_) => None,
                };
                match ended {
                    Some(result) => {
                        if self.refill(i, result, &mut more, jobs) {
                            i += 1;
                        }
                    }
                    None => {
                        self.batch.set_obs(i, &self.lanes[i].obs);
                        i += 1;
                    }
                }
            }
        }
    }

    /// Lane `i`'s episode ended with `result`: it is handed back (its environment first, so a
    /// caller's environments stay one a lane), and the next job that starts takes the lane in
    /// its place — its weights written over the ended episode's, so no batch lane moves; its
    /// first action comes with the next forward pass — and true. With no job left the lane is
    /// dropped (the last lane moves into `i`, not yet stepped), and false.
    fn refill<'p>(
        &mut self,
        i: usize,
        result: Result<Episode, Error>,
        more: &mut bool,
        jobs: &mut impl LaneJobs<'p, E>,
    ) -> bool {
        // The lanes' list only: the batch keeps lane i (and the last lane, now listed at i).
        let old = self.lanes.swap_remove(i);
        self.spare.push((old.obs, old.act));
        jobs.done(old.id, old.env, result);
        while *more {
            match jobs.next() {
                None => *more = false,
                Some(job) => {
                    if let Some(new) = self.ready(Some(i), job, jobs) {
                        self.lanes.push(new);
                        let last = self.lanes.len() - 1;
                        self.lanes.swap(i, last);
                        return true;
                    }
                }
            }
        }
        self.batch.swap_remove(i);
        false
    }

    fn start<'p>(&mut self, job: LaneJob<'p, E>, jobs: &mut impl LaneJobs<'p, E>) {
        if let Some(lane) = self.ready(None, job, jobs) {
            self.lanes.push(lane);
        }
    }

    /// `job`'s episode made ready in batch lane `at` (`None`: a new lane at the end), its lane
    /// returned; a job that cannot run, or ends before its first step, is handed back at once
    /// and `None` (a new lane given back to the batch; lane `at`'s weights are then the
    /// refused job's, for the caller to replace or drop).
    fn ready<'p>(
        &mut self,
        at: Option<usize>,
        job: LaneJob<'p, E>,
        jobs: &mut impl LaneJobs<'p, E>,
    ) -> Option<Lane<E>> {
        let LaneJob {
            id,
            mut env,
            params,
            reset,
        } = job;
        let [ni, _, no] = self.batch.mlp().layout;
        let (mut obs, act) = self
            .spare
            .pop()
            .unwrap_or_else(|| (vec![0.0; ni], vec![0.0; no]));
        // run_episode's checks, in its order: the parameters (the batch checks them as it
        // takes them), the sizes, the reset.
        let taken = match at {
            None => self.batch.push(params),
            Some(lane) => self.batch.set_weights(lane, params).map(|()| lane),
        };
        let result = match taken {
            Err(e) => Err(e.into()),
            Ok(lane) => match crate::check_len("network", "input layer", env.obs_dim(), ni)
                .and_then(|()| crate::check_len("network", "output layer", env.act_dim(), no))
                .and_then(|()| env.reset(reset, &mut obs))
            {
                Ok(()) if self.max_steps > 0 => {
                    self.batch.set_obs(lane, &obs);
                    return Some(Lane {
                        id,
                        sign: env.reads_action_sign(),
                        env,
                        obs,
                        act,
                        ep: Episode::start(),
                    });
                }
                other => {
                    if at.is_none() {
                        self.batch.swap_remove(lane);
                    }
                    other.map(|()| Episode::start())
                }
            },
        };
        self.spare.push((obs, act));
        jobs.done(id, env, result);
        None
    }
}
