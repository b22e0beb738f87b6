//! The gallery's choice and layout, without a GL context: a fake [`FrameSource`] records every
//! clip it is asked for and writes a tiny file, so the test sees which runs, controllers and
//! bodies the gallery picks, in which order and size, under which file names, and the section
//! of `report.md` it writes — and what happens when the source cannot draw.

use std::fs;
use std::path::{Path, PathBuf};

use config::{ExperimentConfig, Reset};
use morph::{GridSpec, Morphology};
use registry::Task;
use report::gallery::{self, Clip, FrameError, FrameSource, GalleryOptions};
use runfmt::{ClusterEntry, ClustersFile, ControllerFile, Manifest, Status};

/// A run to write.
#[derive(Clone)]
struct Spec {
    task: Task,
    size: usize,
    seed: u64,
    clusters: usize,
    algo: evo::Algo,
    status: Status,
    stop_at_threshold: bool,
    max_evaluations: Option<u64>,
}

impl Spec {
    fn series(task: Task, size: usize, seed: u64, clusters: usize) -> Spec {
        Spec {
            task,
            size,
            seed,
            clusters,
            algo: evo::Algo::Generalist,
            status: Status::Done,
            stop_at_threshold: true,
            max_evaluations: None,
        }
    }
}

/// Every weight of a run's cluster's controller: tells which controller reached the source.
fn weight(seed: u64, cluster: usize) -> f64 {
    seed as f64 * 10.0 + cluster as f64
}

/// The learning cells of a `size` run split into `clusters` even chunks, as `write_run` does.
fn cluster_cells(task: Task, size: usize, clusters: usize) -> Vec<Vec<(usize, usize)>> {
    let learning = GridSpec::new(task, registry::GridPreset::Reference)
        .learning(size)
        .unwrap();
    let chunk = learning.len().div_ceil(clusters);
    learning
        .chunks(chunk)
        .map(|c| c.iter().map(|p| (p.i, p.j)).collect())
        .collect()
}

/// A run directory with a typed manifest, `clusters.json` and its controllers (and nothing a
/// gallery does not read).
fn write_run(root: &Path, name: &str, s: &Spec) -> PathBuf {
    let cells = cluster_cells(s.task, s.size, s.clusters);
    write_run_on(root, name, s, None, cells)
}

/// A run learned on `set` (its cells `(k, 0)`, split into `clusters` even chunks).
fn write_body_run(root: &Path, name: &str, s: &Spec, set: &morph::BodySet) -> PathBuf {
    let n = set.bodies.len();
    let cells: Vec<(usize, usize)> = (0..n).map(|k| (k, 0)).collect();
    let chunks = cells
        .chunks(n.div_ceil(s.clusters))
        .map(<[_]>::to_vec)
        .collect();
    let spec = Spec {
        size: n,
        ..s.clone()
    };
    write_run_on(
        root,
        name,
        &spec,
        Some(config::bodies::LearningBodies::of(set)),
        chunks,
    )
}

fn write_run_on(
    root: &Path,
    name: &str,
    s: &Spec,
    learning: Option<config::bodies::LearningBodies>,
    cells: Vec<Vec<(usize, usize)>>,
) -> PathBuf {
    let dir = root.join(name);
    fs::create_dir_all(dir.join("controllers")).unwrap();
    let mut config = ExperimentConfig::for_task(s.task);
    config.set_size = s.size;
    if learning.is_some() {
        config.bodies = learning;
        config.nearest = config::NearestMetric::Span;
    }
    config.run.algo = s.algo;
    config.run.seed = s.seed;
    config.run.stop_at_threshold = s.stop_at_threshold;
    config.run.max_evaluations = s.max_evaluations;
    let mut manifest = Manifest {
        format: runfmt::FORMAT,
        status: s.status,
        task: s.task,
        algo: s.algo,
        schedule: config.run.schedule,
        set_size: s.size,
        seed: s.seed,
        generations: config.run.generations,
        threshold: config.run.threshold,
        grid: config.grid_spec(),
        nearest: None,
        config,
        config_hash: String::new(),
        versions: runfmt::Versions {
            generalist: "0.1.0".into(),
            git: "test".into(),
            rustc: "test".into(),
            profile: "test".into(),
            mujoco: "2.2.2".into(),
            box2d: "2.4.1".into(),
        },
        summary: (s.status == Status::Done).then_some(runfmt::Summary {
            clusters: s.clusters,
            generations: 10,
            evaluations: 100,
            wall_s: 1.0,
            generalist_mean: 900.0,
            unstable_episodes: 0,
            env_steps: 0,
            stop: None,
        }),
        failure: None,
        interrupted: None,
    };
    manifest.rehash().unwrap();
    manifest.write(&dir).unwrap();
    let layout = s.task.info().network;
    let [i, h, o] = layout;
    let n = (i + 1) * h + (h + 1) * o;
    let mut entries = Vec::new();
    for (c, cells) in cells.into_iter().enumerate() {
        let file = format!("controllers/cluster-{c}.json");
        ControllerFile {
            format: runfmt::FORMAT,
            task: s.task,
            layout,
            variant: "reference".into(),
            cluster: c,
            provisional: false,
            params: vec![weight(s.seed, c); n],
        }
        .write(&dir.join(&file))
        .unwrap();
        entries.push(ClusterEntry {
            cluster: c,
            controller: file,
            cells,
            generations: 10,
            evaluations: 100,
            generalist_mean: 900.0,
            stop: Some(evo::StopReason::Threshold),
        });
    }
    ClustersFile {
        format: runfmt::FORMAT,
        provisional: false,
        clusters: entries,
        unassigned: Vec::new(),
    }
    .write(&dir)
    .unwrap();
    dir
}

/// One clip as the fake source saw it.
#[derive(Clone, Debug, PartialEq)]
struct Seen {
    task: Task,
    weight: f64,
    cluster: usize,
    bodies: Vec<Morphology>,
    reset: Reset,
    steps: usize,
    fps: f64,
    panel: (u32, u32),
    labels: bool,
    path: PathBuf,
}

/// What the fake does when asked to draw.
#[derive(Clone, Copy)]
enum Answer {
    /// Write a tiny GIF header and return rewards 1, 2, 3, … (one per body).
    Draw,
    /// Return one reward too few.
    ShortRewards,
    /// Fail as a machine without EGL would.
    NoGl,
    /// Fail as a full disk would.
    DiskFull,
}

/// A frame source that counts and records its calls and draws tiny files.
struct Fake {
    answer: Answer,
    seen: Vec<Seen>,
}

impl Fake {
    fn new(answer: Answer) -> Fake {
        Fake {
            answer,
            seen: Vec::new(),
        }
    }
}

/// The tiny "animation" the fake writes.
const TINY: &[u8] = b"GIF89a\x01\x00\x01\x00";

impl FrameSource for Fake {
    fn draw(&mut self, clip: &Clip<'_>, path: &Path) -> Result<Vec<f64>, FrameError> {
        self.seen.push(Seen {
            task: clip.task,
            weight: clip.controller.params[0],
            cluster: clip.controller.cluster,
            bodies: clip.bodies.to_vec(),
            reset: clip.reset,
            steps: clip.steps,
            fps: clip.fps,
            panel: clip.panel,
            labels: clip.labels,
            path: path.to_path_buf(),
        });
        assert!(
            clip.controller
                .params
                .iter()
                .all(|p| *p == clip.controller.params[0]),
            "the controller arrives whole"
        );
        let rewards = (1..=clip.bodies.len()).map(|r| r as f64).collect();
        match self.answer {
            Answer::Draw => {
                fs::write(path, TINY).unwrap();
                Ok(rewards)
            }
            Answer::ShortRewards => {
                fs::write(path, TINY).unwrap();
                Ok((1..clip.bodies.len()).map(|r| r as f64).collect())
            }
            Answer::NoGl => Err(FrameError::Failed(
                "cannot create a headless OpenGL context: no EGL here".into(),
            )),
            Answer::DiskFull => Err(FrameError::DiskFull(
                std::io::Error::from(std::io::ErrorKind::StorageFull).into(),
            )),
        }
    }
}

/// A tree of runs: CartPole's set-size series (|M| = 1 and two seeds of |M| = 16, the lower
/// one of which the gallery must show), decoys of larger sets that are not series runs, and a
/// Biped series of |M| = 4.
fn runs(root: &Path) {
    let cart = registry::CARTPOLE;
    write_run(root, "cartpole/size-1/run-1", &Spec::series(cart, 1, 1, 1));
    write_run(
        root,
        "cartpole/size-16/run-3",
        &Spec::series(cart, 16, 3, 2),
    );
    write_run(
        root,
        "cartpole/size-16/run-2",
        &Spec::series(cart, 16, 2, 2),
    );
    let decoys = [
        Spec {
            algo: evo::Algo::Baseline,
            ..Spec::series(cart, 36, 1, 1)
        },
        Spec {
            status: Status::Running,
            ..Spec::series(cart, 36, 1, 1)
        },
        Spec {
            stop_at_threshold: false,
            ..Spec::series(cart, 36, 1, 1)
        },
        Spec {
            max_evaluations: Some(1000),
            ..Spec::series(cart, 36, 1, 1)
        },
    ];
    for (k, d) in decoys.iter().enumerate() {
        write_run(root, &format!("cartpole/decoy-{k}/run-1"), d);
    }
    write_run(
        root,
        "biped/size-4/run-1",
        &Spec::series(registry::BIPED, 4, 1, 1),
    );
    // Not a run: a stray manifest that does not parse is passed over.
    fs::create_dir_all(root.join("junk")).unwrap();
    fs::write(root.join("junk/manifest.json"), "{").unwrap();
}

/// The bodies of a clip: the cells `picks` of the owned `cells`, then the far corner.
fn bodies(task: Task, cells: &[(usize, usize)], picks: &[usize]) -> Vec<Morphology> {
    let grid = GridSpec::new(task, registry::GridPreset::Reference);
    picks
        .iter()
        .map(|&k| grid.point(cells[k].0, cells[k].1).morph)
        .chain([grid.point(17, 17).morph])
        .collect()
}

#[test]
fn the_gallery_shows_each_tasks_largest_series_run_lowest_seed_each_cluster_on_own_and_unseen_bodies(
) {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("runs");
    runs(&input);
    let out = tmp.path().join("gallery");
    let opts = GalleryOptions::default();
    let mut fake = Fake::new(Answer::Draw);
    let items = gallery::gallery(&input, &out, &opts, &mut fake).unwrap();

    // One clip per cluster of the chosen runs, tasks in the registry's order.
    let cart = cluster_cells(registry::CARTPOLE, 16, 2);
    let biped = cluster_cells(registry::BIPED, 4, 1);
    assert_eq!((cart[0].len(), cart[1].len(), biped[0].len()), (8, 8, 4));
    let clip = |task: Task, weight: f64, cluster: usize, bodies: Vec<Morphology>| Seen {
        task,
        weight,
        cluster,
        bodies,
        reset: Reset::Reference,
        steps: 150,
        fps: 10.0,
        panel: (160, 120),
        labels: true,
        path: out.join(format!("{task}-cluster-{cluster}.gif")),
    };
    let mut expected = vec![
        // |M| = 16, seed 2 (not 3): of 8 owned cells the first, middle and last.
        clip(
            registry::CARTPOLE,
            weight(2, 0),
            0,
            bodies(registry::CARTPOLE, &cart[0], &[0, 3, 7]),
        ),
        clip(
            registry::CARTPOLE,
            weight(2, 1),
            1,
            bodies(registry::CARTPOLE, &cart[1], &[0, 3, 7]),
        ),
        // |M| = 4, one cluster of four cells.
        clip(
            registry::BIPED,
            weight(1, 0),
            0,
            bodies(registry::BIPED, &biped[0], &[0, 1, 3]),
        ),
    ];
    expected.sort_by_key(|s| s.task);
    assert_eq!(fake.seen, expected);

    // The items say what was drawn, where, with the source's rewards.
    assert_eq!(items.len(), 3);
    for (it, seen) in items.iter().zip(&expected) {
        assert_eq!(out.join(&it.file), seen.path);
        assert_eq!(fs::read(&seen.path).unwrap(), TINY);
        assert_eq!(
            it.bodies.iter().map(|b| b.0).collect::<Vec<_>>(),
            seen.bodies
        );
        assert_eq!(
            it.bodies.iter().map(|b| b.1).collect::<Vec<_>>(),
            [true, true, true, false]
        );
        assert_eq!(it.rewards, [1.0, 2.0, 3.0, 4.0]);
    }
    let c0 = items
        .iter()
        .find(|i| i.task == registry::CARTPOLE && i.cluster == 0)
        .unwrap();
    assert_eq!(
        (c0.run.as_path(), c0.set_size),
        (Path::new("cartpole/size-16/run-2"), 16)
    );

    // The section, line for line as `report.md` shows it.
    let md = gallery::markdown(&items, "gallery", opts.steps);
    let b = &expected
        .iter()
        .find(|s| s.task == registry::CARTPOLE)
        .unwrap()
        .bodies;
    let line = format!(
        "- cartpole |M| = 16, cluster 0 (`cartpole/size-16/run-2`): {} trained on (reward 1.0); \
         {} trained on (reward 2.0); {} trained on (reward 3.0); {} unseen (reward 4.0)\n\n  \
         ![cartpole cluster 0](gallery/cartpole-cluster-0.gif)\n",
        b[0], b[1], b[2], b[3]
    );
    assert!(
        md.starts_with(
            "## Gallery\n\nFor the largest learning set of each task (on the paper's grid when \
             a run learned on it, else on a body set): each cluster's controller on up to three \
             of the bodies it was trained on and on one it never saw (the global grid's far \
             corner; for a body-set run that corner placed in the run's body space), the first \
             150 steps from the reference start.\n\n"
        ),
        "{md}"
    );
    assert!(md.contains(&line), "{md}\nwants\n{line}");
    assert_eq!(md.matches("\n- ").count(), 3, "{md}");
}

#[test]
fn fewer_own_cells_than_asked_are_all_shown_and_the_sizes_are_the_options() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("runs");
    write_run(&input, "run-1", &Spec::series(registry::CARTPOLE, 4, 1, 2));
    let opts = GalleryOptions {
        steps: 7,
        fps: 25.0,
        size: (64, 48),
        own_bodies: 5,
    };
    let mut fake = Fake::new(Answer::Draw);
    gallery::gallery(&input, &tmp.path().join("g"), &opts, &mut fake).unwrap();
    let cells = cluster_cells(registry::CARTPOLE, 4, 2);
    assert_eq!(fake.seen.len(), 2);
    for (seen, own) in fake.seen.iter().zip(&cells) {
        assert_eq!(
            seen.bodies,
            bodies(registry::CARTPOLE, own, &[0, 1]),
            "both owned cells, then the unseen one"
        );
        assert_eq!((seen.steps, seen.fps, seen.panel), (7, 25.0, (64, 48)));
    }
}

/// `report.md` as `build` left it, and the gallery appended by `add_to_report`.
fn add(
    input: &Path,
    answer: Answer,
) -> (
    Result<Option<report::Error>, report::Error>,
    Fake,
    String,
    PathBuf,
) {
    let report_dir = input
        .parent()
        .unwrap()
        .join(format!("report-{}", answer as u8));
    fs::create_dir_all(&report_dir).unwrap();
    fs::write(report_dir.join("report.md"), "# Report\n").unwrap();
    let mut fake = Fake::new(answer);
    let r = gallery::add_to_report(input, &report_dir, &GalleryOptions::default(), &mut fake);
    let md = fs::read_to_string(report_dir.join("report.md")).unwrap();
    (r, fake, md, report_dir)
}

#[test]
fn add_to_report_appends_the_section_or_says_why_there_is_none() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("runs");
    runs(&input);

    // Drawn: the section after the report, linking `gallery/…`.
    let (r, fake, md, dir) = add(&input, Answer::Draw);
    assert!(r.unwrap().is_none());
    assert_eq!(fake.seen.len(), 3);
    assert!(
        md.starts_with("# Report\n\n## Gallery\n\nFor the largest"),
        "{md}"
    );
    assert!(md.contains("](gallery/cartpole-cluster-1.gif)"), "{md}");
    assert!(dir.join("gallery/cartpole-cluster-1.gif").is_file());

    // No OpenGL: the report stands, its section says why, the reason comes back; the source is
    // not asked again after its first failure.
    let (r, fake, md, _) = add(&input, Answer::NoGl);
    let e = r.unwrap().expect("the reason the gallery is missing");
    assert!(e.to_string().contains("no EGL here"), "{e}");
    assert!(!e.is_disk_full());
    assert_eq!(fake.seen.len(), 1);
    assert_eq!(
        md,
        "# Report\n\n## Gallery\n\nNot rendered on this machine: cannot create a headless \
         OpenGL context: no EGL here\n"
    );

    // A source that returns too few rewards is a source's bug, said in the section.
    let (r, _, md, _) = add(&input, Answer::ShortRewards);
    let e = r.unwrap().expect("a short reward list is refused");
    assert!(e.to_string().contains("3 rewards for the 4 bodies"), "{e}");
    assert!(
        md.contains("Not rendered on this machine: the frame source returned 3"),
        "{md}"
    );

    // A full disk: the report is not whole, so the error comes back and `report.md` is left
    // as `build` wrote it.
    let (r, fake, md, _) = add(&input, Answer::DiskFull);
    let e = r.expect_err("a full disk fails the report");
    assert!(e.is_disk_full(), "{e}");
    assert_eq!(fake.seen.len(), 1);
    assert_eq!(md, "# Report\n");
}

#[test]
fn without_a_series_run_the_section_says_so_and_nothing_is_drawn() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("runs");
    write_run(
        &input,
        "baseline/run-1",
        &Spec {
            algo: evo::Algo::Baseline,
            ..Spec::series(registry::CARTPOLE, 16, 1, 1)
        },
    );
    let (r, fake, md, dir) = add(&input, Answer::Draw);
    assert!(r.unwrap().is_none());
    assert!(fake.seen.is_empty());
    assert_eq!(
        md,
        "# Report\n\n## Gallery\n\nNo finished run of a set-size or learning-set series to \
         show.\n"
    );
    assert!(!dir.join("gallery").exists());
}

#[test]
fn a_task_learned_on_body_sets_only_shows_its_largest_set_per_limb_bodies_included_and_the_grid_wins_elsewhere(
) {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("runs");
    let ant = registry::ANT;
    let set = |axes: &str| {
        let spec: morph::LatticeSpec = axes.parse().unwrap();
        morph::BodySet::select(ant, "per-leg", &morph::Selection::Lattice(spec, None)).unwrap()
    };
    let rest = "0.2:0:1,0.4:0:1,0.2:0:1,0.4:0:1,0.2:0:1,0.4:0:1";
    let four = set(&format!("0.2:0:1,0.1:0.1:4,{rest}"));
    let two = set(&format!("0.2:0:1,0.1:0.1:2,{rest}"));
    write_body_run(&input, "ant/four/run-1", &Spec::series(ant, 4, 1, 2), &four);
    write_body_run(&input, "ant/two/run-1", &Spec::series(ant, 2, 1, 1), &two);
    // CartPole has a grid series run and a larger body-set run: the grid's is shown.
    let cart = registry::CARTPOLE;
    write_run(
        &input,
        "cartpole/size-4/run-1",
        &Spec::series(cart, 4, 1, 1),
    );
    let nine: morph::LatticeSpec = "0.1:0.2:3,0.5:0.3:3".parse().unwrap();
    let nine =
        morph::BodySet::select(cart, "paper", &morph::Selection::Lattice(nine, None)).unwrap();
    write_body_run(
        &input,
        "cartpole/nine/run-1",
        &Spec::series(cart, 9, 1, 1),
        &nine,
    );

    let out = tmp.path().join("gallery");
    let mut fake = Fake::new(Answer::Draw);
    let items = gallery::gallery(&input, &out, &GalleryOptions::default(), &mut fake).unwrap();
    let runs: Vec<(Task, &Path)> = items.iter().map(|i| (i.task, i.run.as_path())).collect();
    assert_eq!(
        runs,
        [
            (cart, Path::new("cartpole/size-4/run-1")),
            (ant, Path::new("ant/four/run-1")),
            (ant, Path::new("ant/four/run-1")),
        ]
    );
    // Each Ant cluster on its own two learning bodies (per-leg), then the grid's far corner
    // placed in the per-leg space: every leg's upper and lower segment at the corner's values.
    let grid = GridSpec::new(ant, registry::GridPreset::Reference);
    let corner = grid.point(17, 17).morph;
    let (u, l) = (corner.values()[0], corner.values()[1]);
    let unseen = Morphology::checked(ant, four.space, &[u, l, u, l, u, l, u, l]).unwrap();
    let ant_seen: Vec<&Seen> = fake.seen.iter().filter(|s| s.task == ant).collect();
    assert_eq!(ant_seen.len(), 2);
    for (c, seen) in ant_seen.iter().enumerate() {
        let own = &four.bodies[2 * c..2 * c + 2];
        assert_eq!(seen.bodies, [own[0], own[1], unseen], "cluster {c}");
    }
    let md = gallery::markdown(&items, "gallery", 150);
    assert!(
        md.contains(
            "- ant learned on 4 bodies of per-leg (lattice 0.2:0:1,0.1:0.1:4,0.2:0:1,0.4:0:1,\
             0.2:0:1,0.4:0:1,0.2:0:1,0.4:0:1), cluster 0 (`ant/four/run-1`)"
        ),
        "{md}"
    );
    assert!(md.contains("- cartpole |M| = 4, cluster 0"), "{md}");
}
