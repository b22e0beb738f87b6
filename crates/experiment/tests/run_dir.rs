//! A run directory is opened once (issue 25): the lock taken on opening is held through the
//! work done with the handle, the stale temporaries are swept only then, and the work leaves
//! the run an uninterrupted one would.
use std::cell::Cell;
use std::fs;
use std::path::Path;

use experiment::evolve::{self, Event, EvolveOptions, Outcome};
use experiment::{Error, ExperimentConfig, Holds, Overrides, RunDir};

fn cartpole() -> ExperimentConfig {
    let mut cfg = ExperimentConfig::for_task(registry::CARTPOLE);
    cfg.set_size = 4;
    cfg.run.generations = 12;
    cfg.run.seed = 4;
    cfg
}

fn stop_after(n: usize) -> EvolveOptions {
    EvolveOptions {
        stop_after: Some(n),
        ..EvolveOptions::default()
    }
}

fn is_locked(e: Result<RunDir, Error>) -> bool {
    matches!(e, Err(Error::Locked { .. }))
}

/// What a run ended with: its ensemble's files.
fn ensemble(run: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = vec![(
        "clusters.json".to_string(),
        fs::read(run.join("clusters.json")).unwrap(),
    )];
    let mut names: Vec<_> = fs::read_dir(run.join("controllers"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    for n in names {
        let bytes = fs::read(run.join("controllers").join(&n)).unwrap();
        files.push((n, bytes));
    }
    files
}

fn whole(tmp: &Path) -> Vec<(String, Vec<u8>)> {
    let run = tmp.join("whole");
    let r = evolve::start(cartpole(), &run, &EvolveOptions::default(), &mut |_| {}).unwrap();
    assert!(matches!(r, Outcome::Done(_)), "{r:?}");
    ensemble(&run)
}

#[test]
fn the_lock_taken_on_opening_is_held_through_the_work_and_refuses_a_second_opener() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("r");
    fs::create_dir(&run).unwrap();
    let mut dir = RunDir::open(&run).unwrap();
    assert_eq!(dir.holds(), Holds::Nothing);
    assert!(dir.is_locked());
    // Between the look and the work: held.
    assert!(is_locked(RunDir::open(&run)));
    let refused = evolve::start(cartpole(), &run, &EvolveOptions::default(), &mut |_| {});
    assert!(matches!(refused, Err(Error::Locked { .. })), "{refused:?}");
    // During the work: held (the work takes no lock of its own, which this process's second
    // lock would refuse).
    let seen = Cell::new(0);
    let mut watch = |e: Event<'_>| {
        if let Event::Generation { .. } = e {
            assert!(is_locked(RunDir::open(&run)), "released during the work");
            seen.set(seen.get() + 1);
        }
    };
    let r = evolve::start_in(&mut dir, cartpole(), &stop_after(3), &mut watch).unwrap();
    assert_eq!(r, Outcome::Paused { generation: 3 });
    assert_eq!(seen.get(), 3);
    // After the work, while the handle lives: held, and the handle says what is there now.
    assert_eq!(dir.holds(), Holds::Interrupted);
    assert!(is_locked(RunDir::open(&run)));
    let refused = evolve::resume(
        &run,
        &Overrides::default(),
        &EvolveOptions::default(),
        &mut |_| {},
    );
    assert!(matches!(refused, Err(Error::Locked { .. })), "{refused:?}");
    // The same handle continues the run, and it ends as the uninterrupted run.
    let r = evolve::resume_in(
        &mut dir,
        &Overrides::default(),
        &EvolveOptions::default(),
        &mut watch,
    )
    .unwrap();
    assert!(matches!(r, Outcome::Done(_)), "{r:?}");
    assert_eq!(dir.holds(), Holds::Finished);
    assert!(is_locked(RunDir::open(&run)));
    drop(dir);
    assert_eq!(RunDir::open(&run).unwrap().holds(), Holds::Finished);
    assert_eq!(ensemble(&run), whole(tmp.path()));
}

#[test]
fn an_absent_directory_is_made_and_locked_only_when_the_run_is_about_to_be_written() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("deep/r");
    let mut dir = RunDir::open(&run).unwrap();
    assert_eq!(dir.holds(), Holds::Nothing);
    assert!(!dir.is_locked() && !run.exists());
    let mut watch = |e: Event<'_>| {
        if let Event::Started { .. } = e {
            assert!(is_locked(RunDir::open(&run)), "not locked while it runs");
        }
    };
    let r = evolve::start_in(&mut dir, cartpole(), &stop_after(2), &mut watch).unwrap();
    assert_eq!(r, Outcome::Paused { generation: 2 });
    assert!(dir.is_locked());
    assert!(is_locked(RunDir::open(&run)));
}

#[test]
fn opening_says_which_of_the_four_states_a_run_is_in() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("r");
    assert_eq!(RunDir::open(&run).unwrap().holds(), Holds::Nothing);
    evolve::start(cartpole(), &run, &stop_after(2), &mut |_| {}).unwrap();
    assert_eq!(RunDir::open(&run).unwrap().holds(), Holds::Interrupted);
    // Killed before its first checkpoint: manifest `running`, part of a log, no checkpoint.
    let unstarted = tmp.path().join("u");
    fs::create_dir(&unstarted).unwrap();
    fs::copy(run.join("manifest.json"), unstarted.join("manifest.json")).unwrap();
    fs::copy(
        run.join("generations.csv"),
        unstarted.join("generations.csv"),
    )
    .unwrap();
    assert_eq!(RunDir::open(&unstarted).unwrap().holds(), Holds::Unstarted);
    evolve::resume(
        &run,
        &Overrides::default(),
        &EvolveOptions::default(),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(RunDir::open(&run).unwrap().holds(), Holds::Finished);
    // The unstarted run begins again through its handle and ends as the uninterrupted run.
    let mut dir = RunDir::open(&unstarted).unwrap();
    let r = evolve::resume_in(
        &mut dir,
        &Overrides::default(),
        &EvolveOptions::default(),
        &mut |_| {},
    )
    .unwrap();
    assert!(matches!(r, Outcome::Done(_)), "{r:?}");
    assert_eq!(dir.holds(), Holds::Finished);
    assert_eq!(ensemble(&unstarted), ensemble(&run));
}

#[test]
fn stale_temporaries_are_swept_once_on_opening_and_never_by_the_work() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("r");
    evolve::start(cartpole(), &run, &stop_after(2), &mut |_| {}).unwrap();
    let plant = |name: &str| {
        let p = run.join(name);
        fs::write(&p, b"half a file").unwrap();
        p
    };
    let before = [
        plant(".checkpoint.bin.4242.tmp"),
        plant("controllers/.cluster-0.json.4242.tmp"),
    ];
    let mut dir = RunDir::open(&run).unwrap();
    assert_eq!(dir.holds(), Holds::Interrupted);
    let mut swept = dir.swept().to_vec();
    swept.sort();
    assert_eq!(swept, before.to_vec());
    assert!(before.iter().all(|p| !p.exists()));
    // Planted after the sweep (which no writer under the lock would do): the work leaves them,
    // so it swept nothing again.
    let after = [
        plant(".clusters.json.4343.tmp"),
        plant("controllers/.cluster-1.json.4343.tmp"),
    ];
    let r =
        evolve::resume_in(&mut dir, &Overrides::default(), &stop_after(2), &mut |_| {}).unwrap();
    assert_eq!(r, Outcome::Paused { generation: 4 });
    assert!(after.iter().all(|p| p.exists()), "swept again by the work");
    assert_eq!(dir.swept().len(), 2);
}
