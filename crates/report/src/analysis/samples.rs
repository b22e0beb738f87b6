//! Layer 3 (analysis): sample summaries (quartiles, bootstrap means) and pairwise tests.

use crate::stats;

/// The finite values of `v`, and how many were not finite.
fn finite(v: &[f64]) -> (Vec<f64>, usize) {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len() - f.len();
    (f, n)
}

/// Median and quartiles of the finite values of a sample (a statistic never sees ±∞), and how
/// many values were left out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MedIqr {
    /// Q1, median, Q3; `None` for no finite value.
    pub quartiles: Option<[f64; 3]>,
    pub left_out: usize,
}

pub(crate) fn med_iqr(v: &[f64]) -> MedIqr {
    let (v, left_out) = finite(v);
    MedIqr {
        quartiles: stats::quartiles(&v),
        left_out,
    }
}

/// The mean of the finite values of a sample with its percentile-bootstrap 95 % interval, and
/// how many values were left out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MeanCi {
    /// Mean and interval; `None` for no finite value.
    pub mean: Option<(f64, [f64; 2])>,
    pub left_out: usize,
}

pub(crate) fn mean_ci(v: &[f64]) -> MeanCi {
    let (v, left_out) = finite(v);
    MeanCi {
        mean: stats::bootstrap_mean(&v),
        left_out,
    }
}

/// One row of a pairwise test table.
#[derive(Clone, Debug)]
pub(crate) struct PairTest {
    pub a: String,
    pub b: String,
    pub na: usize,
    pub nb: usize,
    pub mwu: Option<stats::MannWhitney>,
    pub holm: Option<f64>,
    pub a12: Option<f64>,
}

/// All pairs (in order) with MWU, Holm over the pairs that could be tested, and Â12.
pub(crate) fn pairwise(samples: &[(String, Vec<f64>)]) -> Vec<PairTest> {
    let mut rows = Vec::new();
    for x in 0..samples.len() {
        for y in x + 1..samples.len() {
            let (a, xa) = &samples[x];
            let (b, yb) = &samples[y];
            rows.push(test(a, xa, b, yb));
        }
    }
    holm_fill(&mut rows);
    rows
}

pub(crate) fn test(a: &str, xa: &[f64], b: &str, yb: &[f64]) -> PairTest {
    PairTest {
        a: a.to_string(),
        b: b.to_string(),
        na: xa.len(),
        nb: yb.len(),
        mwu: stats::mann_whitney_u(xa, yb),
        holm: None,
        a12: stats::a12(xa, yb),
    }
}

/// Holm-adjust the p-values of the rows that could be tested.
pub(crate) fn holm_fill(rows: &mut [PairTest]) {
    let tested: Vec<usize> = (0..rows.len()).filter(|&k| rows[k].mwu.is_some()).collect();
    let ps: Vec<f64> = tested
        .iter()
        .filter_map(|&k| rows[k].mwu.map(|m| m.p))
        .collect();
    for (&k, adj) in tested.iter().zip(stats::holm(&ps)) {
        rows[k].holm = Some(adj);
    }
}
