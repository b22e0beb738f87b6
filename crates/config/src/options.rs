//! Every task's fidelity switches as data (each defaulting to what the authors' code does),
//! and how an episode's start is drawn: what a configuration says about the simulation,
//! without the simulators (the `tasks` crate reads these to build its models).

use morph::biped::HipAnchor;
use morph::mjcf::{AntSpec, HopperSpec, WalkerSpec};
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

/// Fidelity switches of every task, each defaulting to what the authors' code does.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TaskOptions {
    /// CartPole switches.
    pub cartpole: CartPoleOptions,
    /// BipedalWalker switches.
    pub biped: BipedOptions,
    /// Ant switches.
    pub ant: AntOptions,
    /// Walker2d switches.
    pub walker2d: WalkerOptions,
    /// Hopper switches.
    pub hopper: HopperOptions,
}

impl TaskOptions {
    /// Every task as Gymnasium's own env (CartPole-v1, BipedalWalker-v3, Ant-v4, Walker2d-v4,
    /// Hopper-v4 with their default arguments) rather than the authors' variant: gym's MJCF
    /// (Ant's torso at 0.75, Walker2d's left-foot friction 1.9), healthy reward 1 and gym's
    /// healthy ranges, the Biped's hip anchor `−8/30` on generated terrain in one world per env. The Python package's
    /// envs use it by default (`docs/fidelity.md`, "Gymnasium variant").
    pub fn gymnasium() -> Self {
        TaskOptions {
            cartpole: CartPoleOptions::default(),
            biped: BipedOptions {
                hip_anchor: HipAnchor::Gym,
                terrain: BipedTerrain::Seeded,
                world: BipedWorld::Reused,
                ..BipedOptions::default()
            },
            ant: AntOptions::gym(),
            walker2d: WalkerOptions::gym(),
            hopper: HopperOptions::gym(),
        }
    }
}

/// CartPole has no fidelity switches yet; the struct keeps the option set uniform.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CartPoleOptions {}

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
