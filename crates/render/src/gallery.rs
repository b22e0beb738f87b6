//! The report's gallery: for the largest learning set of each task's set-size series, each
//! cluster's controller on a few of the bodies it owns and on an unseen one, as a short animated
//! montage.
//!
//! Which run: among the finished generalist runs that stop at the threshold with no episode
//! budget (the paper's set-size series), those of the largest set size; of those the lowest
//! seed. Which bodies: up to three of the cluster's own learning cells (its first, middle and
//! last in grid order) and the global grid's far corner (17, 17), which no learning set reaches.

use std::path::{Path, PathBuf};

use experiment::ExperimentConfig;
use morph::Morphology;
use registry::Task;
use runfmt::{ClustersFile, Manifest, Status};
use tasks::{Mlp, NetworkVariant, Reset};

use crate::{encode, Error, RenderRequest};

/// How big the gallery's animations are.
#[derive(Clone, Debug, PartialEq)]
pub struct GalleryOptions {
    /// Steps of each episode shown.
    pub steps: usize,
    /// Frames per second.
    pub fps: f64,
    /// One panel's width and height.
    pub size: (u32, u32),
    /// Owned bodies shown per cluster (besides the unseen one).
    pub own_bodies: usize,
}

impl Default for GalleryOptions {
    fn default() -> Self {
        GalleryOptions {
            steps: 150,
            fps: 10.0,
            size: (160, 120),
            own_bodies: 3,
        }
    }
}

/// One animation of the gallery.
#[derive(Clone, Debug, PartialEq)]
pub struct GalleryItem {
    /// The task.
    pub task: Task,
    /// The run it shows, relative to the gallery's input directory.
    pub run: PathBuf,
    /// The cluster whose controller it shows.
    pub cluster: usize,
    /// The learning-set size of the run.
    pub set_size: usize,
    /// The file, relative to the gallery's output directory.
    pub file: PathBuf,
    /// The bodies, with whether the cluster owns them (was trained on them).
    pub bodies: Vec<(Morphology, bool)>,
    /// Rewards of the episodes shown (as long as `steps`).
    pub rewards: Vec<f64>,
}

fn run_dirs(root: &Path, out: &mut Vec<PathBuf>) {
    if root.join(runfmt::paths::MANIFEST).is_file() {
        out.push(root.to_path_buf());
        return;
    }
    if let Ok(entries) = std::fs::read_dir(root) {
        let mut dirs: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.is_dir())
            .collect();
        dirs.sort();
        for d in dirs {
            run_dirs(&d, out);
        }
    }
}

/// The run each task's gallery shows (see the module docs), with its manifest.
fn chosen_runs(input: &Path) -> Vec<(PathBuf, Manifest<ExperimentConfig>)> {
    let mut dirs = Vec::new();
    run_dirs(input, &mut dirs);
    let mut best: Vec<(PathBuf, Manifest<ExperimentConfig>)> = Vec::new();
    for d in dirs {
        let Ok(m) = Manifest::<ExperimentConfig>::read(&d) else {
            continue;
        };
        let r = &m.config.run;
        // A set-size series run: on the paper's grid (a run learned on a body set has no grid
        // cells to draw its bodies from), the generalist, the threshold stop, no episode cap.
        let series = m.status == Status::Done
            && m.config.bodies.is_none()
            && r.algo == evo::Algo::Generalist
            && r.stop_at_threshold
            && r.max_evaluations.is_none();
        if !series {
            continue;
        }
        match best.iter_mut().find(|(_, b)| b.task == m.task) {
            Some(slot) => {
                if (m.set_size, std::cmp::Reverse(m.seed))
                    > (slot.1.set_size, std::cmp::Reverse(slot.1.seed))
                {
                    *slot = (d, m);
                }
            }
            None => best.push((d, m)),
        }
    }
    best.sort_by_key(|(_, m)| m.task);
    best
}

/// Render the gallery of the runs under `input` into `out` (`TASK-cluster-K.gif`).
///
/// # Errors
/// A file that cannot be read or written, a controller that does not fit, a rendering error.
pub fn gallery(input: &Path, out: &Path, opts: &GalleryOptions) -> Result<Vec<GalleryItem>, Error> {
    let mut items = Vec::new();
    for (run, m) in chosen_runs(input) {
        let ensemble = ClustersFile::read_ensemble(&run)?;
        let grid = m.config.grid_spec();
        let unseen = grid
            .point(morph::GLOBAL_SIDE - 1, morph::GLOBAL_SIDE - 1)
            .morph;
        for (entry, ctrl) in ensemble.clusters.clusters.iter().zip(&ensemble.controllers) {
            let cells = &entry.cells;
            let mut picks: Vec<usize> = match cells.len() {
                0 => vec![],
                n if n <= opts.own_bodies => (0..n).collect(),
                n => (0..opts.own_bodies)
                    .map(|k| k * (n - 1) / (opts.own_bodies - 1).max(1))
                    .collect(),
            };
            picks.dedup();
            let mut bodies: Vec<(Morphology, bool)> = picks
                .iter()
                .map(|&k| (grid.point(cells[k].0, cells[k].1).morph, true))
                .collect();
            bodies.push((unseen, false));
            let variant: NetworkVariant = ctrl
                .variant
                .parse()
                .map_err(|e: String| Error::request("controller", e))?;
            let mlp = Mlp::new(ctrl.layout, variant);
            let mut req = RenderRequest::new(m.task);
            req.options = m.config.options.clone();
            req.reset = Reset::Reference;
            req.max_steps = opts.steps;
            req.fps = opts.fps;
            (req.width, req.height) = opts.size;
            let shown: Vec<Morphology> = bodies.iter().map(|b| b.0).collect();
            let file = PathBuf::from(format!("{}-cluster-{}.gif", m.task, entry.cluster));
            std::fs::create_dir_all(out).map_err(|source| Error::Io {
                path: out.to_path_buf(),
                source,
            })?;
            let mut sink = encode::sink_for_path(&out.join(&file))?;
            let s = crate::render_to(&req, &mlp, &ctrl.params, &shown, sink.as_mut())?;
            items.push(GalleryItem {
                task: m.task,
                run: run.strip_prefix(input).unwrap_or(&run).to_path_buf(),
                cluster: entry.cluster,
                set_size: m.set_size,
                file,
                bodies,
                rewards: s.episodes.iter().map(|e| e.reward).collect(),
            });
        }
    }
    Ok(items)
}

/// Render the gallery of the runs under `input` into `REPORT/gallery/` and append its section
/// to `REPORT/report.md`. When the gallery cannot be made (a machine without EGL, a damaged
/// run file) the section says why instead and the reason is returned: the report stands
/// without it.
///
/// # Errors
/// When `report.md` cannot be read or written, or the disk is full.
pub fn add_to_report(
    input: &Path,
    report: &Path,
    opts: &GalleryOptions,
) -> Result<Option<Error>, Error> {
    let (section, skipped) = match gallery(input, &report.join("gallery"), opts) {
        Ok(items) => (markdown(&items, "gallery", opts.steps), None),
        // A full disk is not a machine that cannot render: the report is not whole.
        Err(e) if e.is_disk_full() => return Err(e),
        Err(e) => (
            format!("## Gallery\n\nNot rendered on this machine: {e}\n"),
            Some(e),
        ),
    };
    let path = report.join("report.md");
    let mut text = std::fs::read_to_string(&path).map_err(|source| Error::Io {
        path: path.clone(),
        source,
    })?;
    text.push('\n');
    text.push_str(&section);
    runfmt::atomic::write_atomic(&path, text.as_bytes())?;
    Ok(skipped)
}

/// The gallery as a Markdown section, `prefix` being the gallery directory relative to the
/// report and `steps` the episode length shown.
pub fn markdown(items: &[GalleryItem], prefix: &str, steps: usize) -> String {
    use std::fmt::Write as _;
    let mut md = String::from("## Gallery\n\n");
    if items.is_empty() {
        md.push_str("No finished run of a set-size series to show.\n");
        return md;
    }
    let _ = writeln!(
        md,
        "For the largest learning set of each task: each cluster's controller on up to three \
         of the bodies it was trained on and on one it never saw (the global grid's far corner), \
         the first {steps} steps from the reference start.\n"
    );
    for it in items {
        let bodies: Vec<String> = it
            .bodies
            .iter()
            .zip(&it.rewards)
            .map(|((b, own), r)| {
                format!(
                    "{b} {} (reward {r:.1})",
                    if *own { "trained on" } else { "unseen" }
                )
            })
            .collect();
        let _ = writeln!(
            md,
            "- {} |M| = {}, cluster {} (`{}`): {}\n\n  ![{} cluster {}]({prefix}/{})\n",
            it.task,
            it.set_size,
            it.cluster,
            it.run.display(),
            bodies.join("; "),
            it.task,
            it.cluster,
            it.file.display()
        );
    }
    md
}
