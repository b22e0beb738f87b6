//! Matrix exponentials for the xNES update.
//!
//! xNES multiplies its d×d transform `A` by `expm(½·η_A·G_M)`, where
//! `G_M = Σ_k u_k z_k z_kᵀ` has rank at most λ (the population size). Writing the exponent
//! as a product `B·C` of a d×λ and a λ×d matrix gives the exact identity
//!
//! ```text
//! exp(B·C) = I + B · φ(C·B) · C,      φ(X) = (e^X − I)·X⁻¹ = Σ_{k≥0} X^k / (k+1)!
//! ```
//!
//! (expand both sides as power series), so only the small λ×λ core `C·B` needs a matrix
//! function. [`phi`] computes φ accurately with scaling and squaring on the block matrix
//! `[[X, I], [0, 0]]`, whose exponential is `[[e^X, φ(X)], [0, I]]`; [`PhiWork`] is the
//! allocation-free variant the optimiser uses every generation.
//!
//! [`expm`] is a plain dense O(n³) exponential (scaling and squaring with a Taylor series).
//! The optimiser never calls it: it exists as an independent reference for tests.

use nalgebra::DMatrix;

/// Truncation tolerance for the Taylor series, relative to the size of the result.
const TAYLOR_TOL: f64 = 1e-18;

/// Upper limit on the number of Taylor terms (never reached for norms ≤ ½).
const MAX_TERMS: usize = 60;

/// After scaling, the 1-norm of the argument is at most this.
const SCALED_NORM: f64 = 0.5;

/// The induced 1-norm (largest absolute column sum).
fn norm1(m: &DMatrix<f64>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The number of halvings `s` such that `norm / 2^s <= SCALED_NORM`.
fn scaling_exponent(norm: f64) -> i32 {
    if norm.is_nan() || norm <= SCALED_NORM {
        // NaN: no scaling, and the NaN propagates to the result.
        return 0;
    }
    let mut s = 0;
    let mut n = norm;
    while n > SCALED_NORM && s < 1100 {
        n *= 0.5;
        s += 1;
    }
    s
}

/// The smallest `K` such that the tail of `Σ_{k>K} θ^k/(k+1)!` is below [`TAYLOR_TOL`]
/// (for `θ ≤ 1/2` the tail is at most twice its first term `θ^{K+1}/(K+2)!`).
fn taylor_terms(theta: f64) -> usize {
    let mut term = 1.0; // θ^k/(k+1)! at k = 0
    let mut k = 0usize;
    while k < MAX_TERMS {
        let next = term * theta / (k + 2) as f64;
        if 2.0 * next <= TAYLOR_TOL {
            return k;
        }
        term = next;
        k += 1;
    }
    k
}

/// Reusable buffers for [`PhiWork::compute`], so that repeated calls at the same size do not
/// allocate.
#[derive(Clone, Debug, Default)]
pub struct PhiWork {
    y: DMatrix<f64>,
    e: DMatrix<f64>,
    f: DMatrix<f64>,
    t: DMatrix<f64>,
}

impl PhiWork {
    /// Empty buffers; they are sized on first use.
    pub fn new() -> Self {
        Self::default()
    }

    fn ensure(&mut self, n: usize) {
        for m in [&mut self.y, &mut self.e, &mut self.f, &mut self.t] {
            if m.shape() != (n, n) {
                *m = DMatrix::zeros(n, n);
            }
        }
    }

    /// Computes φ(X) = Σ_{k≥0} X^k/(k+1)! for a square `x` and returns a reference to it
    /// (valid until the next call).
    ///
    /// Method: choose `s` with ‖X/2^s‖₁ ≤ ½, evaluate `Φ = φ(Y)` for `Y = X/2^s` by Horner's
    /// rule on the Taylor series (truncated below 1e-18 relative), set `E = I + YΦ = e^Y` and
    /// `F = Φ/2^s`, then square the block matrix `[[E, F], [0, I]]` `s` times
    /// (`F ← (E + I)F`, `E ← E²`), which leaves `F = φ(X)`.
    ///
    /// # Panics
    /// If `x` is not square.
    pub fn compute(&mut self, x: &DMatrix<f64>) -> &DMatrix<f64> {
        assert!(x.is_square(), "phi: the argument must be square");
        let n = x.nrows();
        self.ensure(n);
        let s = scaling_exponent(norm1(x));
        let scale = 0.5f64.powi(s);
        self.y.copy_from(x);
        self.y *= scale;
        let k_max = taylor_terms(norm1(&self.y));

        // Horner: P_K = I/(K+1)!, P_k = I/(k+1)! + Y P_{k+1}, Φ = P_0.
        let mut inv_fact = [1.0; MAX_TERMS + 2]; // inv_fact[j] = 1/j!
        for j in 1..k_max + 2 {
            inv_fact[j] = inv_fact[j - 1] / j as f64;
        }
        self.f.fill(0.0);
        self.f.fill_diagonal(inv_fact[k_max + 1]);
        for k in (0..k_max).rev() {
            // t = Y·f + I/(k+1)!
            self.t.fill(0.0);
            self.t.fill_diagonal(inv_fact[k + 1]);
            self.t.gemm(1.0, &self.y, &self.f, 1.0);
            std::mem::swap(&mut self.t, &mut self.f);
        }
        if s == 0 {
            return &self.f;
        }
        // E = I + Y Φ.
        self.e.fill(0.0);
        self.e.fill_diagonal(1.0);
        self.e.gemm(1.0, &self.y, &self.f, 1.0);
        self.f *= scale;
        for _ in 0..s {
            // F ← E F + F.
            self.t.copy_from(&self.f);
            self.t.gemm(1.0, &self.e, &self.f, 1.0);
            std::mem::swap(&mut self.t, &mut self.f);
            // E ← E E (y is free after the series, so use it as the output buffer).
            self.y.gemm(1.0, &self.e, &self.e, 0.0);
            std::mem::swap(&mut self.y, &mut self.e);
        }
        &self.f
    }
}

/// φ(X) = (e^X − I)·X⁻¹ = Σ_{k≥0} X^k/(k+1)! (well defined for singular `X`), accurate to
/// about 1e-14 relative. Allocates; see [`PhiWork`] for the reusable form.
///
/// # Panics
/// If `x` is not square.
pub fn phi(x: &DMatrix<f64>) -> DMatrix<f64> {
    PhiWork::new().compute(x).clone()
}

/// `exp(B·C)` for a thin `b` (n×r) and a wide `c` (r×n), computed as `I + B φ(C B) C` in
/// O(r n² + r³) instead of O(n³). Allocates an n×n result.
///
/// # Panics
/// If the shapes do not match (`b` n×r and `c` r×n).
pub fn expm_low_rank(b: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, r) = b.shape();
    assert_eq!(
        c.shape(),
        (r, n),
        "expm_low_rank: shapes must be n×r and r×n"
    );
    let core = c * b;
    let bp = b * phi(&core);
    let mut out = DMatrix::identity(n, n);
    out.gemm(1.0, &bp, c, 1.0);
    out
}

/// Dense matrix exponential by scaling and squaring with a Taylor series (O(n³) per product).
///
/// A reference implementation for tests, deliberately independent of [`phi`]: the series
/// `Σ Y^k/k!` is summed term by term for `Y = M/2^s` with ‖Y‖₁ ≤ ½, then squared `s` times.
/// Accurate to about 1e-14 relative for moderate norms. xNES never calls it.
///
/// # Panics
/// If `m` is not square.
pub fn expm(m: &DMatrix<f64>) -> DMatrix<f64> {
    assert!(m.is_square(), "expm: the argument must be square");
    let n = m.nrows();
    let s = scaling_exponent(norm1(m));
    let y = m * 0.5f64.powi(s);
    let mut sum = DMatrix::identity(n, n);
    let mut term = DMatrix::identity(n, n);
    for k in 1..80 {
        term = (&term * &y) / k as f64;
        sum += &term;
        if norm1(&term) <= 1e-18 * norm1(&sum) {
            break;
        }
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::StandardNormal;

    fn random(rows: usize, cols: usize, scale: f64, rng: &mut ChaCha8Rng) -> DMatrix<f64> {
        DMatrix::from_fn(rows, cols, |_, _| {
            scale * rng.sample::<f64, _>(StandardNormal)
        })
    }

    fn rel_err(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        (a - b).amax() / b.amax().max(1e-300)
    }

    #[test]
    fn phi_of_diagonal_matches_scalar_formula() {
        let xs = [
            0.0, 1e-12, -3e-9, 1e-4, 0.3, -0.7, 1.0, 2.5, -6.0, 17.0, -40.0, 60.0,
        ];
        let x = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&xs));
        let p = phi(&x);
        for (i, &v) in xs.iter().enumerate() {
            let expected = if v == 0.0 { 1.0 } else { v.exp_m1() / v };
            let got = p[(i, i)];
            assert!(
                ((got - expected) / expected).abs() < 1e-13,
                "phi({v}) = {got}, expected {expected}"
            );
        }
        // Off-diagonal entries stay exactly zero.
        assert_eq!(p.iter().filter(|v| **v != 0.0).count(), xs.len());
    }

    #[test]
    fn expm_of_rotation_generator() {
        // exp([[0, -t], [t, 0]]) = [[cos t, -sin t], [sin t, cos t]].
        for t in [0.1, 1.0, 3.0, 10.0] {
            let m = DMatrix::from_row_slice(2, 2, &[0.0, -t, t, 0.0]);
            let e = expm(&m);
            let want = DMatrix::from_row_slice(2, 2, &[t.cos(), -t.sin(), t.sin(), t.cos()]);
            assert!((e - want).amax() < 1e-13, "t = {t}");
        }
    }

    #[test]
    fn exp_of_x_from_phi_matches_dense() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for scale in [0.01, 0.3, 1.5, 4.0] {
            let x = random(9, 9, scale, &mut rng);
            let e = DMatrix::identity(9, 9) + &x * phi(&x);
            assert!(rel_err(&e, &expm(&x)) < 1e-12, "scale {scale}");
        }
    }

    #[test]
    fn low_rank_matches_dense() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for (n, r, scale) in [
            (30, 10, 0.05),
            (30, 10, 0.4),
            (121, 18, 0.02),
            (40, 40, 0.1),
        ] {
            let b = random(n, r, scale, &mut rng);
            let c = random(r, n, scale, &mut rng);
            let fast = expm_low_rank(&b, &c);
            let dense = expm(&(&b * &c));
            let err = rel_err(&fast, &dense);
            assert!(err < 1e-12, "n={n} r={r} scale={scale}: {err}");
        }
    }

    #[test]
    fn phi_work_reuse_is_deterministic() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let a = random(6, 6, 2.0, &mut rng);
        let b = random(6, 6, 0.01, &mut rng);
        let mut w = PhiWork::new();
        let pa = w.compute(&a).clone();
        let pb = w.compute(&b).clone();
        assert_eq!(pa, phi(&a));
        assert_eq!(pb, phi(&b));
    }
}
