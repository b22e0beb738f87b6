//! The controller: a fully connected in → hidden → out network over a flat parameter vector.
//!
//! Layout of the reference code (`nn.py`): `W0` is `hidden × (inputs+1)` row-major with the bias
//! weight in column 0, followed by `W1`, `outputs × (hidden+1)`, bias weight in column 0.

use serde::{Deserialize, Serialize};

/// A parameter vector that does not fit the network.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "the controller has {got} parameters but a {layout:?} network needs {expected}: is it \
     from another task?"
)]
pub struct ParamLength {
    /// `[inputs, hidden, outputs]`.
    pub layout: [usize; 3],
    /// Parameters the network needs.
    pub expected: usize,
    /// Parameters given.
    pub got: usize,
}

/// Which forward pass the network computes (see `docs/fidelity.md`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum NetworkVariant {
    /// The authors' code: linear hidden layer, hidden bias input `tanh(1)`, tanh output:
    /// `out = tanh(W1 · [tanh(1), W0 · [1, obs]])`.
    #[default]
    Reference,
    /// The paper's text: tanh on every neuron, bias inputs 1:
    /// `out = tanh(W1 · [1, tanh(W0 · [1, obs])])`.
    Paper,
}

impl NetworkVariant {
    /// Name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            NetworkVariant::Reference => "reference",
            NetworkVariant::Paper => "paper",
        }
    }
}

impl std::fmt::Display for NetworkVariant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for NetworkVariant {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "reference" | "code" => Ok(NetworkVariant::Reference),
            "paper" => Ok(NetworkVariant::Paper),
            _ => Err(format!(
                "unknown network `{s}`: expected `reference` or `paper`"
            )),
        }
    }
}

/// A network shape and variant; the weights live in a separate flat slice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Mlp {
    /// `[inputs, hidden, outputs]`.
    pub layout: [usize; 3],
    /// Forward-pass variant.
    pub variant: NetworkVariant,
}

/// `tanh(1)`, the hidden layer's bias input in the reference code.
const TANH_ONE: f64 = 0.761_594_155_955_764_9;

impl Mlp {
    /// A network of the given layout.
    pub fn new(layout: [usize; 3], variant: NetworkVariant) -> Self {
        Mlp { layout, variant }
    }

    /// Number of parameters: `(in+1)·hid + (hid+1)·out` (121 for the paper's CartPole; every task's in `registry::TaskInfo::n_params`).
    pub fn n_params(&self) -> usize {
        registry::n_params(self.layout)
    }

    /// Weights drawn uniformly from `[-half_range, half_range)` with a ChaCha8 generator seeded
    /// with `seed`: a random controller that makes bodies move (benches, tests, pictures).
    pub fn random_params(&self, seed: u64, half_range: f64) -> Vec<f64> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..self.n_params())
            .map(|_| rng.gen_range(-half_range..half_range))
            .collect()
    }

    /// Check that `params` fits this network.
    ///
    /// # Errors
    /// [`ParamLength`] when it does not.
    pub fn check(&self, params: &[f64]) -> Result<(), ParamLength> {
        if params.len() == self.n_params() {
            Ok(())
        } else {
            Err(ParamLength {
                layout: self.layout,
                expected: self.n_params(),
                got: params.len(),
            })
        }
    }

    /// Compute the action for `obs` into `out`, using `hidden` as scratch. Allocates nothing.
    ///
    /// # Panics
    /// When a slice length does not match the layout (callers check once with [`Mlp::check`]).
    pub fn forward(&self, params: &[f64], obs: &[f64], hidden: &mut [f64], out: &mut [f64]) {
        let [ni, nh, no] = self.layout;
        assert!(params.len() == self.n_params() && obs.len() == ni);
        assert!(hidden.len() == nh && out.len() == no);
        let (w0, w1) = params.split_at((ni + 1) * nh);
        for (h, row) in hidden.iter_mut().zip(w0.chunks_exact(ni + 1)) {
            let pre = row[0] + dot(&row[1..], obs);
            *h = match self.variant {
                NetworkVariant::Reference => pre,
                NetworkVariant::Paper => pre.tanh(),
            };
        }
        let bias_in = match self.variant {
            NetworkVariant::Reference => TANH_ONE,
            NetworkVariant::Paper => 1.0,
        };
        for (o, row) in out.iter_mut().zip(w1.chunks_exact(nh + 1)) {
            *o = (row[0] * bias_in + dot(&row[1..], hidden)).tanh();
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_counts_match_the_paper() {
        let count =
            |t: registry::Task| Mlp::new(t.info().network, NetworkVariant::Reference).n_params();
        // The count is the registry's formula, whose numbers `registry`'s `the_paper_facts`
        // pins for every task; here the formula itself: the paper's 4-20-1 CartPole and
        // 24-20-4 Biped have 121 and 584 weights.
        assert_eq!(
            Mlp::new([4, 20, 1], NetworkVariant::Reference).n_params(),
            121
        );
        assert_eq!(
            Mlp::new([24, 20, 4], NetworkVariant::Reference).n_params(),
            584
        );
        // The count is the forward pass's: it reads exactly that many weights.
        for t in registry::Task::all() {
            let mlp = Mlp::new(t.info().network, NetworkVariant::Reference);
            let [i, h, o] = mlp.layout;
            let params: Vec<f64> = (0..count(t)).map(|k| k as f64 * 1e-3).collect();
            let (mut hidden, mut out) = (vec![0.0; h], vec![0.0; o]);
            mlp.forward(&params, &vec![0.5; i], &mut hidden, &mut out);
            assert!(out.iter().all(|v| v.is_finite()), "{t}");
            assert!(mlp.check(&params[1..]).is_err(), "{t}");
        }
    }

    #[test]
    fn forward_matches_hand_computation() {
        // 2 inputs, 2 hidden, 1 output.
        let mlp = Mlp::new([2, 2, 1], NetworkVariant::Reference);
        #[rustfmt::skip]
        let p = [
            0.1, 0.2, -0.3, // hidden 0: bias, w_obs0, w_obs1
            -0.4, 0.5, 0.6, // hidden 1
            0.7, -0.8, 0.9, // output: bias, w_h0, w_h1
        ];
        let obs = [1.5, -2.0];
        let (mut h, mut o) = ([0.0; 2], [0.0; 1]);
        mlp.forward(&p, &obs, &mut h, &mut o);
        let h0 = 0.1 + 0.2 * 1.5 + 0.3 * 2.0;
        let h1 = -0.4 + 0.5 * 1.5 - 0.6 * 2.0;
        let want = (0.7 * 1f64.tanh() - 0.8 * h0 + 0.9 * h1).tanh();
        assert!((o[0] - want).abs() < 1e-15);

        let paper = Mlp::new([2, 2, 1], NetworkVariant::Paper);
        paper.forward(&p, &obs, &mut h, &mut o);
        let want = (0.7 - 0.8 * h0.tanh() + 0.9 * h1.tanh()).tanh();
        assert!((o[0] - want).abs() < 1e-15);
        assert!((TANH_ONE - 1f64.tanh()).abs() < 1e-16);
    }

    #[test]
    fn wrong_length_is_an_error() {
        let mlp = Mlp::new([4, 20, 1], NetworkVariant::Reference);
        assert!(mlp.check(&vec![0.0; 121]).is_ok());
        assert!(matches!(
            mlp.check(&vec![0.0; 120]),
            Err(ParamLength {
                expected: 121,
                got: 120,
                ..
            })
        ));
    }
}
