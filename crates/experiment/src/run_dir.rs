//! A run directory opened once for the work done in it: its lock taken, the temporary files a
//! killed process left swept, and what it holds said, all held until the handle is dropped.

use std::fs;
use std::path::{Path, PathBuf};

use runfmt::{paths, Manifest, Status};

use crate::lock::RunLock;
use crate::Error;

/// What a run directory holds, as [`RunDir::open`] found it (and as the work done through the
/// handle left it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Holds {
    /// Nothing: the directory is absent, or empty but for its lock file.
    Nothing,
    /// A run that never reached its first checkpoint: a manifest that says `running` and no
    /// checkpoint (killed within its first moments, or its first checkpoint refused by a full
    /// disk). There is nothing to continue: it begins again.
    Unstarted,
    /// A run to continue: a manifest that is not `done`, with the checkpoint it resumes from (a
    /// missing or damaged checkpoint, or a manifest that cannot be read, is what resuming it
    /// reports).
    Interrupted,
    /// A finished run: its manifest says `done`.
    Finished,
    /// Not a run: a file, or a directory of files without a manifest.
    Other,
}

/// A run directory opened for work. While the handle lives the directory's lock is held, so
/// what [`RunDir::holds`] says stays true for the work done through it (`evolve::start_in`,
/// `evolve::resume_in`, `score::evaluate_in`): no other process can start, resume or sweep it
/// in between.
///
/// An absent directory is not locked (there is nothing to lock yet): starting a run in it
/// creates it, and locks it, when the run's first file is about to be written.
#[derive(Debug)]
pub struct RunDir {
    path: PathBuf,
    holds: Holds,
    lock: Option<RunLock>,
    swept: Vec<PathBuf>,
}

impl RunDir {
    /// Open the run directory `path`: take its lock, remove the temporary files a killed
    /// process left (in it and in its `controllers/`), and classify what it holds.
    ///
    /// What cannot be a run is classified without touching it (no lock file is made in it):
    /// an absent path ([`Holds::Nothing`]), a file, or a directory of files with neither a
    /// manifest nor a lock file, say a directory given by mistake ([`Holds::Other`]).
    ///
    /// # Errors
    /// [`Error::Locked`] naming the holder when another process has the directory (wait for
    /// it or stop it); [`Error::RunDir`] for a lock file that is a symbolic link; [`Error::Io`]
    /// or [`Error::Files`] when the directory cannot be listed or a stale temporary file cannot
    /// be removed.
    pub fn open(path: &Path) -> Result<RunDir, Error> {
        let mut dir = RunDir {
            path: path.to_path_buf(),
            holds: Holds::Nothing,
            lock: None,
            swept: Vec::new(),
        };
        if !path.exists() {
            return Ok(dir);
        }
        let bare = !path.is_dir()
            || (!path.join(paths::MANIFEST).is_file()
                && fs::symlink_metadata(path.join(paths::LOCK)).is_err()
                && holds_files(path)?);
        if bare {
            dir.holds = Holds::Other;
            return Ok(dir);
        }
        dir.lock_and_look()?;
        Ok(dir)
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// What the directory holds.
    pub fn holds(&self) -> Holds {
        self.holds
    }

    /// Whether this handle holds the directory's lock (every opened directory but an absent
    /// one and what is not a run).
    pub fn is_locked(&self) -> bool {
        self.lock.is_some()
    }

    /// The stale temporary files removed when the directory was opened (under its lock, before
    /// it was classified); they are swept only then.
    pub fn swept(&self) -> &[PathBuf] {
        &self.swept
    }

    /// Take the lock, sweep the stale temporaries, classify.
    fn lock_and_look(&mut self) -> Result<(), Error> {
        self.lock = Some(RunLock::acquire(&self.path)?);
        self.swept
            .extend(runfmt::atomic::remove_stale_temps(&self.path)?);
        // Never through a symbolic link: nothing outside the run is removed (the run itself
        // refuses the link when it writes its ensemble).
        let controllers = self.path.join(paths::CONTROLLERS);
        if fs::symlink_metadata(&controllers).is_ok_and(|m| m.is_dir()) {
            self.swept
                .extend(runfmt::atomic::remove_stale_temps(&controllers)?);
        }
        self.holds = classify(&self.path)?;
        Ok(())
    }

    /// Make an absent directory (and the directories above it) and lock it; what it holds is
    /// looked at again, under the lock, in case another process made it in between. A
    /// directory already locked by this handle is left as it is.
    pub(crate) fn create(&mut self) -> Result<(), Error> {
        if self.lock.is_some() {
            return Ok(());
        }
        fs::create_dir_all(&self.path)
            .map_err(|e| Error::io(format!("cannot create {}", self.path.display()), e))?;
        self.lock_and_look()
    }

    /// Remove a run's manifest and log, under the lock this handle holds, so that it begins
    /// again (a run that died before its first checkpoint left nothing else to continue); then
    /// what is left is classified.
    pub(crate) fn clear_run(&mut self) -> Result<(), Error> {
        debug_assert!(self.lock.is_some(), "cleared without the lock");
        for name in [paths::MANIFEST, paths::GENERATIONS] {
            let p = self.path.join(name);
            if p.exists() {
                fs::remove_file(&p)
                    .map_err(|e| Error::io(format!("cannot remove {}", p.display()), e))?;
            }
        }
        self.holds = classify(&self.path)?;
        Ok(())
    }

    /// Record what the work done through the handle left.
    pub(crate) fn set_holds(&mut self, holds: Holds) {
        self.holds = holds;
    }

    /// Look at what the directory holds now (under the lock, after work that failed).
    pub(crate) fn reclassify(&mut self) {
        if self.path.exists() {
            if let Ok(h) = classify(&self.path) {
                self.holds = h;
            }
        }
    }
}

/// What the existing directory `dir` holds.
fn classify(dir: &Path) -> Result<Holds, Error> {
    if !holds_files(dir)? {
        return Ok(Holds::Nothing);
    }
    if !dir.join(paths::MANIFEST).is_file() {
        return Ok(Holds::Other);
    }
    let status = Manifest::<runfmt::ConfigDoc>::read(dir)
        .ok()
        .map(|m| m.status);
    Ok(match status {
        Some(Status::Done) => Holds::Finished,
        Some(Status::Running) if !dir.join(paths::CHECKPOINT).exists() => Holds::Unstarted,
        _ => Holds::Interrupted,
    })
}

/// Whether `dir` holds anything but a lock file.
fn holds_files(dir: &Path) -> Result<bool, Error> {
    let entries =
        fs::read_dir(dir).map_err(|e| Error::io(format!("cannot list {}", dir.display()), e))?;
    Ok(entries.flatten().any(|e| e.file_name() != paths::LOCK))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A manifest with `status`, as `evolve` writes it.
    fn manifest_with(dir: &Path, status: Status) {
        let mut cfg = crate::ExperimentConfig::for_task(registry::CARTPOLE);
        cfg.set_size = 1;
        let mut m = crate::evolve::new_manifest(&cfg).unwrap();
        m.status = status;
        m.write(dir).unwrap();
    }

    #[test]
    fn opening_classifies_what_the_directory_holds() {
        let tmp = tempfile::tempdir().unwrap();
        let at = |name: &str| tmp.path().join(name);

        let absent = RunDir::open(&at("absent")).unwrap();
        assert_eq!(absent.holds(), Holds::Nothing);
        assert!(
            !absent.is_locked() && !at("absent").exists(),
            "nothing made"
        );

        fs::create_dir(at("empty")).unwrap();
        let empty = RunDir::open(&at("empty")).unwrap();
        assert_eq!(empty.holds(), Holds::Nothing);
        assert!(empty.is_locked());

        fs::create_dir(at("unstarted")).unwrap();
        manifest_with(&at("unstarted"), Status::Running);
        assert_eq!(
            RunDir::open(&at("unstarted")).unwrap().holds(),
            Holds::Unstarted
        );

        fs::create_dir(at("interrupted")).unwrap();
        manifest_with(&at("interrupted"), Status::Running);
        fs::write(at("interrupted").join(paths::CHECKPOINT), b"state").unwrap();
        assert_eq!(
            RunDir::open(&at("interrupted")).unwrap().holds(),
            Holds::Interrupted
        );

        fs::create_dir(at("finished")).unwrap();
        manifest_with(&at("finished"), Status::Done);
        assert_eq!(
            RunDir::open(&at("finished")).unwrap().holds(),
            Holds::Finished
        );

        // Not runs, and left untouched: no lock file is made in them.
        fs::create_dir(at("papers")).unwrap();
        fs::write(at("papers").join("notes.txt"), "mine").unwrap();
        let other = RunDir::open(&at("papers")).unwrap();
        assert_eq!(other.holds(), Holds::Other);
        assert!(!other.is_locked());
        assert!(!at("papers").join(paths::LOCK).exists());
        fs::write(at("file"), "x").unwrap();
        assert_eq!(RunDir::open(&at("file")).unwrap().holds(), Holds::Other);
    }

    #[test]
    fn a_second_opener_is_refused_while_the_handle_lives() {
        let tmp = tempfile::tempdir().unwrap();
        let run = tmp.path().join("r");
        fs::create_dir(&run).unwrap();
        manifest_with(&run, Status::Running);
        let held = RunDir::open(&run).unwrap();
        let e = RunDir::open(&run).unwrap_err();
        assert!(matches!(e, Error::Locked { .. }), "{e}");
        assert!(RunLock::is_held(&run));
        drop(held);
        assert_eq!(RunDir::open(&run).unwrap().holds(), Holds::Unstarted);
    }

    #[test]
    fn stale_temporaries_are_swept_once_when_the_directory_is_opened() {
        let tmp = tempfile::tempdir().unwrap();
        let run = tmp.path().join("r");
        fs::create_dir_all(run.join(paths::CONTROLLERS)).unwrap();
        manifest_with(&run, Status::Running);
        let stale = [
            run.join(".clusters.json.4242.tmp"),
            run.join(paths::CONTROLLERS)
                .join(".cluster-0.json.4242.tmp"),
        ];
        for p in &stale {
            fs::write(p, b"half").unwrap();
        }
        let mut dir = RunDir::open(&run).unwrap();
        let mut swept = dir.swept().to_vec();
        swept.sort();
        assert_eq!(swept, stale.to_vec());
        assert_eq!(dir.holds(), Holds::Unstarted);
        // Work through the handle does not sweep again.
        let later = run.join(".generations.csv.4343.tmp");
        fs::write(&later, b"half").unwrap();
        dir.clear_run().unwrap();
        dir.create().unwrap();
        assert!(later.exists());
        assert_eq!(dir.swept().len(), 2);
        // What the cleared run left (its controllers/ and that file) is not nothing.
        assert_eq!(dir.holds(), Holds::Other);
    }

    #[test]
    fn files_without_a_manifest_or_a_lock_are_not_touched() {
        let tmp = tempfile::tempdir().unwrap();
        let run = tmp.path().join("r");
        fs::create_dir(&run).unwrap();
        let temp = run.join(".manifest.json.4242.tmp");
        fs::write(&temp, b"half").unwrap();
        let dir = RunDir::open(&run).unwrap();
        assert_eq!(dir.holds(), Holds::Other);
        assert!(!dir.is_locked() && dir.swept().is_empty() && temp.exists());
        assert!(!run.join(paths::LOCK).exists());
    }

    #[test]
    fn a_directory_that_held_only_its_lock_and_stale_temporaries_holds_nothing() {
        let tmp = tempfile::tempdir().unwrap();
        let run = tmp.path().join("r");
        fs::create_dir(&run).unwrap();
        drop(RunLock::acquire(&run).unwrap());
        fs::write(run.join(".manifest.json.4242.tmp"), b"half").unwrap();
        let dir = RunDir::open(&run).unwrap();
        assert_eq!(dir.holds(), Holds::Nothing);
        assert_eq!(dir.swept().len(), 1);
    }
}
