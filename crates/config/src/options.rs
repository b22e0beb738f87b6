//! Every task's fidelity switches as data (each defaulting to what the authors' code does),
//! and how an episode's start is drawn: what a configuration says about the simulation,
//! without the simulators (the `tasks` crate reads these to build its models).

use morph::biped::HipAnchor;
use morph::mjcf::{AntSpec, HalfCheetahSpec, HopperSpec, WalkerSpec};
use registry::Box2dBackend as Backend;
use serde::{Deserialize, Serialize};

/// How an episode's initial state is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Reset {
    /// The authors' code: every evaluation starts from gym's `reset(seed=0)` state (the seed-0
    /// constants of the reference report, Appendix A), so fitness is deterministic.
    Reference,
    /// Gym's reset distribution, drawn from a ChaCha RNG seeded with this value.
    Seeded(u64),
}

impl std::str::FromStr for Reset {
    type Err = String;
    /// `reference`, `seeded` (seed 0) or `seeded:SEED`.
    fn from_str(s: &str) -> Result<Self, String> {
        match s.split_once(':') {
            None if s == "reference" => Ok(Reset::Reference),
            None if s == "seeded" => Ok(Reset::Seeded(0)),
            Some(("seeded", seed)) => seed
                .parse()
                .map(Reset::Seeded)
                .map_err(|_| format!("bad seed `{seed}` in `{s}`")),
            _ => Err(format!(
                "unknown reset `{s}`: expected reference or seeded:SEED"
            )),
        }
    }
}

/// What every task's options struct is: its defaults (the authors' code, [`Default`]),
/// Gymnasium's own env ([`TaskSwitches::gym`]) and the range checks of its numbers.
pub trait TaskSwitches: Default {
    /// Gymnasium's own env with its default arguments (the Python package's envs use it).
    fn gym() -> Self;
    /// Check the options' ranges: `Err((field, what it accepts))` for the first bad one
    /// (`ExperimentConfig::validate` names it `options.TASK.FIELD`). Non-finite numbers need
    /// no check here: the configuration's JSON round trip refuses them.
    ///
    /// # Errors
    /// The field and what it must be.
    fn validate(&self) -> Result<(), (&'static str, String)> {
        Ok(())
    }
}

/// `Err((field, message))` unless `range` is two finite numbers `[lo, hi]` with `lo < hi`.
fn check_range(field: &'static str, [lo, hi]: [f64; 2]) -> Result<(), (&'static str, String)> {
    if lo.is_finite() && hi.is_finite() && lo < hi {
        Ok(())
    } else {
        Err((
            field,
            format!("must be two finite numbers [lo, hi] with lo < hi, not [{lo}, {hi}]"),
        ))
    }
}

/// Declares [`TaskOptions`], one field per task named as the registry names the task, and
/// what is done with every field: Gymnasium's options ([`TaskOptions::gymnasium`]) and the
/// range checks ([`TaskOptions::validate`]). A task's entry is its one line here.
macro_rules! task_options {
    ($($(#[$doc:meta])* $task:ident: $options:ty,)+) => {
        /// Fidelity switches of every task, each defaulting to what the authors' code does.
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct TaskOptions {
            $($(#[$doc])* pub $task: $options,)+
        }

        impl TaskOptions {
            /// Every task as Gymnasium's own env (CartPole-v1, BipedalWalker-v3, the MuJoCo
            /// tasks' v4 with their default arguments) rather than the authors' variant: each
            /// task's [`TaskSwitches::gym`] — gym's MJCF (Ant's torso at 0.75, Walker2d's
            /// left-foot friction 1.9), healthy reward 1 and gym's healthy ranges, the Biped's
            /// hip anchor `−8/30` on generated terrain in one world per env. The Python
            /// package's envs use it by default (`docs/fidelity.md`, "Gymnasium variant").
            pub fn gymnasium() -> Self {
                TaskOptions {
                    $($task: <$options as TaskSwitches>::gym(),)+
                }
            }

            /// Task options from a JSON value, as a configuration's `options` is read: a
            /// (partial) object of task entries laid over the authors' defaults, every
            /// entry and key read strictly (an unknown task or key, a value of the wrong
            /// kind), then every range checked ([`validate`](Self::validate)). The Python
            /// package's `options=` dicts are read through this, the rule the CLI's
            /// configurations follow.
            ///
            /// # Errors
            /// What is wrong and where, its path below `options` (`options.ant.healthy_reward`).
            pub fn from_json(given: serde_json::Value) -> Result<Self, String> {
                let parsed = Self::read_json(given)?;
                parsed.validate().map_err(|(path, m)| format!("{path} {m}"))?;
                Ok(parsed)
            }

            /// The reading half of [`from_json`](Self::from_json), without the range checks
            /// (a configuration checks them with the rest of itself).
            ///
            /// # Errors
            /// What is wrong and where, its path below `options`.
            pub fn read_json(given: serde_json::Value) -> Result<Self, String> {
                serde_path_to_error::deserialize(given).map_err(|e| {
                    let at = e.path().to_string();
                    let inner = e.into_inner();
                    if at.is_empty() || at == "." {
                        format!("at `options`: {inner}")
                    } else {
                        format!("at `options.{at}`: {inner}")
                    }
                })
            }

            /// Check every task's option ranges ([`TaskSwitches::validate`]), in field order.
            ///
            /// # Errors
            /// `Err((path, message))` for the first bad one, its path `options.TASK.FIELD`.
            pub fn validate(&self) -> Result<(), (String, String)> {
                $(
                    self.$task
                        .validate()
                        .map_err(|(field, m)| (format!("options.{}.{field}", stringify!($task)), m))?;
                )+
                Ok(())
            }
        }
    };
}

task_options! {
    /// CartPole switches.
    cartpole: CartPoleOptions,
    /// BipedalWalker switches.
    biped: BipedOptions,
    /// Ant switches.
    ant: AntOptions,
    /// Walker2d switches.
    walker2d: WalkerOptions,
    /// Hopper switches.
    hopper: HopperOptions,
    /// HalfCheetah switches.
    halfcheetah: HalfCheetahOptions,
}

/// CartPole has no fidelity switches yet; the struct keeps the option set uniform.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CartPoleOptions {}

impl TaskSwitches for CartPoleOptions {
    /// CartPole-v1 is the authors' CartPole.
    fn gym() -> Self {
        CartPoleOptions {}
    }
}

/// Which terrain a [`Reset::Seeded`] episode runs on. ([`Reset::Reference`] always uses
/// [`REFERENCE_TERRAIN_Y`] and [`REFERENCE_PUSH`].)
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BipedTerrain {
    /// Keep the seed-0 heights; only the hull push is drawn from the seed.
    Reference,
    /// Gym's normal-terrain generator (random-walk heights) driven by the seed.
    #[default]
    Seeded,
}

/// Which Box2D world an episode runs in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BipedWorld {
    /// A new world for every episode: nothing of an earlier episode can reach this one (the
    /// authors' evaluation makes a fresh env for each).
    #[default]
    Fresh,
    /// Gym's own env: one world for the env's life, the previous walker and terrain destroyed
    /// at each reset in gym's `_destroy` order (terrain from the last edge made, hull, legs). Box2D reuses the freed
    /// proxy ids, which orders contacts differently, so the episodes after the first differ
    /// from fresh-world ones; this matches Gymnasium's env reset after reset.
    Reused,
}

impl BipedWorld {
    fn is_fresh(&self) -> bool {
        *self == BipedWorld::Fresh
    }
}

/// BipedalWalker fidelity switches; the defaults are the authors' code.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BipedOptions {
    /// Hip anchor: the authors' `−w/900` quirk (default) or gym's `−8/30`.
    pub hip_anchor: HipAnchor,
    /// Terrain of seeded resets.
    pub terrain: BipedTerrain,
    /// Box2D build: `"pybox2d"` (pybox2d's Box2D 2.3.0, the paper's physics) or `"debian"`
    /// (the system Box2D 2.4.1). Default: `pybox2d`; a build without its source archive
    /// (`cargo xtask deps` fetches it) refuses to run it (`experiment::check_runnable`).
    pub box2d: Backend,
    /// One world per episode (default) or one per env as gym (not written when fresh, so
    /// existing configurations read and hash as before).
    #[serde(skip_serializing_if = "BipedWorld::is_fresh")]
    pub world: BipedWorld,
}

impl TaskSwitches for BipedOptions {
    /// Gym's `BipedalWalker-v3`: the hip anchor `−8/30`, generated terrain, one world per env.
    fn gym() -> Self {
        BipedOptions {
            hip_anchor: HipAnchor::Gym,
            terrain: BipedTerrain::Seeded,
            world: BipedWorld::Reused,
            ..BipedOptions::default()
        }
    }
}

/// Ant fidelity switches; the defaults are the authors' settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AntOptions {
    /// How the body's MJCF is written (torso start height 2.0 as in the authors' files, gym's
    /// 0.75; buffer sizes; render-only elements).
    pub spec: AntSpec,
    /// Healthy torso-z range, inclusive. Authors: `[0.2, 5.0]`; gym's default `[0.2, 1.0]`.
    pub healthy_z_range: [f64; 2],
    /// Reward per step while healthy. Authors: 0; gym's default 1.
    pub healthy_reward: f64,
    /// Weight of `Σa²`. Both: 0.5.
    pub ctrl_cost_weight: f64,
    /// Call `mj_rnePostConstraint` after the frame-skip, as gym does. It only fills
    /// `cacc`/`cfrc_*`, which the v4 observation without contact forces never reads, so the
    /// trajectory is identical either way (tested); off by default.
    pub rne_post_constraint: bool,
}

impl Default for AntOptions {
    fn default() -> Self {
        AntOptions {
            spec: AntSpec::default(),
            healthy_z_range: [0.2, 5.0],
            healthy_reward: 0.0,
            ctrl_cost_weight: 0.5,
            rne_post_constraint: false,
        }
    }
}

impl TaskSwitches for AntOptions {
    fn gym() -> Self {
        AntOptions::gym()
    }

    fn validate(&self) -> Result<(), (&'static str, String)> {
        check_range("healthy_z_range", self.healthy_z_range)
    }
}

impl AntOptions {
    /// Gym 0.26.2's `Ant-v4` defaults: gym's file (torso at 0.75), healthy z `[0.2, 1.0]`,
    /// healthy reward 1, `mj_rnePostConstraint` after each step.
    pub fn gym() -> Self {
        AntOptions {
            spec: AntSpec::gym(),
            healthy_z_range: [0.2, 1.0],
            healthy_reward: 1.0,
            ctrl_cost_weight: 0.5,
            rne_post_constraint: true,
        }
    }
}

/// Walker2d fidelity switches; the defaults are the authors' settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WalkerOptions {
    /// How the body's MJCF is written (left-foot friction 0.9 as in the authors' files, gym's
    /// 1.9; buffer sizes; render-only elements).
    pub spec: WalkerSpec,
    /// Healthy `qpos[1]` range, exclusive. Authors: `(0.8, 6.0)`; gym's default `(0.8, 2.0)`.
    pub healthy_z_range: [f64; 2],
    /// Healthy torso-angle range, exclusive. Both: `(−1, 1)`.
    pub healthy_angle_range: [f64; 2],
    /// Reward per step while healthy. Authors: 0; gym's default 1.
    pub healthy_reward: f64,
    /// Weight of `Σa²`. Both: 1e-3.
    pub ctrl_cost_weight: f64,
    /// Call `mj_rnePostConstraint` after the frame-skip, as gym does. It only fills
    /// `cacc`/`cfrc_*`, which the observation never reads, so the trajectory is identical
    /// either way (tested); off by default.
    pub rne_post_constraint: bool,
}

impl Default for WalkerOptions {
    fn default() -> Self {
        WalkerOptions {
            spec: WalkerSpec::default(),
            healthy_z_range: [0.8, 6.0],
            healthy_angle_range: [-1.0, 1.0],
            healthy_reward: 0.0,
            ctrl_cost_weight: 1e-3,
            rne_post_constraint: false,
        }
    }
}

impl TaskSwitches for WalkerOptions {
    fn gym() -> Self {
        WalkerOptions::gym()
    }

    fn validate(&self) -> Result<(), (&'static str, String)> {
        check_range("healthy_z_range", self.healthy_z_range)?;
        check_range("healthy_angle_range", self.healthy_angle_range)
    }
}

impl WalkerOptions {
    /// Gym 0.26.2's `Walker2d-v4` defaults: gym's file (left-foot friction 1.9), healthy z
    /// `(0.8, 2.0)`, healthy reward 1, `mj_rnePostConstraint` after each step.
    pub fn gym() -> Self {
        WalkerOptions {
            spec: WalkerSpec::gym(),
            healthy_z_range: [0.8, 2.0],
            healthy_angle_range: [-1.0, 1.0],
            healthy_reward: 1.0,
            ctrl_cost_weight: 1e-3,
            rne_post_constraint: true,
        }
    }
}

/// Hopper fidelity switches; the defaults are gym's `Hopper-v4` except the healthy reward,
/// which is 0 as the authors set it for Ant and Walker2d (see `docs/fidelity.md`, "Hopper").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HopperOptions {
    /// How the body's MJCF is written (buffer sizes; render-only elements).
    pub spec: HopperSpec,
    /// Healthy range of every value of `(qpos[2..], qvel)`, exclusive. gym: `(−100, 100)`.
    pub healthy_state_range: [f64; 2],
    /// Healthy `qpos[1]` range, exclusive. gym: `(0.7, ∞)`; ours `(0.7, f64::MAX)`, the same
    /// rule for every finite state (a non-finite one is unstable anyway) that, unlike ∞, a
    /// configuration file can hold (JSON has no infinity).
    pub healthy_z_range: [f64; 2],
    /// Healthy torso-angle range, exclusive. gym: `(−0.2, 0.2)`.
    pub healthy_angle_range: [f64; 2],
    /// Reward per step while healthy. Ours (the authors' choice for Ant and Walker2d): 0;
    /// gym's default 1.
    pub healthy_reward: f64,
    /// Weight of `Σa²`. gym: 1e-3.
    pub ctrl_cost_weight: f64,
    /// Call `mj_rnePostConstraint` after the frame-skip, as gym does. It only fills
    /// `cacc`/`cfrc_*`, which neither the observation nor the health rule reads, so the
    /// trajectory is identical either way (tested); off by default.
    pub rne_post_constraint: bool,
}

impl Default for HopperOptions {
    fn default() -> Self {
        HopperOptions {
            spec: HopperSpec::default(),
            healthy_state_range: [-100.0, 100.0],
            healthy_z_range: [0.7, f64::MAX],
            healthy_angle_range: [-0.2, 0.2],
            healthy_reward: 0.0,
            ctrl_cost_weight: 1e-3,
            rne_post_constraint: false,
        }
    }
}

impl TaskSwitches for HopperOptions {
    fn gym() -> Self {
        HopperOptions::gym()
    }

    fn validate(&self) -> Result<(), (&'static str, String)> {
        check_range("healthy_z_range", self.healthy_z_range)?;
        check_range("healthy_angle_range", self.healthy_angle_range)?;
        check_range("healthy_state_range", self.healthy_state_range)
    }
}

impl HopperOptions {
    /// Gym 0.26.2's `Hopper-v4` defaults: gym's file, healthy reward 1,
    /// `mj_rnePostConstraint` after each step.
    pub fn gym() -> Self {
        HopperOptions {
            spec: HopperSpec::gym(),
            healthy_reward: 1.0,
            rne_post_constraint: true,
            ..HopperOptions::default()
        }
    }
}

/// HalfCheetah fidelity switches; the defaults are gym's `HalfCheetah-v4` (its weights, no
/// health rule) on a body of gym's density rather than gym's fixed total mass (the same body
/// for gym's morphology; see `docs/fidelity.md`, "HalfCheetah").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HalfCheetahOptions {
    /// How the body's MJCF is written (the mass rule; buffer sizes; render-only elements).
    pub spec: HalfCheetahSpec,
    /// Weight of the forward velocity. gym: 1.
    pub forward_reward_weight: f64,
    /// Weight of `Σa²`. gym: 0.1.
    pub ctrl_cost_weight: f64,
    /// Call `mj_rnePostConstraint` after the frame-skip, as gym does. It only fills
    /// `cacc`/`cfrc_*`, which the observation never reads, so the trajectory is identical
    /// either way (tested); off by default.
    pub rne_post_constraint: bool,
}

impl Default for HalfCheetahOptions {
    fn default() -> Self {
        HalfCheetahOptions {
            spec: HalfCheetahSpec::default(),
            forward_reward_weight: 1.0,
            ctrl_cost_weight: 0.1,
            rne_post_constraint: false,
        }
    }
}

impl TaskSwitches for HalfCheetahOptions {
    fn gym() -> Self {
        HalfCheetahOptions::gym()
    }
}

impl HalfCheetahOptions {
    /// Gym 0.26.2's `HalfCheetah-v4` defaults: gym's file (the total mass fixed at 14 kg),
    /// `mj_rnePostConstraint` after each step.
    pub fn gym() -> Self {
        HalfCheetahOptions {
            spec: HalfCheetahSpec::gym(),
            rne_post_constraint: true,
            ..HalfCheetahOptions::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn from_json_lays_a_partial_object_over_the_defaults() {
        let o = TaskOptions::from_json(json!({"ant": {"healthy_reward": 1.0}})).unwrap();
        assert_eq!(o.ant.healthy_reward, 1.0);
        assert_eq!(o.ant.healthy_z_range, AntOptions::default().healthy_z_range);
        assert_eq!(o.walker2d, TaskOptions::default().walker2d);
        assert_eq!(
            TaskOptions::from_json(json!({})).unwrap(),
            TaskOptions::default()
        );
        let gym = serde_json::to_value(TaskOptions::gymnasium()).unwrap();
        assert_eq!(
            TaskOptions::from_json(gym).unwrap(),
            TaskOptions::gymnasium()
        );
    }

    #[test]
    fn from_json_names_what_is_wrong_and_where() {
        let e = TaskOptions::from_json(json!({"ant": {"healthy_rewards": 1.0}})).unwrap_err();
        assert!(
            e.starts_with("at `options.ant.healthy_rewards`: unknown field"),
            "{e}"
        );
        let e = TaskOptions::from_json(json!({"octopus": {}})).unwrap_err();
        assert!(e.starts_with("at `options.octopus`: unknown field"), "{e}");
        let e = TaskOptions::from_json(json!({"ant": {"healthy_reward": "x"}})).unwrap_err();
        assert!(
            e.starts_with("at `options.ant.healthy_reward`: invalid type"),
            "{e}"
        );
        let bad_range = json!({"ant": {"healthy_z_range": [1.0, 0.5]}});
        let e = TaskOptions::from_json(bad_range.clone()).unwrap_err();
        assert!(
            e.starts_with("options.ant.healthy_z_range must be two finite numbers"),
            "{e}"
        );
        // Reading alone leaves the ranges to the configuration's own check.
        assert!(TaskOptions::read_json(bad_range).is_ok());
    }
}
