//! BipedalWalker as in gym 0.26.2 `BipedalWalker-v3` (normal terrain) with the authors'
//! changes: leg width and height from the morphology and their `LEG_DOWN = −LEG_W/SCALE` hip
//! anchor ([`morph::biped::HipAnchor`]). Each leg may have its own width and height
//! ([`BipedModel::from_legs`], our extension).
//!
//! Physics: Box2D through the `box2d` crate on the backend [`BipedOptions::box2d`] names —
//! pybox2d's Box2D 2.3.0 core (the default when built: the physics gym, gymnasium and the paper
//! ran) or Debian's Box2D 2.4.1 — with `Step(1/50, 180, 60)`, gravity (0, −10),
//! 199 static two-sided edge bodies as terrain, hull polygon and four leg boxes joined by motored
//! revolute joints (`motorSpeed = SPEED·sign(a)`, `maxMotorTorque = 80·clip(|a|, 0, 1)`,
//! `SPEED_HIP` 4, `SPEED_KNEE` 6). The 24-value observation, the 10 lidar rays, the v3 reward
//! shaping, the −100 on hull contact or `x < 0`, the end-of-terrain termination and the one
//! zero-action step inside `reset` follow gym's source line by line, in the same `f64`
//! arithmetic, with the observation cast to `f32` as gym returns it.
//!
//! On the pybox2d backend whole episodes equal gymnasium's bit for bit; 2.4.1's joint solver
//! differs, so there trajectories agree with gym only approximately (`tests/biped.rs` states
//! both). Every reset builds a fresh Box2D world, as the authors' fresh-env-per-evaluation does,
//! so an episode never depends on the ones before it.

pub use config::options::{BipedOptions, BipedTerrain, BipedWorld};
use std::sync::Arc;

use box2d::{BackendExt, BodyHandle, JointHandle, Material, Ray, RevoluteDef, World};
use morph::biped::{
    BipedLegs, BipedSpec, FixtureSpec, JointSpec, GROUND_CATEGORY, SCALE, TERRAIN_FRICTION,
    TERRAIN_GRASS, TERRAIN_HEIGHT, TERRAIN_LENGTH, TERRAIN_STARTPAD, TERRAIN_STEP,
};
use morph::Morphology;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{check_len, Env, Error, Reset, Step};

const TASK: &str = "biped";
/// Control frequency (Hz); one env step is `1/FPS` s.
pub const FPS: f64 = 50.0;
/// Velocity iterations per step (`6·30`).
pub const VELOCITY_ITERATIONS: i32 = 180;
/// Position iterations per step (`2·30`).
pub const POSITION_ITERATIONS: i32 = 60;
/// Gravity (pybox2d's `b2World()` default).
pub const GRAVITY: [f32; 2] = [0.0, -10.0];
/// Torque scale of the four motors.
pub const MOTORS_TORQUE: f64 = 80.0;
/// Hip motor speed (rad/s).
pub const SPEED_HIP: f64 = 4.0;
/// Knee motor speed (rad/s).
pub const SPEED_KNEE: f64 = 6.0;
/// Lidar reach (m).
pub const LIDAR_RANGE: f64 = 160.0 / SCALE;
/// Half-range of the random initial hull push (N).
pub const INITIAL_RANDOM: f64 = 5.0;
/// Number of lidar rays.
pub const LIDAR_RAYS: usize = 10;
/// Observation length.
pub const OBS_DIM: usize = 24;
/// Action length.
pub const ACT_DIM: usize = 4;
const VIEWPORT_W: f64 = 600.0;
const VIEWPORT_H: f64 = 400.0;
const HULL_TAG: u32 = 1;
const LOWER_TAGS: [u32; 2] = [2, 4];
const SPEEDS: [f64; 4] = [SPEED_HIP, SPEED_KNEE, SPEED_HIP, SPEED_KNEE];

/// The initial hull force of gym's `reset(seed=0)` (reference report, Appendix A).
pub const REFERENCE_PUSH: [f64; 2] = [4.796887085096564, 0.0];

/// Terrain heights of gym's `reset(seed=0)` (reference report, Appendix A; the same for every
/// morphology). Point `i` is at `x = i·TERRAIN_STEP`.
pub const REFERENCE_TERRAIN_Y: [f64; TERRAIN_LENGTH] = [
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3333333333333335,
    3.3179857809175917,
    3.2851059739140775,
    3.2365706373465017,
    3.2286270507057924,
    3.2597892198784066,
    3.30182800693431,
    3.3607588073112993,
    3.400811780377252,
    3.400811780377252,
    3.4518589870825322,
    3.5037536560548586,
    3.5021186245773963,
    3.514637551167931,
    3.483558397460723,
    3.464005437590286,
    3.4167401110674405,
    3.4167401110674405,
    3.3716919311991034,
    3.3123008466735926,
    3.2696337937996947,
    3.214054796243607,
    3.214054796243607,
    3.1545438166320414,
    3.128309993922364,
    3.1271355698595724,
    3.143888371374756,
    3.1595357828710284,
    3.21520104112066,
    3.3017889369721143,
    3.393428719285324,
    3.393428719285324,
    3.4693036605072876,
    3.5125983750834653,
    3.512907247079235,
    3.517920234022123,
    3.513620911741482,
    3.487530912287566,
    3.4557146033132193,
    3.4462274117570084,
    3.4462274117570084,
    3.457573892909123,
    3.4471707576114197,
    3.4336169047552407,
    3.4008984485420273,
    3.371010352251436,
    3.326293956919439,
    3.293295440689052,
    3.293295440689052,
    3.258707133940301,
    3.249248964853703,
    3.2239501191565836,
    3.2358873191091146,
    3.274576966237052,
    3.274576966237052,
    3.298153313472265,
    3.352113339981149,
    3.3558525635086025,
    3.3379184130336093,
    3.2902563904466042,
    3.2588160634869525,
    3.2634187532717176,
    3.259143719032446,
    3.259143719032446,
    3.2593604809624637,
    3.2494347601404283,
    3.2242110531907415,
    3.2193875800301153,
    3.2121085436895425,
    3.227751639814175,
    3.2302338129784287,
    3.2302338129784287,
    3.2716937588769315,
    3.305869060145389,
    3.316908986464837,
    3.344348137623043,
    3.344348137623043,
    3.352324602197326,
    3.3790118067694688,
    3.390354624673026,
    3.3844441206524767,
    3.377729947570396,
    3.3953650427870863,
    3.429402697289623,
    3.429402697289623,
    3.4439691635122585,
    3.4628042595109196,
    3.4677005160090233,
    3.4635716652206243,
    3.4693209646374923,
    3.4582307941280312,
    3.4549908958397113,
    3.4564751690750386,
    3.4564751690750386,
    3.4219914298820275,
    3.3996721129993723,
    3.400311588068219,
    3.422018247451606,
    3.397030661956007,
    3.391283266242566,
    3.4087650190095693,
    3.443231099863903,
    3.443231099863903,
    3.4373882320295364,
    3.4542225253502403,
    3.483685663721505,
    3.5187477629213877,
    3.535463303868483,
    3.5209939312687792,
    3.51954380510357,
    3.5366190481569677,
    3.5366190481569677,
    3.542874869774498,
    3.534063049000158,
    3.5457480801127628,
    3.5144634857487422,
    3.494902889967963,
    3.476879296473273,
    3.421018112685089,
    3.380943817176324,
    3.380943817176324,
    3.3066171627375507,
    3.2743525726769604,
    3.2593914821792933,
    3.2860295578342935,
    3.2884121848065653,
    3.2884121848065653,
    3.2714309536355226,
    3.257466633952297,
    3.2516484270022383,
    3.2880646668277964,
    3.33134644817014,
    3.3598961794554105,
    3.3598961794554105,
    3.35551434542325,
    3.3678834329081333,
    3.349503331457195,
    3.2997695640187965,
    3.255871267201916,
    3.236494167402594,
    3.234598521041354,
    3.263729389013214,
    3.263729389013214,
    3.2829288310194498,
    3.3024814741364974,
    3.3493316533615296,
    3.3852455609028724,
    3.3852455609028724,
    3.4345818631157763,
    3.4553445322922114,
    3.4654621016681117,
    3.46981777060971,
    3.486521719647993,
    3.4662497814243878,
    3.4662497814243878,
    3.467362828289657,
    3.427791058353086,
    3.407647394415929,
    3.375891399090952,
    3.362473535182844,
    3.309069548110177,
    3.267349435635928,
    3.215882014800905,
    3.215882014800905,
    3.1948823832219957,
    3.1730059511988387,
    3.1790149436242987,
    3.2234088993608063,
    3.2440452041007624,
    3.2948728009194452,
    3.2948728009194452,
    3.3375862455951175,
    3.357075272080894,
    3.361923129725079,
    3.3875655706361636,
    3.416458935905153,
    3.416830785634962,
    3.416830785634962,
    3.3917840511188624,
    3.385954677118604,
];

/// The walker's body spec and precomputed constants for one morphology; shared read-only.
#[derive(Clone, Debug, PartialEq)]
pub struct BipedModel {
    spec: BipedSpec,
    opts: BipedOptions,
    /// `(sin(1.5·i/10)·LIDAR_RANGE, −cos(1.5·i/10)·LIDAR_RANGE)` for each ray.
    lidar_offsets: [[f64; 2]; LIDAR_RAYS],
}

impl BipedModel {
    /// The walker with legs `m[0]` px wide and `m[1]` px high.
    ///
    /// # Errors
    /// [`morph::Error::BadParameter`] for legs outside [`morph::biped::MIN_LEG_PX`] ..=
    /// [`morph::biped::MAX_LEG_PX`] px; [`Error::Model`] when this build lacks the chosen
    /// Box2D backend.
    pub fn new(m: Morphology, opts: &BipedOptions) -> Result<Self, Error> {
        Self::from_spec(BipedSpec::new(m, opts.hip_anchor)?, opts)
    }

    /// The walker with each leg's own width and height in pixels ([`BipedLegs`], `[left,
    /// right]`).
    ///
    /// # Errors
    /// [`morph::Error::BadParameter`] naming the leg outside [`morph::biped::MIN_LEG_PX`] ..=
    /// [`morph::biped::MAX_LEG_PX`] px; [`Error::Model`] when this build lacks the chosen
    /// Box2D backend.
    pub fn from_legs(legs: &BipedLegs, opts: &BipedOptions) -> Result<Self, Error> {
        Self::from_spec(BipedSpec::from_legs(legs, opts.hip_anchor)?, opts)
    }

    fn from_spec(spec: BipedSpec, opts: &BipedOptions) -> Result<Self, Error> {
        if !opts.box2d.is_available() {
            return Err(Error::Model {
                task: TASK,
                morph: spec.body.to_string(),
                message: format!(
                    "{} (in a run configuration: \"options\": {{\"biped\": {{\"box2d\": \"debian\"}}}})",
                    box2d::Error::BackendUnavailable(opts.box2d)
                ),
            });
        }
        let lidar_offsets = std::array::from_fn(|i| {
            let a = 1.5 * i as f64 / 10.0;
            [a.sin() * LIDAR_RANGE, -(a.cos() * LIDAR_RANGE)]
        });
        Ok(BipedModel {
            spec,
            opts: opts.clone(),
            lidar_offsets,
        })
    }

    /// The body spec.
    pub fn spec(&self) -> &BipedSpec {
        &self.spec
    }

    /// The per-leg body this model was built for.
    pub fn legs(&self) -> &BipedLegs {
        &self.spec.body
    }

    /// The two-parameter label of the body: the body itself when both legs are alike, else
    /// the mean width and height.
    pub fn morphology(&self) -> Morphology {
        let b = &self.spec.body;
        let (w, h) = b.as_symmetric().unwrap_or_else(|| {
            (
                crate::locomotion::mean(&b.width),
                crate::locomotion::mean(&b.height),
            )
        });
        Morphology::new(w, h)
    }

    /// The options it was built with.
    pub fn options(&self) -> &BipedOptions {
        &self.opts
    }

    /// A fresh environment, already reset to [`Reset::Reference`].
    ///
    /// # Errors
    /// [`Error::State`] when Box2D cannot build the world.
    pub fn make_env(self: &Arc<Self>) -> Result<BipedEnv, Error> {
        let mut env = BipedEnv {
            model: Arc::clone(self),
            world: World::new(self.opts.box2d, GRAVITY).map_err(state_err)?,
            hull: None,
            legs: [None; 4],
            joints: [None; 4],
            prev_shaping: None,
            terrain_y: REFERENCE_TERRAIN_Y,
            rays: [Ray::default(); LIDAR_RAYS],
            fractions: [1.0; LIDAR_RAYS],
            terrain: Vec::with_capacity(TERRAIN_LENGTH - 1),
            reuse: false,
        };
        let mut obs = [0.0; OBS_DIM];
        env.reset(Reset::Reference, &mut obs)?;
        // The env's first user reset starts in a new world, as a new gym env's does.
        env.reuse = false;
        Ok(env)
    }
}

fn state_err(e: box2d::Error) -> Error {
    Error::State {
        task: TASK,
        message: e.to_string(),
    }
}

fn material(f: &FixtureSpec) -> Material {
    Material {
        density: f.density as f32,
        friction: f.friction as f32,
        restitution: f.restitution as f32,
        category_bits: f.category_bits,
        mask_bits: f.mask_bits,
    }
}

/// A joint def as pybox2d's `revoluteJointDef(bodyA=…, bodyB=…, …)` makes it: without an
/// explicit `referenceAngle` it sets `bodyB.angle − bodyA.angle` (so gym's hip angles read 0 at
/// the ±0.05 rad spawn tilt; Box2D's C++ default would be 0).
fn revolute(j: &JointSpec, motor_speed: f64, angle_a: f32, angle_b: f32) -> RevoluteDef {
    RevoluteDef {
        reference_angle: (angle_b as f64 - angle_a as f64) as f32,
        local_anchor_a: j.anchor_parent.map(|v| v as f32),
        local_anchor_b: j.anchor_child.map(|v| v as f32),
        enable_motor: true,
        motor_speed: motor_speed as f32,
        max_motor_torque: j.max_motor_torque as f32,
        enable_limit: true,
        lower_angle: j.lower_angle as f32,
        upper_angle: j.upper_angle as f32,
        collide_connected: false,
    }
}

/// `np.sign`: 0 for 0 (and NaN for NaN), unlike `f64::signum`.
fn np_sign(a: f64) -> f64 {
    if a > 0.0 {
        1.0
    } else if a < 0.0 {
        -1.0
    } else if a == 0.0 {
        0.0
    } else {
        f64::NAN
    }
}

/// One random number the terrain generator draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TerrainDraw {
    /// A velocity kick, `uniform(-1, 1)`.
    Kick,
    /// A new grass counter, an integer in `[TERRAIN_GRASS / 2, TERRAIN_GRASS)`.
    Counter,
}

/// Gym's normal terrain (`_generate_terrain(hardcore=False)`): a random walk pulled towards
/// `TERRAIN_HEIGHT`, flat for the start pad, and one flat point each time the grass counter
/// restarts (gym's `oneshot` step).
pub fn generate_terrain<R: Rng>(rng: &mut R, y_out: &mut [f64; TERRAIN_LENGTH]) {
    let draw = |d: TerrainDraw| -> Result<f64, std::convert::Infallible> {
        Ok(match d {
            TerrainDraw::Kick => rng.gen_range(-1.0..1.0),
            TerrainDraw::Counter => {
                rng.gen_range(TERRAIN_GRASS as i64 / 2..TERRAIN_GRASS as i64) as f64
            }
        })
    };
    let Ok(()) = terrain_from(draw, y_out);
}

/// [`generate_terrain`] with the random numbers from `draw`, asked for in the order gym draws
/// them (a counter is given as its integer value).
///
/// # Errors
/// The first error of `draw`.
pub fn terrain_from<E>(
    mut draw: impl FnMut(TerrainDraw) -> Result<f64, E>,
    y_out: &mut [f64; TERRAIN_LENGTH],
) -> Result<(), E> {
    let mut velocity = 0.0_f64;
    let mut y = TERRAIN_HEIGHT;
    let mut counter = TERRAIN_STARTPAD as i64;
    let mut oneshot = false;
    for (i, out) in y_out.iter_mut().enumerate() {
        if !oneshot {
            velocity = 0.8 * velocity + 0.01 * np_sign(TERRAIN_HEIGHT - y);
            if i > TERRAIN_STARTPAD {
                velocity += draw(TerrainDraw::Kick)? / SCALE;
            }
            y += velocity;
        }
        oneshot = false;
        *out = y;
        counter -= 1;
        if counter == 0 {
            // A counter is an integer of [5, 10) (checked by the caller's `draw`).
            counter = draw(TerrainDraw::Counter)? as i64;
            oneshot = true;
        }
    }
    Ok(())
}

/// A BipedalWalker episode in progress: one Box2D world.
pub struct BipedEnv {
    model: Arc<BipedModel>,
    world: World,
    hull: Option<BodyHandle>,
    /// Gym's `legs`: upper, lower, upper, lower.
    legs: [Option<BodyHandle>; 4],
    /// Gym's `joints`: hip, knee, hip, knee.
    joints: [Option<JointHandle>; 4],
    prev_shaping: Option<f64>,
    terrain_y: [f64; TERRAIN_LENGTH],
    rays: [Ray; LIDAR_RAYS],
    fractions: [f32; LIDAR_RAYS],
    /// The terrain's edge bodies, in creation order ([`BipedWorld::Reused`] destroys them).
    terrain: Vec<BodyHandle>,
    /// The world holds an episode a user reset started, which the next reset of a
    /// [`BipedWorld::Reused`] env destroys rather than replacing the world.
    reuse: bool,
}

/// Handles of a built walker, copied out so stepping does not re-check `Option`s.
struct Walker {
    hull: BodyHandle,
    legs: [BodyHandle; 4],
    joints: [JointHandle; 4],
}

impl BipedEnv {
    /// The model this env runs.
    pub fn model(&self) -> &Arc<BipedModel> {
        &self.model
    }

    /// Terrain heights of the current episode.
    pub fn terrain_y(&self) -> &[f64; TERRAIN_LENGTH] {
        &self.terrain_y
    }

    /// The Box2D world (read-only), e.g. to inspect contacts.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The Box2D world, mutable: for benchmarks and diagnostics. Changing it changes the
    /// episode; destroying the walker's bodies makes `step` fail with [`Error::State`].
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// The lidar of the last step, as gym's `lidar` list: each ray from the hull's position
    /// towards its far end, and the fraction of it before the first terrain hit (1 when it hit
    /// nothing), so the hit point is `start + fraction·(end − start)`.
    pub fn lidar(&self) -> (&[Ray; LIDAR_RAYS], &[f32; LIDAR_RAYS]) {
        (&self.rays, &self.fractions)
    }

    /// The hull and the four joints (hip, knee, hip, knee), once built.
    pub fn handles(&self) -> Option<(BodyHandle, [JointHandle; 4])> {
        self.walker().ok().map(|w| (w.hull, w.joints))
    }

    /// Hull, upper leg, lower leg, upper leg, lower leg states (gym's creation order).
    ///
    /// # Errors
    /// [`Error::State`] when the walker has not been built.
    pub fn body_states(&self) -> Result<[box2d::BodyState; 5], Error> {
        let w = self.walker()?;
        let mut out = [box2d::BodyState::default(); 5];
        out[0] = self.world.body_state(w.hull).map_err(state_err)?;
        for (o, l) in out[1..].iter_mut().zip(w.legs) {
            *o = self.world.body_state(l).map_err(state_err)?;
        }
        Ok(out)
    }

    fn walker(&self) -> Result<Walker, Error> {
        let missing = || Error::State {
            task: TASK,
            message: "the walker is not built: reset the env first".into(),
        };
        let hull = self.hull.ok_or_else(missing)?;
        let mut legs = [hull; 4];
        for (d, s) in legs.iter_mut().zip(self.legs) {
            *d = s.ok_or_else(missing)?;
        }
        let j0 = self.joints[0].ok_or_else(missing)?;
        let mut joints = [j0; 4];
        for (d, s) in joints.iter_mut().zip(self.joints) {
            *d = s.ok_or_else(missing)?;
        }
        Ok(Walker { hull, legs, joints })
    }

    /// Build terrain and walker in a fresh world, in gym's creation order.
    fn build(&mut self, push: [f64; 2]) -> Result<(), box2d::Error> {
        let (hull, legs) = (self.hull.take(), std::mem::take(&mut self.legs));
        self.joints = [None; 4];
        if self.model.opts.world == BipedWorld::Reused && self.reuse {
            // gym's `_destroy`: the terrain (gym reverses its list after making it, so the
            // last edge made goes first), the hull, the legs (their joints go with them).
            for t in self.terrain.drain(..).rev() {
                self.world.destroy_body(t)?;
            }
            for b in hull.into_iter().chain(legs.into_iter().flatten()) {
                self.world.destroy_body(b)?;
            }
            self.world.clear_contacts();
        } else {
            // A fresh world: the previous episode cannot leak into this one through Box2D's
            // broad-phase tree, proxy ids or contact order.
            self.world = World::new(self.model.opts.box2d, GRAVITY)?;
            self.terrain.clear();
        }
        self.reuse = true;
        let spec = &self.model.spec;
        let w = &mut self.world;
        let ground = Material {
            density: 0.0,
            friction: TERRAIN_FRICTION as f32,
            restitution: 0.0,
            category_bits: GROUND_CATEGORY,
            mask_bits: 0xffff,
        };
        for i in 0..TERRAIN_LENGTH - 1 {
            let a = [(i as f64 * TERRAIN_STEP) as f32, self.terrain_y[i] as f32];
            let b = [
                ((i + 1) as f64 * TERRAIN_STEP) as f32,
                self.terrain_y[i + 1] as f32,
            ];
            let t = w.create_static_edge(a, b, &ground)?;
            self.terrain.push(t);
        }
        let pos = spec.hull_position.map(|v| v as f32);
        let hull = w.create_dynamic_body(pos, 0.0, HULL_TAG)?;
        let verts = spec.hull_vertices.map(|p| p.map(|v| v as f32));
        w.create_polygon_fixture(hull, &verts, &material(&spec.hull_fixture))?;
        w.apply_force_to_center(hull, push.map(|v| v as f32), true)?;
        let leg_mat = material(&spec.leg_fixture);
        let mut legs = [hull; 4];
        let mut jh = [None; 4];
        for (k, leg) in spec.legs.iter().enumerate() {
            let angle = leg.angle as f32;
            let upper = w.create_dynamic_body(leg.upper.map(|v| v as f32), angle, 0)?;
            w.create_box_fixture(upper, leg.upper_half.map(|v| v as f32), &leg_mat)?;
            jh[2 * k] = Some(w.create_revolute_joint(
                hull,
                upper,
                &revolute(&leg.hip, leg.hip_motor_speed, 0.0, angle),
            )?);
            let lower = w.create_dynamic_body(leg.lower.map(|v| v as f32), angle, LOWER_TAGS[k])?;
            w.create_box_fixture(lower, leg.lower_half.map(|v| v as f32), &leg_mat)?;
            jh[2 * k + 1] = Some(w.create_revolute_joint(
                upper,
                lower,
                &revolute(&leg.knee, leg.knee_motor_speed, angle, angle),
            )?);
            legs[2 * k] = upper;
            legs[2 * k + 1] = lower;
        }
        self.hull = Some(hull);
        self.legs = legs.map(Some);
        self.joints = jh;
        Ok(())
    }

    /// Gym's `step` after the physics: lidar, state, shaping reward, termination.
    ///
    /// A non-finite action (from a non-finite controller) is not given to Box2D: the step
    /// reports `unstable` and leaves the world and `obs` as they were. (Gym would feed NaN
    /// motor speeds to Box2D and propagate NaN.)
    fn advance(&mut self, w: &Walker, action: &[f64], obs: &mut [f64]) -> Result<Step, Error> {
        if !action.iter().all(|a| a.is_finite()) {
            return Ok(Step {
                reward: 0.0,
                terminated: false,
                unstable: true,
            });
        }
        for (k, &a) in action.iter().enumerate() {
            let speed = SPEEDS[k] * np_sign(a);
            let torque = MOTORS_TORQUE * a.abs().clamp(0.0, 1.0);
            self.world
                .set_motor(w.joints[k], speed as f32, torque as f32)
                .map_err(state_err)?;
        }
        self.world
            .step((1.0 / FPS) as f32, VELOCITY_ITERATIONS, POSITION_ITERATIONS)
            .map_err(state_err)?;
        let hull = self.world.body_state(w.hull).map_err(state_err)?;
        let (px, py) = (hull.x as f64, hull.y as f64);
        for (r, off) in self.rays.iter_mut().zip(&self.model.lidar_offsets) {
            *r = Ray {
                x1: hull.x,
                y1: hull.y,
                x2: (px + off[0]) as f32,
                y2: (py + off[1]) as f32,
            };
        }
        self.world
            .ray_cast_closest(&self.rays, GROUND_CATEGORY, &mut self.fractions)
            .map_err(state_err)?;
        let contacts = self.world.contacts();
        let mut state = [0.0_f64; OBS_DIM];
        state[0] = hull.angle as f64;
        state[1] = 2.0 * hull.omega as f64 / FPS;
        state[2] = 0.3 * hull.vx as f64 * (VIEWPORT_W / SCALE) / FPS;
        state[3] = 0.3 * hull.vy as f64 * (VIEWPORT_H / SCALE) / FPS;
        for k in 0..2 {
            let hip = self.world.joint_state(w.joints[2 * k]).map_err(state_err)?;
            let knee = self
                .world
                .joint_state(w.joints[2 * k + 1])
                .map_err(state_err)?;
            let s = &mut state[4 + 5 * k..9 + 5 * k];
            s[0] = hip.angle as f64;
            s[1] = hip.speed as f64 / SPEED_HIP;
            s[2] = knee.angle as f64 + 1.0;
            s[3] = knee.speed as f64 / SPEED_KNEE;
            s[4] = if contacts.touching & LOWER_TAGS[k] != 0 {
                1.0
            } else {
                0.0
            };
        }
        for (s, f) in state[14..].iter_mut().zip(self.fractions) {
            *s = f as f64;
        }
        for (o, s) in obs.iter_mut().zip(state) {
            *o = s as f32 as f64;
        }
        let mut shaping = 130.0 * px / SCALE;
        shaping -= 5.0 * state[0].abs();
        let mut reward = match self.prev_shaping {
            Some(prev) => shaping - prev,
            None => 0.0,
        };
        self.prev_shaping = Some(shaping);
        for &a in action {
            reward -= 0.00035 * MOTORS_TORQUE * a.abs().clamp(0.0, 1.0);
        }
        let mut terminated = false;
        if contacts.begun & HULL_TAG != 0 || px < 0.0 {
            reward = -100.0;
            terminated = true;
        }
        if px > (TERRAIN_LENGTH - TERRAIN_GRASS) as f64 * TERRAIN_STEP {
            terminated = true;
        }
        let unstable = !(state.iter().all(|v| v.is_finite())
            && [hull.x, hull.y, hull.vx, hull.vy, hull.omega]
                .iter()
                .all(|v| v.is_finite()));
        Ok(Step {
            reward: if unstable { 0.0 } else { reward },
            terminated,
            unstable,
        })
    }
}

impl Env for BipedEnv {
    fn task(&self) -> registry::Task {
        registry::BIPED
    }
    fn obs_dim(&self) -> usize {
        OBS_DIM
    }
    fn act_dim(&self) -> usize {
        ACT_DIM
    }

    fn pose_columns(&self) -> &'static [&'static str] {
        &["hull_x", "hull_y", "hull_angle"]
    }

    fn pose(&self, out: &mut [f64]) {
        let hull = self
            .hull
            .and_then(|h| self.world.body_state(h).ok())
            .unwrap_or_default();
        out[0] = f64::from(hull.x);
        out[1] = f64::from(hull.y);
        out[2] = f64::from(hull.angle);
    }

    fn reset(&mut self, reset: Reset, obs: &mut [f64]) -> Result<(), Error> {
        check_len(TASK, "observation", OBS_DIM, obs.len())?;
        let push = match reset {
            Reset::Reference => {
                self.terrain_y = REFERENCE_TERRAIN_Y;
                REFERENCE_PUSH
            }
            Reset::Seeded(seed) => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                match self.model.opts.terrain {
                    BipedTerrain::Reference => self.terrain_y = REFERENCE_TERRAIN_Y,
                    BipedTerrain::Seeded => generate_terrain(&mut rng, &mut self.terrain_y),
                }
                [rng.gen_range(-INITIAL_RANDOM..INITIAL_RANDOM), 0.0]
            }
        };
        self.build(push).map_err(state_err)?;
        self.prev_shaping = None;
        let w = self.walker()?;
        self.advance(&w, &[0.0; ACT_DIM], obs)?;
        Ok(())
    }

    fn start_draws(&self) -> Vec<crate::StartDraw> {
        vec![
            crate::StartDraw::Terrain {
                length: TERRAIN_LENGTH,
                startpad: TERRAIN_STARTPAD,
                grass: TERRAIN_GRASS,
            },
            // gym's clouds: TERRAIN_LENGTH / 20 of them, each one x and five (x, y) jitters.
            crate::StartDraw::Skip {
                n: TERRAIN_LENGTH / 20 * 11,
            },
            crate::StartDraw::Uniform {
                low: -INITIAL_RANDOM,
                high: INITIAL_RANDOM,
                n: 1,
            },
        ]
    }

    fn reset_from(&mut self, draws: &[f64], obs: &mut [f64]) -> Result<(), Error> {
        check_len(TASK, "observation", OBS_DIM, obs.len())?;
        let bad = |message: String| Error::Draws {
            task: TASK,
            message,
        };
        let Some((&push, terrain)) = draws.split_last() else {
            return Err(bad(
                "none given: give the terrain's draws, then the hull push".into(),
            ));
        };
        if !(push.is_finite() && (-INITIAL_RANDOM..INITIAL_RANDOM).contains(&push)) {
            return Err(bad(format!(
                "the hull push (the last value) is {push}: gym draws it from \
                 [-{INITIAL_RANDOM}, {INITIAL_RANDOM})"
            )));
        }
        let mut next = terrain.iter().copied().enumerate();
        let grass = (TERRAIN_GRASS as i64 / 2) as f64..TERRAIN_GRASS as f64;
        let mut heights = [0.0; TERRAIN_LENGTH];
        terrain_from(
            |d| {
                let Some((k, v)) = next.next() else {
                    return Err(bad(format!(
                        "the terrain needs more than the {} values given before the push",
                        terrain.len()
                    )));
                };
                let fits = match d {
                    TerrainDraw::Kick => (-1.0..1.0).contains(&v),
                    TerrainDraw::Counter => grass.contains(&v) && v.fract() == 0.0,
                };
                if fits {
                    Ok(v)
                } else {
                    Err(bad(format!(
                        "value {k} is {v}, drawn as {}",
                        match d {
                            TerrainDraw::Kick => "a velocity kick in [-1, 1)".to_string(),
                            TerrainDraw::Counter => format!(
                                "a grass counter, an integer of [{}, {})",
                                grass.start, grass.end
                            ),
                        }
                    )))
                }
            },
            &mut heights,
        )?;
        if let Some((k, _)) = next.next() {
            return Err(bad(format!(
                "the terrain took {k} values; {} given before the push",
                terrain.len()
            )));
        }
        self.terrain_y = match self.model.opts.terrain {
            BipedTerrain::Reference => REFERENCE_TERRAIN_Y,
            BipedTerrain::Seeded => heights,
        };
        self.build([push, 0.0]).map_err(state_err)?;
        self.prev_shaping = None;
        let w = self.walker()?;
        self.advance(&w, &[0.0; ACT_DIM], obs)?;
        Ok(())
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step, Error> {
        check_len(TASK, "action", ACT_DIM, action.len())?;
        check_len(TASK, "observation", OBS_DIM, obs.len())?;
        let w = self.walker()?;
        self.advance(&w, action, obs)
    }
}
