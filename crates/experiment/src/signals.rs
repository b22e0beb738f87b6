//! Stopping a run cleanly on a signal: SIGTERM (a scheduler's stop), SIGINT (Ctrl-C), SIGHUP
//! (the terminal or ssh session went away) and SIGUSR2 (Slurm's `--signal=B:USR2@…` warning
//! before a time limit) set a flag that the evolve
//! driver checks after every generation; it then writes a checkpoint and returns
//! [`crate::Outcome::Interrupted`], and the command exits with [`EXIT_RESUME`]. A second
//! SIGINT, SIGTERM or SIGHUP while the first is being handled ends the process at once, saying
//! so, with status [`EXIT_SECOND_SIGNAL`] (the last checkpoint stays valid); a SIGUSR2 followed
//! by one SIGTERM does not.

use std::sync::atomic::{AtomicBool, AtomicI32, AtomicPtr, AtomicUsize, Ordering};
use std::sync::Arc;

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGUSR2};

use crate::Error;

/// Exit status of a run that stopped on a signal after writing its checkpoint: "resume me"
/// (`EX_TEMPFAIL` of sysexits.h). Scheduler wrappers requeue on it.
pub const EXIT_RESUME: u8 = 75;

/// How a command ended, as its exit status tells a shell or a scheduler wrapper.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// Everything asked for is done: status 0.
    Done,
    /// Stopped on a signal with everything checkpointed: run it again to continue (status
    /// [`EXIT_RESUME`]; wrappers requeue on it).
    Resume,
    /// Something failed: status 1.
    Failed,
}

impl Ending {
    /// The exit status.
    pub fn code(self) -> u8 {
        match self {
            Ending::Done => 0,
            Ending::Resume => EXIT_RESUME,
            Ending::Failed => 1,
        }
    }
}

/// Exit status when a second stop signal ends the process at once (128 + SIGINT, as shells
/// report an interrupted command).
pub const EXIT_SECOND_SIGNAL: i32 = 130;

/// What the process says when a second stop signal ends it at once while it evolves a run
/// ([`Interrupt::checkpointing`]).
const SECOND_SIGNAL: &str = "\ngeneralist: a second stop signal: stopped at once, without a new \
    checkpoint; the last checkpoint stays valid (continue with --resume)\n";

/// What it says when a second stop signal ends any other command at once.
const SECOND_SIGNAL_ELSEWHERE: &str =
    "\ngeneralist: a second stop signal: stopped at once; what was written before stays\n";

/// Whether a run is being evolved (a checkpoint is what a stop writes): which message a second
/// signal prints.
static CHECKPOINTING: AtomicBool = AtomicBool::new(false);

/// Whether input is being read ([`Interrupt::reading`]): a stop signal then ends the process
/// at once (a read can block on a pipe with no writer, and nothing is written before it
/// ends), saying [`READING_MESSAGE`].
static READING: AtomicBool = AtomicBool::new(false);

/// What a stop signal while reading says: a leaked, never freed buffer (set before
/// [`READING`] is raised, so a handler that sees the flag sees the message).
static READING_MESSAGE: AtomicPtr<u8> = AtomicPtr::new(std::ptr::null_mut());
static READING_LEN: AtomicUsize = AtomicUsize::new(0);

/// While it lives, a stop signal ends the process at once (see [`Interrupt::reading`]).
#[derive(Debug)]
pub struct Reading(());

impl Drop for Reading {
    fn drop(&mut self) {
        READING.store(false, Ordering::SeqCst);
    }
}

/// While it lives, a second stop signal says the last checkpoint stays valid (see
/// [`Interrupt::checkpointing`]).
#[derive(Debug)]
pub struct Checkpointing(bool);

impl Drop for Checkpointing {
    fn drop(&mut self) {
        CHECKPOINTING.store(self.0, Ordering::SeqCst);
    }
}

/// A flag raised by a stop signal, and which signal raised it first.
#[derive(Clone, Debug, Default)]
pub struct Interrupt {
    flag: Arc<AtomicBool>,
    /// The number of the first stop signal (0: none).
    first: Arc<AtomicI32>,
}

impl Interrupt {
    /// A flag no signal raises (raise it yourself with [`raise`](Self::raise)).
    pub fn new() -> Self {
        Self::default()
    }

    /// A flag raised by SIGTERM, SIGINT, SIGHUP and SIGUSR2 (see the module docs).
    ///
    /// # Errors
    /// [`Error::Io`] when the handlers cannot be installed.
    pub fn from_signals() -> Result<Self, Error> {
        let flag = Arc::new(AtomicBool::new(false));
        // A flag of its own for "a TERM or INT came": the shutdown fires on the second of
        // those only. A USR2 before a TERM is the normal course under Slurm (the warning,
        // then the scheduler's own TERM to every process of the job) and must not end the
        // process before its checkpoint is written.
        let hard = Arc::new(AtomicBool::new(false));
        let install = |r: std::io::Result<signal_hook::SigId>| {
            r.map(drop)
                .map_err(|e| Error::io("cannot install a signal handler", e))
        };
        for sig in [SIGTERM, SIGINT, SIGHUP] {
            // Order matters: the shutdown only fires once `hard` is already set, i.e. on the
            // second of these signals.
            let h = Arc::clone(&hard);
            // SAFETY: the action runs in a signal handler and does only async-signal-safe
            // things: atomic loads, write(2) to stderr of a static buffer or of the leaked
            // (never freed, never changed once published) reading message, and _exit(2).
            let id = unsafe {
                signal_hook::low_level::register(sig, move || {
                    if READING.load(Ordering::SeqCst) {
                        let ptr = READING_MESSAGE.load(Ordering::SeqCst);
                        if !ptr.is_null() {
                            libc::write(2, ptr.cast(), READING_LEN.load(Ordering::SeqCst));
                        }
                        libc::_exit(EXIT_SECOND_SIGNAL);
                    }
                    if h.load(Ordering::SeqCst) {
                        let msg = if CHECKPOINTING.load(Ordering::SeqCst) {
                            SECOND_SIGNAL.as_bytes()
                        } else {
                            SECOND_SIGNAL_ELSEWHERE.as_bytes()
                        };
                        libc::write(2, msg.as_ptr().cast(), msg.len());
                        libc::_exit(EXIT_SECOND_SIGNAL);
                    }
                })
            };
            install(id)?;
            install(signal_hook::flag::register(sig, Arc::clone(&hard)))?;
        }
        let first = Arc::new(AtomicI32::new(0));
        for sig in [SIGTERM, SIGINT, SIGHUP, SIGUSR2] {
            let f = Arc::clone(&first);
            // SAFETY: the action runs in a signal handler and does only an atomic
            // compare-exchange, which is async-signal-safe. Registered before the flag, so
            // that a loop that sees the flag also sees which signal raised it.
            let id = unsafe {
                signal_hook::low_level::register(sig, move || {
                    let _ = f.compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst);
                })
            };
            install(id)?;
            install(signal_hook::flag::register(sig, Arc::clone(&flag)))?;
        }
        Ok(Interrupt { flag, first })
    }

    /// Whether a stop was asked for.
    pub fn is_raised(&self) -> bool {
        self.flag.load(Ordering::Relaxed)
    }

    /// What asked for the stop: the first stop signal's name (`SIGTERM`, `SIGINT`, `SIGHUP`,
    /// `SIGUSR2`), `request` when it was raised without a signal, `None` when nothing did.
    pub fn cause(&self) -> Option<&'static str> {
        if !self.is_raised() {
            return None;
        }
        Some(match self.first.load(Ordering::SeqCst) {
            SIGTERM => "SIGTERM",
            SIGINT => "SIGINT",
            SIGHUP => "SIGHUP",
            SIGUSR2 => "SIGUSR2",
            _ => "request",
        })
    }

    /// The flag itself, for loops in crates that do not know this type (rendering).
    pub fn flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.flag)
    }

    /// Ask for a stop.
    pub fn raise(&self) {
        self.flag.store(true, Ordering::Relaxed);
    }

    /// Run `read` (reading a command's input: a body file, which may be huge or a pipe with
    /// no writer) so that the first stop signal ends the process at once, saying
    /// `generalist: stopped by SIGNAL while reading WHAT; nothing was written` (with the
    /// handlers of [`from_signals`](Self::from_signals); without them a signal does nothing
    /// here). Status [`EXIT_SECOND_SIGNAL`].
    pub fn reading<T>(&self, what: &str, read: impl FnOnce() -> T) -> T {
        let _guard = self.reading_guard(what);
        read()
    }

    /// The guard of [`reading`](Self::reading).
    pub fn reading_guard(&self, what: &str) -> Reading {
        let msg: &'static [u8] = Box::leak(
            format!(
                "\ngeneralist: stopped by a signal while reading {what}; nothing was written\n"
            )
            .into_bytes()
            .into_boxed_slice(),
        );
        READING.store(false, Ordering::SeqCst);
        READING_LEN.store(msg.len(), Ordering::SeqCst);
        READING_MESSAGE.store(msg.as_ptr().cast_mut(), Ordering::SeqCst);
        READING.store(true, Ordering::SeqCst);
        Reading(())
    }

    /// While the guard lives, a second stop signal says that the last checkpoint stays
    /// valid (the evolve driver holds it); otherwise it says only that the command stopped.
    pub fn checkpointing(&self) -> Checkpointing {
        Checkpointing(CHECKPOINTING.swap(true, Ordering::SeqCst))
    }
}
