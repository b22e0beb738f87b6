//! Stopping a run cleanly on a signal: SIGTERM (a scheduler's stop), SIGINT (Ctrl-C) and
//! SIGUSR2 (Slurm's `--signal=B:USR2@…` warning before a time limit) set a flag that the evolve
//! driver checks after every generation; it then writes a checkpoint and returns
//! [`crate::Outcome::Interrupted`], and the command exits with [`EXIT_RESUME`]. A second
//! SIGINT or SIGTERM while the first is being handled ends the process at once (the last
//! checkpoint stays valid).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use signal_hook::consts::{SIGINT, SIGTERM, SIGUSR2};

use crate::Error;

/// Exit status of a run that stopped on a signal after writing its checkpoint: "resume me"
/// (`EX_TEMPFAIL` of sysexits.h). Scheduler wrappers requeue on it.
pub const EXIT_RESUME: u8 = 75;

/// A flag raised by a stop signal.
#[derive(Clone, Debug, Default)]
pub struct Interrupt(Arc<AtomicBool>);

impl Interrupt {
    /// A flag no signal raises (raise it yourself with [`raise`](Self::raise)).
    pub fn new() -> Self {
        Self::default()
    }

    /// A flag raised by SIGTERM, SIGINT and SIGUSR2 (see the module docs).
    ///
    /// # Errors
    /// [`Error::Io`] when the handlers cannot be installed.
    pub fn from_signals() -> Result<Self, Error> {
        let flag = Arc::new(AtomicBool::new(false));
        for sig in [SIGTERM, SIGINT] {
            // Order matters: the conditional shutdown only fires once the flag is already set.
            signal_hook::flag::register_conditional_shutdown(sig, 1, Arc::clone(&flag))
                .map_err(|e| Error::io("cannot install a signal handler", e))?;
        }
        for sig in [SIGTERM, SIGINT, SIGUSR2] {
            signal_hook::flag::register(sig, Arc::clone(&flag))
                .map_err(|e| Error::io("cannot install a signal handler", e))?;
        }
        Ok(Interrupt(flag))
    }

    /// Whether a stop was asked for.
    pub fn is_raised(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// Ask for a stop.
    pub fn raise(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
}
