//! BipedalWalker step cost: `step/biped/env` (our `Env::step` plus a random-weight `Mlp`
//! forward), `step/biped/raw` (the same world and action sequence driven through `box2d-sys`
//! directly: set motors, `Step(1/50, 180, 60)`, hull state, 10 ray casts), and `episode/biped`
//! (one full `run_episode` with reset). Both step benches replay the same deterministic episode
//! (`Reset::Reference`, fixed weights) and reset through the env at the same steps, so their
//! ratio is the overhead of the observation, reward, checks and network.

use std::hint::black_box;
use std::sync::Arc;

use box2d::sys;
use criterion::{criterion_group, criterion_main, Criterion};
use morph::Morphology;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tasks::biped::{BipedModel, BipedOptions, ACT_DIM, LIDAR_RANGE, OBS_DIM};
use tasks::{run_episode, Env, Mlp, NetworkVariant, Reset, Scratch};

const MAX_STEPS: usize = 1601;

fn setup() -> (tasks::biped::BipedEnv, Mlp, Vec<f64>) {
    let model =
        Arc::new(BipedModel::new(Morphology::new(8.0, 34.0), &BipedOptions::default()).unwrap());
    let env = model.make_env().unwrap();
    let mlp = Mlp::new([OBS_DIM, 20, ACT_DIM], NetworkVariant::Reference);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let params = (0..mlp.n_params())
        .map(|_| rng.gen_range(-0.5..0.5))
        .collect();
    (env, mlp, params)
}

fn bench(c: &mut Criterion) {
    let (mut env, mlp, params) = setup();
    let mut obs = vec![0.0; OBS_DIM];
    let mut hidden = vec![0.0; 20];
    let mut act = vec![0.0; ACT_DIM];

    // Record the deterministic episode the env bench repeats.
    let mut actions: Vec<[f64; ACT_DIM]> = Vec::new();
    env.reset(Reset::Reference, &mut obs).unwrap();
    loop {
        mlp.forward(&params, &obs, &mut hidden, &mut act);
        actions.push([act[0], act[1], act[2], act[3]]);
        let s = env.step(&act, &mut obs).unwrap();
        if s.terminated || s.unstable || actions.len() == MAX_STEPS {
            break;
        }
    }
    let episode_len = actions.len();

    let mut g = c.benchmark_group("step/biped");
    env.reset(Reset::Reference, &mut obs).unwrap();
    let mut t = 0;
    g.bench_function("env", |b| {
        b.iter(|| {
            mlp.forward(&params, &obs, &mut hidden, &mut act);
            let s = env.step(&act, &mut obs).unwrap();
            t += 1;
            if s.terminated || s.unstable || t == MAX_STEPS {
                env.reset(Reset::Reference, &mut obs).unwrap();
                t = 0;
            }
            black_box(s.reward)
        })
    });

    env.reset(Reset::Reference, &mut obs).unwrap();
    let offsets: Vec<[f64; 2]> = (0..10)
        .map(|i| {
            let a = 1.5 * i as f64 / 10.0;
            [a.sin() * LIDAR_RANGE, -(a.cos() * LIDAR_RANGE)]
        })
        .collect();
    let speeds = [4.0, 6.0, 4.0, 6.0];
    let mut rays = [sys::B2ShimRay::default(); 10];
    let mut fractions = [0.0_f32; 10];
    let mut t = 0;
    g.bench_function("raw", |b| {
        b.iter(|| {
            let (hull, joints) = env.handles().unwrap();
            let w = env.world_mut().as_raw();
            let a = &actions[t];
            let mut st = sys::B2ShimBodyState::default();
            // SAFETY: `w` is the env's live world, used only on this thread while `env` is not
            // otherwise borrowed; handles come from the env; out-pointers are local PODs.
            unsafe {
                for k in 0..ACT_DIM {
                    let s = if a[k] > 0.0 {
                        1.0
                    } else if a[k] < 0.0 {
                        -1.0
                    } else {
                        0.0
                    };
                    sys::RevoluteJoint_set_motor(
                        w,
                        joints[k].index(),
                        (speeds[k] * s) as f32,
                        (80.0 * a[k].abs().min(1.0)) as f32,
                    );
                }
                sys::World_step(w, 1.0 / 50.0, 180, 60);
                sys::Body_get_state(w, hull.index(), &mut st);
                for (r, o) in rays.iter_mut().zip(&offsets) {
                    *r = sys::B2ShimRay {
                        x1: st.x,
                        y1: st.y,
                        x2: (st.x as f64 + o[0]) as f32,
                        y2: (st.y as f64 + o[1]) as f32,
                    };
                }
                sys::World_ray_cast_closest(w, rays.as_ptr(), 10, 1, fractions.as_mut_ptr());
            }
            t += 1;
            if t == episode_len {
                env.reset(Reset::Reference, &mut obs).unwrap();
                t = 0;
            }
            black_box(fractions[0])
        })
    });
    g.finish();

    let mut scratch = Scratch::new(&mlp);
    c.bench_function("episode/biped", |b| {
        b.iter(|| {
            let ep = run_episode(
                &mut env,
                &mlp,
                &params,
                Reset::Reference,
                MAX_STEPS,
                &mut scratch,
                None,
            )
            .unwrap();
            black_box(ep.reward)
        })
    });
    eprintln!("biped bench episode: {episode_len} steps");
}

criterion_group!(benches, bench);
criterion_main!(benches);
