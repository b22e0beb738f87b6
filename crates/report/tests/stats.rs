//! The statistics against golden values from scipy, numpy and statsmodels
//! (`fixtures/gen_stats.py` → `fixtures/stats.json`).

use report::stats;
use serde_json::Value;

fn fixtures() -> Value {
    let text = include_str!("fixtures/stats.json");
    serde_json::from_str(text).expect("fixtures/stats.json parses")
}

fn vec(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    a == b || (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn mann_whitney_matches_scipy() {
    let f = fixtures();
    let cases = f["mannwhitneyu"].as_array().unwrap();
    assert!(cases.len() >= 10);
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let (x, y) = (vec(&c["x"]), vec(&c["y"]));
        let r = stats::mann_whitney_u(&x, &y).unwrap();
        let (u, p) = (c["u"].as_f64().unwrap(), c["p"].as_f64().unwrap());
        assert!(close(r.u, u, 1e-12), "{name}: U {} vs scipy {u}", r.u);
        assert!(close(r.p, p, 1e-9), "{name}: p {} vs scipy {p}", r.p);
    }
}

#[test]
fn mann_whitney_method_choice_and_edge_cases() {
    use stats::MwuMethod::*;
    let r = stats::mann_whitney_u(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]).unwrap();
    assert_eq!(r.method, Exact);
    assert!((r.p - 0.1).abs() < 1e-15);
    let r = stats::mann_whitney_u(&[1.0, 2.0, 2.0], &[4.0, 5.0, 6.0]).unwrap();
    assert_eq!(r.method, Asymptotic, "ties force the normal approximation");
    let same: Vec<f64> = (0..30).map(f64::from).collect();
    let r = stats::mann_whitney_u(&same, &same).unwrap();
    assert_eq!(r.p, 1.0);
    let r = stats::mann_whitney_u(&[7.0; 10], &[7.0; 12]).unwrap();
    assert_eq!((r.u, r.p), (60.0, 1.0));
    assert!(stats::mann_whitney_u(&[], &[1.0]).is_none());
    assert!(stats::mann_whitney_u(&[f64::NAN], &[1.0]).is_none());
}

#[test]
fn holm_matches_statsmodels() {
    let f = fixtures();
    for c in f["holm"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let got = stats::holm(&vec(&c["p"]));
        let want = vec(&c["adjusted"]);
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            assert!(close(*g, *w, 1e-12), "{name}: {got:?} vs {want:?}");
        }
    }
    assert!(stats::holm(&[]).is_empty());
}

#[test]
fn percentiles_match_numpy() {
    let f = fixtures();
    for c in f["percentiles"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let x = vec(&c["x"]);
        let chk = |got: Option<f64>, key: &str| {
            let w = c[key].as_f64().unwrap();
            let g = got.unwrap();
            assert!(close(g, w, 1e-12), "{name} {key}: {g} vs numpy {w}");
        };
        chk(stats::median(&x), "median");
        chk(stats::percentile(&x, 25.0), "q25");
        chk(stats::percentile(&x, 75.0), "q75");
        chk(stats::percentile(&x, 10.0), "q10");
        chk(stats::percentile(&x, 90.0), "q90");
        chk(stats::iqr(&x), "iqr");
    }
    assert_eq!(stats::median(&[]), None);
}

#[test]
fn a12_matches_definition() {
    let f = fixtures();
    for c in f["a12"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let got = stats::a12(&vec(&c["x"]), &vec(&c["y"])).unwrap();
        let want = c["a12"].as_f64().unwrap();
        assert!(close(got, want, 1e-12), "{name}: {got} vs {want}");
    }
    assert_eq!(stats::a12(&[1.0, 1.0], &[1.0]), Some(0.5));
    assert_eq!(stats::a12(&[2.0], &[1.0, 3.0]), Some(0.5));
}

#[test]
fn mean_and_sample_std() {
    assert_eq!(stats::mean(&[1.0, 2.0, 3.0]), Some(2.0));
    assert_eq!(stats::std_sample(&[1.0, 2.0, 3.0]), Some(1.0));
    assert_eq!(stats::std_sample(&[5.0]), Some(0.0));
    assert_eq!(stats::std_sample(&[]), None);
}

fn bootstrap_fixtures() -> Value {
    serde_json::from_str(include_str!("fixtures/bootstrap.json"))
        .expect("fixtures/bootstrap.json parses")
}

#[test]
fn bootstrap_intervals_match_numpy_draw_for_draw() {
    let f = bootstrap_fixtures();
    assert_eq!(
        f["resamples"].as_u64(),
        Some(stats::BOOTSTRAP_RESAMPLES as u64)
    );
    assert_eq!(f["seed"].as_u64(), Some(stats::BOOTSTRAP_SEED));
    let mut rng = stats::SplitMix64::new(stats::BOOTSTRAP_SEED);
    for d in f["splitmix64_first_draws"].as_array().unwrap() {
        let want: u64 = d.as_str().unwrap().parse().unwrap();
        assert_eq!(rng.next_u64(), want);
    }
    for c in f["means"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let x = vec(&c["x"]);
        let (m, [lo, hi]) = stats::bootstrap_mean(&x).unwrap();
        let ci = vec(&c["ci"]);
        assert!(
            close(m, c["mean"].as_f64().unwrap(), 1e-12),
            "{name}: mean {m}"
        );
        assert!(
            close(lo, ci[0], 1e-12) && close(hi, ci[1], 1e-12),
            "{name}: [{lo}, {hi}] vs {ci:?}"
        );
        // The same kind of interval as scipy's percentile bootstrap (other draws: loosely).
        if let Some(s) = c.get("scipy_ci") {
            let s = vec(s);
            let width = s[1] - s[0];
            assert!(
                (lo - s[0]).abs() < 0.1 * width && (hi - s[1]).abs() < 0.1 * width,
                "{name}"
            );
        }
    }
    for c in f["relative_increase"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let (p, [lo, hi]) =
            stats::bootstrap_relative_increase(&vec(&c["a"]), &vec(&c["b"])).unwrap();
        let ci = vec(&c["ci"]);
        assert!(
            close(p, c["increase"].as_f64().unwrap(), 1e-12),
            "{name}: {p}"
        );
        assert!(
            close(lo, ci[0], 1e-12) && close(hi, ci[1], 1e-12),
            "{name}: [{lo}, {hi}] vs {ci:?}"
        );
    }
    assert!(stats::bootstrap_mean(&[]).is_none());
    assert!(stats::bootstrap_relative_increase(&[0.0, 0.0], &[1.0]).is_none());
}
