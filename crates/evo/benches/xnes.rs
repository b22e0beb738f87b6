//! One xNES generation (ask + cheap fitness + tell) at every registry task's controller size
//! (`registry::TaskInfo::n_params`, from d = 121 for CartPole to 728 for Ant), each with the
//! default λ.
//!
//! `cargo bench -p evo --bench xnes -- --warm-up-time 1 --measurement-time 3`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use evo::xnes::XnesOptions;
use std::hint::black_box;

fn generation(c: &mut Criterion) {
    let mut group = c.benchmark_group("xnes_generation");
    // Every registry task's controller size (paper §4.2 layouts, plus any later task's).
    let mut dims: Vec<usize> = registry::Task::all().map(|t| t.info().n_params()).collect();
    dims.sort_unstable();
    dims.dedup();
    for d in dims {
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
