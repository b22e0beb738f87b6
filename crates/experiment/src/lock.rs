//! The run directory's exclusive lock: an OS file lock on `RUN/.lock`, released by the
//! operating system when the holder exits or dies, so a crashed run never blocks its own
//! resume. The holder writes its process id into the file for the refusal message.

use std::fs;
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

use crate::Error;

/// A held lock; dropping it releases the lock.
#[derive(Debug)]
pub struct RunLock {
    file: fs::File,
    path: PathBuf,
}

impl RunLock {
    /// Take the lock of `dir` (which must exist) without waiting.
    ///
    /// # Errors
    /// [`Error::Locked`] naming the holder's pid when another process has it, [`Error::Io`]
    /// when the lock file cannot be opened.
    pub fn acquire(dir: &Path) -> Result<RunLock, Error> {
        let path = dir.join(runfmt::paths::LOCK);
        // Never through a symbolic link: the pid written below would truncate its target.
        let mut opts = fs::OpenOptions::new();
        opts.read(true).write(true).create(true).truncate(false);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            opts.custom_flags(libc::O_NOFOLLOW);
        }
        let mut file = opts.open(&path).map_err(|e| {
            let link = fs::symlink_metadata(&path).is_ok_and(|m| m.file_type().is_symlink());
            if link {
                Error::run_dir(
                    dir,
                    format!(
                        "has a symbolic link as its lock file {}: refusing to write through it \
                         (remove the link)",
                        path.display()
                    ),
                )
            } else {
                Error::io(format!("cannot open {}", path.display()), e)
            }
        })?;
        match file.try_lock() {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                let mut pid = String::new();
                let _ = file.read_to_string(&mut pid);
                let pid = pid.trim();
                return Err(Error::Locked {
                    dir: dir.to_path_buf(),
                    pid: if pid.is_empty() {
                        "?".into()
                    } else {
                        pid.into()
                    },
                });
            }
            Err(fs::TryLockError::Error(e)) => {
                return Err(Error::io(format!("cannot lock {}", path.display()), e))
            }
        }
        file.set_len(0)
            .and_then(|()| file.rewind())
            .and_then(|()| write!(file, "{}", std::process::id()))
            .and_then(|()| file.sync_data())
            .map_err(|e| Error::io(format!("cannot write {}", path.display()), e))?;
        Ok(RunLock { file, path })
    }

    /// Whether another process holds the lock of `dir` right now.
    pub fn is_held(dir: &Path) -> bool {
        let path = dir.join(runfmt::paths::LOCK);
        let Ok(file) = fs::OpenOptions::new().read(true).write(true).open(&path) else {
            return false;
        };
        match file.try_lock() {
            Ok(()) => {
                let _ = file.unlock();
                false
            }
            Err(_) => true,
        }
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        let _ = self.file.unlock();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_holder_is_refused_and_a_released_lock_is_free() {
        let dir = tempfile::tempdir().unwrap();
        let a = RunLock::acquire(dir.path()).unwrap();
        assert!(RunLock::is_held(dir.path()));
        let e = RunLock::acquire(dir.path()).unwrap_err().to_string();
        assert!(e.contains(&std::process::id().to_string()), "{e}");
        drop(a);
        assert!(!RunLock::is_held(dir.path()));
        let _b = RunLock::acquire(dir.path()).unwrap();
    }
}
