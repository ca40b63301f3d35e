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
