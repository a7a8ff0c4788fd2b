//! A sign of life for long single computations: after a second of work, a spinner with the
//! elapsed time on stderr, when stderr is a terminal (never in pipes, files or tests). Sweeps
//! and `reproduce` draw their own progress bars. Ctrl-C is not intercepted anywhere, so it
//! ends a computation at once (sweeps resume from their checkpoint).

use std::io::IsTerminal;
use std::sync::mpsc::{RecvTimeoutError, Sender, channel};
use std::thread::JoinHandle;
use std::time::Duration;

/// Shows the spinner from one second after [`Busy::start`] until it is dropped.
pub struct Busy {
    done: Option<Sender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl Busy {
    /// Starts the clock; `what` is the spinner's message.
    pub fn start(what: String) -> Busy {
        if !std::io::stderr().is_terminal() {
            return Busy {
                done: None,
                thread: None,
            };
        }
        let (tx, rx) = channel::<()>();
        let thread = std::thread::spawn(move || {
            // finished (or dropped) within the first second: nothing is drawn
            if rx.recv_timeout(Duration::from_secs(1)) != Err(RecvTimeoutError::Timeout) {
                return;
            }
            let bar = indicatif::ProgressBar::new_spinner();
            if let Ok(style) = indicatif::ProgressStyle::with_template("{spinner} {msg}, {elapsed}")
            {
                bar.set_style(style);
            }
            bar.set_message(what);
            bar.enable_steady_tick(Duration::from_millis(200));
            let _ = rx.recv();
            bar.finish_and_clear();
        });
        Busy {
            done: Some(tx),
            thread: Some(thread),
        }
    }
}

impl Drop for Busy {
    fn drop(&mut self) {
        // dropping the sender wakes the thread whether it is waiting or drawing
        self.done.take();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
