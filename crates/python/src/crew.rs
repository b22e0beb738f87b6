//! A vector env's helper threads: a few threads kept for one vector env that run a borrowed
//! closure beside the calling thread, each step, and spin a little between steps.
//!
//! Why not rayon's pool: on this kind of two-core virtual machine a rayon job's round trip
//! (wake a parked worker, block the caller until the job ends, wake the caller) took 26–75 µs
//! (median, measured 2026-12-24 with a concurrent build on the other core) and a spinning
//! thread's 0.15 µs. A vector step of 16 MuJoCo envs takes 0.5–3 ms on two threads, so rayon's
//! round trip alone cost 2–10 % of its 2-thread scaling, and a CartPole step (a few µs) could
//! never pay for it. Here a helper that finished a step spins for [`IDLE_SPIN`] waiting for the
//! next (a Python loop's step comes well within it), then parks until woken; the caller spins
//! for the helpers' last envs instead of blocking.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a helper spins after a step for the next before it parks. Both spins yield the
/// core every 64 turns, so that on a machine busy with other work they take little from it.
const IDLE_SPIN: Duration = Duration::from_micros(300);

/// The closure of the step under way, its lifetime erased ([`Crew::run`] says why that holds).
#[derive(Clone, Copy)]
struct Job(*const (dyn Fn() + Sync + 'static));

// SAFETY: a `Job` points to a `dyn Fn() + Sync`, which any thread may call through a shared
// reference; it is only dereferenced while `Crew::run` keeps the closure alive.
unsafe impl Send for Job {}

/// What the caller and the helpers share.
struct Shared {
    /// Steps published so far; a helper runs each one once.
    epoch: AtomicU64,
    /// Helpers that have not yet finished the step under way.
    running: AtomicUsize,
    /// Helpers parked (or about to park) on `wake`.
    parked: AtomicUsize,
    /// A helper's call panicked during the step under way.
    panicked: AtomicBool,
    quit: AtomicBool,
    job: Mutex<Option<Job>>,
    lock: Mutex<()>,
    wake: Condvar,
}

/// `n` helper threads (none: [`Crew::run`] calls the closure in the calling thread alone).
pub(crate) struct Crew {
    shared: Arc<Shared>,
    helpers: Vec<JoinHandle<()>>,
}

impl Crew {
    /// A crew of `n` helpers, or the error of a thread that could not be started.
    pub(crate) fn new(n: usize) -> std::io::Result<Crew> {
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            running: AtomicUsize::new(0),
            parked: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
            quit: AtomicBool::new(false),
            job: Mutex::new(None),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        });
        let mut crew = Crew {
            shared,
            helpers: Vec::new(),
        };
        for i in 0..n {
            let s = Arc::clone(&crew.shared);
            let h = std::thread::Builder::new()
                .name(format!("generalist-vec-{i}"))
                .spawn(move || helper(&s))?;
            crew.helpers.push(h);
        }
        Ok(crew)
    }

    /// Threads that run a step: the helpers and the caller.
    pub(crate) fn threads(&self) -> usize {
        self.helpers.len() + 1
    }

    /// Call `f` once in every helper and once in the calling thread, all at once; return when
    /// every call has returned (an error if a call panicked; a panic of the caller's own call
    /// goes on once the helpers are done).
    pub(crate) fn run(&self, f: &(dyn Fn() + Sync)) -> Result<(), String> {
        let s = &*self.shared;
        if !self.helpers.is_empty() {
            // SAFETY: only the lifetime is erased. The helpers dereference the pointer only
            // between seeing the new epoch and counting themselves out of `running`, and this
            // function does not return, nor unwind (the caller's own call is caught below),
            // before `running` is back to 0: `f` outlives every use.
            let job = Job(unsafe {
                std::mem::transmute::<*const (dyn Fn() + Sync + '_), *const (dyn Fn() + Sync)>(f)
            });
            *s.job.lock().unwrap_or_else(PoisonError::into_inner) = Some(job);
            s.running.store(self.helpers.len(), Ordering::SeqCst);
            s.epoch.fetch_add(1, Ordering::SeqCst);
            if s.parked.load(Ordering::SeqCst) > 0 {
                let _g = s.lock.lock().unwrap_or_else(PoisonError::into_inner);
                s.wake.notify_all();
            }
        }
        let mine = catch_unwind(AssertUnwindSafe(f));
        let mut spins = 0u32;
        while s.running.load(Ordering::SeqCst) > 0 {
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(64) {
                // Gives the core away if the machine has other work for it (a helper of ours
                // that it took away); returns at once if not.
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
        if let Err(p) = mine {
            std::panic::resume_unwind(p);
        }
        if s.panicked.swap(false, Ordering::SeqCst) {
            return Err("a helper thread of the vector env panicked while stepping (a bug: please report it with the task and bodies)".into());
        }
        Ok(())
    }
}

impl Drop for Crew {
    fn drop(&mut self) {
        let s = &*self.shared;
        s.quit.store(true, Ordering::SeqCst);
        {
            let _g = s.lock.lock().unwrap_or_else(PoisonError::into_inner);
            s.wake.notify_all();
        }
        for h in self.helpers.drain(..) {
            let _ = h.join();
        }
    }
}

/// A helper's life: wait for each new epoch (spinning, then parked), run its job once.
fn helper(s: &Shared) {
    let mut seen = 0u64;
    loop {
        let t0 = Instant::now();
        let mut spins = 0u32;
        loop {
            if s.quit.load(Ordering::SeqCst) {
                return;
            }
            if s.epoch.load(Ordering::SeqCst) != seen {
                break;
            }
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(64) && t0.elapsed() <= IDLE_SPIN {
                std::thread::yield_now();
            } else if spins.is_multiple_of(64) {
                let mut g = s.lock.lock().unwrap_or_else(PoisonError::into_inner);
                s.parked.fetch_add(1, Ordering::SeqCst);
                // Parked is counted before the epoch is read again, and the caller bumps the
                // epoch before it reads parked: one of the two sees the other's write.
                while s.epoch.load(Ordering::SeqCst) == seen && !s.quit.load(Ordering::SeqCst) {
                    g = s.wake.wait(g).unwrap_or_else(PoisonError::into_inner);
                }
                s.parked.fetch_sub(1, Ordering::SeqCst);
            } else {
                std::hint::spin_loop();
            }
        }
        seen = s.epoch.load(Ordering::SeqCst);
        let job = *s.job.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(Job(f)) = job {
            // SAFETY: `Crew::run` published this job for the epoch just seen and keeps the
            // closure alive until this helper leaves `running` below.
            let f = unsafe { &*f };
            if catch_unwind(AssertUnwindSafe(f)).is_err() {
                s.panicked.store(true, Ordering::SeqCst);
            }
        }
        s.running.fetch_sub(1, Ordering::SeqCst);
    }
}
