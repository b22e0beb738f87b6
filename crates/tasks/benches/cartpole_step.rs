//! CartPole step cost: `step/cartpole/env` (our `Env::step` plus the network forward pass)
//! against `step/cartpole/raw` (the bare Euler update of gym's equations with a fixed push
//! pattern), `step/cartpole/lockstep` (a step of episodes run in lockstep, as a generation
//! runs them), `forward/cartpole/{one,batch}` (the network per state, alone and batched), and
//! `episode/cartpole` (a full 1001-step episode of a balancing controller).
use std::hint::black_box;

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use morph::Morphology;
use tasks::cartpole::{CartPoleModel, REFERENCE_START};
use tasks::{run_episode, Env, Mlp, NetworkVariant, Reset, Scratch, TaskModel};

fn bench(c: &mut Criterion) {
    let model = CartPoleModel::new(Morphology::new(0.1, 0.5), &Default::default()).unwrap();
    let mut env = model.make_env();
    let mlp = Mlp::new([4, 20, 1], NetworkVariant::Reference);
    let params = mlp.random_params(1, 0.5);
    let (mut obs, mut hidden, mut act) = ([0.0; 4], [0.0; 20], [0.0; 1]);

    let mut g = c.benchmark_group("step/cartpole");
    env.reset(Reset::Reference, &mut obs).unwrap();
    g.bench_function("env", |b| {
        b.iter(|| {
            mlp.forward(&params, &obs, &mut hidden, &mut act);
            let s = env.step(&act, &mut obs).unwrap();
            if s.terminated {
                env.reset(Reset::Reference, &mut obs).unwrap();
            }
            black_box(s.reward)
        })
    });
    let mut state = REFERENCE_START;
    let mut t = 0u32;
    g.bench_function("raw", |b| {
        b.iter(|| {
            let (mp, l, mc) = (0.1, 0.5, 1.0);
            let [x, xd, th, thd] = state;
            t = t.wrapping_add(1);
            let force = if t.is_multiple_of(3) { -10.0 } else { 10.0 };
            let (s, co) = th.sin_cos();
            let temp = (force + mp * l * (thd * thd) * s) / (mp + mc);
            let tha = (9.8 * s - co * temp) / (l * (4.0 / 3.0 - mp * (co * co) / (mp + mc)));
            let xa = temp - mp * l * tha * co / (mp + mc);
            state = [
                x + 0.02 * xd,
                xd + 0.02 * xa,
                th + 0.02 * thd,
                thd + 0.02 * tha,
            ];
            if state[0].abs() > 2.4 || state[2].abs() > 0.2094 {
                state = REFERENCE_START;
            }
            black_box(state[0])
        })
    });
    let task_model = TaskModel::build(
        registry::CARTPOLE,
        Morphology::new(0.1, 0.5),
        &Default::default(),
    )
    .unwrap();
    common::lockstep(&mut g, &task_model, mlp, &params, 1001);
    g.finish();
    common::forward(c, "cartpole", mlp, task_model.lockstep_width());

    // A controller that balances: push towards the way the pole leans.
    let mut balance = vec![0.0; mlp.n_params()];
    let w1 = 5 * 20;
    balance[3] = 1.0; // hidden 0 reads θ
    balance[4] = 0.3; // and θ̇
    balance[w1 + 1] = 5.0; // output reads hidden 0
    let mut scratch = Scratch::new(&mlp);
    c.bench_function("episode/cartpole", |b| {
        b.iter(|| {
            let ep = run_episode(
                &mut env,
                &mlp,
                &balance,
                Reset::Reference,
                1001,
                &mut scratch,
                None,
            )
            .unwrap();
            black_box(ep.reward)
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
