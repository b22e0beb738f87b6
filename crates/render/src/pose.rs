//! Where the body is: the absolute positions a replay needs, one [`Pose`] per step, for trace
//! files (`generalist rollout --trace` can write [`Pose::columns`] / [`Pose::values`] as extra
//! columns after each step).
//!
//! ```no_run
//! # fn demo(env: &tasks::TaskEnv) -> Result<(), render::Error> {
//! use render::pose::Pose;
//! let pose = Pose::of(env)?;
//! let header = Pose::columns(pose.task()); // e.g. ["x", "theta"] for CartPole
//! let mut row = [0.0; Pose::MAX_COLUMNS];
//! let n = pose.values(&mut row);
//! assert_eq!(n, header.len());
//! # Ok(()) }
//! ```
//!
//! `tasks::run_episode`'s trace callback cannot read the environment, so
//! [`run_episode_with_poses`] runs the same loop and hands each step's [`tasks::TraceRow`]
//! together with the pose after that step (and first the start pose).
//!
//! The MuJoCo poses read only `&mujoco::Model` and `&mujoco::Data` (through
//! [`Pose::of_mujoco`]), so they do not depend on which environment type holds the state.

use morph::Task;
use mujoco::{Data, Model};
use tasks::{Env, Episode, Mlp, Reset, TaskEnv, TraceRow};

use crate::Error;

/// The absolute pose of a task's body after a step (metres, radians).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pose {
    /// CartPole: cart position and pole angle (0 upright, positive to the right).
    CartPole {
        /// Cart x.
        x: f64,
        /// Pole angle θ.
        theta: f64,
    },
    /// BipedalWalker: the hull's Box2D origin and angle.
    Biped {
        /// Hull x.
        x: f64,
        /// Hull y.
        y: f64,
        /// Hull angle.
        angle: f64,
    },
    /// Ant: the torso's world position and orientation quaternion (w, x, y, z).
    Ant {
        /// Torso x.
        x: f64,
        /// Torso y.
        y: f64,
        /// Torso z.
        z: f64,
        /// Torso orientation.
        quat: [f64; 4],
    },
    /// Walker2d: the torso's world position in its x–z plane and its pitch.
    Walker2d {
        /// Torso x.
        x: f64,
        /// Torso z (absolute, not the `rootz` coordinate, which starts at 1.25 for every body).
        z: f64,
        /// Torso pitch (rotation about y).
        angle: f64,
    },
}

impl Pose {
    /// The most values any pose has (Ant: 7).
    pub const MAX_COLUMNS: usize = 7;

    /// Column names of `task`'s pose, in the order of [`Pose::values`].
    pub fn columns(task: Task) -> &'static [&'static str] {
        match task {
            Task::CartPole => &["x", "theta"],
            Task::Biped => &["hull_x", "hull_y", "hull_angle"],
            Task::Ant => &[
                "torso_x", "torso_y", "torso_z", "torso_qw", "torso_qx", "torso_qy", "torso_qz",
            ],
            Task::Walker2d => &["torso_x", "torso_z", "torso_angle"],
        }
    }

    /// The pose's task.
    pub fn task(&self) -> Task {
        match self {
            Pose::CartPole { .. } => Task::CartPole,
            Pose::Biped { .. } => Task::Biped,
            Pose::Ant { .. } => Task::Ant,
            Pose::Walker2d { .. } => Task::Walker2d,
        }
    }

    /// Write the values into `out` (at least [`Pose::MAX_COLUMNS`] long, or as long as the
    /// task's columns) and return how many were written. Allocates nothing.
    ///
    /// # Panics
    /// When `out` is shorter than the task's column count.
    pub fn values(&self, out: &mut [f64]) -> usize {
        let v: &[f64] = match *self {
            Pose::CartPole { x, theta } => &[x, theta],
            Pose::Biped { x, y, angle } => &[x, y, angle],
            Pose::Ant { x, y, z, quat } => &[x, y, z, quat[0], quat[1], quat[2], quat[3]],
            Pose::Walker2d { x, z, angle } => &[x, z, angle],
        };
        out[..v.len()].copy_from_slice(v);
        v.len()
    }

    /// The pose of `env`'s current state.
    ///
    /// # Errors
    /// [`Error::Task`] for a Biped env whose walker is not built.
    pub fn of(env: &TaskEnv) -> Result<Pose, Error> {
        Ok(match env {
            TaskEnv::CartPole(e) => {
                let [x, _, theta, _] = e.state();
                Pose::CartPole { x, theta }
            }
            TaskEnv::Biped(e) => {
                let hull = e.body_states()?[0];
                Pose::Biped {
                    x: f64::from(hull.x),
                    y: f64::from(hull.y),
                    angle: f64::from(hull.angle),
                }
            }
            TaskEnv::Ant(e) => Pose::of_mujoco(Task::Ant, e.data())?,
            TaskEnv::Walker2d(e) => Pose::of_mujoco(Task::Walker2d, e.data())?,
        })
    }

    /// The pose of a MuJoCo task's state, from `qpos` (which is current after a step, unlike
    /// `xpos`, which MuJoCo computes before the last integration).
    ///
    /// Ant: the free joint's `qpos[0..7]` is the torso's world position and quaternion.
    /// Walker2d: the torso's `body_pos` plus the slide joints' displacements from their
    /// reference (`qpos[0] − qpos0[0]`, `qpos[1] − qpos0[1]`), and the hinge `qpos[2]`.
    ///
    /// # Errors
    /// [`Error::Request`] when the state does not look like the task's body (too few
    /// coordinates, no `torso` body, or `task` is not a MuJoCo task).
    pub fn of_mujoco(task: Task, data: &Data) -> Result<Pose, Error> {
        let q = data.qpos();
        let model: &Model = data.model();
        let need = match task {
            Task::Ant => 7,
            Task::Walker2d => 3,
            _ => {
                return Err(Error::request(
                    "pose",
                    format!("{task} is not a MuJoCo task"),
                ))
            }
        };
        if q.len() < need {
            return Err(Error::request(
                "pose",
                format!("{task} needs {need} coordinates, the state has {}", q.len()),
            ));
        }
        Ok(match task {
            Task::Ant => Pose::Ant {
                x: q[0],
                y: q[1],
                z: q[2],
                quat: [q[3], q[4], q[5], q[6]],
            },
            _ => {
                let torso = model
                    .body_id("torso")
                    .ok_or_else(|| Error::request("pose", "the model has no body `torso`"))?;
                let p = &model.body_pos()[3 * torso..3 * torso + 3];
                let q0 = model.qpos0();
                Pose::Walker2d {
                    x: p[0] + q[0] - q0[0],
                    z: p[2] + q[1] - q0[1],
                    angle: q[2],
                }
            }
        })
    }
}

/// `tasks::run_episode` with poses: the same loop (the same [`Episode`], bit for bit), calling
/// `each(None, start pose)` after the reset and `each(Some(row), pose after the step)` after
/// every step. Allocates the controller's buffers once, nothing per step.
///
/// # Errors
/// When the controller does not fit the task, as `tasks::run_episode`, and as [`Pose::of`].
pub fn run_episode_with_poses(
    env: &mut TaskEnv,
    policy: &Mlp,
    params: &[f64],
    reset: Reset,
    max_steps: usize,
    each: &mut dyn FnMut(Option<&TraceRow<'_>>, &Pose),
) -> Result<Episode, Error> {
    policy.check(params)?;
    let [ni, nh, no] = policy.layout;
    if (ni, no) != (env.obs_dim(), env.act_dim()) {
        return Err(Error::request(
            "controller",
            format!(
                "is a {:?} network but the task observes {} values and takes {} actions",
                policy.layout,
                env.obs_dim(),
                env.act_dim()
            ),
        ));
    }
    let (mut obs, mut prev, mut hidden, mut act) =
        (vec![0.0; ni], vec![0.0; ni], vec![0.0; nh], vec![0.0; no]);
    env.reset(reset, &mut obs)?;
    each(None, &Pose::of(env)?);
    let mut ep = Episode {
        reward: 0.0,
        steps: 0,
        terminated: false,
        unstable: false,
    };
    while ep.steps < max_steps {
        policy.forward(params, &obs, &mut hidden, &mut act);
        prev.copy_from_slice(&obs);
        let s = env.step(&act, &mut obs)?;
        let row = TraceRow {
            step: ep.steps,
            reward: s.reward,
            terminated: s.terminated,
            obs: &prev,
            act: &act,
        };
        each(Some(&row), &Pose::of(env)?);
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
    }
    Ok(ep)
}
