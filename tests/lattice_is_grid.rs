//! A lattice equal to the paper's k×k learning grid is the grid: a run learned on it
//! (`--lattice`) is bit for bit the run of `--set-size k²`, under every schedule and both
//! readings of `--incremental-order` and `--walk-neighbourhood`, on CartPole and Hopper, for
//! every set size the grid allows up to 64 (short runs with a short patience, so clusters
//! branch and walks move on parts of the set too).
use std::path::Path;

mod common;

use common::{ensemble, generalist, generations_without_wall};

/// `--lattice` of the task's reference grid's first k×k block.
fn grid_lattice(task: registry::Task, k: usize) -> String {
    let axes = task.info().grid(registry::GridPreset::Reference);
    format!(
        "{}:{}:{k},{}:{}:{k}",
        axes.start[0], axes.step[0], axes.start[1], axes.step[1]
    )
}

/// The runs of `flags` on the grid and on the lattice, compared.
fn compare(task: registry::Task, k: usize, flags: &[&str], tmp: &Path) {
    let name = format!("{task} k = {k} {flags:?}");
    let size = (k * k).to_string();
    let lattice = grid_lattice(task, k);
    let run = |source: &[&str], dir: &str| {
        let out = tmp.join(dir);
        let mut args = vec!["evolve", "--task", task.name()];
        args.extend_from_slice(source);
        args.extend_from_slice(flags);
        args.extend(["--out", out.to_str().unwrap(), "-q"]);
        generalist(&args).unwrap_or_else(|e| panic!("{name} {source:?}: {e}"));
        out
    };
    let grid = run(&["--set-size", &size], "grid");
    let lat = run(&["--lattice", &lattice], "lattice");
    // The cell of lattice body b is (b / k, b % k): the lattice lists its first axis
    // outermost, as the grid lists its cells.
    let cell = |b: usize| (b / k, b % k);
    let (g, l) = (ensemble(&grid), ensemble(&lat));
    assert_eq!(
        g.clusters.clusters.len(),
        l.clusters.clusters.len(),
        "{name}: clusters"
    );
    for (gc, lc) in g.clusters.clusters.iter().zip(&l.clusters.clusters) {
        let cells: Vec<(usize, usize)> = lc
            .cells
            .iter()
            .map(|&(b, j)| {
                assert_eq!(j, 0, "{name}");
                cell(b)
            })
            .collect();
        assert_eq!(gc.cells, cells, "{name}: cluster {}", gc.cluster);
        assert_eq!(
            (gc.generations, gc.evaluations, gc.stop),
            (lc.generations, lc.evaluations, lc.stop),
            "{name}"
        );
        assert_eq!(
            gc.generalist_mean.to_bits(),
            lc.generalist_mean.to_bits(),
            "{name}"
        );
    }
    for (a, b) in g.controllers.iter().zip(&l.controllers) {
        let bits = |p: &[f64]| p.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.params), bits(&b.params), "{name}: controller");
    }
    let unassigned: Vec<(usize, usize)> = l
        .clusters
        .unassigned
        .iter()
        .map(|&(b, _)| cell(b))
        .collect();
    assert_eq!(g.clusters.unassigned, unassigned, "{name}");
    // generations.csv: every column alike but the cell's indices (i, j) against (b, 0).
    let (gl, ll) = (
        generations_without_wall(&grid),
        generations_without_wall(&lat),
    );
    assert_eq!(gl.lines().count(), ll.lines().count(), "{name}");
    let mut moved = false;
    for (k_line, (a, b)) in gl.lines().zip(ll.lines()).enumerate().skip(1) {
        let (a, b): (Vec<&str>, Vec<&str>) = (a.split(',').collect(), b.split(',').collect());
        assert_eq!(
            (&a[..2], &a[4..]),
            (&b[..2], &b[4..]),
            "{name}: generation {k_line}"
        );
        let bi: usize = b[2].parse().unwrap();
        assert_eq!(
            (a[2], a[3]),
            (&*cell(bi).0.to_string(), &*cell(bi).1.to_string())
        );
        moved |= k_line > 1 && b[2] != "0";
    }
    assert!(moved || k == 1, "{name}: the schedule never left body 0");
    std::fs::remove_dir_all(grid).unwrap();
    std::fs::remove_dir_all(lat).unwrap();
}

/// Every schedule, each reading of each switch (walk1 has one: its moves of one step are the
/// same under both readings of `--walk-neighbourhood`, which is refused there).
const SCHEDULES: [&[&str]; 6] = [
    &[
        "--schedule",
        "incremental",
        "--incremental-order",
        "param2-fastest",
    ],
    &[
        "--schedule",
        "incremental",
        "--incremental-order",
        "param1-fastest",
    ],
    &["--schedule", "random"],
    &["--schedule", "walk1"],
    &["--schedule", "walk5", "--walk-neighbourhood", "compass"],
    &["--schedule", "walk5", "--walk-neighbourhood", "up-to"],
];

#[test]
fn a_cartpole_lattice_equal_to_the_grid_runs_as_the_grid() {
    let tmp = tempfile::tempdir().unwrap();
    for k in 1..=8 {
        // One body: every schedule trains on it, and the schedule flags are refused.
        let schedules: &[&[&str]] = if k == 1 { &[&[]] } else { &SCHEDULES };
        for s in schedules {
            let mut flags = vec!["--generations", "8", "--patience", "2", "--seed", "3"];
            flags.extend_from_slice(s);
            compare(registry::CARTPOLE, k, &flags, tmp.path());
        }
    }
}

#[test]
fn a_hopper_lattice_equal_to_the_grid_runs_as_the_grid() {
    let tmp = tempfile::tempdir().unwrap();
    // CartPole walks every size; a MuJoCo task the smallest with a centre, edges and corners
    // (3 × 3) and the paper's largest (8 × 8), which keeps the test under a minute.
    for k in [3, 8] {
        for s in SCHEDULES {
            let mut flags = vec!["--generations", "4", "--patience", "1", "--seed", "5"];
            flags.extend_from_slice(s);
            compare(registry::HOPPER, k, &flags, tmp.path());
        }
    }
}
