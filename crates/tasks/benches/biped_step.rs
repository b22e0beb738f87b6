//! BipedalWalker step cost on every Box2D backend this build has, in one run: `step/biped/env`
//! (our `Env::step` plus a random-weight `Mlp` forward), `step/biped/raw` (the same world and
//! action sequence driven through the backend's `box2d-sys` table directly: set motors,
//! `Step(1/50, 180, 60)`, hull state, 10 ray casts), and `episode/biped` (one full
//! `run_episode` with reset). Unsuffixed names are the default backend (pybox2d's Box2D 2.3
//! when built); the other backend's groups carry its name (`step/biped-debian`, …). Both step
//! benches replay the same deterministic episode (`Reset::Reference`, fixed weights) and reset
//! through the env at the same steps, so their ratio is the overhead of the observation,
//! reward, checks and network. At the end the run prints the ratios of criterion's medians.

use std::hint::black_box;

mod common;
use std::path::PathBuf;
use std::sync::Arc;

use box2d::{sys, Backend, BackendExt};
use criterion::{criterion_group, criterion_main, Criterion};
use morph::Morphology;
use tasks::biped::{BipedModel, BipedOptions, ACT_DIM, LIDAR_RANGE, OBS_DIM};
use tasks::{run_episode, Env, Mlp, NetworkVariant, Reset, Scratch};

const MAX_STEPS: usize = 1601;

fn setup(box2d: Backend) -> (tasks::biped::BipedEnv, Mlp, Vec<f64>) {
    let opts = BipedOptions {
        box2d,
        ..Default::default()
    };
    let model = Arc::new(BipedModel::new(Morphology::new(8.0, 34.0), &opts).unwrap());
    let env = model.make_env().unwrap();
    let mlp = Mlp::new([OBS_DIM, 20, ACT_DIM], NetworkVariant::Reference);
    let params = mlp.random_params(1, 0.5);
    (env, mlp, params)
}

/// `biped` for the default backend, `biped-NAME` for the other.
fn label(backend: Backend) -> String {
    if backend == Backend::default() {
        "biped".into()
    } else {
        format!("biped-{backend}")
    }
}

fn bench(c: &mut Criterion) {
    for &backend in Backend::available() {
        bench_backend(c, backend);
    }
    print_ratios();
}

fn bench_backend(c: &mut Criterion, backend: Backend) {
    let name = label(backend);
    let (mut env, mlp, params) = setup(backend);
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

    let mut g = c.benchmark_group(format!("step/{name}"));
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
            let (w, api) = env.world_mut().as_raw();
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
                    (api.RevoluteJoint_set_motor)(
                        w,
                        joints[k].index(),
                        (speeds[k] * s) as f32,
                        (80.0 * a[k].abs().min(1.0)) as f32,
                    );
                }
                (api.World_step)(w, 1.0 / 50.0, 180, 60);
                (api.Body_get_state)(w, hull.index(), &mut st);
                for (r, o) in rays.iter_mut().zip(&offsets) {
                    *r = sys::B2ShimRay {
                        x1: st.x,
                        y1: st.y,
                        x2: (st.x as f64 + o[0]) as f32,
                        y2: (st.y as f64 + o[1]) as f32,
                    };
                }
                (api.World_ray_cast_closest)(w, rays.as_ptr(), 10, 1, fractions.as_mut_ptr());
            }
            t += 1;
            if t == episode_len {
                env.reset(Reset::Reference, &mut obs).unwrap();
                t = 0;
            }
            black_box(fractions[0])
        })
    });
    if backend == Backend::default() {
        let model = tasks::TaskModel::build(
            registry::BIPED,
            Morphology::new(8.0, 34.0),
            &Default::default(),
        )
        .unwrap();
        common::lockstep(&mut g, &model, mlp, &params, MAX_STEPS);
    }
    g.finish();
    if backend == Backend::default() {
        common::forward(c, &name, mlp, 16);
    }

    let mut scratch = Scratch::new(&mlp);
    c.bench_function(&format!("episode/{name}"), |b| {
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
    eprintln!("{name} ({backend}) bench episode: {episode_len} steps");
}

/// criterion's output directory: `$CARGO_TARGET_DIR/criterion`, else the nearest
/// `target/criterion` above the working directory.
fn criterion_dir() -> Option<PathBuf> {
    if let Some(t) = std::env::var_os("CARGO_TARGET_DIR") {
        return Some(PathBuf::from(t).join("criterion"));
    }
    let mut dir = std::env::current_dir().ok()?;
    loop {
        let c = dir.join("target").join("criterion");
        if c.is_dir() {
            return Some(c);
        }
        if !dir.pop() {
            return None;
        }
    }
}

/// Median point estimate (ns) of one benchmark, if criterion saved it (the median: this machine
/// is shared, and the mean carries the other jobs' bursts).
fn estimate(dir: &std::path::Path, group: &str, function: &str) -> Option<f64> {
    let path = dir
        .join(group.replace('/', "_"))
        .join(function)
        .join("new")
        .join("estimates.json");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
    v["median"]["point_estimate"].as_f64()
}

/// The run's ratios, printed from criterion's median estimates (best effort: nothing when
/// absent).
fn print_ratios() {
    let Some(dir) = criterion_dir() else { return };
    let mut raws = vec![];
    for &backend in Backend::available() {
        let group = format!("step/{}", label(backend));
        if let (Some(env), Some(raw)) =
            (estimate(&dir, &group, "env"), estimate(&dir, &group, "raw"))
        {
            eprintln!(
                "{backend} (medians): env {:.2} µs, raw {:.2} µs, env ÷ raw {:.3}×",
                env / 1e3,
                raw / 1e3,
                env / raw
            );
            raws.push((backend, env, raw));
        }
    }
    if let [(a, ea, ra), (b, eb, rb)] = raws[..] {
        eprintln!("{a} ÷ {b}: env {:.3}×, raw {:.3}×", ea / eb, ra / rb);
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
