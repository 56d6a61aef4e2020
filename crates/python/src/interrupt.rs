//! Long calls with the GIL released that Ctrl-C still interrupts. Python runs signal handlers
//! only on its main thread while that thread holds the GIL, so the work runs on a thread of
//! its own and the calling thread wakes every [`POLL`] to let Python check its signals; on
//! `KeyboardInterrupt` it raises the stop flag the work polls and waits for the work to
//! unwind. The engine has no cancellation of its own, so the work's observers stop it: their
//! per-step callbacks call [`Stop::check`], which unwinds the work's thread (never the
//! caller's) with a payload the panic hook does not see.

use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

use pyo3::prelude::*;

/// How often the calling thread lets Python look at its signals.
const POLL: Duration = Duration::from_millis(50);

/// The stop flag a piece of work polls.
#[derive(Debug)]
pub struct Stop<'a>(&'a AtomicBool);

/// The payload a stopped work unwinds with.
struct Stopped;

impl Stop<'_> {
    /// Unwinds the work if the caller was interrupted.
    pub fn check(&self) {
        if self.0.load(Ordering::Relaxed) {
            resume_unwind(Box::new(Stopped));
        }
    }

    /// Whether the caller was interrupted (for async work that returns instead of unwinding).
    pub fn stopped(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Runs `work` with the GIL released, answering Python's signals meanwhile: a
/// `KeyboardInterrupt` (or any exception a signal handler raises) stops the work and is
/// raised here. A panic of the work becomes a `PanicException`, as PyO3 makes of any panic.
pub fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&Stop<'_>) -> T + Send,
) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    let done = (Mutex::new(false), Condvar::new());
    std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            let out = catch_unwind(AssertUnwindSafe(|| work(&Stop(&stop))));
            let (lock, ready) = &done;
            *lock.lock().unwrap_or_else(|e| e.into_inner()) = true;
            ready.notify_all();
            out
        });
        let mut raised = None;
        loop {
            let finished = py.detach(|| {
                let (lock, ready) = &done;
                let guard = lock.lock().unwrap_or_else(|e| e.into_inner());
                let (guard, _) = ready
                    .wait_timeout_while(guard, POLL, |finished| !*finished)
                    .unwrap_or_else(|e| e.into_inner());
                *guard
            });
            if finished {
                break;
            }
            if let Err(e) = py.check_signals() {
                stop.store(true, Ordering::Relaxed);
                raised = Some(e);
                break;
            }
        }
        let outcome = py.detach(|| worker.join());
        match (raised, outcome) {
            (Some(e), _) => Err(e),
            (None, Ok(Ok(value))) => Ok(value),
            (None, Ok(Err(payload)) | Err(payload)) => resume_unwind(payload),
        }
    })
}
