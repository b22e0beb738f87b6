//! Ctrl-C during a long native call: the work runs on a worker thread without the GIL while
//! the calling thread — the one Python delivers signals to — checks for them every
//! [`POLL`]; a signal raises the work's [`Interrupt`], waits for it to give up (the episodes
//! under way finish, no new one starts, nothing is written), and raises Python's exception
//! (`KeyboardInterrupt` for SIGINT) instead of returning the work's result.

use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use experiment::Interrupt;
use pyo3::prelude::*;

/// How often the calling thread checks for signals while the work runs.
pub(crate) const POLL: Duration = Duration::from_millis(20);

/// `work(interrupt)` on a worker thread with the GIL released — one of `pool`'s when given (no
/// thread to start: a call costs a wake-up, some microseconds), else a scoped thread of its own
/// — its result once done; or, when a signal handler raises (Python's SIGINT handler raises
/// `KeyboardInterrupt`) while it runs, that exception after `work` has returned (it must watch
/// `interrupt` to give up early).
pub(crate) fn interruptible<T, W>(
    py: Python<'_>,
    pool: Option<&rayon::ThreadPool>,
    work: W,
) -> PyResult<T>
where
    T: Send,
    W: FnOnce(&Interrupt) -> T + Send,
{
    let interrupt = Interrupt::new();
    let flag = &interrupt;
    py.detach(move || {
        let (tx, rx) = mpsc::channel();
        // The receiver outlives the worker: each scope joins it before returning.
        let job = move || {
            let _ = tx.send(work(flag));
        };
        match pool {
            Some(p) => p.in_place_scope(|s| {
                s.spawn(move |_| job());
                wait(&rx, flag)
            }),
            None => std::thread::scope(|s| {
                s.spawn(job);
                wait(&rx, flag)
            }),
        }
    })
}

/// The work's result from `rx`, checking for signals every [`POLL`] meanwhile: on the first
/// that raises, raise `interrupt` and return the signal's exception once the work is done.
fn wait<T>(rx: &mpsc::Receiver<T>, interrupt: &Interrupt) -> PyResult<T> {
    let mut raised: Option<PyErr> = None;
    loop {
        match rx.recv_timeout(POLL) {
            Ok(done) => {
                return match raised {
                    Some(e) => Err(e),
                    None => Ok(done),
                }
            }
            Err(RecvTimeoutError::Timeout) => {
                if raised.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        interrupt.raise();
                        raised = Some(e);
                    }
                }
            }
            // The worker panicked: the scope's join passes the panic on (PyO3 makes it a
            // `PanicException`).
            Err(RecvTimeoutError::Disconnected) => {
                return Err(crate::errors::SimulationError::new_err(
                    "the native worker thread stopped without a result",
                ))
            }
        }
    }
}
