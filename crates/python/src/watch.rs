//! Long calls without the GIL, interruptible by Ctrl-C.
//!
//! Python runs signal handlers only on the main thread, and only when that thread runs Python
//! code: a computation holding the main thread would see Ctrl-C only when it returns. So a
//! long call runs on a worker thread while the calling thread, GIL released, waits for it in
//! slices of [`POLL`] and calls `PyErr_CheckSignals` between them: a KeyboardInterrupt (or any
//! exception a signal handler raises) is raised within [`POLL`] of the signal. The library
//! has no cancellation points inside a single command, so the interrupted computation runs to
//! its end on its thread and its result is dropped; a sweep stops between points instead
//! (`crate::sweep`). Workers are kept for the next call ([`IDLE`]). A call runs on the
//! calling thread instead (no hand-over to a worker, which at small sizes costs about as much
//! as the computation) when [`crate::commands`] estimates it at a few milliseconds at most (a
//! Ctrl-C then waits for it), or when the caller is not the main thread (signals never reach
//! it).

use pyo3::prelude::*;
use std::sync::{Mutex, mpsc};
use std::time::Duration;

/// How often the waiting thread looks at Python's signal flags.
pub const POLL: Duration = Duration::from_millis(50);

/// A computation's result, or the message of its panic.
type Outcome<T> = Result<T, String>;

/// Runs `f` without the GIL: on the calling thread when `short`, else on a worker thread
/// watched for signals.
pub fn run<T, F>(py: Python<'_>, short: bool, f: F) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    if short || !on_main_thread() {
        return Ok(py.detach(f));
    }
    let (tx, rx) = mpsc::sync_channel::<Outcome<T>>(1);
    let job: Job = Box::new(move || {
        let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
            .map_err(|p| panic_message(&p));
        // the caller may have gone (interrupted): the result is dropped
        let _ = tx.send(out);
    });
    dispatch(job)
        .map_err(|e| crate::errors::message(format!("cannot start a worker thread: {e}")))?;
    let mut rx = rx;
    loop {
        // the receiver moves in and out: `detach` wants what it borrows to be `Sync`
        let (got, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
        rx = back;
        match got {
            Ok(Ok(v)) => return Ok(v),
            Ok(Err(panic)) => return Err(internal(&panic)),
            Err(mpsc::RecvTimeoutError::Timeout) => py.check_signals()?,
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(internal("the worker thread ended without a result"));
            }
        }
    }
}

type Job = Box<dyn FnOnce() + Send>;

/// An idle worker: the sending end of its job queue, and the process it was started in (a
/// fork inherits the list but not the threads).
struct Worker {
    jobs: mpsc::Sender<Job>,
    pid: u32,
}

/// Idle workers, kept (at most [`IDLE_MAX`]) so that a call reuses a thread and its
/// allocator's warm pages instead of starting one: a new thread's first large solve pays for
/// faulting in fresh memory (benches/README.md, "Python bindings"). Never waited on: a
/// lock held by another thread (or by a thread that did not survive a fork) means a new
/// worker instead.
static IDLE: Mutex<Vec<Worker>> = Mutex::new(Vec::new());
const IDLE_MAX: usize = 8;

fn dispatch(job: Job) -> std::io::Result<()> {
    let pid = std::process::id();
    let mut job = job;
    if let Ok(mut idle) = IDLE.try_lock() {
        while let Some(w) = idle.pop() {
            if w.pid != pid {
                continue;
            }
            match w.jobs.send(job) {
                Ok(()) => return Ok(()),
                Err(mpsc::SendError(back)) => job = back,
            }
        }
    }
    let (tx, rx) = mpsc::channel::<Job>();
    tx.send(job).expect("the receiver is alive");
    std::thread::Builder::new()
        .name("peristalsis-call".into())
        .spawn(move || {
            for job in rx.iter() {
                job();
                let back = Worker {
                    jobs: tx.clone(),
                    pid,
                };
                match IDLE.try_lock() {
                    Ok(mut idle) if idle.len() < IDLE_MAX => idle.push(back),
                    _ => return,
                }
            }
        })?;
    Ok(())
}

/// Whether the calling thread is the process's main thread (where Python delivers signals).
pub fn on_main_thread() -> bool {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: both calls only read the caller's ids
        unsafe { libc::getpid() == libc::gettid() }
    }
    #[cfg(not(target_os = "linux"))]
    {
        true
    }
}

pub fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".into())
}

pub fn internal(what: &str) -> PyErr {
    pyo3::exceptions::PyRuntimeError::new_err(format!(
        "peristalsis: internal error ({what}); please report it with the call that caused it"
    ))
}
