//! The worker threads of the parallel commands (`compare --jobs`, `sweep
//! --threads`, `claims --threads`). Results do not depend on the count (each
//! run is seeded by its own index), only the wall time does.

use anyhow::{bail, Context, Result};

/// Most worker threads a command starts. Each is an OS thread with its own
/// stack, and the runs are CPU-bound, so more threads than cores only add
/// switching; a count in the billions would be created one by one until the
/// system refused.
pub const MAX_THREADS: usize = 1024;

/// A pool of `n` threads, or one per core when `n` is `None`; `flag` names the
/// option in the error.
pub fn build(flag: &str, n: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = n {
        if !(1..=MAX_THREADS).contains(&n) {
            bail!("{flag}: {n} worker threads; give 1 to {MAX_THREADS}, or leave it out for one per core");
        }
        pool = pool.num_threads(n);
    }
    pool.build().context("starting the worker threads")
}
