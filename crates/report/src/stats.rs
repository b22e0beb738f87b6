//! Layer 0 (base): nonparametric statistics for comparing independent runs.
//!
//! - [`mann_whitney_u`]: two-sided Mann–Whitney U test with the defaults of
//!   `scipy.stats.mannwhitneyu(x, y, alternative='two-sided')` (`method='auto'`,
//!   `use_continuity=True`).
//! - [`holm`]: Holm step-down adjustment, as `statsmodels`' `multipletests(method='holm')`.
//! - [`a12`]: the Vargha–Delaney effect size Â12 = P(X > Y) + ½·P(X = Y).
//! - [`percentile`], [`median`], [`iqr`]: numpy's default (linear interpolation) percentiles.
//! - [`mean`], [`std_sample`]: arithmetic mean and sample standard deviation (n − 1).
//! - [`bootstrap_mean`], [`bootstrap_relative_increase`]: percentile-bootstrap 95 % intervals
//!   with [`BOOTSTRAP_RESAMPLES`] resamples drawn from a [`SplitMix64`] seeded with
//!   [`BOOTSTRAP_SEED`] for every interval, so the report is a deterministic function of its
//!   runs.
//!
//! All functions ignore nothing: the caller passes finite values (NaN makes the result
//! meaningless; [`mann_whitney_u`] returns `None` for it).

/// The result of a two-sided Mann–Whitney U test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MannWhitney {
    /// U₁, the statistic of the first sample: the number of pairs (x, y) with x > y plus half
    /// the number of ties (scipy's `statistic`).
    pub u: f64,
    /// Two-sided p-value, clipped to [0, 1].
    pub p: f64,
    /// Which way p was computed.
    pub method: MwuMethod,
}

/// How [`mann_whitney_u`] computed its p-value (scipy's `method='auto'` choice).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MwuMethod {
    /// The exact null distribution of U: used when a sample has at most 8 values and the pooled
    /// data has no ties.
    Exact,
    /// The normal approximation with tie correction and continuity correction.
    Asymptotic,
}

/// Two-sided Mann–Whitney U test of `x` against `y`.
///
/// Matches `scipy.stats.mannwhitneyu(x, y, alternative='two-sided')`: the exact distribution
/// when `min(n₁, n₂) ≤ 8` and there are no ties, otherwise the normal approximation
/// `z = (max(U₁, U₂) − n₁n₂/2 − 0.5) / σ` with the tie-corrected
/// `σ² = n₁n₂/12 · ((n + 1) − Σ(t³ − t) / (n(n − 1)))`; `p = 2·P(Z ≥ z)` (or `2·P(U ≥ max)`)
/// clipped to 1. All-equal samples (σ = 0) give p = 1.
///
/// Returns `None` when a sample is empty or holds a NaN.
pub fn mann_whitney_u(x: &[f64], y: &[f64]) -> Option<MannWhitney> {
    let (n1, n2) = (x.len(), y.len());
    if n1 == 0 || n2 == 0 || x.iter().chain(y).any(|v| v.is_nan()) {
        return None;
    }
    let mut pooled: Vec<(f64, bool)> = x
        .iter()
        .map(|&v| (v, true))
        .chain(y.iter().map(|&v| (v, false)))
        .collect();
    pooled.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Midranks and tie group sizes.
    let n = pooled.len();
    let mut rank_sum_x = 0.0;
    let mut tie_term = 0.0;
    let mut ties = false;
    let mut k = 0;
    while k < n {
        let mut e = k + 1;
        while e < n && pooled[e].0 == pooled[k].0 {
            e += 1;
        }
        let t = (e - k) as f64;
        if e - k > 1 {
            ties = true;
            tie_term += t * t * t - t;
        }
        let midrank = (k + 1 + e) as f64 / 2.0; // mean of ranks k+1 ..= e
        rank_sum_x += midrank * pooled[k..e].iter().filter(|p| p.1).count() as f64;
        k = e;
    }
    let (n1f, n2f) = (n1 as f64, n2 as f64);
    let u1 = rank_sum_x - n1f * (n1f + 1.0) / 2.0;
    let u2 = n1f * n2f - u1;
    let u = u1.max(u2);
    let exact = n1.min(n2) <= 8 && !ties;
    let p = if exact {
        2.0 * exact_sf(u.round() as usize, n1.min(n2), n1.max(n2))
    } else {
        let nf = n as f64;
        let mu = n1f * n2f / 2.0;
        let var = n1f * n2f / 12.0 * ((nf + 1.0) - tie_term / (nf * (nf - 1.0)));
        if var <= 0.0 {
            1.0
        } else {
            2.0 * normal_sf((u - mu - 0.5) / var.sqrt())
        }
    };
    Some(MannWhitney {
        u: u1,
        p: p.clamp(0.0, 1.0),
        method: if exact {
            MwuMethod::Exact
        } else {
            MwuMethod::Asymptotic
        },
    })
}

/// P(U ≥ k) under the null for samples of sizes m ≤ n without ties.
///
/// The counts of U = 0..=mn are the coefficients of the Gaussian binomial
/// [m+n choose m]_q = Π_{i=1..m} (1 − q^{n+i}) / (1 − q^i), built with exact integers.
fn exact_sf(k: usize, m: usize, n: usize) -> f64 {
    let len = m * n + 1;
    let mut c = vec![0i128; len];
    c[0] = 1;
    for i in 1..=m {
        // multiply by (1 − q^{n+i}), keeping terms up to degree mn
        let a = n + i;
        for d in (a..len).rev() {
            c[d] -= c[d - a];
        }
        // divide by (1 − q^i): c'[d] = c[d] + c'[d − i]
        for d in i..len {
            c[d] += c[d - i];
        }
    }
    let total: f64 = c.iter().map(|&v| v as f64).sum();
    let upper: f64 = c.iter().skip(k.min(len)).map(|&v| v as f64).sum();
    upper / total
}

/// Upper tail P(Z ≥ z) of the standard normal distribution (relative error ~1e-15).
pub fn normal_sf(z: f64) -> f64 {
    if z.is_nan() {
        return f64::NAN;
    }
    let x = z / std::f64::consts::SQRT_2;
    if x >= 0.0 {
        0.5 * erfc_pos(x)
    } else {
        1.0 - 0.5 * erfc_pos(-x)
    }
}

/// erfc(x) for x ≥ 0: the positive-term series of erf below 2.5, a continued fraction above.
fn erfc_pos(x: f64) -> f64 {
    use std::f64::consts::PI;
    if x.is_infinite() {
        return 0.0;
    }
    if x < 2.5 {
        // erf(x) = 2/√π · e^{−x²} · Σ 2ⁿ x^{2n+1} / (1·3·…·(2n+1))
        let x2 = x * x;
        let mut term = x;
        let mut sum = x;
        let mut k = 0.0;
        while term > sum * 1e-17 {
            k += 1.0;
            term *= 2.0 * x2 / (2.0 * k + 1.0);
            sum += term;
        }
        1.0 - 2.0 / PI.sqrt() * (-x2).exp() * sum
    } else {
        // erfc(x) = e^{−x²}/√π · 1/(x + (1/2)/(x + 1/(x + (3/2)/(x + 2/(x + …)))))
        // evaluated with the modified Lentz method.
        let tiny = 1e-300;
        let mut f = x;
        let mut c = x;
        let mut d = 0.0;
        for n in 1..500 {
            let a = n as f64 / 2.0;
            d = x + a * d;
            d = if d.abs() < tiny { tiny } else { d };
            c = x + a / c;
            c = if c.abs() < tiny { tiny } else { c };
            d = 1.0 / d;
            let delta = c * d;
            f *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (-x * x).exp() / PI.sqrt() / f
    }
}

/// Holm step-down adjusted p-values, in the order of `p`.
///
/// Sort ascending, multiply the i-th smallest (0-based) by m − i, take the running maximum and
/// clip to 1 — statsmodels' `multipletests(p, method='holm')[1]`.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let mut out = vec![0.0; m];
    let mut running = 0.0f64;
    for (rank, &idx) in order.iter().enumerate() {
        running = running.max((m - rank) as f64 * p[idx]);
        out[idx] = running.min(1.0);
    }
    out
}

/// Vargha–Delaney Â12 of `x` over `y`: P(X > Y) + ½·P(X = Y) over all pairs.
///
/// 0.5 means no effect; above 0.5 the values of `x` tend to be larger. `None` when a sample is
/// empty.
pub fn a12(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.is_empty() || y.is_empty() {
        return None;
    }
    let mut wins = 0.0;
    for &a in x {
        for &b in y {
            if a > b {
                wins += 1.0;
            } else if a == b {
                wins += 0.5;
            }
        }
    }
    Some(wins / (x.len() * y.len()) as f64)
}

/// The `q`-th percentile (0..=100) with numpy's default linear interpolation:
/// position h = (n − 1)·q/100 between the sorted values. `None` for an empty sample.
pub fn percentile(x: &[f64], q: f64) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    let mut s = x.to_vec();
    s.sort_by(f64::total_cmp);
    Some(percentile_sorted(&s, q))
}

fn percentile_sorted(s: &[f64], q: f64) -> f64 {
    let h = (s.len() - 1) as f64 * (q / 100.0).clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(s.len() - 1);
    let t = h - lo as f64;
    let (a, b) = (s[lo], s[hi]);
    if t == 0.0 {
        a
    } else if t < 0.5 {
        a + t * (b - a)
    } else {
        b - (1.0 - t) * (b - a)
    }
}

/// The median (50th percentile). `None` for an empty sample.
pub fn median(x: &[f64]) -> Option<f64> {
    percentile(x, 50.0)
}

/// First quartile, median and third quartile (numpy's linear percentiles). `None` when empty.
pub fn quartiles(x: &[f64]) -> Option<[f64; 3]> {
    if x.is_empty() {
        return None;
    }
    let mut s = x.to_vec();
    s.sort_by(f64::total_cmp);
    Some([
        percentile_sorted(&s, 25.0),
        percentile_sorted(&s, 50.0),
        percentile_sorted(&s, 75.0),
    ])
}

/// Interquartile range q75 − q25. `None` for an empty sample.
pub fn iqr(x: &[f64]) -> Option<f64> {
    quartiles(x).map(|q| q[2] - q[0])
}

/// Arithmetic mean. `None` for an empty sample.
pub fn mean(x: &[f64]) -> Option<f64> {
    if x.is_empty() {
        None
    } else {
        Some(x.iter().sum::<f64>() / x.len() as f64)
    }
}

/// Sample standard deviation (divisor n − 1); 0 for a single value, `None` when empty.
pub fn std_sample(x: &[f64]) -> Option<f64> {
    let m = mean(x)?;
    if x.len() < 2 {
        return Some(0.0);
    }
    let ss: f64 = x.iter().map(|v| (v - m) * (v - m)).sum();
    Some((ss / (x.len() - 1) as f64).sqrt())
}

/// Resamples of every bootstrap interval.
pub const BOOTSTRAP_RESAMPLES: usize = 10_000;

/// Seed of every bootstrap interval (each interval starts a fresh generator from it, so an
/// interval depends on its sample alone).
pub const BOOTSTRAP_SEED: u64 = 20_240_714;

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny generator whose stream is easy to reproduce
/// in any language, so the bootstrap can be checked against numpy draw for draw
/// (`tests/fixtures/gen_bootstrap.py`).
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator in state `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// An index in `0..n` (`n > 0`): the high 64 bits of `next_u64() · n`.
    pub fn index(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

/// A bootstrap 95 % interval: the 2.5th and 97.5th percentiles (numpy's linear interpolation)
/// of `stat` over [`BOOTSTRAP_RESAMPLES`] resamples. Each resample draws, for every sample in
/// turn, as many indices with replacement as the sample has values ([`SplitMix64::index`]).
/// Resamples whose statistic is not finite are left out. `None` when a sample is empty or no
/// resample gave a finite statistic.
pub fn bootstrap_ci(samples: &[&[f64]], stat: impl Fn(&[Vec<f64>]) -> f64) -> Option<[f64; 2]> {
    if samples.is_empty() || samples.iter().any(|s| s.is_empty()) {
        return None;
    }
    let mut rng = SplitMix64::new(BOOTSTRAP_SEED);
    let mut drawn: Vec<Vec<f64>> = samples.iter().map(|s| vec![0.0; s.len()]).collect();
    let mut values = Vec::with_capacity(BOOTSTRAP_RESAMPLES);
    for _ in 0..BOOTSTRAP_RESAMPLES {
        for (d, s) in drawn.iter_mut().zip(samples) {
            for slot in d.iter_mut() {
                *slot = s[rng.index(s.len())];
            }
        }
        let v = stat(&drawn);
        if v.is_finite() {
            values.push(v);
        }
    }
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    Some([
        percentile_sorted(&values, 2.5),
        percentile_sorted(&values, 97.5),
    ])
}

/// The mean with its percentile-bootstrap 95 % interval ([`bootstrap_ci`]).
pub fn bootstrap_mean(x: &[f64]) -> Option<(f64, [f64; 2])> {
    let m = mean(x)?;
    let ci = bootstrap_ci(&[x], |d| mean_seq(&d[0]))?;
    Some((m, ci))
}

/// The relative increase of the mean from `a` to `b`, in per cent (`100·(mean b / mean a − 1)`),
/// with its percentile-bootstrap 95 % interval (`a` and `b` resampled independently).
pub fn bootstrap_relative_increase(a: &[f64], b: &[f64]) -> Option<(f64, [f64; 2])> {
    let increase = |ma: f64, mb: f64| 100.0 * (mb / ma - 1.0);
    let point = increase(mean(a)?, mean(b)?);
    if !point.is_finite() {
        return None;
    }
    let ci = bootstrap_ci(&[a, b], |d| increase(mean_seq(&d[0]), mean_seq(&d[1])))?;
    Some((point, ci))
}

/// Mean by a left-to-right sum (the order the fixture reproduces).
fn mean_seq(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |acc, v| acc + v) / x.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_distribution_sums_to_one_and_is_symmetric() {
        assert!((exact_sf(0, 3, 4) - 1.0).abs() < 1e-15);
        // P(U ≥ 12) for m = 3, n = 4 is 1 / C(7, 3)
        assert!((exact_sf(12, 3, 4) - 1.0 / 35.0).abs() < 1e-15);
        assert_eq!(exact_sf(13, 3, 4), 0.0);
    }

    #[test]
    fn normal_tail_matches_known_values() {
        assert!((normal_sf(0.0) - 0.5).abs() < 1e-16);
        assert!((normal_sf(1.959963984540054) - 0.025).abs() < 1e-15);
        let p = normal_sf(6.0);
        assert!((p / 9.865876450376946e-10 - 1.0).abs() < 1e-12, "{p}");
        assert!((normal_sf(-1.0) - 0.8413447460685429).abs() < 1e-15);
        assert!((normal_sf(2.4) / 0.008197535924596131 - 1.0).abs() < 1e-12);
        assert!((normal_sf(3.6) / 1.591085901575338e-4 - 1.0).abs() < 1e-12);
    }
}
