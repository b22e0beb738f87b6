//! Rendering episodes: the same controller on one or several bodies, stepped in lockstep,
//! sampled at the requested frame rate and drawn panel by panel into a montage.

use std::sync::Arc;

use morph::mjcf::RenderLook;
use morph::Morphology;
use registry::Task;
use tasks::{Env, Episode, Mlp, Reset, TaskEnv, TaskModel, TaskOptions};
use tiny_skia::PixmapMut;

use crate::draw2d::{self, Clouds};
use crate::encode::{FrameSink, VideoInfo};
use crate::mjview::{Effects, MjView, TrackingCamera, MAX_VIEW_SIDE};
use crate::text::Labeller;
use crate::{Error, Frame};

/// Largest montage side accepted (a panel is at most [`MAX_VIEW_SIDE`]).
pub const MAX_SIDE: u32 = 8192;
/// Most bodies in one montage.
pub const MAX_BODIES: usize = 64;
/// Colour of montage cells without a body.
const EMPTY_CELL: [u8; 4] = [32, 32, 32, 255];
/// Seed of the BipedalWalker's clouds (the same sky for every body and run).
const CLOUD_SEED: u64 = 0;

/// What to render: the task and its settings, the episode and the pictures. The bodies and
/// the controller are passed to [`render`] / [`render_to`].
#[derive(Clone, Debug, PartialEq)]
pub struct RenderRequest {
    /// The task.
    pub task: Task,
    /// Its fidelity switches (for MuJoCo tasks the render look is added on top; it leaves the
    /// physics unchanged).
    pub options: TaskOptions,
    /// How each episode starts.
    pub reset: Reset,
    /// Step cap of each episode (the reference's `nStep + 1`: [`Task::n_step`] + 1).
    pub max_steps: usize,
    /// Frames per second of the video. The physics keeps its own rate (CartPole and Biped 50 Hz,
    /// Ant 20 Hz, Walker2d 125 Hz); frame `k` shows the state after step `⌊k / (fps · dt)⌋`
    /// ([`frame_step`]), and the last frame the final state ([`frame_count`]).
    pub fps: f64,
    /// Width of one body's panel (pixels).
    pub width: u32,
    /// Height of one body's panel (pixels).
    pub height: u32,
    /// Label each panel with the body's parameters and the running reward.
    pub labels: bool,
    /// OpenGL effects of the MuJoCo tasks (all off by default: they multiply the cost).
    pub effects: Effects,
    /// Raised to stop the rendering (a signal): checked every step and every frame, it ends
    /// [`render_to`] with [`Error::Interrupted`] and the sink's partial file removed.
    pub stop: Option<StopFlag>,
}

/// The longest episode a render draws (`--steps`), as `rollout --max-steps`.
pub const MAX_STEPS: usize = 10_000_000;

/// A shared flag that stops a rendering when raised; two flags are equal when they are the
/// same flag.
#[derive(Clone, Debug, Default)]
pub struct StopFlag(pub std::sync::Arc<std::sync::atomic::AtomicBool>);

impl PartialEq for StopFlag {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0)
    }
}

impl RenderRequest {
    /// The defaults for `task`: the authors' options and reference reset, `n_step + 1` steps,
    /// [`default_fps`], [`default_size`], labels on, no OpenGL effects.
    pub fn new(task: Task) -> RenderRequest {
        let (width, height) = default_size(task);
        RenderRequest {
            task,
            options: TaskOptions::default(),
            reset: Reset::Reference,
            max_steps: task.info().max_steps(),
            fps: default_fps(task),
            width,
            height,
            labels: true,
            effects: Effects::default(),
            stop: None,
        }
    }

    fn stopped(&self) -> Result<(), Error> {
        match &self.stop {
            Some(f) if f.0.load(std::sync::atomic::Ordering::Relaxed) => Err(Error::Interrupted),
            _ => Ok(()),
        }
    }

    fn check(&self, bodies: &[Morphology]) -> Result<(), Error> {
        if bodies.is_empty() || bodies.len() > MAX_BODIES {
            return Err(Error::request(
                "bodies",
                format!("{} given: between 1 and {MAX_BODIES}", bodies.len()),
            ));
        }
        if self.max_steps > MAX_STEPS {
            return Err(Error::request(
                "steps",
                format!(
                    "{} must be at most {MAX_STEPS} (0 draws the reset state)",
                    self.max_steps
                ),
            ));
        }
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0) {
            return Err(Error::request(
                "fps",
                format!("{} must be in (0, 1000]", self.fps),
            ));
        }
        let (cols, rows) = grid(bodies.len());
        let ok = |side: u32, n: usize| {
            side > 0 && side <= MAX_VIEW_SIDE && side as u64 * n as u64 <= u64::from(MAX_SIDE)
        };
        if !ok(self.width, cols) || !ok(self.height, rows) {
            return Err(Error::request(
                "size",
                format!(
                    "{}×{} panels in a {cols}×{rows} grid: panels at most \
                     {MAX_VIEW_SIDE}×{MAX_VIEW_SIDE}, the montage at most {MAX_SIDE}×{MAX_SIDE}",
                    self.width, self.height
                ),
            ));
        }
        Ok(())
    }
}

/// A video's default frame rate for `task` (its `tasks::View`): the physics rate where it is
/// at most 50 Hz, else a whole fraction of it (CartPole 50, Walker2d 25). 25 for a task
/// without an environment.
pub fn default_fps(task: Task) -> f64 {
    view(task).map_or(25.0, |v| v.fps)
}

/// The default picture size of `task` (its `tasks::View`): Gymnasium's 600×400 for the 2-D
/// tasks, 480×480 for the MuJoCo ones.
pub fn default_size(task: Task) -> (u32, u32) {
    view(task).map_or((480, 480), |v| v.size)
}

/// Seconds of simulated time per environment step (the same for every body of a task).
pub fn step_seconds(task: Task) -> f64 {
    view(task).map_or(0.02, |v| v.step_seconds)
}

/// What the task's environment entry says about pictures of it.
fn view(task: Task) -> Option<&'static tasks::View> {
    tasks::environment(task).ok().map(|e| &e.view)
}

/// Columns and rows of a montage of `n` panels: as square as possible, filled row by row.
pub fn grid(n: usize) -> (usize, usize) {
    let n = n.max(1);
    let mut cols = 1;
    while cols * cols < n {
        cols += 1;
    }
    (cols, n.div_ceil(cols))
}

/// Where panel `i` of `n` sits: `(x, y)` of its top-left corner in a montage of `w × h`
/// panels.
pub fn panel_origin(i: usize, n: usize, w: u32, h: u32) -> (u32, u32) {
    let (cols, _) = grid(n);
    ((i % cols) as u32 * w, (i / cols) as u32 * h)
}

/// The state index frame `k` shows, at `fps` frames per second and `dt` seconds a step.
pub fn frame_step(k: usize, fps: f64, dt: f64) -> usize {
    (k as f64 / (fps * dt) + 1e-9).floor() as usize
}

/// How many frames an episode of `steps` steps gives: the reset state, then one every
/// `1/fps` s, the last one showing the final state (a partial interval at the end still gets
/// its frame).
pub fn frame_count(steps: usize, fps: f64, dt: f64) -> usize {
    (steps as f64 * dt * fps - 1e-9).ceil().max(0.0) as usize + 1
}

/// What was rendered.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Each body's episode, in the order given (bit-identical to `tasks::run_episode`'s).
    pub episodes: Vec<Episode>,
    /// Frames written.
    pub frames: usize,
    /// Montage width (pixels).
    pub width: u32,
    /// Montage height (pixels).
    pub height: u32,
}

/// One body's episode: the env, the controller's buffers and the running totals. Stepping
/// allocates nothing.
struct Runner {
    env: TaskEnv,
    obs: Vec<f64>,
    hidden: Vec<f64>,
    act: Vec<f64>,
    ep: Episode,
    done: bool,
}

impl Runner {
    fn new(model: &TaskModel, policy: &Mlp, params: &[f64]) -> Result<Runner, Error> {
        let env = model.make_env()?;
        policy.check(params).map_err(tasks::Error::from)?;
        let [i, h, o] = policy.layout;
        if (i, o) != (env.obs_dim(), env.act_dim()) {
            return Err(Error::request(
                "controller",
                format!(
                    "is a {:?} network but {} observes {} values and takes {} actions",
                    policy.layout,
                    model.task(),
                    env.obs_dim(),
                    env.act_dim()
                ),
            ));
        }
        Ok(Runner {
            env,
            obs: vec![0.0; i],
            hidden: vec![0.0; h],
            act: vec![0.0; o],
            ep: Episode {
                reward: 0.0,
                steps: 0,
                terminated: false,
                unstable: false,
            },
            done: false,
        })
    }

    fn reset(&mut self, reset: Reset, max_steps: usize) -> Result<(), Error> {
        self.env.reset(reset, &mut self.obs)?;
        self.ep = Episode {
            reward: 0.0,
            steps: 0,
            terminated: false,
            unstable: false,
        };
        self.done = max_steps == 0;
        Ok(())
    }

    /// One step of `tasks::run_episode`'s loop, in its order.
    fn step(&mut self, policy: &Mlp, params: &[f64], max_steps: usize) -> Result<(), Error> {
        if self.done {
            return Ok(());
        }
        policy.forward(params, &self.obs, &mut self.hidden, &mut self.act);
        let s = self.env.step(&self.act, &mut self.obs)?;
        self.ep.steps += 1;
        if s.unstable {
            self.ep.unstable = true;
            self.done = true;
        } else {
            self.ep.reward += s.reward;
            if s.terminated {
                self.ep.terminated = true;
                self.done = true;
            }
        }
        if self.ep.steps >= max_steps {
            self.done = true;
        }
        Ok(())
    }
}

/// Draws one body's panel.
enum Painter {
    CartPole { half_length: f64, zoom: f64 },
    Biped { clouds: Box<Clouds> },
    Mujoco(Box<MjView>),
}

fn pixmap(rgba: &mut [u8], w: u32, h: u32) -> Result<PixmapMut<'_>, Error> {
    PixmapMut::from_bytes(rgba, w, h)
        .ok_or_else(|| Error::request("panel", format!("{w}×{h} cannot be drawn")))
}

impl Painter {
    fn paint(&mut self, env: &TaskEnv, w: u32, h: u32, rgba: &mut [u8]) -> Result<(), Error> {
        let mismatch = || Error::request("painter", "does not match the environment");
        match self {
            Painter::CartPole { half_length, zoom } => {
                let e = env
                    .downcast_ref::<tasks::cartpole::CartPoleEnv>()
                    .ok_or_else(mismatch)?;
                draw2d::cartpole(&mut pixmap(rgba, w, h)?, e.state(), *half_length, *zoom);
            }
            Painter::Biped { clouds } => {
                let e = env
                    .downcast_ref::<tasks::biped::BipedEnv>()
                    .ok_or_else(mismatch)?;
                draw2d::biped(&mut pixmap(rgba, w, h)?, e, clouds)?;
            }
            Painter::Mujoco(view) => view.render(env.mujoco_data().ok_or_else(mismatch)?, rgba)?,
        }
        Ok(())
    }
}

/// The tracking camera of a MuJoCo task, far enough for the largest of `bodies` (so that in a
/// montage every body is seen from the same distance and sizes compare).
pub fn camera(task: Task, model: &mujoco::Model, bodies: &[Morphology]) -> TrackingCamera {
    let body = model
        .body_id("torso")
        .unwrap_or(usize::from(model.nbody() > 1));
    let widest = |f: fn(Morphology) -> f64| bodies.iter().map(|&m| f(m)).fold(0.0, f64::max);
    match view(task).map(|v| v.framing) {
        Some(tasks::Framing::Reach(reach)) => TrackingCamera {
            body,
            lift: 0.0,
            distance: 2.75 * widest(reach),
            azimuth: 90.0,
            elevation: -25.0,
        },
        Some(tasks::Framing::Standing(height)) => side_view(body, model, widest(height)),
        Some(tasks::Framing::Flat) | None => {
            // A task without its own framing: MuJoCo's own size of the (largest) model,
            // `stat.extent`, seen from the side at MuJoCo's default free-camera distance.
            TrackingCamera {
                body,
                lift: 0.0,
                distance: 1.5 * model.extent(),
                azimuth: 90.0,
                elevation: -15.0,
            }
        }
    }
}

/// A side view of a planar body `height` tall standing on the floor (Walker2d, Hopper): the
/// centre of mass of such a body lies about a third of its height up, so the camera looks
/// WALKER_LIFT heights above it, near the middle of the body, from where half the picture's
/// height spans WALKER_FIT heights (the model's vertical field of view at the look-at
/// distance).
fn side_view(body: usize, model: &mujoco::Model, height: f64) -> TrackingCamera {
    let half_fov = (f64::from(model.fovy()) / 2.0).to_radians();
    TrackingCamera {
        body,
        lift: WALKER_LIFT * height,
        distance: WALKER_FIT * height / half_fov.tan(),
        azimuth: 90.0,
        elevation: -15.0,
    }
}

/// Half the picture's height in standing heights of the tallest Walker2d or Hopper body: the
/// standing body fills about 60 % of the picture's height, its head below the labels.
const WALKER_FIT: f64 = 0.8;
/// How far above a Walker2d's or Hopper's centre of mass the camera looks, in standing heights.
const WALKER_LIFT: f64 = 0.2;

/// Short names of a task's two parameters, for labels.
fn short_names(task: Task) -> [&'static str; 2] {
    view(task).map_or_else(|| task.info().params().map(|p| p.name), |v| v.short_names)
}

/// Most decimals a label prints before it falls back to the shortest round-trip form.
const MAX_DECIMALS: usize = 9;

/// Decimals of a grid step: the fewest that write it exactly (0.025 → 3, 0.1 → 1, 2 → 0).
fn step_decimals(step: f64) -> usize {
    (0..=MAX_DECIMALS)
        .find(|&d| {
            let scale = 10f64.powi(d as i32);
            ((step * scale).round() / scale - step).abs() <= 1e-9 * step.abs().max(1e-12)
        })
        .unwrap_or(MAX_DECIMALS)
}

/// Decimals parameter `axis` of `task` is written with: those of its finest grid step over
/// the presets, so every value of an axis has the same number of digits.
pub fn param_decimals(task: Task, axis: usize) -> usize {
    registry::GridPreset::ALL
        .iter()
        .map(|&p| step_decimals(task.info().grid(p).step[axis]))
        .max()
        .unwrap_or(0)
}

/// `value` with at least `decimals` decimals and as many more as it needs to read back as the
/// same number (a grid value is never rounded; an off-grid one keeps its digits).
pub fn format_param(value: f64, decimals: usize) -> String {
    (decimals..=MAX_DECIMALS)
        .map(|d| format!("{value:.d$}"))
        .find(|s| s.parse::<f64>() == Ok(value))
        .unwrap_or_else(|| value.to_string())
}

/// The label of a body of a space with more parameters: the parameters that differ from the
/// gym default body (all of them if none does), each with its column name and unit, e.g.
/// `"front_left_lower_leg 0.1 m"`; at most four, then `…`.
fn limb_label(task: Task, m: Morphology) -> String {
    let Some(space) = task.info().spaces.get(m.space()) else {
        return m.to_string();
    };
    let shown: Vec<String> = space
        .params
        .iter()
        .zip(m.values())
        .filter(|(p, v)| **v != p.default)
        .map(|(p, v)| format!("{} {} {}", p.column, format_param(*v, 2), p.unit))
        .collect();
    match shown.len() {
        0 => format!("{} (gym default)", space.name),
        1..=4 => shown.join(" · "),
        _ => format!("{} · …", shown[..4].join(" · ")),
    }
}

/// The label of a body: short parameter names, values at the parameter's own precision
/// ([`param_decimals`], [`format_param`]) and units from the registry, e.g.
/// `"mass 0.1 kg · half-length 0.5 m"` (CartPole) or `"thigh 0.225 m · leg 0.25 m"`
/// (Walker2d).
pub fn body_label(task: Task, m: Morphology) -> String {
    if !m.is_paper() {
        return limb_label(task, m);
    }
    let [a, b] = short_names(task);
    let [pa, pb] = task.info().params();
    let v = |value: f64, axis: usize| format_param(value, param_decimals(task, axis));
    format!(
        "{a} {} {} · {b} {} {}",
        v(m[0], 0),
        pa.unit,
        v(m[1], 1),
        pb.unit
    )
}

fn reward_label(ep: &Episode, done: bool) -> String {
    let end = if !done {
        ""
    } else if ep.unstable {
        " · unstable"
    } else if ep.terminated {
        " · ended"
    } else {
        ""
    };
    format!("R {:.1}{end}", ep.reward)
}

/// One body in the montage.
struct Panel {
    runner: Runner,
    painter: Painter,
    label: String,
    rgba: Vec<u8>,
    /// The state index last painted (`None` before the first paint).
    painted: Option<usize>,
}

/// The options a MuJoCo body is compiled with for rendering: the request's plus the render look.
fn render_options(req: &RenderRequest) -> TaskOptions {
    with_render_look(req.task, &req.options, req.width, req.height)
}

/// `opts` with the render look of a `width × height` view for `task` (MuJoCo's offscreen
/// buffer, floor, light and colours in the MJCF; the physics is unchanged bit for bit). Build
/// the model a [`Viewer`] draws from these options.
pub fn with_render_look(task: Task, opts: &TaskOptions, width: u32, height: u32) -> TaskOptions {
    let mut o = opts.clone();
    if let Some(set) = view(task).and_then(|v| v.render_look) {
        set(&mut o, RenderLook { width, height });
    }
    o
}

/// Render the controller `params` (network `policy`) on each of `bodies` into `sink`: one
/// panel per body, side by side in a grid ([`grid`], [`panel_origin`]), every panel kept on
/// its last frame once its episode has ended, until the longest has.
///
/// The episodes are run once without drawing to know their lengths (the frame count goes to
/// [`FrameSink::begin`]), then again while drawing; both runs are the same deterministic
/// episode. The per-step loop allocates nothing; frames are drawn into reused buffers.
///
/// # Errors
/// [`Error::Request`] for an unusable request or a controller that does not fit the task;
/// [`Error::Task`] / [`Error::Morph`] for impossible bodies; [`Error::Gl`] when MuJoCo tasks
/// cannot get an OpenGL context; the sink's errors.
pub fn render_to(
    req: &RenderRequest,
    policy: &Mlp,
    params: &[f64],
    bodies: &[Morphology],
    sink: &mut dyn FrameSink,
) -> Result<Summary, Error> {
    req.check(bodies)?;
    let opts = render_options(req);
    let models = bodies
        .iter()
        .map(|&m| TaskModel::build(req.task, m, &opts))
        .collect::<Result<Vec<_>, _>>()?;

    // Pass 1: episode lengths and rewards.
    let mut episodes = Vec::with_capacity(bodies.len());
    for model in &models {
        let mut r = Runner::new(model, policy, params)?;
        r.reset(req.reset, req.max_steps)?;
        while !r.done {
            req.stopped()?;
            r.step(policy, params, req.max_steps)?;
        }
        episodes.push(r.ep);
    }
    let dt = models
        .first()
        .map_or_else(|| step_seconds(req.task), |m| m.dt());
    let longest = episodes.iter().map(|e| e.steps).max().unwrap_or(0);
    let frames = frame_count(longest, req.fps, dt);

    // Pass 2: draw.
    let (w, h) = (req.width, req.height);
    // The 2-D CartPole view fits the tallest pole of the montage below the labels, so that
    // every panel has the same scale and sizes compare (as the MuJoCo camera does).
    let top = f64::from(if req.labels { label_band(h) } else { 0 }) + TOP_MARGIN * f64::from(h);
    let tallest = bodies.iter().map(|m| m[1]).fold(0.0, f64::max);
    let cartpole_zoom = draw2d::cartpole_zoom(w, h, tallest, top);
    let mut panels = Vec::with_capacity(bodies.len());
    for (model, &m) in models.iter().zip(bodies) {
        let mut runner = Runner::new(model, policy, params)?;
        runner.reset(req.reset, req.max_steps)?;
        let painter = match (model.mujoco(), model.task()) {
            (Some(mj), _) => Painter::Mujoco(Box::new(mujoco_view(req, mj, bodies)?)),
            (None, registry::CARTPOLE) => Painter::CartPole {
                half_length: m[1],
                zoom: cartpole_zoom,
            },
            (None, registry::BIPED) => Painter::Biped {
                clouds: Box::new(Clouds::new(CLOUD_SEED)),
            },
            (None, other) => {
                return Err(Error::request(
                    "task",
                    format!("{other} has no renderer (add a painter to render::episode)"),
                ))
            }
        };
        panels.push(Panel {
            runner,
            painter,
            label: body_label(req.task, m),
            rgba: vec![0; 4 * w as usize * h as usize],
            painted: None,
        });
    }
    let labeller = if req.labels {
        Some(Labeller::new()?)
    } else {
        None
    };
    let (cols, rows) = grid(bodies.len());
    let mut frame = Frame::filled(cols as u32 * w, rows as u32 * h, EMPTY_CELL);
    sink.begin(&VideoInfo {
        width: frame.width,
        height: frame.height,
        fps: req.fps,
        frames,
    })?;
    for k in 0..frames {
        req.stopped()?;
        let target = frame_step(k, req.fps, dt);
        for (i, p) in panels.iter_mut().enumerate() {
            while !p.runner.done && p.runner.ep.steps < target {
                p.runner.step(policy, params, req.max_steps)?;
            }
            let at = p.runner.ep.steps;
            if p.painted != Some(at) {
                p.painter.paint(&p.runner.env, w, h, &mut p.rgba)?;
                if let Some(l) = &labeller {
                    label(l, &mut p.rgba, w, h, &p.label, &p.runner);
                }
                p.painted = Some(at);
            }
            blit(
                &mut frame,
                &p.rgba,
                panel_origin(i, bodies.len(), w, h),
                w,
                h,
            );
        }
        sink.frame(&frame)?;
    }
    sink.finish()?;
    // The drawn episodes are the planned ones (same deterministic loop).
    debug_assert!(panels
        .iter()
        .zip(&episodes)
        .all(|(p, e)| p.runner.ep.steps == e.steps));
    Ok(Summary {
        episodes,
        frames,
        width: frame.width,
        height: frame.height,
    })
}

/// [`render_to`] into memory: every frame.
///
/// # Errors
/// As [`render_to`].
pub fn render(
    req: &RenderRequest,
    policy: &Mlp,
    params: &[f64],
    bodies: &[Morphology],
) -> Result<(Vec<Frame>, Summary), Error> {
    let mut frames = Vec::new();
    let summary = render_to(req, policy, params, bodies, &mut frames)?;
    Ok((frames, summary))
}

fn mujoco_view(
    req: &RenderRequest,
    model: &Arc<mujoco::Model>,
    bodies: &[Morphology],
) -> Result<MjView, Error> {
    let cam = camera(req.task, model, bodies);
    MjView::new(Arc::clone(model), req.width, req.height, cam, req.effects)
}

/// Font size of the labels on a panel `h` pixels high.
fn label_size(h: u32) -> f32 {
    (h as f32 / 22.0).clamp(8.0, 24.0)
}

/// Pixel rows from the top of a panel `h` pixels high that its labels may cover (both lines
/// with their backgrounds, rounded up); the framing keeps the bodies below it.
pub fn label_band(h: u32) -> u32 {
    // Half a size of padding, the second line 1.35 sizes down, a line's box at most 1.2 sizes
    // high plus a fifth of a size of background padding.
    (3.3 * label_size(h)).ceil() as u32
}

/// Margin between the label band (or the top edge) and the tallest body, as a share of the
/// panel's height.
const TOP_MARGIN: f64 = 0.03;

/// Two lines in the panel's top-left corner: the body, then the running reward.
fn label(l: &Labeller, rgba: &mut [u8], w: u32, h: u32, body: &str, r: &Runner) {
    let size = label_size(h);
    let (fg, bg) = ([255, 255, 255, 255], Some([0, 0, 0, 140]));
    let pad = size / 2.0;
    l.draw(rgba, w, h, (pad, pad), size, body, fg, bg);
    let text = reward_label(&r.ep, r.done);
    l.draw(rgba, w, h, (pad, pad + 1.35 * size), size, &text, fg, bg);
}

/// Copy a `w × h` panel into `frame` at `origin`.
fn blit(frame: &mut Frame, panel: &[u8], origin: (u32, u32), w: u32, h: u32) {
    let fw = frame.width as usize;
    let row = 4 * w as usize;
    for (y, src) in panel.chunks_exact(row).enumerate().take(h as usize) {
        let start = 4 * ((origin.1 as usize + y) * fw + origin.0 as usize);
        frame.rgba[start..start + row].copy_from_slice(src);
    }
}

/// Draws the current state of one body's environment as one picture, as a Gymnasium env's
/// `render()` does (the Python package's `render_mode="rgb_array"`): the same painters as
/// [`render_to`], without labels, the MuJoCo camera framed for this body.
pub struct Viewer {
    painter: Painter,
    width: u32,
    height: u32,
    rgba: Vec<u8>,
}

impl Viewer {
    /// A `width × height` view of `model`'s body. For a MuJoCo task the model must have been
    /// built from [`with_render_look`] options of the same size.
    ///
    /// # Errors
    /// [`Error::Request`] for an empty or huge size or a task without a painter; [`Error::Gl`]
    /// when no offscreen OpenGL context can be made.
    pub fn new(model: &TaskModel, width: u32, height: u32) -> Result<Viewer, Error> {
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            return Err(Error::request(
                "size",
                format!("{width}×{height}: give 1 to {MAX_SIDE} pixels each way"),
            ));
        }
        let m = model.morphology();
        let painter = match (model.mujoco(), model.task()) {
            (Some(mj), task) => Painter::Mujoco(Box::new(MjView::new(
                Arc::clone(mj),
                width,
                height,
                camera(task, mj, &[m]),
                crate::Effects::default(),
            )?)),
            (None, registry::CARTPOLE) => {
                let top = TOP_MARGIN * f64::from(height);
                Painter::CartPole {
                    half_length: m[1],
                    zoom: draw2d::cartpole_zoom(width, height, m[1], top),
                }
            }
            (None, registry::BIPED) => Painter::Biped {
                clouds: Box::new(Clouds::new(CLOUD_SEED)),
            },
            (None, other) => {
                return Err(Error::request(
                    "task",
                    format!("{other} has no renderer (add a painter to render::episode)"),
                ))
            }
        };
        Ok(Viewer {
            painter,
            width,
            height,
            rgba: vec![0; 4 * width as usize * height as usize],
        })
    }

    /// Width and height in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Draw `env`'s current state; the picture is `width × height × 4` RGBA bytes, rows from
    /// the top.
    ///
    /// # Errors
    /// [`Error::Request`] for an environment of another task than the viewer's; [`Error::Gl`]
    /// when drawing fails.
    pub fn draw(&mut self, env: &TaskEnv) -> Result<&[u8], Error> {
        self.painter
            .paint(env, self.width, self.height, &mut self.rgba)?;
        Ok(&self.rgba)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_are_nearly_square() {
        assert_eq!(grid(1), (1, 1));
        assert_eq!(grid(2), (2, 1));
        assert_eq!(grid(3), (2, 2));
        assert_eq!(grid(4), (2, 2));
        assert_eq!(grid(5), (3, 2));
        assert_eq!(grid(9), (3, 3));
        assert_eq!(grid(10), (4, 3));
        assert_eq!(panel_origin(4, 5, 10, 20), (10, 20));
    }

    #[test]
    fn frames_sample_the_physics_rate() {
        // Walker2d: 125 Hz physics, 25 fps: every fifth step.
        let dt = step_seconds(registry::WALKER2D);
        assert_eq!(
            (0..4).map(|k| frame_step(k, 25.0, dt)).collect::<Vec<_>>(),
            [0, 5, 10, 15]
        );
        assert_eq!(frame_count(1000, 25.0, dt), 201);
        assert_eq!(frame_count(1001, 25.0, dt), 202);
        assert_eq!(frame_count(0, 25.0, dt), 1);
        // Ant at its own 20 Hz: one frame per step, plus the reset state.
        let dt = step_seconds(registry::ANT);
        assert_eq!(frame_step(7, 20.0, dt), 7);
        assert_eq!(frame_count(10, 20.0, dt), 11);
        // Faster than the physics: states repeat.
        assert_eq!(frame_step(1, 100.0, 0.02), 0);
        assert_eq!(frame_step(2, 100.0, 0.02), 1);
    }

    #[test]
    fn a_per_limb_body_is_labelled_by_the_limbs_that_differ() {
        let legs = |v: &[f64]| Morphology::in_space(1, v).unwrap();
        let short = legs(&[0.2, 0.1, 0.2, 0.4, 0.2, 0.4, 0.2, 0.4]);
        assert_eq!(
            body_label(registry::ANT, short),
            "front_left_lower_leg 0.10 m"
        );
        let back = legs(&[0.2, 0.4, 0.2, 0.4, 0.2, 0.4, 0.2, 0.1]);
        assert_eq!(
            body_label(registry::ANT, back),
            "back_right_lower_leg 0.10 m"
        );
        let default = legs(&[0.2, 0.4, 0.2, 0.4, 0.2, 0.4, 0.2, 0.4]);
        assert_eq!(body_label(registry::ANT, default), "per-leg (gym default)");
    }

    #[test]
    fn labels_carry_units_and_the_parameters_own_precision() {
        assert_eq!(
            body_label(registry::CARTPOLE, Morphology::new(0.1, 0.5)),
            "mass 0.1 kg · half-length 0.5 m"
        );
        assert_eq!(
            body_label(registry::CARTPOLE, Morphology::new(1.8, 2.2)),
            "mass 1.8 kg · half-length 2.2 m"
        );
        // Walker2d's thigh grid steps by 0.025: 0.225 stays 0.225, every thigh has 3 decimals.
        assert_eq!(
            body_label(registry::WALKER2D, Morphology::new(0.225, 0.25)),
            "thigh 0.225 m · leg 0.25 m"
        );
        assert_eq!(
            body_label(registry::WALKER2D, Morphology::new(0.45, 0.5)),
            "thigh 0.450 m · leg 0.50 m"
        );
        assert_eq!(
            body_label(registry::ANT, Morphology::new(0.2, 0.4)),
            "upper 0.2 m · lower 0.4 m"
        );
        assert_eq!(
            body_label(registry::BIPED, Morphology::new(8.0, 34.0)),
            "width 8 px · height 34 px"
        );
        // Off the grid: the digits stay.
        assert_eq!(
            body_label(registry::WALKER2D, Morphology::new(0.2251, 0.25)),
            "thigh 0.2251 m · leg 0.25 m"
        );
    }

    #[test]
    fn every_grid_value_reads_back_from_its_label() {
        for task in registry::Task::all() {
            for preset in registry::GridPreset::ALL {
                for p in morph::GridSpec::new(task, preset).global() {
                    let label = body_label(task, p.morph);
                    let numbers: Vec<f64> = label
                        .split(' ')
                        .filter_map(|w| w.parse::<f64>().ok())
                        .collect();
                    assert_eq!(
                        numbers,
                        [p.morph[0], p.morph[1]],
                        "{task} {preset}: {label}"
                    );
                }
            }
        }
    }
}
