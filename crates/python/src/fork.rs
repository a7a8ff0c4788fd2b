//! Fork safety. `fang` and `optimize` run their starts on rayon's global thread pool; a process
//! forked after that pool started (Python's `multiprocessing` with the fork start method)
//! inherits the pool's bookkeeping but none of its threads, and its first parallel call would
//! wait forever. A `pthread_atfork` handler marks the child, and every computation of a
//! forked process runs in a thread pool of its own (built for the call: a few hundred µs,
//! paid only after a fork). Sweeps build their own pool anyway.

use std::sync::Once;
use std::sync::atomic::{AtomicBool, Ordering};

static FORKED: AtomicBool = AtomicBool::new(false);
static REGISTER: Once = Once::new();

extern "C" fn child_after_fork() {
    // async-signal-safe: one atomic store
    FORKED.store(true, Ordering::Relaxed);
}

/// Installs the child handler (once per process).
pub fn register() {
    REGISTER.call_once(|| {
        #[cfg(unix)]
        // SAFETY: the handler only stores to an atomic, which is async-signal-safe
        unsafe {
            libc::pthread_atfork(None, None, Some(child_after_fork));
        }
    });
}

/// Runs `f`, in a fresh rayon pool when this process is a fork.
pub fn guarded<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    if !FORKED.load(Ordering::Relaxed) {
        return f();
    }
    match rayon::ThreadPoolBuilder::new().build() {
        Ok(pool) => pool.install(f),
        Err(_) => f(),
    }
}
