//! Integration tests of `evo::xnes`: golden numbers, statistical convergence with a failure
//! budget, defaults, invariants, checkpoint/resume and error handling.

use evo::xnes::{
    default_popsize, default_stdev_learning_rate, nes_rank_utilities, nes_utilities, Termination,
    Xnes, XnesError, XnesOptions,
};

/// Maximise −‖x − 1‖² (optimum 0 at x = 1).
fn sphere(x: &[f64]) -> f64 {
    -x.iter().map(|v| (v - 1.0).powi(2)).sum::<f64>()
}

/// Maximise −Rosenbrock (optimum 0 at x = 1).
fn rosenbrock(x: &[f64]) -> f64 {
    -x.windows(2)
        .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum::<f64>()
}

fn step(opt: &mut Xnes, f: impl Fn(&[f64]) -> f64) {
    let fitness: Vec<f64> = opt.ask().iter().map(&f).collect();
    opt.tell(&fitness).expect("tell");
}

/// Golden fixed-seed run. These numbers must only be updated after a deliberate change to the
/// algorithm (sampling order, utilities, update rule, defaults) — never to make a refactor pass.
#[test]
fn golden_sphere_d10_seed42() {
    let mut opt = XnesOptions::new(10, 0.5).seed(42).build().expect("options");
    for _ in 0..10 {
        step(&mut opt, sphere);
    }
    if std::env::var_os("XNES_PRINT_GOLDEN").is_some() {
        println!("center {:?}", opt.center());
        for &(i, j, _) in &GOLDEN_A {
            println!("A[{i},{j}] = {:?}", opt.a()[(i, j)]);
        }
        println!("best {:?}", opt.best().map(|b| b.fitness));
    }
    for (i, (got, want)) in opt.center().iter().zip(GOLDEN_CENTER).enumerate() {
        assert!(
            (got - want).abs() < 1e-12,
            "center[{i}] = {got:?}, want {want:?}"
        );
    }
    for &(i, j, want) in &GOLDEN_A {
        let got = opt.a()[(i, j)];
        assert!(
            (got - want).abs() < 1e-12,
            "A[{i},{j}] = {got:?}, want {want:?}"
        );
    }
    let best = opt.best().expect("best");
    assert!(
        (best.fitness - GOLDEN_BEST).abs() < 1e-12,
        "best = {:?}, want {GOLDEN_BEST:?}",
        best.fitness
    );
    assert_eq!(opt.generation(), 10);
    assert_eq!(opt.evaluations(), 100);
}

// Print fresh values with `XNES_PRINT_GOLDEN=1 cargo test -p evo --test xnes golden -- --nocapture`.
const GOLDEN_CENTER: [f64; 10] = [
    1.0318596282816637,
    1.1589890149223847,
    1.2095989348435636,
    0.723779642754582,
    0.5511236776173084,
    0.7324523262368678,
    1.1260567734665543,
    1.0337386768385057,
    0.6196786233551903,
    0.6327602629325546,
];
const GOLDEN_A: [(usize, usize, f64); 4] = [
    (0, 0, 0.4696047992935826),
    (3, 7, -0.003408952696795137),
    (7, 3, 0.0006799155725047291),
    (9, 9, 0.4645664465379985),
];
const GOLDEN_BEST: f64 = -1.096125213723545;

/// A deliberately naive xNES written straight from EvoTorch's description: z recovered as
/// A⁻¹(x − μ), dense G_M with the −I term, dense matrix exponentials. It must agree with the
/// fast rank-λ implementation on the same random stream.
#[test]
fn naive_dense_reference_agrees() {
    use nalgebra::{DMatrix, DVector};
    use rand::{Rng, SeedableRng};

    let (d, seed, sd) = (10usize, 42u64, 0.5);
    let lam = default_popsize(d);
    let eta_a = default_stdev_learning_rate(d);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut mu = DVector::from_fn(d, |_, _| -1e-5 + 2e-5 * rng.gen::<f64>());
    let mut a = DMatrix::from_diagonal_element(d, d, sd);
    let mut a_inv = DMatrix::from_diagonal_element(d, d, 1.0 / sd);
    let mut opt = XnesOptions::new(d, sd).seed(seed).build().expect("options");
    for _ in 0..10 {
        let xs: Vec<DVector<f64>> = (0..lam)
            .map(|_| {
                let z = DVector::from_fn(d, |_, _| rng.sample(rand_distr::StandardNormal));
                &mu + &a * z
            })
            .collect();
        let fit: Vec<f64> = xs.iter().map(|x| sphere(x.as_slice())).collect();
        let mut order: Vec<usize> = (0..lam).collect();
        order.sort_by(|&i, &j| fit[j].partial_cmp(&fit[i]).expect("finite"));
        let by_rank = nes_rank_utilities(lam);
        let mut u = vec![0.0; lam];
        for (r, &k) in order.iter().enumerate() {
            u[k] = by_rank[r];
        }
        let mut g_d = DVector::zeros(d);
        let mut g_m = DMatrix::zeros(d, d);
        for k in 0..lam {
            let z = &a_inv * (&xs[k] - &mu);
            g_d += &z * u[k];
            g_m += (&z * z.transpose() - DMatrix::identity(d, d)) * u[k];
        }
        mu += &a * g_d;
        a = &a * evo::expm::expm(&(&g_m * (0.5 * eta_a)));
        a_inv = evo::expm::expm(&(&g_m * (-0.5 * eta_a))) * &a_inv;

        step(&mut opt, sphere);
    }
    let center_err = (DVector::from_column_slice(opt.center()) - &mu).amax();
    let a_err = (opt.a() - &a).amax();
    assert!(center_err < 1e-12, "center differs by {center_err:e}");
    assert!(a_err < 1e-12, "A differs by {a_err:e}");
}

/// Runs `f` from the origin for 30 seeds and returns the number of failures and the
/// generations used by the successful runs.
fn repeated(f: fn(&[f64]) -> f64, d: usize, max_gen: u64, target: f64) -> (usize, Vec<u64>) {
    let mut fails = 0;
    let mut gens = Vec::new();
    for seed in 0..30 {
        let mut opt = XnesOptions::new(d, 0.5)
            .center_init(vec![0.0; d])
            .seed(seed)
            .build()
            .expect("options");
        match opt.run(f, max_gen, Some(target)) {
            Termination::TargetReached { generation } => gens.push(generation),
            _ => fails += 1,
        }
    }
    (fails, gens)
}

/// λ = 10 at d = 10; observed 540–620 generations (5.4k–6.2k evaluations) to 1e-8.
#[test]
fn solves_sphere_d10() {
    let (fails, gens) = repeated(sphere, 10, 800, -1e-8);
    assert!(
        fails <= 2,
        "{fails} of 30 seeds failed; successes took {gens:?}"
    );
}

/// λ = 10 at d = 10; observed ~720–1600 generations to 1e-6, and about one seed in 30
/// converging to the known local optimum near x₁ = −1.
#[test]
fn solves_rosenbrock_d10() {
    let (fails, gens) = repeated(rosenbrock, 10, 2000, -1e-6);
    assert!(
        fails <= 2,
        "{fails} of 30 seeds failed; successes took {gens:?}"
    );
}

#[test]
fn default_popsize_and_rates_at_paper_sizes() {
    let expected = [
        (121, 18, 0.0035143),
        (246, 20, 0.0013226),
        (584, 23, 0.00039835),
        (728, 23, 0.00029295),
    ];
    for (d, lam, eta) in expected {
        assert_eq!(default_popsize(d), lam, "d = {d}");
        let got = default_stdev_learning_rate(d);
        assert!((got - eta).abs() < 1e-7, "d = {d}: η_A = {got}");
        let opts = XnesOptions::new(d, 0.1);
        assert_eq!(opts.popsize, lam);
        assert_eq!(opts.stdev_learning_rate, got);
        assert_eq!(opts.center_learning_rate, 1.0);
        assert_eq!(opts.initial_bounds, (-1e-5, 1e-5));
    }
}

#[test]
fn default_center_is_tiny_and_a_is_scaled_identity() {
    let opt = XnesOptions::new(50, 0.1).seed(3).build().expect("options");
    assert!(opt.center().iter().all(|c| c.abs() <= 1e-5));
    assert!(opt.center().iter().any(|c| *c != 0.0));
    assert_eq!(
        opt.a(),
        &nalgebra::DMatrix::from_diagonal_element(50, 50, 0.1)
    );
    let inv = opt.a_inv().expect("A is invertible");
    assert!((inv - nalgebra::DMatrix::from_diagonal_element(50, 50, 10.0)).amax() < 1e-12);
    let wide = XnesOptions::new(50, 0.1)
        .initial_bounds(2.0, 3.0)
        .build()
        .expect("options");
    assert!(wide.center().iter().all(|c| (2.0..=3.0).contains(c)));
}

#[test]
fn utilities_sum_to_zero_and_follow_the_formula() {
    for lam in [2, 3, 10, 18, 23, 100] {
        let u = nes_rank_utilities(lam);
        assert!(u.iter().sum::<f64>().abs() < 1e-14, "λ = {lam}");
        assert!(
            u.windows(2).all(|w| w[0] >= w[1]),
            "non-increasing, λ = {lam}"
        );
    }
    // λ = 18: w_j = max(0, ln 10 − ln j), nine non-zero weights.
    let u = nes_rank_utilities(18);
    let w: Vec<f64> = (1..=18)
        .map(|j| (10f64.ln() - (j as f64).ln()).max(0.0))
        .collect();
    let sw: f64 = w.iter().sum();
    for j in 0..18 {
        assert!((u[j] - (w[j] / sw - 1.0 / 18.0)).abs() < 1e-15);
    }
    assert_eq!(w.iter().filter(|v| **v > 0.0).count(), 9);
}

#[test]
fn utilities_follow_fitness_rank_and_ties_are_stable() {
    let by_rank = nes_rank_utilities(6);
    let u = nes_utilities(&[0.5, 3.0, -1.0, 2.0, 0.0, 1.0]);
    let ranks = [3, 0, 5, 1, 4, 2];
    for k in 0..6 {
        assert!((u[k] - by_rank[ranks[k]]).abs() < 1e-15);
    }
    // All equal: population order decides (earlier ranks higher).
    let tied = nes_utilities(&[1.0; 6]);
    for k in 0..6 {
        assert!((tied[k] - by_rank[k]).abs() < 1e-15);
    }
    // Partial ties: the two 2.0s keep their order, NaN ranks below −∞'s position… last.
    let u = nes_utilities(&[2.0, f64::NAN, 2.0, 5.0, f64::NEG_INFINITY, 2.0]);
    let ranks = [1, 4, 2, 0, 5, 3];
    for k in 0..6 {
        assert!((u[k] - by_rank[ranks[k]]).abs() < 1e-15, "k = {k}");
    }
}

#[test]
fn a_moves_and_its_inverse_is_available_on_demand() {
    let d = 40;
    let mut opt = XnesOptions::new(d, 0.3)
        .center_init(vec![0.0; d])
        .seed(5)
        .build()
        .expect("options");
    for _ in 0..50 {
        step(&mut opt, rosenbrock);
    }
    let prod = opt.a() * opt.a_inv().expect("invertible");
    let err = (prod - nalgebra::DMatrix::identity(d, d)).amax();
    assert!(err < 1e-9, "‖A A⁻¹ − I‖_max = {err:e}");
    // A has really moved away from 0.3·I.
    assert!((opt.a() - nalgebra::DMatrix::from_diagonal_element(d, d, 0.3)).amax() > 1e-3);
}

#[test]
fn same_seed_same_run_different_seed_different_run() {
    let run = |seed| {
        let mut opt = XnesOptions::new(8, 0.2)
            .seed(seed)
            .build()
            .expect("options");
        for _ in 0..20 {
            step(&mut opt, sphere);
        }
        opt
    };
    let (a, b, c) = (run(9), run(9), run(10));
    assert_eq!(a.center(), b.center());
    assert_eq!(a.a(), b.a());
    assert_eq!(a.best(), b.best());
    assert_ne!(a.center(), c.center());
}

/// Serialise mid-run (with a population pending, and between generations), deserialise, and
/// check that both copies continue bit-identically.
#[test]
fn checkpoint_resume_is_bit_identical() {
    let mut opt = XnesOptions::new(12, 0.4).seed(77).build().expect("options");
    for _ in 0..7 {
        step(&mut opt, rosenbrock);
    }
    let between = serde_json::to_string(&opt).expect("serialise");
    opt.ask();
    let pending = serde_json::to_string(&opt).expect("serialise");

    let mut from_pending: Xnes = serde_json::from_str(&pending).expect("deserialise");
    assert!(from_pending.is_pending());
    assert_eq!(
        from_pending.population().as_slice(),
        opt.population().as_slice()
    );
    let mut from_between: Xnes = serde_json::from_str(&between).expect("deserialise");
    assert!(!from_between.is_pending());

    for _ in 0..15 {
        step(&mut opt, rosenbrock);
        step(&mut from_pending, rosenbrock);
        step(&mut from_between, rosenbrock);
    }
    for other in [&from_pending, &from_between] {
        assert_eq!(other.generation(), opt.generation());
        assert_eq!(other.center(), opt.center());
        assert_eq!(other.a(), opt.a());
        assert_eq!(other.best(), opt.best());
        assert_eq!(other.stats(), opt.stats());
        assert_eq!(other.population().as_slice(), opt.population().as_slice());
    }
    // And the serialised forms agree too.
    assert_eq!(
        serde_json::to_string(&from_pending).expect("serialise"),
        serde_json::to_string(&opt).expect("serialise")
    );
}

#[test]
fn corrupt_checkpoint_is_rejected() {
    let opt = XnesOptions::new(4, 0.4).build().expect("options");
    let mut v: serde_json::Value = serde_json::to_value(&opt).expect("serialise");
    v["options"]["dim"] = serde_json::json!(5);
    let err = serde_json::from_value::<Xnes>(v).expect_err("must be rejected");
    assert!(
        err.to_string().contains("inconsistent xNES checkpoint"),
        "{err}"
    );
}

#[test]
fn ask_is_idempotent_until_tell() {
    let mut opt = XnesOptions::new(6, 0.3).seed(1).build().expect("options");
    let first = opt.ask().as_slice().to_vec();
    let again = opt.ask().as_slice().to_vec();
    assert_eq!(first, again);
    let pop = opt.population();
    assert_eq!(pop.len(), opt.popsize());
    assert_eq!(pop.dim(), 6);
    for k in 0..pop.len() {
        assert_eq!(pop.candidate(k), &first[k * 6..(k + 1) * 6]);
        assert_eq!(opt.candidate(k), pop.candidate(k));
        // x_k = μ + A z_k, with A = 0.3 I at the start.
        for i in 0..6 {
            let want = opt.center()[i] + 0.3 * opt.noise(k)[i];
            assert!((pop.candidate(k)[i] - want).abs() < 1e-15);
        }
    }
    opt.tell(&vec![0.0; opt.popsize()]).expect("tell");
    let next = opt.ask().as_slice().to_vec();
    assert_ne!(first, next);
}

#[test]
fn stats_and_best_track_the_fitnesses() {
    let mut opt = XnesOptions::new(3, 0.3)
        .popsize(4)
        .seed(2)
        .build()
        .expect("options");
    assert!(opt.stats().is_none() && opt.best().is_none());
    opt.ask();
    let x2 = opt.candidate(2).to_vec();
    opt.tell(&[1.0, -2.0, 4.0, 3.0]).expect("tell");
    let s = *opt.stats().expect("stats");
    assert_eq!((s.pop_best, s.pop_best_index, s.worst), (4.0, 2, -2.0));
    assert_eq!(s.mean, 1.5);
    assert_eq!(s.median, 2.0);
    let best = opt.best().expect("best");
    assert_eq!((best.fitness, best.generation), (4.0, 0));
    assert_eq!(best.x, x2);
    // A worse generation keeps the all-time best.
    opt.ask();
    opt.tell(&[0.0, 1.0, 0.5, -1.0]).expect("tell");
    assert_eq!(opt.stats().expect("stats").pop_best, 1.0);
    assert_eq!(opt.best().expect("best").fitness, 4.0);
    assert_eq!(opt.last_fitness(), &[0.0, 1.0, 0.5, -1.0]);
}

#[test]
fn nan_fitness_is_worst_and_never_poisons_the_state() {
    let mut opt = XnesOptions::new(5, 0.3).seed(4).build().expect("options");
    let lam = opt.popsize();
    for g in 0..30 {
        let mut fitness: Vec<f64> = opt.ask().iter().map(sphere).collect();
        fitness[g % lam] = f64::NAN;
        fitness[(g + 3) % lam] = f64::NEG_INFINITY;
        opt.tell(&fitness).expect("tell");
        let u = opt.last_utilities();
        let worst = u.iter().cloned().fold(f64::INFINITY, f64::min);
        assert_eq!(u[g % lam], worst);
        assert_eq!(opt.stats().expect("stats").worst, f64::NEG_INFINITY);
    }
    assert!(opt.center().iter().all(|v| v.is_finite()));
    assert!(opt.a().iter().all(|v| v.is_finite()));
    assert!(opt.best().expect("best").fitness.is_finite());

    // An all-NaN generation leaves the best unset and the parameters finite.
    let mut fresh = XnesOptions::new(5, 0.3).build().expect("options");
    fresh.ask();
    fresh.tell(&vec![f64::NAN; fresh.popsize()]).expect("tell");
    assert!(fresh.best().is_none());
    assert!(fresh.a().iter().all(|v| v.is_finite()));
}

#[test]
fn tell_errors() {
    let mut opt = XnesOptions::new(4, 0.1).build().expect("options");
    assert_eq!(opt.tell(&[0.0; 8]), Err(XnesError::NotAsked));
    opt.ask();
    let lam = opt.popsize();
    let err = opt.tell(&[0.0; 3]).expect_err("wrong length");
    assert_eq!(
        err,
        XnesError::FitnessLength {
            expected: lam,
            got: 3
        }
    );
    assert!(err.to_string().contains("one value per candidate"));
    // The failed tell changed nothing: the population is still pending.
    assert!(opt.is_pending());
    assert_eq!(opt.generation(), 0);
    opt.tell(&vec![1.0; lam]).expect("tell");
    assert_eq!(opt.generation(), 1);
}

#[test]
fn bad_options_are_rejected() {
    let cases: Vec<(XnesOptions, XnesError)> = vec![
        (XnesOptions::new(0, 0.1), XnesError::Dimension),
        (XnesOptions::new(3, 0.0), XnesError::StdevInit(0.0)),
        (XnesOptions::new(3, -1.0), XnesError::StdevInit(-1.0)),
        (
            XnesOptions::new(3, f64::INFINITY),
            XnesError::StdevInit(f64::INFINITY),
        ),
        (
            XnesOptions::new(3, 0.1).popsize(1),
            XnesError::PopulationSize(1),
        ),
        (
            XnesOptions::new(3, 0.1).center_learning_rate(-0.5),
            XnesError::CenterLearningRate(-0.5),
        ),
        (
            XnesOptions::new(3, 0.1).stdev_learning_rate(f64::INFINITY),
            XnesError::StdevLearningRate(f64::INFINITY),
        ),
        (
            XnesOptions::new(3, 0.1).initial_bounds(1.0, -1.0),
            XnesError::InitialBounds { lo: 1.0, hi: -1.0 },
        ),
        (
            XnesOptions::new(3, 0.1).center_init(vec![0.0; 2]),
            XnesError::CenterInitLength {
                expected: 3,
                got: 2,
            },
        ),
        (
            XnesOptions::new(3, 0.1).center_init(vec![0.0, f64::INFINITY, 0.0]),
            XnesError::CenterInitNotFinite {
                index: 1,
                value: f64::INFINITY,
            },
        ),
    ];
    for (opts, want) in cases {
        let got = opts.clone().build().expect_err("must be rejected");
        assert_eq!(got, want, "{opts:?}");
        assert!(!got.to_string().is_empty());
    }
    // NaN stdev is rejected too (NaN != NaN, so match instead of assert_eq).
    assert!(matches!(
        XnesOptions::new(3, f64::NAN).build(),
        Err(XnesError::StdevInit(_))
    ));
}

#[test]
fn run_stops_at_target_or_budget() {
    let mut opt = XnesOptions::new(3, 0.5).seed(8).build().expect("options");
    assert_eq!(opt.run(sphere, 5, None), Termination::MaxGenerations);
    assert_eq!(opt.generation(), 5);
    let end = opt.run(sphere, 10_000, Some(-1e-3));
    let Termination::TargetReached { generation } = end else {
        panic!("did not reach the target: {end:?}");
    };
    // The expected stop, found independently: a twin with the same seed, stepped by hand,
    // keeping its own best-so-far. `run` checks the target after each tell of its own call
    // (generations 6, 7, …), and reports the generations completed in all.
    let mut twin = XnesOptions::new(3, 0.5).seed(8).build().expect("options");
    let mut best = f64::NEG_INFINITY;
    let mut expected = None;
    for g in 1..=10_005u64 {
        let fitness: Vec<f64> = twin.ask().iter().map(sphere).collect();
        twin.tell(&fitness).expect("tell");
        best = fitness.iter().copied().fold(best, f64::max);
        if g > 5 && best >= -1e-3 {
            expected = Some(g);
            break;
        }
    }
    let expected = expected.expect("the twin reaches the target");
    assert!(
        expected > 6,
        "reached too early to tell the rule apart: {expected}"
    );
    assert_eq!(generation, expected);
    assert_eq!(opt.generation(), expected);
    assert_eq!(opt.evaluations(), expected * opt.popsize() as u64);
    assert_eq!(opt.best().expect("best").fitness, best);
    assert!(best >= -1e-3);
}
