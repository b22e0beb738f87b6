//! CartPole as in gym 0.26.2 `CartPoleEnv` with the authors' two changes: the pole's mass and
//! half-length come from the morphology, and the single network output pushes right when
//! positive, left otherwise. The cart mass is a third body parameter ([`CartPoleBody`], our
//! extension), gym's 1 kg unless set.
//!
//! Euler integration with τ = 0.02, force ±10, termination at |θ| > 12° or |x| > 2.4, reward +1
//! per step including the terminating one. The observation is the state cast to `f32` (gym
//! returns a float32 array), widened back to `f64`.

/// Episodes a worker steps in lockstep: the network is most of a CartPole step, and a batch
/// of this many computes it several times cheaper per state (`BENCHMARKS.md`).
pub const LOCKSTEP_WIDTH: usize = 16;

pub use config::options::CartPoleOptions;
use morph::Morphology;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::{check_len, Env, Error, Reset, Step};

const GRAVITY: f64 = 9.8;
/// Gym's cart mass (kg), the paper's fixed value.
pub const GYM_MASS_CART: f64 = 1.0;
const FORCE_MAG: f64 = 10.0;
/// Seconds per step (Euler integration step).
pub const TAU: f64 = 0.02;
const THETA_THRESHOLD: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;
const X_THRESHOLD: f64 = 2.4;

/// gym 0.26.2 `CartPoleEnv().reset(seed=0)` state `[x, ẋ, θ, θ̇]` (reference report, App. A).
pub const REFERENCE_START: [f64; 4] = [
    0.013_696_168_732_145_44,
    -0.023_021_328_623_612_97,
    -0.045_902_647_606_380_53,
    -0.048_347_236_447_147_09,
];

/// A CartPole body: its three physical parameters (our extension: the paper varies the pole
/// only and keeps gym's cart mass 1 kg).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CartPoleBody {
    /// Pole mass (kg), gym's `masspole`.
    pub masspole: f64,
    /// Pole half-length (m), gym's `length`.
    pub length: f64,
    /// Cart mass (kg), gym's `masscart`.
    pub masscart: f64,
}

impl CartPoleBody {
    /// The body of a morphology of either of CartPole's spaces: `paper` (pole mass,
    /// half-length; gym's cart) or `cart-mass` (pole mass, half-length, cart mass).
    ///
    /// # Errors
    /// [`morph::Error::BadBody`] for a body of another space or size.
    pub fn of(m: Morphology) -> Result<Self, morph::Error> {
        match (m.space(), m.values()) {
            (0, &[p, l]) => Ok(CartPoleBody::paper(p, l)),
            (1, &[p, l, c]) => Ok(CartPoleBody {
                masspole: p,
                length: l,
                masscart: c,
            }),
            _ => {
                m.check(registry::CARTPOLE)?;
                Err(morph::Error::BadBody(format!(
                    "cartpole cannot build the body {m:?}"
                )))
            }
        }
    }

    /// The paper's body: pole mass and half-length, gym's cart ([`GYM_MASS_CART`]).
    pub fn paper(masspole: f64, length: f64) -> Self {
        CartPoleBody {
            masspole,
            length,
            masscart: GYM_MASS_CART,
        }
    }

    /// Check every parameter: [`morph::Error::BadParameter`] naming it.
    ///
    /// # Errors
    /// A non-finite value or one outside (0, 1000].
    pub fn check(&self) -> Result<(), morph::Error> {
        for (name, value) in [
            ("pole mass", self.masspole),
            ("pole half-length", self.length),
            ("cart mass", self.masscart),
        ] {
            if !(value.is_finite() && value > 0.0 && value <= 1e3) {
                return Err(morph::Error::BadParameter {
                    task: registry::CARTPOLE.name(),
                    name,
                    value,
                    reason: "must be a finite number in (0, 1000]".into(),
                });
            }
        }
        Ok(())
    }
}

/// CartPole physics for one body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartPoleModel {
    masspole: f64,
    length: f64,
    masscart: f64,
    /// gym's `total_mass = masspole + masscart`.
    total_mass: f64,
    /// gym's `polemass_length = masspole * length`.
    polemass_length: f64,
}

impl CartPoleModel {
    /// Pole mass `m[0]` (kg) and half-length `m[1]` (m) on gym's cart (1 kg).
    ///
    /// # Errors
    /// [`morph::Error::BadParameter`] for non-finite or non-positive values.
    pub fn new(m: Morphology, opts: &CartPoleOptions) -> Result<Self, Error> {
        Self::from_body(&CartPoleBody::of(m)?, opts)
    }

    /// Pole mass `m[0]` (kg) and half-length `m[1]` (m) on a cart of `masscart` kg.
    ///
    /// # Errors
    /// [`morph::Error::BadParameter`] naming the non-finite or non-positive value.
    pub fn with_cart_mass(
        m: Morphology,
        masscart: f64,
        opts: &CartPoleOptions,
    ) -> Result<Self, Error> {
        Self::from_body(
            &CartPoleBody {
                masscart,
                ..CartPoleBody::of(m)?
            },
            opts,
        )
    }

    /// The physics of `body`, with gym's derived constants (`total_mass`, `polemass_length`,
    /// computed once as gym's `__init__` does).
    ///
    /// # Errors
    /// [`morph::Error::BadParameter`] naming the non-finite or non-positive value.
    pub fn from_body(body: &CartPoleBody, _opts: &CartPoleOptions) -> Result<Self, Error> {
        body.check()?;
        let CartPoleBody {
            masspole,
            length,
            masscart,
        } = *body;
        Ok(CartPoleModel {
            masspole,
            length,
            masscart,
            total_mass: masspole + masscart,
            polemass_length: masspole * length,
        })
    }

    /// The body: pole mass and half-length (the paper's two parameters).
    pub fn morphology(&self) -> Morphology {
        Morphology::new(self.masspole, self.length)
    }

    /// The body with all three parameters.
    pub fn body(&self) -> CartPoleBody {
        CartPoleBody {
            masspole: self.masspole,
            length: self.length,
            masscart: self.masscart,
        }
    }

    /// A fresh environment.
    pub fn make_env(&self) -> CartPoleEnv {
        CartPoleEnv {
            model: *self,
            state: REFERENCE_START,
        }
    }
}

/// A CartPole episode in progress.
#[derive(Clone, Debug)]
pub struct CartPoleEnv {
    model: CartPoleModel,
    state: [f64; 4],
}

impl CartPoleEnv {
    /// The full-precision state `[x, ẋ, θ, θ̇]`.
    pub fn state(&self) -> [f64; 4] {
        self.state
    }

    fn write_obs(&self, obs: &mut [f64]) {
        for (o, s) in obs.iter_mut().zip(self.state) {
            *o = s as f32 as f64;
        }
    }
}

impl Env for CartPoleEnv {
    fn task(&self) -> registry::Task {
        registry::CARTPOLE
    }
    fn obs_dim(&self) -> usize {
        4
    }
    fn act_dim(&self) -> usize {
        1
    }

    fn pose_columns(&self) -> &'static [&'static str] {
        &["cart_x", "pole_angle"]
    }

    fn pose(&self, out: &mut [f64]) {
        out[0] = self.state[0];
        out[1] = self.state[2];
    }

    fn reset(&mut self, reset: Reset, obs: &mut [f64]) -> Result<(), Error> {
        check_len("cartpole", "observation", 4, obs.len())?;
        self.state = match reset {
            Reset::Reference => REFERENCE_START,
            Reset::Seeded(seed) => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                std::array::from_fn(|_| rng.gen_range(-0.05..0.05))
            }
        };
        self.write_obs(obs);
        Ok(())
    }

    fn start_draws(&self) -> Vec<crate::StartDraw> {
        vec![crate::StartDraw::Uniform {
            low: -0.05,
            high: 0.05,
            n: 4,
        }]
    }

    fn reset_from(&mut self, draws: &[f64], obs: &mut [f64]) -> Result<(), Error> {
        check_len("cartpole", "observation", 4, obs.len())?;
        crate::check_draws("cartpole", 4, draws)?;
        self.state.copy_from_slice(draws);
        self.write_obs(obs);
        Ok(())
    }

    fn reads_action_sign(&self) -> bool {
        // `step` pushes right when `action[0] > 0.0`, left otherwise.
        true
    }
    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step, Error> {
        check_len("cartpole", "action", 1, action.len())?;
        check_len("cartpole", "observation", 4, obs.len())?;
        let CartPoleModel {
            masspole,
            length,
            total_mass,
            polemass_length,
            ..
        } = self.model;
        let [x, x_dot, theta, theta_dot] = self.state;
        let force = if action[0] > 0.0 {
            FORCE_MAG
        } else {
            -FORCE_MAG
        };
        let (sintheta, costheta) = theta.sin_cos();
        // Operation order as in gym (`x**2` is one rounded square) so trajectories agree bit for bit.
        let temp = (force + polemass_length * (theta_dot * theta_dot) * sintheta) / total_mass;
        let thetaacc = (GRAVITY * sintheta - costheta * temp)
            / (length * (4.0 / 3.0 - masspole * (costheta * costheta) / total_mass));
        let xacc = temp - polemass_length * thetaacc * costheta / total_mass;
        self.state = [
            x + TAU * x_dot,
            x_dot + TAU * xacc,
            theta + TAU * theta_dot,
            theta_dot + TAU * thetaacc,
        ];
        let [x, _, theta, _] = self.state;
        let terminated = !(-X_THRESHOLD..=X_THRESHOLD).contains(&x)
            || !(-THETA_THRESHOLD..=THETA_THRESHOLD).contains(&theta);
        self.write_obs(obs);
        Ok(Step {
            reward: 1.0,
            terminated,
            unstable: !self.state.iter().all(|v| v.is_finite()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_impossible_poles() {
        for (p1, p2) in [
            (0.0, 0.5),
            (-0.1, 0.5),
            (0.1, f64::NAN),
            (0.1, f64::INFINITY),
        ] {
            let err = CartPoleModel::new(Morphology::new(p1, p2), &Default::default());
            assert!(err.is_err(), "({p1}, {p2}) accepted");
        }
    }

    #[test]
    fn cart_mass_enters_as_gyms_formula_says() {
        // From rest with the pole upright and a push of +10 N, gym's equations reduce to
        // ẍ = 4F/(4(m_c + m_p) − 3m_p) and θ̈ = −3F/(l(4(m_c + m_p) − 3m_p)).
        for (masscart, denominator) in [(2.0, 8.1), (1.0, 4.1)] {
            let m = Morphology::new(0.1, 0.5);
            let model = CartPoleModel::with_cart_mass(m, masscart, &Default::default()).unwrap();
            let mut env = model.make_env();
            env.state = [0.0; 4];
            let mut obs = [0.0; 4];
            env.step(&[1.0], &mut obs).unwrap();
            let [x, x_dot, theta, theta_dot] = env.state();
            let (xacc, thetaacc) = (40.0 / denominator, -30.0 / (0.5 * denominator));
            assert_eq!((x, theta), (0.0, 0.0));
            assert!((x_dot - TAU * xacc).abs() < 1e-14, "{masscart}: {x_dot}");
            assert!(
                (theta_dot - TAU * thetaacc).abs() < 1e-14,
                "{masscart}: {theta_dot}"
            );
        }
        // Gym's cart is the default.
        let m = Morphology::new(0.3, 0.9);
        let paper = CartPoleModel::new(m, &Default::default()).unwrap();
        assert_eq!(paper.body().masscart, GYM_MASS_CART);
        assert_eq!(
            CartPoleModel::with_cart_mass(m, 1.0, &Default::default()).unwrap(),
            paper
        );
    }

    #[test]
    fn reference_reset_is_the_seed_zero_state_as_f32() {
        let mut env = CartPoleModel::new(Morphology::new(0.1, 0.5), &Default::default())
            .unwrap()
            .make_env();
        let mut obs = [0.0; 4];
        env.reset(Reset::Reference, &mut obs).unwrap();
        assert_eq!(obs[0], REFERENCE_START[0] as f32 as f64);
        assert_eq!(env.state(), REFERENCE_START);
    }

    #[test]
    fn seeded_reset_is_reproducible_and_in_range() {
        let model = CartPoleModel::new(Morphology::new(0.1, 0.5), &Default::default()).unwrap();
        let (mut a, mut b) = (model.make_env(), model.make_env());
        let (mut oa, mut ob) = ([0.0; 4], [0.0; 4]);
        a.reset(Reset::Seeded(7), &mut oa).unwrap();
        b.reset(Reset::Seeded(7), &mut ob).unwrap();
        assert_eq!(oa, ob);
        assert!(oa.iter().all(|v| v.abs() < 0.05));
        b.reset(Reset::Seeded(8), &mut ob).unwrap();
        assert_ne!(oa, ob);
    }
}
