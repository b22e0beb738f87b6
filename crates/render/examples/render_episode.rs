//! Render a controller on one or several bodies of a task.
//!
//! ```text
//! cargo run -p render --example render_episode -- TASK OUT [P1,P2 ...] [--size WxH] [--fps F]
//!     [--steps N] [--seed S] [--params FILE]
//! ```
//!
//! Without `--params` the controller's weights are drawn from N(0, 0.5²) with `--seed`
//! (default 1): a random controller, which is enough to see the bodies move. `--params FILE`
//! reads a JSON array of numbers.

use std::path::PathBuf;
use std::time::Instant;

use morph::Morphology;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use registry::Task;
use render::{encode, RenderRequest};
use tasks::{Mlp, NetworkVariant};

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let task: Task = args.next().ok_or("usage: TASK OUT [P1,P2 ...]")?.parse()?;
    let out = PathBuf::from(args.next().ok_or("usage: TASK OUT [P1,P2 ...]")?);
    let mut req = RenderRequest::new(task);
    let mut bodies = Vec::new();
    let mut seed = 1;
    let mut params: Option<Vec<f64>> = None;
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--size" => {
                let v = value()?;
                let (w, h) = v.split_once('x').ok_or("--size WxH")?;
                (req.width, req.height) = (w.parse()?, h.parse()?);
            }
            "--fps" => req.fps = value()?.parse()?,
            "--steps" => req.max_steps = value()?.parse()?,
            "--seed" => seed = value()?.parse()?,
            "--params" => params = Some(serde_json::from_str(&std::fs::read_to_string(value()?)?)?),
            "--shadows" => req.effects.shadows = true,
            "--skybox" => req.effects.skybox = true,
            "--reflections" => req.effects.reflections = true,
            body => {
                let (p1, p2) = body
                    .split_once(',')
                    .ok_or(format!("body `{body}`: P1,P2"))?;
                bodies.push(Morphology::new(p1.parse()?, p2.parse()?));
            }
        }
    }
    if bodies.is_empty() {
        bodies.push(
            morph::GridSpec::new(task, registry::GridPreset::Reference)
                .default_point()
                .morph,
        );
    }
    let mlp = Mlp::new(task.info().network, NetworkVariant::Reference);
    let params = params.unwrap_or_else(|| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = Normal::new(0.0, 0.5).expect("valid normal");
        (0..mlp.n_params()).map(|_| n.sample(&mut rng)).collect()
    });
    let mut sink = encode::sink_for_path(&out)?;
    let t = Instant::now();
    let s = render::render_to(&req, &mlp, &params, &bodies, sink.as_mut())?;
    let secs = t.elapsed().as_secs_f64();
    println!(
        "{}: {} frames of {}×{} in {secs:.2} s ({:.1} ms a frame)",
        out.display(),
        s.frames,
        s.width,
        s.height,
        1e3 * secs / s.frames as f64
    );
    for (m, e) in bodies.iter().zip(&s.episodes) {
        println!("  {m}: reward {:.2} in {} steps", e.reward, e.steps);
    }
    Ok(())
}
