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

/// `Σ a_k b_k` summed from −0.0 in order of `k`: the order every forward pass keeps, so
/// that [`Batch::forward`] gives each state bit for bit what [`Mlp::forward`] gives it.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(-0.0, |acc, (x, y)| acc + x * y)
}

/// The forward passes of up to `width` states at once, each with its own weights: the states
/// of episodes that step in lockstep. Lanes are grouped in chunks of [`LANES`]; a chunk's
/// weights, observations and activations are blocks of [`LANES`] values (`[chunk][feature]
/// [lane]`), so a forward pass walks each chunk's weights in order, a sweep of multiply-adds
/// over the lanes that the compiler vectorises. Every lane's sums are taken in
/// [`Mlp::forward`]'s order and its result is bit-identical to it. Allocates only in
/// [`Batch::new`].
#[derive(Clone, Debug)]
pub struct Batch {
    mlp: Mlp,
    width: usize,
    live: usize,
    /// Per chunk, `n_params` blocks: `W0` as in the flat vector, then `W1` column by column
    /// (`W1[o][j]` at `j · outputs + o`), so each hidden unit's output weights are adjacent.
    weights: Vec<Block>,
    obs: Vec<Block>,
    out: Vec<Block>,
    /// `tanh` of `out`, computed by the first [`Batch::action`] after a change to `out`.
    actions: Vec<Block>,
    actions_current: bool,
}

/// One value of each of a chunk's [`LANES`] lanes.
type Block = [f64; LANES];

impl Batch {
    /// Room for `width` lanes (at least 1) of `mlp`.
    pub fn new(mlp: Mlp, width: usize) -> Self {
        let width = width.max(1);
        // Whole chunks: `forward` computes the padding lanes and ignores them.
        let chunks = width.div_ceil(LANES);
        let [ni, _, no] = mlp.layout;
        Batch {
            mlp,
            width,
            live: 0,
            weights: vec![[0.0; LANES]; mlp.n_params() * chunks],
            obs: vec![[0.0; LANES]; ni * chunks],
            out: vec![[0.0; LANES]; no * chunks],
            actions: vec![[0.0; LANES]; no * chunks],
            actions_current: false,
        }
    }

    /// The network.
    pub fn mlp(&self) -> &Mlp {
        &self.mlp
    }

    /// Lanes it has room for.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Whether it is what [`Batch::new`] makes of `mlp` and `width`.
    pub fn fits(&self, mlp: &Mlp, width: usize) -> bool {
        self.mlp == *mlp && self.width == width.max(1)
    }

    /// Lanes in use: `0..live()`.
    pub fn live(&self) -> usize {
        self.live
    }

    /// Add a lane with weights `params`; returns its index (`live() - 1`).
    ///
    /// # Errors
    /// [`ParamLength`] when `params` does not fit the network.
    ///
    /// # Panics
    /// When every lane is in use.
    #[inline]
    pub fn push(&mut self, params: &[f64]) -> Result<usize, ParamLength> {
        self.mlp.check(params)?;
        assert!(self.live < self.width, "every lane of the batch is in use");
        self.live += 1;
        self.write_weights(self.live - 1, params);
        Ok(self.live - 1)
    }

    /// Give lane `lane` the weights `params` in place of its own (a new episode where one
    /// ended: no lane moves, unlike [`Batch::swap_remove`] then [`Batch::push`]).
    ///
    /// # Errors
    /// [`ParamLength`] when `params` does not fit the network (the lane is left as it was).
    ///
    /// # Panics
    /// When `lane` is not in use.
    #[inline]
    pub fn set_weights(&mut self, lane: usize, params: &[f64]) -> Result<(), ParamLength> {
        self.mlp.check(params)?;
        assert!(lane < self.live, "lane {lane} is not in use");
        self.write_weights(lane, params);
        Ok(())
    }

    fn write_weights(&mut self, lane: usize, params: &[f64]) {
        let [ni, nh, no] = self.mlp.layout;
        let n0 = (ni + 1) * nh;
        let (c, l) = (lane / LANES, lane % LANES);
        let blocks = &mut self.weights[c * params.len()..(c + 1) * params.len()];
        let (w0, w1) = params.split_at(n0);
        let (b0, b1) = blocks.split_at_mut(n0);
        for (b, &w) in b0.iter_mut().zip(w0) {
            b[l] = w;
        }
        for (o, row) in w1.chunks_exact(nh + 1).enumerate() {
            for (j, &w) in row.iter().enumerate() {
                b1[j * no + o][l] = w;
            }
        }
    }

    /// Drop lane `lane`: the last lane, with its weights, observation and last action, moves
    /// into its place (its index becomes `lane`), as `Vec::swap_remove` does.
    ///
    /// # Panics
    /// When `lane` is not in use.
    #[inline]
    pub fn swap_remove(&mut self, lane: usize) {
        assert!(lane < self.live, "lane {lane} is not in use");
        let last = self.live - 1;
        if lane != last {
            let [ni, _, no] = self.mlp.layout;
            let (c, l) = (lane / LANES, lane % LANES);
            let (lc, ll) = (last / LANES, last % LANES);
            let np = self.mlp.n_params();
            for (buf, rows) in [
                (&mut self.weights, np),
                (&mut self.obs, ni),
                (&mut self.out, no),
            ] {
                for r in 0..rows {
                    buf[c * rows + r][l] = buf[lc * rows + r][ll];
                }
            }
            self.actions_current = false;
        }
        self.live -= 1;
    }

    /// Write lane `lane`'s observation.
    #[inline]
    pub fn set_obs(&mut self, lane: usize, obs: &[f64]) {
        let ni = self.mlp.layout[0];
        debug_assert!(lane < self.live && obs.len() == ni);
        let (c, l) = (lane / LANES, lane % LANES);
        for (b, &x) in self.obs[c * ni..(c + 1) * ni].iter_mut().zip(obs) {
            b[l] = x;
        }
    }

    /// Read lane `lane`'s action (of the last [`forward`](Self::forward)) into `act`: what
    /// [`Mlp::forward`] gives, bit for bit. The first call after a forward pass takes the
    /// output tanh of every live lane at once, four lanes at a time where the CPU allows (by
    /// glibc's own algorithm, so still bit for bit `f64::tanh`).
    #[inline]
    pub fn action(&mut self, lane: usize, act: &mut [f64]) {
        let no = self.mlp.layout[2];
        debug_assert!(lane < self.live && act.len() == no);
        if !self.actions_current {
            // The live lanes only: a lone lane (the simulated tasks' width) costs one tanh an
            // output, as in the one-state pass.
            let rows = self
                .actions
                .chunks_exact_mut(no)
                .zip(self.out.chunks_exact(no));
            for (c, (squashed, out)) in rows.enumerate().take(self.live.div_ceil(LANES)) {
                let lanes = (self.live - c * LANES).min(LANES);
                for (to, from) in squashed.iter_mut().zip(out) {
                    to[..lanes].copy_from_slice(&from[..lanes]);
                    crate::tanh::tanh_in_place(&mut to[..lanes]);
                }
            }
            self.actions_current = true;
        }
        let (c, l) = (lane / LANES, lane % LANES);
        for (a, b) in act.iter_mut().zip(&self.actions[c * no..(c + 1) * no]) {
            *a = b[l];
        }
    }

    /// Read lane `lane`'s action before its output tanh into `act`, for a reader that uses
    /// only whether each action is `> 0.0`: tanh keeps that exactly (`tanh(x) > 0` ⇔ `x > 0`,
    /// `tanh(±0) = ±0`, NaN stays NaN), and it is most of a small network's cost.
    #[inline]
    pub fn action_sign(&self, lane: usize, act: &mut [f64]) {
        let no = self.mlp.layout[2];
        debug_assert!(lane < self.live && act.len() == no);
        let (c, l) = (lane / LANES, lane % LANES);
        for (a, b) in act.iter_mut().zip(&self.out[c * no..(c + 1) * no]) {
            *a = b[l];
        }
    }

    /// The actions of every live lane from their observations.
    pub fn forward(&mut self) {
        self.actions_current = false;
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            #[allow(unsafe_code)]
            // SAFETY: the CPU has AVX2 (checked on the line above), the one requirement of a
            // `target_feature(enable = "avx2")` function. It runs the same code as the
            // fallback, compiled with wider vectors: IEEE products and sums are the same at
            // any width, and Rust never fuses `a * b + c`, so the results are bit-identical.
            unsafe {
                self.forward_avx2();
            }
            return;
        }
        self.forward_any();
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn forward_avx2(&mut self) {
        self.forward_any();
    }

    /// Both layers in one sweep per chunk of [`LANES`] lanes: each hidden unit, once computed,
    /// is added into every output's sum (the outputs' sums run over the hidden units in order,
    /// as [`dot`] does), so no hidden activation is stored and each weight is read once, in
    /// storage order. CartPole's four inputs and one output are compile-time lengths (`N`,
    /// `O`; 0: known only when running), so a chunk's observation and its output's sum stay
    /// in registers across the hidden units; the variant is a compile-time choice too.
    #[inline(always)]
    fn forward_any(&mut self) {
        let [ni, _, no] = self.mlp.layout;
        match (ni, no, self.mlp.variant) {
            (4, 1, NetworkVariant::Reference) => self.sweep::<4, 1, false>(),
            (4, 1, NetworkVariant::Paper) => self.sweep::<4, 1, true>(),
            (_, _, NetworkVariant::Reference) => self.sweep::<0, OUTPUTS, false>(),
            (_, _, NetworkVariant::Paper) => self.sweep::<0, OUTPUTS, true>(),
        }
    }

    /// One forward pass; `O` outputs summed at a time, every one of them when `N > 0`.
    #[inline(always)]
    fn sweep<const N: usize, const O: usize, const PAPER: bool>(&mut self) {
        let [ni, nh, no] = self.mlp.layout;
        debug_assert!(
            N == 0 || (N == ni && O == no),
            "sizes fixed at compile time differ"
        );
        let np = self.mlp.n_params();
        let bias_in = if PAPER { 1.0 } else { TANH_ONE };
        let chunks = self.live.div_ceil(LANES);
        let weights = self.weights.chunks_exact(np);
        let inputs = self.obs.chunks_exact(ni.max(1));
        let outputs = self.out.chunks_exact_mut(no);
        for ((w, obs), out) in weights.zip(inputs).zip(outputs).take(chunks) {
            let (w0, w1) = w.split_at((ni + 1) * nh);
            let (bias1, w1) = w1.split_at(no);
            // With N = ni the inputs are read once a chunk; with N = 0 once a hidden unit.
            let xs: [Block; N] = std::array::from_fn(|k| obs[k]);
            // The outputs' sums live in registers or on the stack, apart from every buffer,
            // `O` at a time (the hidden layer is computed again for each further group).
            for first in (0..no).step_by(O) {
                // With N > 0 every output in one group of exactly O: a length known to the
                // compiler, which then keeps the sums in registers.
                let group = if N > 0 { O } else { (no - first).min(O) };
                let mut sums = [[-0.0f64; LANES]; O];
                for (row, wo) in w0.chunks_exact(ni + 1).zip(w1.chunks_exact(no)) {
                    let (b, ws) = row.split_first().expect("a bias weight");
                    let mut acc = [-0.0f64; LANES];
                    if N == 0 {
                        for (wk, xk) in ws.iter().zip(obs) {
                            mul_add(&mut acc, wk, xk);
                        }
                    } else {
                        for (wk, xk) in ws.iter().zip(&xs) {
                            mul_add(&mut acc, wk, xk);
                        }
                    }
                    // `row[0] + Σ`, as the one-state pass.
                    acc = std::array::from_fn(|l| acc[l] + b[l]);
                    if PAPER {
                        crate::tanh::tanh_in_place(&mut acc);
                    }
                    for (sum, w) in sums.iter_mut().zip(&wo[first..first + group]) {
                        mul_add(sum, w, &acc);
                    }
                }
                let ends = out[first..first + group].iter_mut().zip(&bias1[first..]);
                for ((o, b), sum) in ends.zip(&sums) {
                    // The output's tanh waits for `action`: a reader of signs skips it.
                    *o = std::array::from_fn(|l| b[l] * bias_in + sum[l]);
                }
            }
        }
    }
}

/// Outputs summed in one sweep of the hidden layer (every task's network has at most 8).
const OUTPUTS: usize = 8;

/// `sum += w · x`, lane by lane (a product, then a sum: never fused).
#[inline(always)]
fn mul_add(sum: &mut Block, w: &Block, x: &Block) {
    *sum = std::array::from_fn(|l| sum[l] + w[l] * x[l]);
}

/// Lanes computed together: a multiple of every vector width (2 for SSE2, 4 for AVX2).
const LANES: usize = 8;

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

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn a_batch_computes_each_lane_bit_for_bit_as_one_state_at_a_time() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for variant in [NetworkVariant::Reference, NetworkVariant::Paper] {
            for layout in [[4, 20, 1], [24, 20, 4], [27, 20, 8], [1, 1, 1], [3, 5, 11]] {
                let mlp = Mlp::new(layout, variant);
                let [ni, nh, no] = layout;
                let mut batch = Batch::new(mlp, 7);
                let mut lanes: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
                // Fill, drop lanes from the middle and the end, refill: every live lane
                // keeps its own weights and observation.
                for round in 0..6 {
                    while batch.live() < batch.width() {
                        let p = mlp.random_params(rng.gen(), 2.0);
                        let lane = batch.push(&p).unwrap();
                        assert_eq!(lane, lanes.len());
                        lanes.push((p, vec![0.0; ni]));
                    }
                    for (lane, (_, obs)) in lanes.iter_mut().enumerate() {
                        for x in obs.iter_mut() {
                            // Signed zeros and large values too.
                            *x = match rng.gen_range(0..8) {
                                0 => -0.0,
                                1 => 1e6,
                                _ => rng.gen_range(-3.0..3.0),
                            };
                        }
                        batch.set_obs(lane, obs);
                    }
                    batch.forward();
                    let (mut h, mut want, mut got) = (vec![0.0; nh], vec![0.0; no], vec![0.0; no]);
                    let mut actions = Vec::new();
                    for (lane, (p, obs)) in lanes.iter().enumerate() {
                        mlp.forward(p, obs, &mut h, &mut want);
                        batch.action(lane, &mut got);
                        assert_eq!(bits(&got), bits(&want), "{variant} {layout:?} lane {lane}");
                        actions.push(got.clone());
                        batch.action_sign(lane, &mut got);
                        let signs = |v: &[f64]| v.iter().map(|&x| x > 0.0).collect::<Vec<_>>();
                        assert_eq!(
                            signs(&got),
                            signs(&want),
                            "{variant} {layout:?} lane {lane}"
                        );
                    }
                    // A lane given new weights in place (a new episode where one ended).
                    let lane = rng.gen_range(0..batch.live());
                    let p = mlp.random_params(rng.gen(), 2.0);
                    batch.set_weights(lane, &p).unwrap();
                    lanes[lane].0 = p;
                    assert!(batch.set_weights(lane, &[0.0]).is_err());
                    for _ in 0..=(round % 3) {
                        let lane = rng.gen_range(0..batch.live());
                        batch.swap_remove(lane);
                        lanes.swap_remove(lane);
                        actions.swap_remove(lane);
                    }
                    // Until the next forward pass each lane keeps its action, the moved lane too.
                    for (lane, want) in actions.iter().enumerate() {
                        batch.action(lane, &mut got);
                        assert_eq!(
                            bits(&got),
                            bits(want),
                            "{variant} {layout:?} lane {lane} after a drop"
                        );
                    }
                }
                assert!(batch.push(&[0.0]).is_err());
            }
        }
    }

    #[test]
    fn a_batch_fits_the_network_and_width_it_was_made_for() {
        let mlp = Mlp::new([4, 20, 1], NetworkVariant::Reference);
        let batch = Batch::new(mlp, 0);
        assert!(
            batch.fits(&mlp, 0) && batch.fits(&mlp, 1),
            "width 0 is made width 1"
        );
        assert!(!batch.fits(&mlp, 2));
        assert!(!batch.fits(&Mlp::new([4, 20, 1], NetworkVariant::Paper), 1));
    }

    #[test]
    fn tanh_keeps_what_a_sign_reader_sees() {
        let tiny = f64::from_bits(1);
        for x in [
            0.0, -0.0, tiny, -tiny, 1e-300, -1e-300, 2e-17, 0.3, -0.3, 30.0, -30.0,
        ] {
            assert_eq!(x.tanh() > 0.0, x > 0.0, "{x:e}");
            assert_eq!(
                x.tanh().to_bits() == x.to_bits(),
                x == 0.0 || x.abs() < 1e-16,
                "{x:e}"
            );
        }
        // NaN stays NaN: `> 0.0` is false for it, as for NaN itself.
        assert!(f64::NAN.tanh().is_nan());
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
