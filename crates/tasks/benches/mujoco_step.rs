//! MuJoCo step cost for every MuJoCo task of the registry.
//!
//! - `step/<task>/env`: our `Env::step` plus a random-weight `Mlp` forward, resetting through
//!   the env when the episode ends;
//! - `step/<task>/raw`: the same compiled model and the same recorded action sequence driven
//!   through `mujoco-sys` directly (write `ctrl`, `mj_step` × frame skip), resetting at the same
//!   steps (`mj_resetData`, the same start state, `mj_forward`);
//! - `step/<task>/lockstep`, `forward/<task>/{one,batch}`: as `benches/common` says;
//! - `episode/<task>`: one full `run_episode` (1001 steps at most) including the reset;
//! - `compile/<task>`: MJCF generation plus MuJoCo compilation of the default body.
//!
//! The env/raw ratio is the overhead of the observation, reward, checks and network.

use std::hint::black_box;

mod common;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
use mujoco::sys;
use registry::Task;
use tasks::{
    run_episode, Env, Mlp, NetworkVariant, Reset, Scratch, TaskEnv, TaskModel, TaskOptions,
};

use morph::default_body;

fn policy(task: Task) -> (Mlp, Vec<f64>) {
    let mlp = Mlp::new(task.info().network, NetworkVariant::Reference);
    let params = mlp.random_params(1, 0.5);
    (mlp, params)
}

fn parts(model: &TaskModel) -> (Arc<mujoco::Model>, usize) {
    let mj = Arc::clone(model.mujoco().expect("MuJoCo tasks only"));
    // The control period is `timestep × frame_skip` for every locomotion task.
    let frame_skip = (model.dt() / mj.timestep()).round() as usize;
    (mj, frame_skip)
}

fn start_state(env: &TaskEnv) -> (Vec<f64>, Vec<f64>) {
    let d = env.mujoco_data().expect("MuJoCo tasks only");
    (d.qpos().to_vec(), d.qvel().to_vec())
}

fn bench_task(c: &mut Criterion, task: Task) {
    let name = task.name();
    let model = TaskModel::build(task, default_body(task), &TaskOptions::default()).unwrap();
    let (mlp, params) = policy(task);
    let [ni, nh, no] = mlp.layout;
    let max_steps = task.info().max_steps();
    let mut env = model.make_env().unwrap();
    let (mut obs, mut hidden, mut act) = (vec![0.0; ni], vec![0.0; nh], vec![0.0; no]);

    // Record the deterministic episode both step benches repeat.
    env.reset(Reset::Reference, &mut obs).unwrap();
    let (qpos0, qvel0) = start_state(&env);
    let mut actions: Vec<Vec<f64>> = Vec::new();
    loop {
        mlp.forward(&params, &obs, &mut hidden, &mut act);
        actions.push(act.clone());
        let s = env.step(&act, &mut obs).unwrap();
        if s.terminated || s.unstable || actions.len() == max_steps {
            break;
        }
    }
    let len = actions.len();
    eprintln!("{name}: benchmark episode lasts {len} steps");

    let mut g = c.benchmark_group(format!("step/{name}"));
    env.reset(Reset::Reference, &mut obs).unwrap();
    let mut t = 0;
    g.bench_function("env", |b| {
        b.iter(|| {
            mlp.forward(&params, &obs, &mut hidden, &mut act);
            let s = env.step(black_box(&act), &mut obs).unwrap();
            t += 1;
            if s.terminated || t == len {
                env.reset(Reset::Reference, &mut obs).unwrap();
                t = 0;
            }
            black_box(s.reward)
        })
    });

    let (mjmodel, frame_skip) = parts(&model);
    let mut data = mujoco::Data::new(Arc::clone(&mjmodel)).unwrap();
    let (m, d) = data.as_raw();
    let (nq, nv, nu) = (mjmodel.nq(), mjmodel.nv(), mjmodel.nu());
    let raw_reset = || {
        // SAFETY: `m`/`d` are a valid model and a state of it, kept alive by `mjmodel` and
        // `data` until after the last call; qpos0/qvel0 were read from a state of the same
        // model, so they hold nq/nv values, as many as the state's qpos/qvel take; one thread.
        unsafe {
            sys::mj_resetData(m, d);
            std::ptr::copy_nonoverlapping(qpos0.as_ptr(), (*d).qpos, nq);
            std::ptr::copy_nonoverlapping(qvel0.as_ptr(), (*d).qvel, nv);
            sys::mj_forward(m, d);
        }
    };
    raw_reset();
    let mut t = 0;
    g.bench_function("raw", |b| {
        b.iter(|| {
            // SAFETY: as above; the action has nu entries.
            unsafe {
                std::ptr::copy_nonoverlapping(actions[t].as_ptr(), (*d).ctrl, nu);
                for _ in 0..frame_skip {
                    sys::mj_step(m, d);
                }
            }
            t += 1;
            if t == len {
                raw_reset();
                t = 0;
            }
            // SAFETY: qpos has at least one entry.
            black_box(unsafe { *(*d).qpos })
        })
    });
    common::lockstep(&mut g, &model, mlp, &params, max_steps);
    g.finish();
    common::forward(c, name, mlp, 16);
    drop(data);

    let mut scratch = Scratch::new(&mlp);
    c.bench_function(&format!("episode/{name}"), |b| {
        b.iter(|| {
            run_episode(
                &mut env,
                &mlp,
                &params,
                Reset::Reference,
                max_steps,
                &mut scratch,
                None,
            )
            .unwrap()
        })
    });

    let opts = TaskOptions::default();
    c.bench_function(&format!("compile/{name}"), |b| {
        b.iter(|| TaskModel::build(task, black_box(default_body(task)), &opts).unwrap())
    });
}

fn bench(c: &mut Criterion) {
    // Every MuJoCo task of the registry.
    for task in Task::all() {
        let model = TaskModel::build(task, default_body(task), &TaskOptions::default()).unwrap();
        if model.mujoco().is_some() {
            bench_task(c, task);
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
