//! One xNES generation (ask + cheap fitness + tell) at the paper's controller sizes:
//! d = 121 (CartPole… sized), 246, 584 and 728 (Ant), each with the default λ.
//!
//! `cargo bench -p evo --bench xnes -- --warm-up-time 1 --measurement-time 3`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use evo::xnes::XnesOptions;
use std::hint::black_box;

fn generation(c: &mut Criterion) {
    let mut group = c.benchmark_group("xnes_generation");
    for d in [121usize, 246, 584, 728] {
        let mut opt = XnesOptions::new(d, 0.1)
            .seed(1)
            .build()
            .expect("valid options");
        let lam = opt.popsize();
        let mut fitness = vec![0.0; lam];
        // Warm the optimiser so that A is a dense, non-diagonal matrix.
        for _ in 0..3 {
            let pop = opt.ask();
            for (f, x) in fitness.iter_mut().zip(pop.iter()) {
                *f = -x.iter().map(|v| v * v).sum::<f64>();
            }
            opt.tell(&fitness).expect("tell");
        }
        group.bench_function(BenchmarkId::new(format!("lambda{lam}"), d), |b| {
            b.iter(|| {
                let pop = opt.ask();
                for (f, x) in fitness.iter_mut().zip(pop.iter()) {
                    *f = -x.iter().map(|v| v * v).sum::<f64>();
                }
                opt.tell(black_box(&fitness)).expect("tell");
            })
        });
    }
    group.finish();
}

criterion_group!(benches, generation);
criterion_main!(benches);
