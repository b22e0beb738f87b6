//! What a video frame costs, per task, against the simulation behind it.
//!
//! - `frame/<task>/render`: drawing one panel at the task's default size (2-D: 600×400 with
//!   tiny-skia; MuJoCo: 480×480 offscreen through EGL/llvmpipe, effects off, including the
//!   copy of the state into the view's private `mjData` and its `mj_forward`);
//! - `frame/<task>/simulate`: the environment steps behind one frame at the task's default fps
//!   (CartPole, Biped, Ant: 1 step; Walker2d at 25 fps: 5 steps of 125 Hz), each with the
//!   controller's forward pass, resetting when the episode ends;
//! - `frame/ant/render_with_effects`: the same Ant frame with shadows, reflections and the
//!   skybox on;
//! - `frame/label`: the two label lines of a 480×480 panel;
//! - `frame/gif`: quantising and encoding one 480×480 MuJoCo frame as GIF.
//!
//! The render ÷ simulate ratio is what watching costs over evaluating.
//!
//! Run: `cargo bench -p render --bench render`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use registry::Task;
use render::draw2d::{self, Clouds};
use render::encode::{FrameSink, GifSink, VideoInfo};
use render::mjview::MjView;
use render::text::Labeller;
use render::{Effects, Frame, RenderRequest};
use tasks::{Env, Mlp, NetworkVariant, Reset, TaskModel};
use tiny_skia::PixmapMut;

use morph::default_body;

fn policy(task: Task) -> (Mlp, Vec<f64>) {
    let mlp = Mlp::new(task.info().network, NetworkVariant::Reference);
    let params = mlp.random_params(1, 0.5);
    (mlp, params)
}

/// The options `render` compiles a body with: the task's own plus the render look.
fn build(task: Task, w: u32, h: u32) -> TaskModel {
    let mut opts = tasks::TaskOptions::default();
    let look = Some(morph::mjcf::RenderLook {
        width: w,
        height: h,
    });
    opts.ant.spec.render = look;
    opts.walker2d.spec.render = look;
    TaskModel::build(task, default_body(task), &opts).expect("default body builds")
}

fn bench_task(c: &mut Criterion, task: Task) {
    let req = RenderRequest::new(task);
    let (w, h) = (req.width, req.height);
    let model = build(task, w, h);
    let (mlp, params) = policy(task);
    let mut env = model.make_env().expect("env");
    let (mut obs, mut hid, mut act) = (
        vec![0.0; env.obs_dim()],
        vec![0.0; mlp.layout[1]],
        vec![0.0; env.act_dim()],
    );
    env.reset(Reset::Reference, &mut obs).expect("reset");
    for _ in 0..5 {
        mlp.forward(&params, &obs, &mut hid, &mut act);
        env.step(&act, &mut obs).expect("step");
    }
    let mut rgba = vec![0u8; 4 * w as usize * h as usize];
    let name = task.name();
    let mut group = c.benchmark_group(format!("frame/{name}"));
    let cart = env.downcast_ref::<tasks::cartpole::CartPoleEnv>();
    let biped = env.downcast_ref::<tasks::biped::BipedEnv>();
    match (env.mujoco_data(), cart, biped) {
        (None, Some(e), _) => {
            let state = e.state();
            group.bench_function("render", |b| {
                b.iter(|| {
                    let mut pm = PixmapMut::from_bytes(&mut rgba, w, h).expect("pixmap");
                    draw2d::cartpole(&mut pm, black_box(state), 0.5, 1.0);
                })
            });
        }
        (None, None, Some(e)) => {
            let clouds = Clouds::new(0);
            group.bench_function("render", |b| {
                b.iter(|| {
                    let mut pm = PixmapMut::from_bytes(&mut rgba, w, h).expect("pixmap");
                    draw2d::biped(&mut pm, black_box(e), &clouds).expect("draw");
                })
            });
        }
        (Some(data), _, _) => {
            let m = data.model().clone();
            let cam = render::camera(task, &m, &[default_body(task)]);
            let mut view = MjView::new(m.clone(), w, h, cam, Effects::default()).expect("view");
            group.bench_function("render", |b| {
                b.iter(|| view.render(black_box(data), &mut rgba).expect("render"))
            });
            if task == registry::ANT {
                let all = Effects {
                    shadows: true,
                    reflections: true,
                    skybox: true,
                };
                let mut view = MjView::new(m, w, h, cam, all).expect("view");
                group.bench_function("render_with_effects", |b| {
                    b.iter(|| view.render(black_box(data), &mut rgba).expect("render"))
                });
            }
        }
        _ => unreachable!("env and model of one task"),
    }
    let dt = render::step_seconds(task);
    let per_frame = (1.0 / (req.fps * dt)).round().max(1.0) as usize;
    group.bench_function("simulate", |b| {
        b.iter(|| {
            for _ in 0..per_frame {
                mlp.forward(&params, &obs, &mut hid, &mut act);
                let s = env.step(&act, &mut obs).expect("step");
                if s.terminated || s.unstable {
                    env.reset(Reset::Reference, &mut obs).expect("reset");
                }
            }
        })
    });
    group.finish();
}

fn bench_frames(c: &mut Criterion) {
    for task in Task::all() {
        bench_task(c, task);
    }
}

fn bench_label_and_gif(c: &mut Criterion) {
    let (w, h) = (480u32, 480u32);
    let labeller = Labeller::new().expect("font");
    let mut rgba = vec![128u8; 4 * w as usize * h as usize];
    let mut group = c.benchmark_group("frame");
    group.bench_function("label", |b| {
        b.iter(|| {
            for (y, text) in [(10.0, "upper 0.20 · lower 0.40"), (40.0, "R 1234.5")] {
                labeller.draw(
                    &mut rgba,
                    w,
                    h,
                    (10.0, y),
                    21.8,
                    black_box(text),
                    [255; 4],
                    Some([0, 0, 0, 140]),
                );
            }
        })
    });
    // A real MuJoCo picture: gradients are what makes a GIF palette work.
    let model = build(registry::ANT, w, h);
    let env = model.make_env().expect("env");
    let data = env.mujoco_data().expect("a MuJoCo task");
    let m = data.model().clone();
    let cam = render::camera(registry::ANT, &m, &[default_body(registry::ANT)]);
    let mut view = MjView::new(m, w, h, cam, Effects::default()).expect("view");
    let mut frame = Frame::filled(w, h, [0, 0, 0, 255]);
    view.render(data, &mut frame.rgba).expect("render");
    let dir = tempfile::tempdir().expect("tempdir");
    let mut gif = GifSink::new(&dir.path().join("bench.gif"));
    gif.begin(&VideoInfo {
        width: w,
        height: h,
        fps: 20.0,
        frames: 0,
    })
    .expect("gif");
    group.bench_function("gif", |b| {
        b.iter(|| gif.frame(black_box(&frame)).expect("gif frame"))
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench_frames, bench_label_and_gif
}
criterion_main!(benches);
