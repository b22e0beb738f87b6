//! Headless rendering of every task: pictures that show something and move, montages with one
//! panel per body, byte-identical output for identical input, encoders that decode, and
//! physics untouched by the render look.

use morph::mjcf::RenderLook;
use morph::Morphology;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use registry::Task;
use render::encode::{self, FrameSink, VideoFormat};
use render::{Error, Frame, RenderRequest};
use tasks::{Env, Mlp, NetworkVariant, Reset, Scratch, TaskModel, TaskOptions};

use morph::default_body;

/// A second body, visibly different.
fn other_body(task: Task) -> Morphology {
    match task {
        registry::CARTPOLE => Morphology::new(0.5, 1.0),
        registry::BIPED => Morphology::new(20.0, 60.0),
        registry::ANT => Morphology::new(0.6, 0.9),
        registry::WALKER2D => Morphology::new(0.45, 0.5),
        // Any other task: a body well inside its global grid.
        _ => {
            morph::GridSpec::new(task, registry::GridPreset::Reference)
                .point(9, 9)
                .morph
        }
    }
}

/// The registry's MuJoCo tasks (those whose model is a MuJoCo model).
fn mujoco_tasks() -> Vec<Task> {
    Task::all()
        .filter(|&t| {
            TaskModel::build(t, default_body(t), &TaskOptions::default())
                .is_ok_and(|m| m.mujoco().is_some())
        })
        .collect()
}

/// `opts` with `spec.<key> = value` set on every MuJoCo task's options (each task's options
/// are the `TaskOptions` field named as the task).
fn with_spec(opts: &TaskOptions, key: &str, value: serde_json::Value) -> TaskOptions {
    let mut v = serde_json::to_value(opts).unwrap();
    for t in mujoco_tasks() {
        v[t.name()]["spec"][key] = value.clone();
    }
    serde_json::from_value(v).unwrap()
}

/// A random controller: enough to make every body move.
fn controller(task: Task, seed: u64) -> (Mlp, Vec<f64>) {
    let mlp = Mlp::new(task.info().network, NetworkVariant::Reference);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = Normal::new(0.0, 0.5).unwrap();
    let params = (0..mlp.n_params()).map(|_| n.sample(&mut rng)).collect();
    (mlp, params)
}

/// A small, short request: 64×64 panels, a handful of frames.
fn small(task: Task, steps: usize) -> RenderRequest {
    let mut req = RenderRequest::new(task);
    req.width = 64;
    req.height = 64;
    req.max_steps = steps;
    req
}

fn distinct_colours(f: &Frame) -> usize {
    let mut c: Vec<[u8; 4]> = f
        .rgba
        .chunks_exact(4)
        .map(|p| [p[0], p[1], p[2], p[3]])
        .collect();
    c.sort_unstable();
    c.dedup();
    c.len()
}

#[test]
fn every_task_renders_a_moving_picture() {
    for task in Task::all() {
        let (mlp, params) = controller(task, 1);
        let mut req = small(task, 12);
        // Two frames a second would show nothing in a 12-step CartPole; keep every few steps.
        req.fps = 1.0 / (4.0 * render::step_seconds(task));
        let (frames, summary) = render::render(&req, &mlp, &params, &[default_body(task)])
            .unwrap_or_else(|e| panic!("{task}: {e}"));
        assert!(frames.len() >= 2, "{task}: {} frames", frames.len());
        assert_eq!(frames.len(), summary.frames);
        for f in &frames {
            assert_eq!((f.width, f.height), (64, 64));
            assert_eq!(f.rgba.len(), 64 * 64 * 4);
            assert!(
                f.rgba.chunks_exact(4).all(|p| p[3] == 255),
                "{task}: opaque"
            );
            assert!(distinct_colours(f) > 8, "{task}: a uniform picture");
        }
        assert_ne!(frames[0], frames[frames.len() - 1], "{task}: nothing moved");
    }
}

#[test]
fn rendered_episodes_are_the_evaluated_ones() {
    // The episodes the renderer steps (with the render look on the MuJoCo bodies) give exactly
    // the rewards of `tasks::run_episode` with the task's own options.
    for task in Task::all() {
        let (mlp, params) = controller(task, 2);
        let req = small(task, 40);
        let bodies = [default_body(task), other_body(task)];
        // Frames are not needed: a sink that counts and drops them.
        let mut sink = Discard(0);
        let summary = render::render_to(&req, &mlp, &params, &bodies, &mut sink).unwrap();
        assert_eq!(sink.0, summary.frames);
        for (m, ep) in bodies.iter().zip(&summary.episodes) {
            let model = TaskModel::build(task, *m, &TaskOptions::default()).unwrap();
            let mut env = model.make_env().unwrap();
            let mut scratch = Scratch::new(&mlp);
            let want =
                tasks::run_episode(&mut env, &mlp, &params, req.reset, 40, &mut scratch, None)
                    .unwrap();
            assert_eq!(ep.reward.to_bits(), want.reward.to_bits(), "{task} {m}");
            assert_eq!(ep, &want, "{task} {m}");
        }
    }
}

struct Discard(usize);

impl FrameSink for Discard {
    fn begin(&mut self, _: &encode::VideoInfo) -> Result<(), Error> {
        Ok(())
    }
    fn frame(&mut self, _: &Frame) -> Result<(), Error> {
        self.0 += 1;
        Ok(())
    }
    fn finish(&mut self) -> Result<(), Error> {
        Ok(())
    }
}

#[test]
fn the_render_look_leaves_the_physics_bit_identical() {
    let look = Some(RenderLook {
        width: 320,
        height: 240,
    });
    let tasks = mujoco_tasks();
    assert!(tasks.len() >= 3, "{tasks:?}");
    for task in tasks {
        let plain = TaskOptions::default();
        let looked = with_spec(&plain, "render", serde_json::to_value(look).unwrap());
        assert_ne!(looked, plain);
        // Gym's own render elements on top of the look, too.
        let both = with_spec(&looked, "gym_extras", serde_json::Value::Bool(true));
        for (seed, body) in [
            (0, default_body(task)),
            (1, other_body(task)),
            (2, default_body(task)),
        ] {
            let (mlp, params) = controller(task, 10 + seed);
            let rollout = |opts: &TaskOptions| {
                let model = TaskModel::build(task, body, opts).unwrap();
                let mut env = model.make_env().unwrap();
                let (mut obs, mut h, mut act) = (
                    vec![0.0; env.obs_dim()],
                    vec![0.0; mlp.layout[1]],
                    vec![0.0; env.act_dim()],
                );
                env.reset(Reset::Seeded(seed), &mut obs).unwrap();
                let mut rewards = Vec::new();
                let mut steps = 0;
                for _ in 0..300 {
                    steps += 1;
                    mlp.forward(&params, &obs, &mut h, &mut act);
                    let s = env.step(&act, &mut obs).unwrap();
                    rewards.push(s.reward.to_bits());
                    rewards.extend(obs.iter().map(|v| v.to_bits()));
                    // Past termination too: a fallen body lies on the floor, whose drawing
                    // the look changes.
                    if s.unstable {
                        break;
                    }
                }
                (steps, rewards)
            };
            let (steps, a) = rollout(&plain);
            assert!(steps >= 20, "{task}: {steps} steps are too few to tell");
            let a = (steps, a);
            assert_eq!(a, rollout(&looked), "{task} seed {seed}: render look");
            assert_eq!(a, rollout(&both), "{task} seed {seed}: look + gym extras");
        }
    }
}

#[test]
fn same_input_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    for task in [registry::BIPED, registry::WALKER2D] {
        let (mlp, params) = controller(task, 3);
        let req = small(task, 10);
        let bodies = [default_body(task)];
        let (a, _) = render::render(&req, &mlp, &params, &bodies).unwrap();
        let (b, _) = render::render(&req, &mlp, &params, &bodies).unwrap();
        // Two renders of nothing would be equal too.
        assert!(a.len() >= 2, "{task}: {} frames", a.len());
        assert_eq!(a, b, "{task}: frames differ between identical renders");
        for name in ["x.gif", "x.png"] {
            let bytes = |run: usize| {
                let path = dir.path().join(format!("{task}-{run}-{name}"));
                let mut sink = encode::sink_for_path(&path).unwrap();
                render::render_to(&req, &mlp, &params, &bodies, sink.as_mut()).unwrap();
                std::fs::read(&path).unwrap()
            };
            let first = bytes(0);
            assert!(first.len() > 100);
            assert_eq!(first, bytes(1), "{task} {name}: bytes differ");
        }
    }
}

#[test]
fn montage_panels_are_the_single_body_pictures() {
    // 2-D tasks: the montage's panel i is exactly body i rendered alone (the MuJoCo camera
    // distance depends on all bodies, so those are checked for distinct panels below; so does
    // the CartPole zoom, through the tallest pole: these poles are all as long).
    for task in [registry::CARTPOLE, registry::BIPED] {
        let (mlp, params) = controller(task, 4);
        let req = small(task, 30);
        let bodies = if task == registry::BIPED {
            [
                default_body(task),
                other_body(task),
                Morphology::new(12.0, 40.0),
            ]
        } else {
            [
                default_body(task),
                Morphology::new(0.5, 0.5),
                Morphology::new(0.3, 0.5),
            ]
        };
        let (montage, summary) = render::render(&req, &mlp, &params, &bodies).unwrap();
        // Three bodies: a 2×2 grid with one empty cell.
        assert_eq!((summary.width, summary.height), (128, 128));
        assert_eq!(summary.episodes.len(), 3);
        let longest = summary.episodes.iter().map(|e| e.steps).max().unwrap();
        for (i, m) in bodies.iter().enumerate() {
            let (alone, s) = render::render(&req, &mlp, &params, &[*m]).unwrap();
            assert_eq!(s.episodes[0], summary.episodes[i]);
            let (x, y) = render::panel_origin(i, 3, 64, 64);
            for (k, f) in montage.iter().enumerate() {
                // An episode that ended early keeps its last frame.
                let want = &alone[k.min(alone.len() - 1)];
                assert_eq!(&f.crop(x, y, 64, 64), want, "{task} body {i} frame {k}");
            }
            if summary.episodes[i].steps < longest {
                assert!(alone.len() < montage.len());
            }
        }
        let empty = montage[0].crop(64, 64, 64, 64);
        assert!(empty.rgba.chunks_exact(4).all(|p| p == [32, 32, 32, 255]));
    }
}

#[test]
fn mujoco_montage_has_one_distinct_panel_per_body() {
    for task in mujoco_tasks() {
        let (mlp, params) = controller(task, 5);
        let mut req = small(task, 6);
        req.labels = false;
        let bodies = [default_body(task), other_body(task)];
        let (frames, summary) = render::render(&req, &mlp, &params, &bodies).unwrap();
        assert_eq!((summary.width, summary.height), (128, 64));
        let last = frames.last().unwrap();
        let (a, b) = (last.crop(0, 0, 64, 64), last.crop(64, 0, 64, 64));
        assert!(
            distinct_colours(&a) > 8 && distinct_colours(&b) > 8,
            "{task}"
        );
        assert_ne!(a, b, "{task}: both panels show the same picture");
    }
}

#[test]
fn encoders_write_files_that_decode() {
    let dir = tempfile::tempdir().unwrap();
    let task = registry::CARTPOLE;
    let (mlp, params) = controller(task, 6);
    let mut req = small(task, 9);
    req.width = 50; // odd sizes too
    req.height = 31;
    let bodies = [default_body(task)];
    let (frames, _) = render::render(&req, &mlp, &params, &bodies).unwrap();
    let n = frames.len();

    let gif_path = dir.path().join("sub/a.gif");
    let mut sink = encode::sink_for_path(&gif_path).unwrap();
    render::render_to(&req, &mlp, &params, &bodies, sink.as_mut()).unwrap();
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts
        .read_info(std::fs::File::open(&gif_path).unwrap())
        .unwrap();
    let mut count = 0;
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height), (50, 31));
        assert_eq!(f.delay, 2); // 50 fps
        count += 1;
    }
    assert_eq!(count, n);

    let png_path = dir.path().join("a.png");
    let mut sink = encode::sink_for_path(&png_path).unwrap();
    render::render_to(&req, &mlp, &params, &bodies, sink.as_mut()).unwrap();
    let dec = png::Decoder::new(std::fs::File::open(&png_path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let actl = reader.info().animation_control().unwrap();
    assert_eq!(actl.num_frames as usize, n);
    // The first frame decodes to exactly the rendered pixels (lossless).
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let rgb: Vec<u8> = frames[0]
        .rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    assert_eq!(&buf[..info.buffer_size()], &rgb[..]);

    let frames_dir = dir.path().join("frames/");
    let mut sink = encode::sink_for_path(&frames_dir).unwrap();
    render::render_to(&req, &mlp, &params, &bodies, sink.as_mut()).unwrap();
    let mut names: Vec<String> = std::fs::read_dir(&frames_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.len(), n);
    assert_eq!(names[0], "frame_00000.png");
    // No partial files left behind anywhere.
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.ends_with(".partial"), "{name}");
    }

    let mp4 = dir.path().join("a.mp4");
    if encode::ffmpeg_available() {
        let mut sink = encode::sink_for_path(&mp4).unwrap();
        render::render_to(&req, &mlp, &params, &bodies, sink.as_mut()).unwrap();
        let first = std::fs::read(&mp4).unwrap();
        assert!(first.len() > 100);
        let mut sink = encode::sink_for_path(&mp4).unwrap();
        render::render_to(&req, &mlp, &params, &bodies, sink.as_mut()).unwrap();
        assert_eq!(first, std::fs::read(&mp4).unwrap(), "mp4 bytes differ");
    } else {
        let err = encode::sink_for_path(&mp4)
            .err()
            .expect("no ffmpeg: an error");
        assert!(matches!(err, Error::FfmpegMissing(_)));
        assert!(err.to_string().contains("apt-get install ffmpeg"), "{err}");
    }
    assert!(matches!(
        VideoFormat::from_path("a.mov".as_ref()),
        Err(Error::UnknownFormat(_))
    ));
}

#[test]
fn bad_requests_are_errors_not_panics() {
    let task = registry::CARTPOLE;
    let (mlp, params) = controller(task, 7);
    let body = [default_body(task)];
    let try_req = |f: &dyn Fn(&mut RenderRequest)| {
        let mut req = small(task, 5);
        f(&mut req);
        render::render(&req, &mlp, &params, &body).err()
    };
    assert!(matches!(
        try_req(&|r| r.fps = 0.0),
        Some(Error::Request { .. })
    ));
    assert!(matches!(
        try_req(&|r| r.fps = f64::NAN),
        Some(Error::Request { .. })
    ));
    assert!(matches!(
        try_req(&|r| r.width = 0),
        Some(Error::Request { .. })
    ));
    assert!(matches!(
        try_req(&|r| r.height = 100_000),
        Some(Error::Request { .. })
    ));
    assert!(matches!(
        render::render(&small(task, 5), &mlp, &params, &[]),
        Err(Error::Request { .. })
    ));
    assert!(matches!(
        render::render(&small(task, 5), &mlp, &params[1..], &body),
        Err(Error::Task(tasks::Error::ParamLength { .. }))
    ));
    let ant = Mlp::new(registry::ANT.info().network, NetworkVariant::Reference);
    let err = render::render(&small(task, 5), &ant, &vec![0.0; ant.n_params()], &body);
    assert!(matches!(err, Err(Error::Request { .. })), "{err:?}");
    let bad_body = [Morphology::new(-1.0, 0.5)];
    assert!(render::render(&small(task, 5), &mlp, &params, &bad_body).is_err());
    // Zero steps: one frame of the reset state.
    let (frames, s) = render::render(&small(task, 0), &mlp, &params, &body).unwrap();
    assert_eq!((frames.len(), s.episodes[0].steps), (1, 0));
}

#[test]
fn a_model_without_the_look_is_too_small_for_big_pictures() {
    // MuJoCo's default offscreen buffer is 640×480.
    let model = TaskModel::build(
        registry::ANT,
        default_body(registry::ANT),
        &TaskOptions::default(),
    )
    .unwrap();
    let mj = model.mujoco().expect("a MuJoCo task");
    let cam = render::camera(registry::ANT, mj, &[default_body(registry::ANT)]);
    let view = render::mjview::MjView::new(mj.clone(), 800, 600, cam, render::Effects::default());
    let err = view.expect_err("800×600 does not fit 640×480");
    assert!(matches!(err, Error::OffscreenTooSmall { .. }));
    assert!(err.to_string().contains("RenderLook"), "{err}");
}

#[test]
fn the_camera_is_centred_on_the_body_in_every_frame() {
    // Move the Ant sideways between frames: the body must stay where it is in the picture
    // (MuJoCo's own tracking camera lags behind by a low-pass filter).
    let (w, h) = (96u32, 96u32);
    let mut opts = TaskOptions::default();
    opts.ant.spec.render = Some(RenderLook {
        width: w,
        height: h,
    });
    let ant = TaskModel::build(registry::ANT, default_body(registry::ANT), &opts).unwrap();
    let m = ant.mujoco().expect("a MuJoCo task").clone();
    let cam = render::camera(registry::ANT, &m, &[default_body(registry::ANT)]);
    let mut view =
        render::mjview::MjView::new(m.clone(), w, h, cam, render::Effects::default()).unwrap();
    let mut data = mujoco::Data::new(m).unwrap();
    data.forward();
    let mut rgba = vec![0u8; (4 * w * h) as usize];
    // Centroid and size of the body's tan pixels (the floor and sky are blue-grey).
    let mut body = |data: &mujoco::Data| {
        view.render(data, &mut rgba).unwrap();
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
        for (i, p) in rgba.chunks_exact(4).enumerate() {
            if i32::from(p[0]) > i32::from(p[2]) + 60 {
                sx += f64::from(i as u32 % w);
                sy += f64::from(i as u32 / w);
                n += 1.0;
            }
        }
        assert!(n > 100.0, "the body is hardly visible: {n} pixels");
        (sx / n, sy / n, n)
    };
    let (x0, y0, n0) = body(&data);
    assert!(
        (x0 - 48.0).abs() < 4.0 && (y0 - 48.0).abs() < 8.0,
        "({x0}, {y0})"
    );
    for k in 1..4 {
        data.qpos_mut()[0] = 2.0 * k as f64;
        data.qpos_mut()[1] = -(k as f64);
        let (x, y, n) = body(&data);
        assert!(
            (x - x0).abs() < 0.5 && (y - y0).abs() < 0.5 && (n - n0).abs() <= 0.02 * n0,
            "moved by {k}: ({x0}, {y0}, {n0}) → ({x}, {y}, {n})"
        );
    }
}

/// The first frame (the reset state) of `bodies` at the task's default size, zero controller.
fn still(task: Task, bodies: &[Morphology], labels: bool) -> Frame {
    let mlp = Mlp::new(task.info().network, NetworkVariant::Reference);
    let params = vec![0.0; mlp.n_params()];
    let mut req = RenderRequest::new(task);
    req.max_steps = 0;
    req.labels = labels;
    let (frames, _) = render::render(&req, &mlp, &params, bodies).unwrap();
    frames.into_iter().next().unwrap()
}

/// First and last row holding a pixel that `hit` picks, in the top-left panel of `f`.
fn rows(f: &Frame, panel_w: u32, hit: impl Fn(&[u8]) -> bool) -> Option<(u32, u32)> {
    let mut found: Option<(u32, u32)> = None;
    for (y, row) in f.rgba.chunks_exact(4 * f.width as usize).enumerate() {
        if row[..4 * panel_w as usize].chunks_exact(4).any(&hit) {
            let y = y as u32;
            found = Some(found.map_or((y, y), |(a, _)| (a, y)));
        }
    }
    found
}

#[test]
fn the_label_band_covers_the_labels() {
    // Default bodies: their framing is the same with and without labels (the CartPole keeps
    // Gymnasium's view, the MuJoCo camera ignores labels), so only the labels differ.
    for task in [registry::CARTPOLE, registry::WALKER2D] {
        let b = [default_body(task)];
        let (on, off) = (still(task, &b, true), still(task, &b, false));
        let last = on
            .rgba
            .chunks_exact(4 * on.width as usize)
            .zip(off.rgba.chunks_exact(4 * off.width as usize))
            .rposition(|(a, b)| a != b)
            .expect("the labels show");
        assert!(
            (last as u32) < render::label_band(on.height),
            "{task}: labels reach row {last}, the band ends at {}",
            render::label_band(on.height)
        );
    }
}

#[test]
fn the_tallest_cartpole_pole_ends_below_the_labels() {
    let (w, h) = render::default_size(registry::CARTPOLE);
    // Gymnasium's pole colour, exactly where the pole is not antialiased.
    let pole = |p: &[u8]| p[..3] == [202, 152, 101];
    // The tallest pole of the grids (half-length 0.5 + 17 · 0.1 = 2.2 m) and the default one.
    let tall = still(registry::CARTPOLE, &[Morphology::new(0.1, 2.2)], true);
    let (top, _) = rows(&tall, w, pole).expect("the pole is drawn");
    assert!(
        top > render::label_band(h),
        "the 2.2 m half-length pole reaches row {top}, inside the label band (0..{})",
        render::label_band(h)
    );
    // Its end shows: white background right above the topmost pole pixel, not the label.
    let row = &tall.rgba[4 * (top as usize - 2) * tall.width as usize..][..4 * w as usize];
    let x = (0..w as usize)
        .find(|&x| pole(&tall.rgba[4 * (top as usize * tall.width as usize + x)..]))
        .unwrap();
    assert_eq!(
        &row[4 * x..4 * x + 3],
        [255, 255, 255],
        "above the pole's end"
    );
    // The default body keeps Gymnasium's own view: its pole is 1 m = 125 px long.
    let default = still(
        registry::CARTPOLE,
        &[default_body(registry::CARTPOLE)],
        false,
    );
    let (top, bottom) = rows(&default, w, pole).unwrap();
    assert!((115..=130).contains(&(bottom - top)), "{top}..{bottom}");
}

#[test]
fn walkers_fill_their_frame_and_fit_below_the_labels() {
    // The side-view tasks (those their `tasks::View` frames standing): their default and their
    // largest global-grid body.
    let side_view = |t: &Task| {
        matches!(
            tasks::environment(*t).map(|e| e.view.framing),
            Ok(tasks::Framing::Standing(_))
        )
    };
    let tasks: Vec<Task> = Task::all().filter(side_view).collect();
    assert!(tasks.contains(&registry::WALKER2D) && tasks.contains(&registry::HOPPER));
    for task in tasks {
        let (w, h) = render::default_size(task);
        // The body's tan (the sky, floor and the pink feet are not).
        let tan = |p: &[u8]| i32::from(p[0]) > i32::from(p[2]) + 60 && p[1] > 100;
        let largest = morph::GridSpec::new(task, registry::GridPreset::Reference)
            .point(17, 17)
            .morph;
        for (body, share) in [(default_body(task), 0.5), (largest, 0.45)] {
            let f = still(task, &[body], false);
            let (top, bottom) = rows(&f, w, tan).expect("the body is drawn");
            let fill = f64::from(bottom - top) / f64::from(h);
            assert!(
                fill >= share,
                "{task} {body}: the body spans rows {top}..{bottom}, {:.0} % of {h}",
                100.0 * fill
            );
            assert!(
                top > render::label_band(h) && bottom < h - 1,
                "{task} {body}: rows {top}..{bottom} leave the frame below the label band"
            );
        }
    }
}

/// The report gallery's frame source draws exactly the clip it is given: the same file as
/// `render_to` with the clip's task, options, controller, bodies, reset, steps, fps, panel size
/// and labels, and the same rewards; a controller it cannot build is a `Failed` clip, which the
/// report survives.
#[test]
fn the_report_frame_source_draws_the_clip_it_is_given() {
    use report::gallery::{Clip, FrameError, FrameSource};
    let dir = tempfile::tempdir().unwrap();
    let task = registry::CARTPOLE;
    let (mlp, params) = controller(task, 4);
    let controller = runfmt::ControllerFile {
        format: runfmt::FORMAT,
        task,
        layout: task.info().network,
        variant: "reference".into(),
        cluster: 0,
        provisional: false,
        params: params.clone(),
    };
    let options = TaskOptions::default();
    let bodies = [default_body(task), other_body(task)];
    let clip = Clip {
        task,
        options: &options,
        controller: &controller,
        bodies: &bodies,
        reset: Reset::Reference,
        steps: 12,
        fps: 25.0,
        panel: (64, 48),
        labels: false,
    };
    let drawn = dir.path().join("clip.gif");
    let rewards = render::Renderer.draw(&clip, &drawn).unwrap();

    let mut req = RenderRequest::new(task);
    (req.max_steps, req.fps, req.width, req.height, req.labels) = (12, 25.0, 64, 48, false);
    let by_hand = dir.path().join("by-hand.gif");
    let mut sink = encode::sink_for_path(&by_hand).unwrap();
    let s = render::render_to(&req, &mlp, &params, &bodies, sink.as_mut()).unwrap();
    drop(sink);
    assert_eq!(
        rewards,
        s.episodes.iter().map(|e| e.reward).collect::<Vec<_>>()
    );
    let (a, b) = (
        std::fs::read(&drawn).unwrap(),
        std::fs::read(&by_hand).unwrap(),
    );
    assert!(
        a == b,
        "the frame source drew another clip than the one asked for ({} bytes, by hand {})",
        a.len(),
        b.len()
    );

    let bad = runfmt::ControllerFile {
        variant: "nonsense".into(),
        ..controller.clone()
    };
    let e = render::Renderer
        .draw(
            &Clip {
                controller: &bad,
                ..clip
            },
            &dir.path().join("bad.gif"),
        )
        .unwrap_err();
    assert!(matches!(e, FrameError::Failed(_)), "{e:?}");
    assert!(e.to_string().contains("nonsense"), "{e}");
}
