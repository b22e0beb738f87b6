//! `tanh` of many values at once, bit for bit what `f64::tanh` (glibc's `tanh`) gives each.
//!
//! glibc's `tanh` is fdlibm's: `±(1 − 2/(expm1(2|x|) + 2))` for `1 ≤ |x| < 22` and
//! `±(−t/(t + 2))`, `t = expm1(−2|x|)`, below; `expm1` reduces its argument by `k·ln 2` and
//! ends in one of five forms chosen by `k`. On a CPU with AVX2 and FMA, glibc 2.36 runs its
//! `expm1` built with FMA (its `ifunc` picks `__expm1_fma`), so some of its products and sums
//! are fused. [`tanh_in_place`] computes the same steps, the same fused where glibc's are, four
//! lanes at a time, every form computed and the lane's own chosen: no rounding differs, so
//! neither does the result. From 22 up (infinities too) glibc's `tanh` is ±1; lanes below
//! `2⁻⁵⁵` in magnitude (zeros, tiny values) and NaN take `f64::tanh` itself.
//!
//! A replica is only as good as its match with the library that is loaded: the first call
//! compares both on [`probe_points`] (every branch and the edges between them), and if any
//! value differs, or the CPU lacks AVX2 or FMA, every value takes `f64::tanh`.

use std::sync::OnceLock;

/// Apply `f64::tanh` to every value of `xs`, bit for bit, four at a time where the CPU and
/// the C library allow (see the module's text).
pub(crate) fn tanh_in_place(xs: &mut [f64]) {
    let cpu = fast();
    let mut chunks = xs.chunks_exact_mut(4);
    for chunk in &mut chunks {
        let chunk: &mut [f64; 4] = chunk.try_into().expect("chunks of four");
        *chunk = four(chunk, cpu);
    }
    for x in chunks.into_remainder() {
        *x = x.tanh();
    }
}

/// Proof that the CPU has AVX2 and FMA: made only by [`Avx2Fma::detect`], so a function that
/// takes one may run `x86::tanh4`.
#[derive(Clone, Copy, Debug)]
struct Avx2Fma(());

impl Avx2Fma {
    #[cfg(target_arch = "x86_64")]
    fn detect() -> Option<Self> {
        let avx2 = std::arch::is_x86_feature_detected!("avx2");
        (avx2 && std::arch::is_x86_feature_detected!("fma")).then_some(Avx2Fma(()))
    }

    #[cfg(not(target_arch = "x86_64"))]
    fn detect() -> Option<Self> {
        None
    }
}

/// The CPU's vector path if it has one and it agrees with `f64::tanh` on every probe point
/// (else `None`: `f64::tanh` everywhere); decided once a process.
fn fast() -> Option<Avx2Fma> {
    static FAST: OnceLock<Option<Avx2Fma>> = OnceLock::new();
    *FAST.get_or_init(|| Avx2Fma::detect().filter(|_| agrees(replica)))
}

/// Whether `candidate` gives `f64::tanh`'s bits at every [probe point](probe_points).
fn agrees(candidate: impl Fn(&[f64; 4]) -> [f64; 4]) -> bool {
    let points = probe_points();
    points.chunks(4).all(|c| {
        let mut xs = [0.0; 4];
        xs[..c.len()].copy_from_slice(c);
        let got = candidate(&xs);
        xs.iter()
            .zip(got)
            .all(|(x, y)| x.tanh().to_bits() == y.to_bits())
    })
}

/// Inputs that reach every branch of glibc's `tanh` and `expm1`, and both sides of every edge
/// between them: magnitudes a factor 1.3 apart from `2⁻⁵⁶` to 30, and a few ulps either side
/// of `tanh`'s own edges (`2⁻⁵⁵`, 1, 22), of `expm1`'s argument reduction (`|a|` = ½ ln 2,
/// 1½ ln 2 at `a = −2|x|`) and of each `k` of it (`a = (k ± ½) ln 2`), both signs.
fn probe_points() -> Vec<f64> {
    let ulps =
        |x: f64| (-3i64..=3).map(move |d| f64::from_bits(x.to_bits().wrapping_add_signed(d)));
    let mut edges = vec![
        f64::from_bits(0x3c80_0000_0000_0000),
        1.0,
        22.0,
        f64::from_bits(0x3fd6_2e42_0000_0000) / 2.0,
        f64::from_bits(0x3fd6_2e43_0000_0000) / 2.0,
        f64::from_bits(0x3ff0_a2b2_0000_0000) / 2.0,
    ];
    edges.extend((-4..64).map(|k| (f64::from(k) + 0.5) * std::f64::consts::LN_2 / 2.0));
    let mut points: Vec<f64> = edges.into_iter().flat_map(ulps).collect();
    let mut m = 2f64.powi(-56);
    while m < 30.0 {
        points.push(m);
        m *= 1.3;
    }
    let negatives: Vec<f64> = points.iter().map(|x| -x).collect();
    points.extend(negatives);
    points.extend([
        0.0,
        -0.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        1e-310,
    ]);
    points
}

/// Four `tanh`s: by glibc's algorithm four lanes at a time given the CPU's [`Avx2Fma`], else
/// by `f64::tanh`.
fn four(xs: &[f64; 4], cpu: Option<Avx2Fma>) -> [f64; 4] {
    #[cfg(target_arch = "x86_64")]
    if let Some(Avx2Fma(())) = cpu {
        #[allow(unsafe_code)]
        // SAFETY: an `Avx2Fma` exists only where the CPU has AVX2 and FMA, the one
        // requirement of `x86::tanh4`, a `target_feature(enable = "avx2,fma")` function that
        // reads and writes only its arguments.
        return unsafe { x86::tanh4(xs) };
    }
    let _ = cpu;
    xs.map(f64::tanh)
}

/// glibc's algorithm, vectorised, where the CPU has it.
fn replica(xs: &[f64; 4]) -> [f64; 4] {
    four(xs, Avx2Fma::detect())
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod x86 {
    use std::arch::x86_64::*;

    // fdlibm's constants, as glibc's `expm1` has them.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    const INV_LN2: f64 = f64::from_bits(0x3ff7_1547_652b_82fe);
    const Q1: f64 = f64::from_bits(0xbfa1_1111_1111_10f4);
    const Q2: f64 = f64::from_bits(0x3f5a_01a0_19fe_5585);
    const Q3: f64 = f64::from_bits(0xbf14_ce19_9eaa_dbb7);
    const Q4: f64 = f64::from_bits(0x3ed0_cfca_86e6_5239);
    const Q5: f64 = f64::from_bits(0xbe8a_fdb7_6e09_c32d);

    /// glibc's `tanh` of four lanes; lanes below `2⁻⁵⁵` in magnitude, and NaN, are
    /// recomputed by `f64::tanh`. Comments give fdlibm's names; "fused" marks what glibc's FMA build fuses.
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn tanh4(xs: &[f64; 4]) -> [f64; 4] {
        // The intrinsics need this function's target features, nothing else, except the
        // load and the store.
        // SAFETY: reads the four f64 of `xs`.
        let x = unsafe { _mm256_loadu_pd(xs.as_ptr()) };
        let f = |v: f64| _mm256_set1_pd(v);
        let i = |v: i64| _mm256_set1_epi64x(v);
        let as_pd = |v: __m256i| _mm256_castsi256_pd(v);
        let sign = f(-0.0);
        let one = f(1.0);
        let half = f(0.5);
        let ax = _mm256_andnot_pd(sign, x);
        // tanh: a = 2|x| when |x| ≥ 1, else −2|x| (both exact).
        let big = _mm256_cmp_pd::<_CMP_GE_OQ>(ax, one);
        let a = _mm256_blendv_pd(_mm256_mul_pd(ax, f(-2.0)), _mm256_add_pd(ax, ax), big);

        // expm1(a). The branches test the high word of |a|.
        let high = _mm256_srli_epi64::<32>(_mm256_castpd_si256(_mm256_andnot_pd(sign, a)));
        let reduced = _mm256_cmpgt_epi64(high, i(0x3fd6_2e42)); // |a| > ½ ln 2
        let near = _mm256_cmpgt_epi64(i(0x3ff0_a2b2), high); // |a| < 1½ ln 2 (only a < 0 here)
        let minus_one = as_pd(_mm256_andnot_si256(
            _mm256_castpd_si256(big),
            _mm256_and_si256(near, reduced),
        ));
        // k = (int)(invln2·a ± ½), a product then a sum.
        let kf = _mm256_add_pd(
            _mm256_mul_pd(a, f(INV_LN2)),
            _mm256_blendv_pd(f(-0.5), half, big),
        );
        let k32 = _mm256_cvttpd_epi32(kf);
        let t = _mm256_cvtepi32_pd(k32);
        let hi = _mm256_blendv_pd(
            _mm256_fnmadd_pd(t, f(LN2_HI), a), // a − t·ln2_hi, fused
            _mm256_add_pd(a, f(LN2_HI)),
            minus_one,
        );
        let lo = _mm256_blendv_pd(_mm256_mul_pd(t, f(LN2_LO)), f(-LN2_LO), minus_one);
        let k = _mm256_blendv_epi8(
            _mm256_cvtepi32_epi64(k32),
            i(-1),
            _mm256_castpd_si256(minus_one),
        );
        let k = _mm256_and_si256(k, reduced); // k = 0 unreduced
        let xr = _mm256_sub_pd(hi, lo);
        let c = _mm256_sub_pd(_mm256_sub_pd(hi, xr), lo);
        let x_ = _mm256_blendv_pd(a, xr, as_pd(reduced));

        // The primary range.
        let hfx = _mm256_mul_pd(x_, half);
        let hxs = _mm256_mul_pd(x_, hfx);
        let r1 = _mm256_fmadd_pd(hxs, f(Q1), one);
        let r2 = _mm256_fmadd_pd(hxs, f(Q3), f(Q2));
        let r3 = _mm256_fmadd_pd(hxs, f(Q5), f(Q4));
        let h2 = _mm256_mul_pd(hxs, hxs);
        let h4 = _mm256_mul_pd(h2, h2);
        let r1 = _mm256_fmadd_pd(h4, r3, _mm256_fmadd_pd(h2, r2, r1));
        let t = _mm256_fnmadd_pd(r1, hfx, f(3.0)); // 3 − r1·hfx, fused
        let den = _mm256_fnmadd_pd(x_, t, f(6.0)); // 6 − x·t, fused
        let e = _mm256_mul_pd(_mm256_div_pd(_mm256_sub_pd(r1, t), den), hxs);

        // The five ends. k = 0: x − (x·e − hxs), fused inside.
        let k0 = _mm256_sub_pd(x_, _mm256_fmsub_pd(e, x_, hxs));
        // Else e = (x·(e − c) − c) − hxs, fused inside.
        let e = _mm256_sub_pd(_mm256_fmsub_pd(_mm256_sub_pd(e, c), x_, c), hxs);
        // k = −1: ½(x − e) − ½, fused.
        let km1 = _mm256_fmadd_pd(_mm256_sub_pd(x_, e), half, f(-0.5));
        let scale = _mm256_slli_epi64::<52>(k); // k added to the exponent, as an integer
        let add_k = |y: __m256d| as_pd(_mm256_add_epi64(_mm256_castpd_si256(y), scale));
        let e_x = _mm256_sub_pd(e, x_);
        // k ≤ −2 or k > 56: (1 − (e − x))·2^k − 1.
        let far = _mm256_sub_pd(add_k(_mm256_sub_pd(one, e_x)), one);
        // 2 ≤ k < 20: ((1 − 2^−k) − (e − x))·2^k.
        let t_mid = as_pd(_mm256_slli_epi64::<32>(_mm256_sub_epi64(
            i(0x3ff0_0000),
            _mm256_srlv_epi64(i(0x20_0000), k),
        )));
        let mid = add_k(_mm256_sub_pd(t_mid, e_x));
        // 20 ≤ k ≤ 56: ((x − (e + 2^−k)) + 1)·2^k.
        let t_high = as_pd(_mm256_slli_epi64::<52>(_mm256_sub_epi64(i(0x3ff), k)));
        let high_k = add_k(_mm256_add_pd(
            _mm256_sub_pd(x_, _mm256_add_pd(e, t_high)),
            one,
        ));
        let k1 = _mm256_add_epi64(k, i(1));
        let is_far = _mm256_or_si256(
            _mm256_cmpgt_epi64(_mm256_setzero_si256(), k1),
            _mm256_cmpgt_epi64(k1, i(57)),
        );
        let mut em1 = _mm256_blendv_pd(mid, high_k, as_pd(_mm256_cmpgt_epi64(k, i(19))));
        em1 = _mm256_blendv_pd(em1, far, as_pd(is_far));
        em1 = _mm256_blendv_pd(em1, km1, as_pd(_mm256_cmpeq_epi64(k, i(-1))));
        em1 = _mm256_blendv_pd(em1, k0, as_pd(_mm256_cmpeq_epi64(k, i(0))));

        // tanh from t = expm1(a): 1 − 2/(t + 2) for |x| ≥ 1, else −t/(t + 2); ±1 (glibc's
        // `1 − tiny`, rounded) from 22 up, infinities included; the sign of x put back.
        let two = f(2.0);
        let q = _mm256_div_pd(
            _mm256_blendv_pd(_mm256_xor_pd(em1, sign), two, big),
            _mm256_add_pd(em1, two),
        );
        let z = _mm256_blendv_pd(q, _mm256_sub_pd(one, q), big);
        let z = _mm256_blendv_pd(z, one, _mm256_cmp_pd::<_CMP_GE_OQ>(ax, f(22.0)));
        let z = _mm256_xor_pd(z, _mm256_and_pd(x, sign));
        let mut out = [0.0; 4];
        // SAFETY: writes the four f64 of `out`.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), z) };
        // Lanes left to `f64::tanh`: |x| below 2⁻⁵⁵, and NaN (bits of |x| above infinity's).
        let bits = _mm256_castpd_si256(ax);
        let outside = _mm256_or_si256(
            _mm256_cmpgt_epi64(i(0x3c80_0000_0000_0000), bits),
            _mm256_cmpgt_epi64(bits, i(0x7ff0_0000_0000_0000)),
        );
        let outside = _mm256_movemask_pd(as_pd(outside));
        if outside != 0 {
            for l in 0..4 {
                if outside & (1 << l) != 0 {
                    out[l] = xs[l].tanh();
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same_bits(xs: &[f64]) {
        let mut got = xs.to_vec();
        tanh_in_place(&mut got);
        for (x, y) in xs.iter().zip(got) {
            assert_eq!(
                y.to_bits(),
                x.tanh().to_bits(),
                "tanh({x:e}) = {y:e}, not {:e}",
                x.tanh()
            );
        }
    }

    #[test]
    fn every_probe_point_and_its_neighbours_match_f64_tanh() {
        let mut xs = Vec::new();
        for p in probe_points() {
            for d in -200i64..=200 {
                xs.push(f64::from_bits(p.to_bits().wrapping_add_signed(d * 7)));
            }
        }
        same_bits(&xs);
    }

    #[test]
    fn random_values_match_f64_tanh() {
        let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let xs: Vec<f64> = (0..600_000)
            .map(|n| {
                let r = next();
                let unit = (r >> 11) as f64 / (1u64 << 53) as f64;
                match n % 4 {
                    // Every magnitude of the vector range alike, either sign.
                    0 => {
                        let (lo, hi) = (0x3c80_0000_0000_0000u64, 0x4036_0000_0000_0000u64);
                        f64::from_bits((lo + r % (hi - lo)) | (r & (1 << 63)))
                    }
                    1 => unit * 50.0 - 25.0,
                    2 => unit * 6.0 - 3.0,
                    // Any bits: huge, subnormal, infinite, NaN.
                    _ => f64::from_bits(r),
                }
            })
            .collect();
        // Every length, so that the remainder after whole chunks is tried too.
        for len in [xs.len(), 1, 2, 3, 5, 7] {
            same_bits(&xs[..len]);
        }
    }

    #[test]
    fn the_probe_refuses_a_replica_one_ulp_off_at_a_probe_point() {
        assert!(agrees(replica));
        let finite = probe_points().into_iter().filter(|p| p.is_finite());
        for (n, p) in finite.enumerate().step_by(37) {
            let off = |xs: &[f64; 4]| {
                replica(xs).map(|y| {
                    if y.to_bits() == p.tanh().to_bits() {
                        f64::from_bits(y.to_bits() ^ 1)
                    } else {
                        y
                    }
                })
            };
            assert!(!agrees(off), "probe point {n} ({p:e}) let an error through");
        }
    }

    #[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
    #[test]
    fn the_vector_path_runs_where_the_cpu_has_avx2_and_fma() {
        // On this project's machines (glibc, AVX2 and FMA) the replica must not have fallen
        // back: if it has, the loaded libm is not the one it copies.
        if Avx2Fma::detect().is_some() {
            assert!(
                fast().is_some(),
                "the vectorised tanh disagrees with this libm's tanh"
            );
        }
    }
}
