//! The one place run files are written: through a temporary file in the same directory that
//! is synced, renamed over the target and whose directory is then synced, so a reader (or a
//! resumed run after a crash) sees either the old file or the new one, never a mix.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::Error;

/// Suffix of temporary files; [`remove_stale_temps`] removes what a killed writer left.
const TMP_SUFFIX: &str = ".tmp";

fn tmp_path(path: &Path) -> PathBuf {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    dir.join(format!(".{name}.{}{TMP_SUFFIX}", std::process::id()))
}

/// Write `bytes` to `path` atomically and durably: temporary file, `fsync`, rename, `fsync` of
/// the directory. On any error the temporary file is removed and the target is untouched.
///
/// # Errors
/// [`Error::Io`] naming the file whose write, sync or rename failed (e.g. a full disk).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let tmp = tmp_path(path);
    // A temporary name that exists (a crash's leftover, or a symbolic link someone placed) is
    // removed, never written through: the new file is created exclusively.
    match fs::symlink_metadata(&tmp) {
        Ok(_) => fs::remove_file(&tmp).map_err(|e| Error::io(&tmp, e))?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(Error::io(&tmp, e)),
    }
    let result = (|| {
        let mut f = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| Error::io(&tmp, e))?;
        f.write_all(bytes).map_err(|e| Error::io(&tmp, e))?;
        f.sync_all().map_err(|e| Error::io(&tmp, e))?;
        drop(f);
        fs::rename(&tmp, path).map_err(|e| Error::io(path, e))?;
        sync_dir(path.parent().unwrap_or(Path::new(".")))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Create `root/sub` (and the directories between) as real directories: a symbolic link at
/// any level below `root` is refused, so nothing a run writes lands outside it. `root` itself
/// may be a link (a study kept on another disk).
///
/// # Errors
/// [`Error::Invalid`] naming the link, [`Error::Io`] when a directory cannot be created.
pub fn real_dir(root: &Path, sub: &Path) -> Result<std::path::PathBuf, Error> {
    let mut at = root.to_path_buf();
    for part in sub.components() {
        at.push(part);
        // Make it first and look after: another process (a task of the same job array) may
        // make it at the same moment, and an existing entry is checked like any other.
        if let Err(e) = fs::create_dir(&at) {
            if e.kind() != std::io::ErrorKind::AlreadyExists {
                return Err(Error::io(&at, e));
            }
        }
        match fs::symlink_metadata(&at) {
            Ok(m) if m.file_type().is_symlink() => {
                return Err(Error::invalid(
                    &at,
                    "is a symbolic link inside a run or study directory: refusing to write \
                     through it (replace it with a directory)",
                ))
            }
            Ok(m) if m.is_dir() => {}
            Ok(_) => return Err(Error::invalid(&at, "is not a directory")),
            Err(e) => return Err(Error::io(&at, e)),
        }
    }
    Ok(at)
}

/// `fsync` a directory, so that a rename or a new file in it survives a crash.
///
/// # Errors
/// [`Error::Io`] naming the directory.
pub fn sync_dir(dir: &Path) -> Result<(), Error> {
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    fs::File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| Error::io(dir, e))
}

/// Remove the temporary files a killed writer left in `dir` (not recursive). Returns what was
/// removed. Call it only while holding the run's lock: another live writer's temporary file
/// would be removed too.
///
/// # Errors
/// [`Error::Io`] when the directory cannot be listed or a file cannot be removed.
pub fn remove_stale_temps(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut removed = Vec::new();
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(removed),
        Err(e) => return Err(Error::io(dir, e)),
    };
    for entry in entries {
        let entry = entry.map_err(|e| Error::io(dir, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && name.ends_with(TMP_SUFFIX) && entry.path().is_file() {
            fs::remove_file(entry.path()).map_err(|e| Error::io(entry.path(), e))?;
            removed.push(entry.path());
        }
    }
    Ok(removed)
}

/// The largest run file read (a table of every controller on a million bodies fits): anything
/// larger, or a stream without end, is refused before it is read whole.
pub const MAX_RUN_FILE_BYTES: u64 = 4 << 30;

/// Read a whole run file, naming it in the error: a regular file (never through a symbolic
/// link), at most [`MAX_RUN_FILE_BYTES`].
///
/// # Errors
/// [`Error::Missing`] (with `hint`) when absent, [`Error::Invalid`] for a link or a file over
/// the bound, [`Error::Io`] otherwise.
pub fn read(path: &Path, hint: &str) -> Result<Vec<u8>, Error> {
    read_run_file(path, hint, MAX_RUN_FILE_BYTES)
}

/// [`read`] with the bound `max` bytes.
///
/// # Errors
/// As [`read`].
pub fn read_run_file(path: &Path, hint: &str, max: u64) -> Result<Vec<u8>, Error> {
    // A run file is a regular file: a symbolic link (to /etc/passwd, say) is not read.
    if fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
        return Err(Error::invalid(
            path,
            "is a symbolic link: run files are read only from regular files inside the run \
             directory",
        ));
    }
    read_at_most(path, hint, max)
}

/// Read the file `path` (a run file, or one a user gave: a configuration, a setup script), at
/// most `max` bytes: the bound is checked while reading, so a stream without end
/// (`/dev/zero`) or a huge file is refused after `max` bytes, not read into memory whole.
///
/// # Errors
/// [`Error::Missing`] (with `hint`) when absent; [`Error::Invalid`] for more than `max`
/// bytes, naming the bound; [`Error::Io`] otherwise (a directory, say).
pub fn read_at_most(path: &Path, hint: &str, max: u64) -> Result<Vec<u8>, Error> {
    use std::io::Read;
    let file = match fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(Error::Missing {
                path: path.to_path_buf(),
                hint: if hint.is_empty() {
                    String::new()
                } else {
                    format!(": {hint}")
                },
            })
        }
        Err(e) => return Err(Error::io(path, e)),
    };
    // (A directory fails to be read, with the system's reason.)
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    if meta.is_file() && meta.len() > max {
        return Err(too_large(path, max));
    }
    let mut bytes = Vec::new();
    file.take(max + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > max {
        return Err(too_large(path, max));
    }
    Ok(bytes)
}

fn too_large(path: &Path, max: u64) -> Error {
    Error::invalid(
        path,
        format!(
            "holds more than {max} bytes, the most such a file is read for (or is a stream \
             without end, like /dev/zero): give the file itself"
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_replace_and_leave_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = fs::read_dir(dir.path()).unwrap().flatten().collect();
        assert_eq!(names.len(), 1);
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_stale_temps_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        write_atomic(&p, b"kept").unwrap();
        // A target that is a directory cannot be replaced by a file: the rename fails.
        let d = dir.path().join("sub");
        fs::create_dir(&d).unwrap();
        fs::write(d.join("x"), b"").unwrap();
        assert!(write_atomic(&d, b"new").is_err());
        assert_eq!(fs::read(&p).unwrap(), b"kept");
        fs::write(dir.path().join(".a.json.999.tmp"), b"half").unwrap();
        let removed = remove_stale_temps(dir.path()).unwrap();
        assert_eq!(removed.len(), 1);
        assert!(remove_stale_temps(dir.path()).unwrap().is_empty());
        assert!(read(&dir.path().join("none"), "hint")
            .unwrap_err()
            .is_missing());
    }

    #[test]
    fn real_dirs_made_at_once_by_many_writers_all_succeed() {
        // Tasks of one job array make the same group directory at the same moment.
        for round in 0..20 {
            let dir = tempfile::tempdir().unwrap();
            let barrier = std::sync::Barrier::new(8);
            std::thread::scope(|s| {
                let handles: Vec<_> = (0..8)
                    .map(|k| {
                        let (root, barrier) = (dir.path(), &barrier);
                        s.spawn(move || {
                            barrier.wait();
                            real_dir(root, &Path::new("size-1/run").join(format!("run-{k}")))
                        })
                    })
                    .collect();
                for h in handles {
                    let made = h.join().unwrap();
                    assert!(made.is_ok(), "round {round}: {made:?}");
                }
            });
        }
        let dir = tempfile::tempdir().unwrap();
        std::os::unix::fs::symlink(dir.path(), dir.path().join("link")).unwrap();
        assert!(real_dir(dir.path(), Path::new("link/x")).is_err());
        fs::write(dir.path().join("file"), b"").unwrap();
        assert!(real_dir(dir.path(), Path::new("file/x")).is_err());
    }
}
