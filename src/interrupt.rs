//! Ctrl-C for the long commands (`compare`, `sweep`): a flag their runs look
//! at within 1000 steps. The CLI sets it from SIGINT ([`on_sigint`]); the
//! Python module sets it when the interpreter sees the signal, since a handler
//! that another library installs after ours would leave SIGINT ours no more.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::{Context, Result};

/// `f` with a flag that SIGINT sets while it runs.
pub fn on_sigint<T>(f: impl FnOnce(&AtomicBool) -> Result<T>) -> Result<T> {
    let stop = Arc::new(AtomicBool::new(false));
    let sig = signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&stop))
        .context("installing the SIGINT handler")?;
    let r = f(&stop);
    signal_hook::low_level::unregister(sig);
    r
}

/// `work` on a thread of its own, waited for until `stop` is set (looked at
/// every 50 ms): its result, or `None` once stopped, the work then left to end
/// unseen. For work that does not look at the flag itself.
pub fn unless_stopped<T: Send + 'static>(
    stop: &AtomicBool,
    work: impl FnOnce() -> T + Send + 'static,
) -> Result<Option<T>> {
    use std::sync::atomic::Ordering;
    use std::sync::mpsc::{self, RecvTimeoutError};
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(work());
    });
    loop {
        match rx.recv_timeout(std::time::Duration::from_millis(50)) {
            Ok(v) => return Ok(Some(v)),
            Err(RecvTimeoutError::Timeout) if stop.load(Ordering::SeqCst) => return Ok(None),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => anyhow::bail!("the work's thread failed"),
        }
    }
}
